"""Landmark names across marker sets, overrides, and the error when one is missing."""
from __future__ import annotations

import numpy as np
import pytest

from conftest import shared_file
from pipeline.errors import MissingLandmarkError
from pipeline.io.c3d import read_c3d
from pipeline.io.landmarks import landmark, resolve
from pipeline.trial import Trial


@pytest.mark.parametrize("names, canon", [
    (["LHEE", "LTOE", "LASI"], {"LHEE": 0, "LTOE": 1, "LASI": 2}),
    (["L.Heel", "L.MT2", "L.ASIS"], {"LHEE": 0, "LTOE": 1, "LASI": 2}),
    (["left heel", "left toe", "left asis"], {"LHEE": 0, "LTOE": 1, "LASI": 2}),
    (["l heel", "l toe", "l asis"], {"LHEE": 0, "LTOE": 1, "LASI": 2}),            # Davis
    (["l heel", "l met", "r met", "r heel"], {"LHEE": 0, "LTOE": 1, "RTOE": 2, "RHEE": 3}),  # Davis toes
    (["R Heel", "R Knee", "R ASIS"], {"RHEE": 0, "RKNE": 1, "RASI": 2}),
    (["L_FCC", "L_FM1", "L_IAS"], {"LHEE": 0, "LTOE": 1, "LASI": 2}),
    (["LCAL", "LMT2", "LASI"], {"LHEE": 0, "LTOE": 1, "LASI": 2}),
])
def test_common_marker_sets(names, canon):
    found = resolve(names)
    assert {k: found[k] for k in canon} == canon


def test_override_and_empty_markers():
    assert resolve(["HeelL", "LHEE"], {"LHEE": "HeelL"})["LHEE"] == 0
    # SACR is present but never seen; the later VSAC alias with data wins
    assert resolve(["SACR", "VSAC"], None, np.array([False, True]))["SACR"] == 1


def test_missing_landmark_names_file_and_landmark():
    t = Trial(markers=np.zeros((3, 1, 3)), marker_names=["XYZ"], point_rate=100, source="lab/trial.c3d")
    with pytest.raises(MissingLandmarkError) as e:
        landmark(t, "LHEE")
    assert "lab/trial.c3d" in str(e.value) and "LHEE" in str(e.value)


@pytest.mark.parametrize("rel, expected", [
    ("opensim/walking2.c3d", {"LHEE", "RHEE", "LTOE", "RTOE", "LASI", "RPSI"}),
    ("gaitkit/fukuchi_WBDS19walkT01.c3d", {"LHEE", "RHEE", "LTOE", "RTOE", "LASI", "RPSI", "LKNE", "LANK"}),
    ("c3dorg/newwalk.c3d", {"LHEE", "RTOE", "LASI", "SACR", "LKNE"}),
])
def test_real_marker_sets_resolve(rel, expected):
    t = read_c3d(shared_file(rel))
    assert expected <= set(resolve(t.marker_names))


def _sides(left: dict) -> dict:
    """A left-side table and its right side: ``l `` → ``r ``, ``L`` → ``R`` / ``r`` as the protocol writes it."""
    out = dict(left)
    for canon, label in left.items():
        if canon[0] != "L":
            continue
        if label.startswith("l "):
            out["R" + canon[1:]] = "r " + label[2:]
        elif label.endswith("_study") and "." not in label:
            out["R" + canon[1:]] = "r" + label[1:]              # OpenCap: L_knee_study, r_knee_study
        else:
            out["R" + canon[1:]] = "R" + label[1:]
    return out


PROTOCOLS = {   # canonical → the protocol's own label
    "BTS / Davis": _sides({"LASI": "l asis", "LPSI": "l psis", "LTHI": "l bar 1", "LKNE": "l knee 1",
                           "LTIB": "l bar 2", "LANK": "l mall", "LHEE": "l heel", "LTOE": "l met"}),
    "OpenCap": _sides({"LASI": "L.ASIS_study", "LPSI": "L.PSIS_study", "LKNE": "L_knee_study",
                       "LANK": "L_ankle_study", "LHEE": "L_calc_study", "LTOE": "L_toe_study"}),
    "ISB": _sides({"LASI": "L_IAS", "LPSI": "L_IPS", "LKNE": "L_FLE", "LANK": "L_FAL", "LHEE": "L_FCC",
                   "LTOE": "L_FM2"}),
    "IOR": _sides({"LASI": "LASIS", "LPSI": "LPSIS", "LKNE": "LLE", "LANK": "LLM", "LHEE": "LCA", "LTOE": "LSMH"}),
    "OpenSim": _sides({"LASI": "L.ASIS", "LPSI": "L.PSIS", "LKNE": "L.Knee.Lat", "LANK": "L.Ankle.Lat",
                       "LHEE": "L.Heel", "LTOE": "L.Toe.Tip"}),
}


@pytest.mark.parametrize("protocol", sorted(PROTOCOLS))
def test_a_protocol_s_names_on_a_renamed_copy_of_the_default_data(protocol):
    """The default data's walk with its markers renamed to a protocol's labels: every landmark the pipeline
    needs resolves to the same marker, and the legs' joint centres are the same to the bit."""
    from pipeline.kinematics.joint_centres import leg_joint_centres
    from tests.conftest import ROOT

    t = read_c3d(ROOT / "raw" / "S01_normal_01.c3d")
    t.subject_height_m = 1.85
    before = resolve(t.marker_names)
    centres = leg_joint_centres(t)
    table = PROTOCOLS[protocol]
    assert set(table) <= set(before)
    label_of = {before[c]: lab for c, lab in table.items()}
    t.marker_names = [label_of.get(i, n) for i, n in enumerate(t.marker_names)]
    after = resolve(t.marker_names)
    assert {c: after.get(c) for c in table} == {c: before[c] for c in table}
    again = leg_joint_centres(t)
    assert all(np.array_equal(again[k], centres[k], equal_nan=True) for k in centres)
    assert resolve(["sacrum", "V.Sacral"])["SACR"] == 0


def test_a_label_the_names_miss_is_named_by_an_option(tmp_path, capsys):
    """The default walk with its knee markers under a lab's own labels: ingest → demo stops on the knee with one
    line naming --landmarks and the file's closest labels; with ``--landmarks`` (or ``--landmarks-file``) it
    gives a demonstration; a name the pipeline does not use is one error naming the option."""
    from pipeline.io.trc import write_trc
    from stages import demo as demo_stage
    from stages import events as events_stage
    from stages import ingest as ingest_stage
    from tests.conftest import ROOT

    t = read_c3d(ROOT / "raw" / "S01_normal_01.c3d")
    t.marker_names = [{"LKNE": "KneeLatL", "RKNE": "KneeLatR"}.get(n, n) for n in t.marker_names]
    trc = tmp_path / "walk.trc"
    write_trc(t, trc)

    def chain(*extra):
        out = tmp_path / f"run{len(extra)}"
        code = ingest_stage.cli(["-q", str(trc), "-o", str(out / "T.npz"), "--height", "1.85", *extra])
        if code == 0:
            code = events_stage.cli(["-q", str(out / "T.npz"), "--method", "auto", "-o", str(out / "e" / "T.json")])
        if code == 0:
            code = demo_stage.cli(["-q", str(out / "T.npz"), "--events-dir", str(out / "e"), "-o", str(out / "d.npz")])
        return code, capsys.readouterr().err.strip().splitlines()

    code, err = chain()
    assert code == 2 and len(err) == 1 and ("LKNE" in err[0] or "RKNE" in err[0])
    assert "--landmarks" in err[0] and "'KneeLat" in err[0]
    assert chain("--landmarks", "LKNE=KneeLatL", "RKNE=KneeLatR")[0] == 0
    (tmp_path / "names.toml").write_text('[landmarks]\nLKNE = "KneeLatL"\nRKNE = "KneeLatR"\n')
    assert chain("--landmarks-file", str(tmp_path / "names.toml"))[0] == 0
    code, err = chain("--landmarks", "KNEE=KneeLatL")
    assert code == 2 and len(err) == 1 and err[0].startswith("error: --landmarks:") and "KNEE" in err[0]
