"""Stages filter, demo, scale, ik (and the report's transfer sections) on default trials; their refusals."""
from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from conftest import ROOT, shared_file
from pipeline.io.artifacts import load_trial, read_npz, write_json
from stages import demo as demo_stage
from stages import filter as filter_stage
from stages import ik as ik_stage
from stages import ingest as ingest_stage
from stages import report as report_stage
from stages import scale as scale_stage

RAW = ROOT / "raw"


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    root = tmp_path_factory.mktemp("transfer")
    trials, events = root / "trials", root / "events"
    events.mkdir()
    for tid in ("S01_robot_01", "S01_robot_02"):
        assert ingest_stage.cli(["-q", str(RAW / f"{tid}.c3d"), "-o", str(trials / f"{tid}.npz"),
                                 "--condition", "robot-like", "--height", "1.85", "--mass", "76"]) == 0
        t = load_trial(trials / f"{tid}.npz")
        write_json(events / f"{tid}.json", {"schema": "events/1", "trial": tid, "method": "labels", "labelled": [],
                                            "accuracy": None, "events": [
                                                {"side": e.side, "kind": e.kind, "time_s": e.time_s, "frame": 0,
                                                 "source": "label"} for e in t.events]})
    assert demo_stage.cli(["-q", "--trials", str(trials), "--events-dir", str(events),
                           "-o", str(root / "demo.npz")]) == 0
    # --no-sim: the dynamics stage's own test walks it in PyBullet (the retarget tests run the fit's walk)
    assert scale_stage.cli(["-q", "--robot", "g1", "--robots", str(ROOT / "robots"), "--strides", "3", "--no-sim",
                            "--demo", str(root / "demo.npz"), "--out", str(root / "robots")]) == 0
    assert ik_stage.cli(["-q", "--robot", "g1", "--robots", str(ROOT / "robots"), "--out", str(root / "robots")]) == 0
    return root


def test_joints_csv_layout(built):
    d = built / "robots" / "g1"
    rows = list(csv.reader((d / "joints.csv").open()))
    head = rows[0]
    assert head[:8] == ["time_s", "root_x_m", "root_y_m", "root_z_m", "root_qx", "root_qy", "root_qz", "root_qw"]
    assert all(h.endswith("_rad") for h in head[8:]) and len(head) > 8 + 12
    q = np.array(rows[1:], float)
    assert np.allclose(np.linalg.norm(q[:, 4:8], axis=1), 1.0, atol=1e-6)      # unit quaternions
    assert np.allclose(np.diff(q[:, 0]), 0.01, atol=1e-6)                    # plan rate
    q30 = np.array(list(csv.reader((d / "joints_30hz.csv").open()))[1:], float)
    assert np.allclose(np.diff(q30[:, 0]), 1 / 30, atol=1e-6) and q30.shape[1] == q.shape[1]
    ik = json.loads((d / "ik.json").read_text())
    assert ik["foot_pos_err_m"] <= 1e-3 and ik["cog_err_m"] <= 1e-3 and ik["stance_drift_m"] <= 1e-4
    feet = read_npz(d / "feet.npz", "feet/1")
    assert feet["left"].shape == (len(q), 3) and np.all(feet["left"][:, 2] < 0)  # the soles are below the pelvis


def test_report_has_the_transfer_sections(built, tmp_path):
    # gait inputs are not needed for this check: point them at empty folders and expect the error for them…
    out = tmp_path / "rep"
    code = report_stage.cli(["-q", "--trials", str(built / "trials"), "--events", str(built / "events"),
                             "--strides", str(tmp_path / "none"), "--comparison", str(tmp_path / "none.json"),
                             "--demo", str(built / "demo.npz"), "--robots-out", str(built / "robots"), "--out", str(out)])
    assert code == 2 and not out.exists()  # the gait part's inputs are required


def test_transfer_section_builder(built):
    from pipeline.report.sections import ReportContext
    from pipeline.report.transfer import transfer_sections

    sections = transfer_sections(ReportContext(paths={"demo": built / "demo.npz", "robot_dir": built / "robots" / "g1"}))
    titles = [s.title for s in sections]
    assert titles[0].startswith("Single demonstration") and titles[1] == "Transfer to the robot: g1"
    assert sum(len(s.figures) for s in sections) == 3


def test_the_report_shows_every_robot_built(built, tmp_path):
    """`ROBOT=g1 make all` then `ROBOT=talos make all`: one report, a set of sections per robot folder (issue
    20); here two folders holding the same walk under two names."""
    import shutil

    from pipeline.io.artifacts import read_json, write_json
    from pipeline.report.sections import ReportContext
    from pipeline.report.transfer import transfer_sections

    robots = tmp_path / "robots"
    for name in ("g1", "talos"):
        shutil.copytree(built / "robots" / "g1", robots / name)
        pj = read_json(robots / name / "plan.json")
        write_json(robots / name / "plan.json", {**pj, "robot": name})
    titles = [s.title for s in transfer_sections(ReportContext(paths={"demo": built / "demo.npz", "robots": robots}))]
    assert [t for t in titles if t.startswith("Transfer to the robot")] == ["Transfer to the robot: g1",
                                                                           "Transfer to the robot: talos"]
    assert len({s for s in titles}) == len(titles)            # one id per section: no clash between robots


def _err(capsys):
    return capsys.readouterr().err.strip().splitlines()


def test_unknown_robot(built, capsys):
    code = scale_stage.cli(["-q", "--robot", "nosuchbot", "--robots", str(ROOT / "robots"),
                            "--demo", str(built / "demo.npz"), "--out", str(built / "robots")])
    err = _err(capsys)
    assert code == 2 and len(err) == 1 and "nosuchbot" in err[0]


def test_unreachable_plan(built, tmp_path, capsys):
    # a stride far beyond G1's legs, planned as it is (no fit): the IK says which frame and foot, one line,
    # names the plan and the setting that would change it, and writes nothing
    out = tmp_path / "robots"
    assert scale_stage.cli(["-q", "--robot", "g1", "--robots", str(ROOT / "robots"), "--strides", "3",
                            "--no-fit", "--demo", str(_long_demo(built, tmp_path)),
                            "--out", str(out)]) == 0
    code = ik_stage.cli(["-q", "--robot", "g1", "--robots", str(ROOT / "robots"), "--out", str(out)])
    err = _err(capsys)
    assert code == 2 and len(err) == 1 and "reach" in err[0]
    assert err[0].startswith(f"error: {out / 'g1' / 'plan.npz'}:") and "--max-stride" in err[0]
    assert not (out / "g1" / "joints.csv").exists()


def _long_demo(built, tmp_path):
    """The demonstration with its stride tripled (a plan no robot leg can reach)."""
    from pipeline.io.demo_file import load_demo, save_demo

    d = load_demo(built / "demo.npz")
    d.stride_length_m *= 3.0
    out = tmp_path / "long_demo.npz"
    save_demo(d, out, {})
    return out


def test_filter_without_landmarks(tmp_path, capsys):
    t = tmp_path / "T.npz"
    assert ingest_stage.cli(["-q", str(shared_file("c3dorg/Eb015pi.c3d")), "-o", str(t)]) == 0  # cluster markers only
    code = filter_stage.cli(["-q", str(t), "-o", str(tmp_path / "J.npz")])
    err = _err(capsys)
    assert code == 2 and len(err) == 1 and "LASI" in err[0]
    assert err[0].startswith(f"error: {t}:") and "Eb015pi" in err[0]  # the file given, and where it came from
    assert not (tmp_path / "J.npz").exists()


@pytest.mark.parametrize("robot", ["g1", "talos", "romeo", "icub"])
def test_every_robot_walks_the_default_demonstration(built, tmp_path, robot):
    """Done-when of the transfer issue, on the default data: IK errors, stance drift, limits."""
    from pipeline.transfer.robot import load_robot

    out = tmp_path / "robots"
    assert scale_stage.cli(["-q", "--robot", robot, "--robots", str(ROOT / "robots"), "--strides", "3", "--no-sim",
                            "--demo", str(built / "demo.npz"), "--out", str(out)]) == 0
    assert ik_stage.cli(["-q", "--robot", robot, "--robots", str(ROOT / "robots"), "--out", str(out)]) == 0
    ik = json.loads((out / robot / "ik.json").read_text())
    assert ik["foot_pos_err_m"] <= 1e-3 and ik["foot_ori_err_deg"] <= 0.5
    assert ik["cog_err_m"] <= 1e-3 and ik["stance_drift_m"] <= 1e-4
    r = load_robot(robot, robots_dir=ROOT / "robots")
    q = np.array(list(csv.reader((out / robot / "joints.csv").open()))[1:], float)
    t, joints = q[:, 0], q[:, 8:]
    lo, hi = r.model.lowerPositionLimit[7:], r.model.upperPositionLimit[7:]
    assert np.all(joints >= lo - 1e-9) and np.all(joints <= hi + 1e-9)
    speed = np.abs(np.diff(joints, axis=0)) / np.diff(t)[:, None]
    assert np.all(speed <= r.model.velocityLimit[6:] * 1.001)


def test_walk_replay_and_dynamics_stages(built, capsys):
    """dmp → walk → replay → dynamics on the built demonstration; a fall is a result written down, and a
    failed check (exit 1), not an input error (exit 2)."""
    from stages import dmp as dmp_stage
    from stages import dynamics as dynamics_stage
    from stages import replay as replay_stage
    from stages import walk as walk_stage

    robots = ["-q", "--robot", "g1", "--robots", str(ROOT / "robots"), "--out", str(built / "robots")]
    g1 = built / "robots" / "g1"
    assert dmp_stage.cli(["-q", "--robot", "g1", "--out", str(built / "robots")]) == 0
    assert walk_stage.cli([*robots, "--strides", "2"]) == 0
    for gait in ("nominal", "modulated"):
        meta = json.loads((g1 / f"walk_{gait}.json").read_text())
        assert meta["schema"] == "walk/1" and meta["steps"] >= 6 and meta["distance_m"] > 0.3
        rows = list(csv.reader((g1 / f"walk_{gait}.csv").open()))
        assert rows[0][:2] == ["time_s", "root_x_m"] and len(rows) == meta["frames"] + 1
    mod = json.loads((g1 / "walk_modulated.json").read_text())
    nom = json.loads((g1 / "walk_nominal.json").read_text())
    assert mod["task"]["step_length"] == pytest.approx(1.2 * nom["task"]["step_length"])
    assert replay_stage.cli(robots) == 0
    rep = json.loads((g1 / "replay.json").read_text())
    assert rep["schema"] == "replay/2" and set(rep["gaits"]) == {"nominal", "modulated"}
    for gait, r in rep["gaits"].items():
        assert r["foot_pos_err_m"] <= 1e-3 and r["position_limit_violations"] == 0 and r["zmp_outside_frames"] == 0
        assert (g1 / r["png"]).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert (g1 / r["gif"]).read_bytes()[:6] in (b"GIF89a", b"GIF87a")
        # the robot with its own meshes (issue 20)
        assert (g1 / r["robot_png"]).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert (g1 / r["robot_gif"]).read_bytes()[:6] == b"GIF89a"
        assert (g1 / r["viewer"]).read_text(encoding="utf-8").startswith("<!DOCTYPE html>")   # the 3D viewer
        assert read_npz(g1 / f"replay_{gait}.npz", "replay-series/1")["zmp_margin"].min() > 0
    code = dynamics_stage.cli(robots)
    dyn = json.loads((g1 / "dynamics.json").read_text())
    assert code == (0 if not dyn["fell"] and dyn["distance_ratio"] >= 0.95 else 1)
    assert not {"wall_s", "realtime_factor"} & set(dyn)   # same walk, same bytes: no wall-clock figure
    # (a DMP fitted on this fixture's 3-stride plan is not the default gait; whether it walks is
    # tests/validate/test_dynamic_walk.py's question, on the default data)
    assert dyn["schema"] == "dynamics/2" and isinstance(dyn["fell"], bool) and dyn["steps_planned"] >= 6
    assert (g1 / "dynamics.png").exists() and read_npz(g1 / "dynamics.npz", "dynamics-series/1")["t"].size > 100
    assert (g1 / dyn["robot_png"]).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"      # the simulated robot's meshes
    assert (g1 / dyn["robot_gif"]).read_bytes()[:6] == b"GIF89a"
    # servos too weak to hold the robot: it falls, that is written down, and the check fails (exit 1)
    assert dynamics_stage.cli([*robots, "--kp", "0.001", "--no-render"]) == 1
    fell = json.loads((g1 / "dynamics.json").read_text())
    assert fell["fell"] is True and fell["fall_time_s"] is not None and fell["fall_reason"]


def test_walk_needs_the_dmp(tmp_path, capsys):
    from stages import walk as walk_stage

    code = walk_stage.cli(["-q", "--robot", "g1", "--robots", str(ROOT / "robots"), "--out", str(tmp_path)])
    err = _err(capsys)
    assert code == 2 and len(err) == 1 and "dmp.json" in err[0] and "missing" in err[0]
    code = walk_stage.cli(["-q", "--robot", "no_such_robot", "--robots", str(ROOT / "robots"), "--out", str(tmp_path)])
    err = _err(capsys)
    assert code == 2 and len(err) == 1 and "no_such_robot" in err[0]


def test_replay_needs_the_walk(tmp_path, capsys):
    from stages import replay as replay_stage

    code = replay_stage.cli(["-q", "--robot", "g1", "--robots", str(ROOT / "robots"), "--out", str(tmp_path)])
    err = _err(capsys)
    assert code == 2 and len(err) == 1 and "walk_nominal.npz" in err[0]


def test_demo_reads_only_its_conditions_trials_and_names_missing_events(built, tmp_path, capsys):
    """The demo stage chooses its trials by their metadata and loads only those, one at a time: another
    condition's trial with unreadable arrays does not stop it, and the demonstration is the same bytes; a chosen
    trial without its events is refused in one line, with no demonstration written."""
    import shutil

    trials = tmp_path / "trials"
    shutil.copytree(built / "trials", trials)
    assert ingest_stage.cli(["-q", str(RAW / "S01_normal_01.c3d"), "-o", str(trials / "S01_normal_01.npz"),
                             "--condition", "normal", "--height", "1.85", "--mass", "76"]) == 0
    (trials / "S01_normal_01.npz").write_bytes(b"not an npz")
    out = tmp_path / "demo.npz"
    assert demo_stage.cli(["-q", "--trials", str(trials), "--events-dir", str(built / "events"), "-o", str(out)]) == 0
    assert out.read_bytes() == (built / "demo.npz").read_bytes()
    events = tmp_path / "events"
    shutil.copytree(built / "events", events)
    (events / "S01_robot_02.json").unlink()
    capsys.readouterr()
    assert demo_stage.cli(["-q", "--trials", str(trials), "--events-dir", str(events),
                           "-o", str(tmp_path / "d2.npz")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: ") and "events of S01_robot_02.npz missing" in err
    assert not (tmp_path / "d2.npz").exists()
