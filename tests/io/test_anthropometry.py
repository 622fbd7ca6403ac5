"""The subject's stature and mass from each source a capture can carry (pipeline/io/anthropometry.py), as ingest
takes them: the user's options, a C3D's PROCESSING or SUBJECT group, a Vicon .mp beside the file, the static
trial, an estimate from the legs' markers, the defaults; each recorded with its source."""
from __future__ import annotations

import json

import pytest

from pipeline.io.c3d import read_c3d
from pipeline.io.trc import write_trc
from stages import ingest as ingest_stage
from tests.conftest import ROOT, shared_file


def _ingest(tmp_path, src, *extra) -> dict:
    out = tmp_path / "t" / "T.npz"
    assert ingest_stage.cli(["-q", str(src), "-o", str(out), *extra]) == 0
    doc = json.loads(out.with_suffix(".json").read_text())
    return doc["meta"]["anthropometry"] | {"_height": doc["subject_height_m"]}


@pytest.mark.parametrize("rel, height, mass, source", [
    ("btk/PiG_Motion3_FF.c3d", 1.760, 74.0, "C3D PROCESSING:Height"),
    ("pycgm/Movement_trial.c3d", 1.679, 85.0, "C3D PROCESSING:Height"),
    ("c3dorg/Eb015pi.c3d", 1.63, 82.7, "C3D SUBJECT:HEIGHT"),
])
def test_the_file_s_own_stature_and_mass(tmp_path, rel, height, mass, source):
    a = _ingest(tmp_path, shared_file(rel))
    assert a["height_m"]["value"] == pytest.approx(height, abs=1e-6) and a["height_m"]["source"] == source
    assert a["mass_kg"]["value"] == pytest.approx(mass, abs=0.01) and a["mass_kg"]["source"].startswith("C3D ")
    assert a["_height"] == pytest.approx(height, abs=1e-6)
    # the user's option wins, and says so
    b = _ingest(tmp_path, shared_file(rel), "--height", "1.9", "--mass", "70")
    assert (b["height_m"]["value"], b["height_m"]["source"], b["mass_kg"]["source"]) == (1.9, "--height", "--mass")


@pytest.mark.parametrize("rel", ["btk/PiG_Motion3_FF.c3d", "pycgm/Movement_trial.c3d", "gaitalytics/test_small.c3d",
                                 "btk/PiG_Motion-FlatFoot-Full.c3d"])
def test_the_legs_estimate_the_stature_the_file_records(rel):
    """Where a file records the stature, the estimate from its legs' markers (were it not there) is within 15 %
    of it (anthropometric proportions, not the subject's own)."""
    from pipeline.io.anthropometry import stature_from_markers

    t = read_c3d(shared_file(rel))
    recorded = t.meta["anthropometry_file"]["height_m"][0]
    assert stature_from_markers(t).value == pytest.approx(recorded, rel=0.15)


def test_a_vicon_subject_file_beside_the_capture_then_the_estimate_then_the_defaults(tmp_path):
    t = read_c3d(ROOT / "raw" / "S01_normal_01.c3d")
    walk = tmp_path / "capture" / "walk.trc"
    walk.parent.mkdir()
    write_trc(t, walk)
    est = _ingest(tmp_path, walk)
    assert est["height_m"]["source"].startswith("estimated") and 1.5 < est["height_m"]["value"] < 2.2
    assert est["mass_kg"]["source"].startswith("default") and est["mass_kg"]["value"] == 75.0
    (walk.parent / "Subject01.mp").write_text("$Bodymass = 76\n$Height = 1850\n$LeftLegLength = 960\n")
    mp = _ingest(tmp_path, walk)
    assert (mp["height_m"]["value"], mp["mass_kg"]["value"]) == (pytest.approx(1.85), 76.0)
    assert mp["height_m"]["source"] == "Subject01.mp Height"
    t.marker_names = [n + "_x" if n[1:] in ("ASI", "ANK") else n for n in t.marker_names]
    bare = tmp_path / "bare" / "walk.trc"
    bare.parent.mkdir()
    write_trc(t, bare)
    d = _ingest(tmp_path, bare)
    assert d["height_m"]["source"].startswith("default") and d["height_m"]["value"] == 1.75
    d = _ingest(tmp_path, bare, "--landmarks", "LASI=LASI_x", "RASI=RASI_x", "LANK=LANK_x", "RANK=RANK_x")
    assert d["height_m"]["source"].startswith("estimated")          # the user's names reach the estimate too
