"""OpenSim TRC markers with their .mot forces, and the static calibration trial (pipeline/io/trc.py, mot.py,
pipeline/gait/static_calibration.py): round trips of the default data in both up axes and line endings, the
header's checks, and a rigid cluster's landmark carried onto a walk; the real OpenSim walk of ../shared/data
read into a demonstration with its static trial."""
from __future__ import annotations

import numpy as np
import pytest

from pipeline.errors import InputError
from pipeline.gait.static_calibration import add_static_landmarks
from pipeline.io.artifacts import load_trial
from pipeline.io.readers import read_trial
from pipeline.io.trc import Y_UP, write_trc
from pipeline.trial import Trial
from stages import ingest as ingest_stage
from tests.conftest import ROOT

BASE = ROOT / "raw" / "S01_normal_04.c3d"


@pytest.fixture(scope="module")
def base():
    return read_trial(BASE)


@pytest.mark.parametrize("up,newline", [("z", "\n"), ("y", "\r\n")])
def test_trc_round_trip_in_either_up_axis_and_line_ending(base, tmp_path, up, newline):
    """Written as TRC (mm, 5 decimals) with its .mot, read back: markers within 1e-5 m and the plates' forces
    within 1e-4 N of the C3D's, in the file's own frame (y up: OpenSim's ground); the .mot is found beside
    the TRC by its stem."""
    path = tmp_path / "walk.trc"
    write_trc(base, path, up=up, newline=newline)
    assert (b"\r\n" in path.read_bytes()) == (newline == "\r\n")
    back = read_trial(path)
    R = Y_UP if up == "y" else np.eye(3)
    assert back.marker_names == base.marker_names and back.point_rate == base.point_rate
    seen = np.isfinite(base.markers)
    assert np.array_equal(np.isfinite(back.markers), seen)
    assert np.allclose(back.markers[seen], (base.markers @ R.T)[seen], atol=1e-5)
    assert len(back.plates) == len(base.plates) and back.analog_rate == base.analog_rate
    for a, b in zip(back.plates, base.plates):
        assert np.allclose(a.force, b.force @ R.T, atol=1e-4)


def test_either_up_axis_gives_the_same_progression_frame_trial(base, tmp_path):
    """Ingested, the y-up and z-up TRC of one walk are the same trial in the progression frame (the up axis
    found from the markers): markers within 0.1 mm."""
    out = {}
    for up in ("z", "y"):
        path = tmp_path / up / "walk.trc"
        path.parent.mkdir()
        write_trc(base, path, up=up)
        assert ingest_stage.cli(["-q", str(path), "-o", str(tmp_path / f"{up}.npz"), "--height", "1.85"]) == 0
        out[up] = load_trial(tmp_path / f"{up}.npz")
    a, b = out["z"].markers, out["y"].markers
    both = np.isfinite(a) & np.isfinite(b)
    assert both.mean() > 0.9 and np.nanmax(np.abs(a[both] - b[both])) < 1e-4


def test_trc_gaps_rate_and_header_checks(base, tmp_path):
    """Empty cells and NaN are gaps; a DataRate that the Time column contradicts gives way to the Time column,
    printed; a header that disagrees with its rows is one error naming what."""
    path = tmp_path / "walk.trc"
    write_trc(base, path)
    lines = path.read_text().split("\n")
    row = lines[10].split("\t")
    row[2:5] = ["", "", ""]
    row[5:8] = ["NaN", "NaN", "NaN"]
    lines[10] = "\t".join(row)
    lines[2] = lines[2].replace(f"{base.point_rate:g}\t", "50\t", 1)
    path.write_text("\n".join(lines))
    t = read_trial(path)
    assert np.isnan(t.markers[4, :2]).all()   # line 11 is frame 5 (rows start on line 7)
    assert t.point_rate == pytest.approx(base.point_rate) and any("Time column" in ln for ln in t.log)
    lines[3] = lines[3].replace(base.marker_names[0], "", 1)
    path.write_text("\n".join(lines))
    with pytest.raises(InputError, match="NumMarkers"):
        read_trial(path)
    path.write_text("not a trc\n")
    with pytest.raises(InputError, match="PathFileType"):
        read_trial(path)


def _rigid_walk(n: int = 200, seed: int = 3):
    """A static pose of a 4-marker cluster and a landmark 8 cm off it, plus three nearer markers that are no
    rigid body (skin markers over moving tissue); a walk in which the cluster turns and travels rigidly and
    the other markers move on their own; and the landmark's true walk trajectory."""
    from scipy.spatial.transform import Rotation

    rs = np.random.RandomState(seed)
    cluster = np.array([[0.0, 0.0, 0.0], [0.08, 0.01, 0.0], [0.02, 0.07, 0.01], [0.03, 0.02, 0.09]])
    point = np.array([0.05, -0.06, 0.04])
    other = point + np.array([[0.0, -0.05, 0.0], [0.03, -0.06, 0.02], [-0.02, -0.05, 0.04]])
    rot = Rotation.from_rotvec(np.cumsum(rs.normal(0, 0.05, (n, 3)), axis=0))
    shift = np.cumsum(rs.normal(0, 0.01, (n, 3)), axis=0) + [0.0, 0.0, 0.5]
    walk_cluster = np.stack([rot.apply(c) + shift for c in cluster], axis=1)
    wobble = rs.normal(0, 0.02, (n, 3, 3))
    walk_other = other[None] + shift[:, None] + wobble        # each marker on its own: no rigid cluster
    truth = rot.apply(point) + shift
    names = ["C1", "C2", "C3", "C4", "O1", "O2", "O3"]
    static = Trial(markers=np.tile(np.vstack([cluster, other, point])[None], (10, 1, 1)),
                   marker_names=names + ["R.Knee.Lat"], point_rate=100.0)
    walk = Trial(markers=np.concatenate([walk_cluster, walk_other], axis=1), marker_names=names, point_rate=100.0)
    return static, walk, truth


def test_static_landmark_is_carried_on_its_rigid_cluster_within_a_millimetre():
    """A landmark of the static trial that the walk lacks (the knee, RKNE) is placed on the walk by its rigid
    cluster within 1 mm of its true path; the nearer markers that do not move as one body are not used."""
    static, walk, truth = _rigid_walk()
    out = add_static_landmarks(walk, static)
    assert out.marker_names[-1] == "R.Knee.Lat" and out.markers.shape[1] == walk.markers.shape[1] + 1
    assert np.max(np.linalg.norm(out.markers[:, -1] - truth, axis=1)) < 1e-3
    assert any("static calibration: R.Knee.Lat (RKNE)" in ln and "O1" not in ln for ln in out.log)
    assert add_static_landmarks(out, static) is out          # nothing missing: the walk as it is


def test_real_opensim_walk_with_its_static_trial_gives_a_demonstration(tmp_path):
    """OpenSim's tutorial walk (TRC, clusters only at knee and ankle) with its static trial and its .mot:
    forces read (two channels, each peaking near body weight), the knees and ankles carried from the static
    trial, events and a demonstration from it."""
    from stages import demo as demo_stage
    from stages import events as events_stage
    from tests.conftest import shared_file

    walk, static = shared_file("opensim/subject01_walk1.trc"), shared_file("opensim/subject01_static.trc")
    npz, ev = tmp_path / "t" / "walk.npz", tmp_path / "e" / "walk.json"
    assert ingest_stage.cli(["-q", str(walk), "--static", str(static), "-o", str(npz), "--height", "1.8"]) == 0
    t = load_trial(npz)
    assert len(t.plates) == 2 and all(400 < np.nanmax(p.force[:, 2]) < 1500 for p in t.plates)   # [N]
    assert {"R.Knee.Lat", "L.Knee.Lat", "R.Ankle.Lat", "L.Ankle.Lat"} <= set(t.marker_names)
    assert events_stage.cli(["-q", str(npz), "-o", str(ev)]) == 0
    assert demo_stage.cli(["-q", str(npz), "--events-dir", str(ev.parent), "-o", str(tmp_path / "demo.npz")]) == 0
    assert ingest_stage.cli(["-q", str(walk), "-o", str(tmp_path / "x.npz"), "--forces", str(tmp_path / "no.mot")]) == 2
