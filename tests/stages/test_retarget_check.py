"""One capture in, robot motion out (stages.retarget), and the check lines that end `make all` (stages.check).

The retarget runs are real: a real lab's C3D (../shared/data, skipped without it) and the default data's Nexus
CSV export (a heel-toe normal walk), each through every stage on G1 (a walk of 2 strides), and both pass
every check.
"""
from __future__ import annotations

import json

import pytest

from pipeline.io.artifacts import write_json
from stages import check as check_stage
from stages import retarget as retarget_stage
from tests.conftest import ROOT, shared_file

ARTIFACTS = ("plan.json", "joints.csv", "dmp.json", "walk_nominal.csv", "walk_modulated.csv", "replay.json",
             "dynamics.json")


def _retarget(path, out, capsys, *extra):
    code = retarget_stage.cli(["-q", str(path), "--robot", "g1", "--robots", str(ROOT / "robots"), "--height",
                               "1.75", "--mass", "70", "--strides", "2", "-o", str(out), *extra])
    return code, capsys.readouterr()


@pytest.mark.parametrize("source", ["real c3d", "nexus csv"])
def test_retarget_one_capture(source, tmp_path, capsys):
    path = shared_file("btk/PiG_Motion3_FF.c3d") if source == "real c3d" else ROOT / "raw" / "S01_normal_03.csv"
    out = tmp_path / "out"
    # --no-render reaches replay and dynamics: no mesh renders (the stages' own tests draw them)
    code, cap = _retarget(path, out, capsys, "--no-render")
    summary = json.loads((out / "summary.json").read_text())
    g1 = out / "robots" / "g1"
    assert all((g1 / f).exists() for f in ARTIFACTS)
    drawn = ("replay_nominal_viewer.html", "replay_nominal_robot.gif", "dynamics_nominal_robot.gif")
    assert not any((g1 / f).exists() for f in drawn)
    # the exit status is the checks' verdict, and the summary and the printed lines say the same
    assert code == (0 if summary["passed"] else 1)
    names = {c["name"]: c["ok"] for c in summary["checks"]}
    assert set(names) == {"replay nominal", "replay modulated", "dynamics nominal"}
    lines = cap.out.splitlines()
    assert sum(ln.startswith(("PASS", "FAIL")) for ln in lines) == 3
    # the fit adapted the human stride to G1 and says what bound it
    stride = next(a for a in summary["adaptations"] if a["parameter"] == "stride")
    assert stride["kept"] < stride["scaled"] and stride["binding"]
    assert any(ln.strip().startswith("stride ") and "→ scaled" in ln for ln in lines)
    # the heel-toe demonstration walks: both gaits balanced, and PyBullet walks it without a fall (issue 16)
    assert summary["passed"], summary["checks"]
    f = summary["figures"]
    assert f["fell"] is False and f["distance_ratio"] >= 0.95 and min(f["zmp_margin_min_m"].values()) > 0
    assert 0 < f["fractions"]["stride"] < 1 and f["walking_speed_mps"] > 0 and f["scaled_speed_mps"] > 0.5
    # the fit walked the same walk in PyBullet before the stages did (its length the walk stage's 2 strides)
    plan = json.loads((g1 / "plan.json").read_text())
    assert plan["fit"]["simulation"]["fell"] is False and plan["fit"]["verified"]


def test_retarget_refuses_what_it_cannot_read(tmp_path, capsys):
    png = tmp_path / "walk.png"
    png.write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(64))
    code = retarget_stage.cli(["-q", str(png), "-o", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and err[0].startswith(f"error: {png}:")
    code = retarget_stage.cli(["-q", str(tmp_path / "none.c3d"), "-o", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "no such file" in err[0]
    assert not (tmp_path / "out").exists()


def _robot_folder(root, outside: int, fell: bool, ratio: float, progress: float = 1.4, crossed: int = 0):
    g = root / "g1"
    g.mkdir(parents=True)
    oriented = {"forward_progress_m": progress, "feet_crossed_frames": crossed}
    write_json(g / "replay.json", {"schema": "replay/2", "gaits": {
        "nominal": {"zmp_outside_frames": 0, "zmp_margin_min_m": 0.012, "n_frames": 900, **oriented},
        "modulated": {"zmp_outside_frames": outside, "zmp_margin_min_m": -0.02 if outside else 0.01,
                      "n_frames": 900, **oriented}}})
    write_json(g / "dynamics.json", {"schema": "dynamics/2", "gait": "nominal", "fell": fell,
                                     "fall_time_s": 4.5 if fell else None, "fall_reason": "trunk tilt" if fell else None,
                                     "distance_ratio": ratio, "mean_speed_mps": 0.3})


@pytest.mark.parametrize("outside, fell, ratio, ok", [(0, False, 0.99, True), (3, False, 0.99, False),
                                                      (0, True, 0.2, False), (0, False, 0.9, False)])
def test_check_lines_and_status(tmp_path, capsys, outside, fell, ratio, ok):
    _robot_folder(tmp_path, outside, fell, ratio)
    code = check_stage.cli(["-q", "--robot", "g1", "--out", str(tmp_path)])
    lines = capsys.readouterr().out.strip().splitlines()
    assert code == (0 if ok else 1) and len(lines) == 3
    assert lines[0].startswith("FAIL" if outside else "PASS") and "replay modulated" in lines[0]
    assert lines[2].startswith("PASS" if not fell and ratio >= 0.95 else "FAIL") and "dynamics" in lines[2]


@pytest.mark.parametrize("progress, crossed", [(-1.7, 0), (1.7, 312), (None, None)])
def test_a_walk_backward_or_on_crossed_feet_fails_the_replay_check(tmp_path, capsys, progress, crossed):
    """Balanced is not enough: a walk that goes backward along its feet, or with the left foot right of the right
    one (a root frame read with the wrong axes turns the whole gait), fails its replay check, and so does a
    replay.json that does not say (made before the check existed)."""
    _robot_folder(tmp_path, 0, False, 0.99, progress, crossed)
    if progress is None:
        doc = json.loads((tmp_path / "g1" / "replay.json").read_text())
        for g in doc["gaits"].values():
            del g["forward_progress_m"], g["feet_crossed_frames"]
        write_json(tmp_path / "g1" / "replay.json", doc)
    code = check_stage.cli(["-q", "--robot", "g1", "--out", str(tmp_path)])
    lines = capsys.readouterr().out.strip().splitlines()
    assert code == 1 and lines[0].startswith("FAIL") and lines[1].startswith("FAIL") and lines[2].startswith("PASS")
    assert ("not measured" if progress is None else "a root frame read with the wrong axes") in lines[0]


def test_check_without_artifacts_fails(tmp_path, capsys):
    code = check_stage.cli(["-q", "--robot", "g1", "--out", str(tmp_path)])
    assert code == 1 and "missing" in capsys.readouterr().out
