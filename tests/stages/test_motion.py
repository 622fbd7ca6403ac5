"""stages.motion and pipeline.transfer.motion: a walk becomes a motion clip that the documented numpy loader
reads and whose forward kinematics puts the soles back where the walk had them (issue 20: to 1 mm)."""
from __future__ import annotations

import re

import numpy as np
import pinocchio as pin
import pytest

from pipeline.io.layout import GAITS, RobotFolder
from pipeline.transfer.ik import example_walk, solve_ik
from pipeline.transfer.motion import motion_clip
from pipeline.transfer.robot import load_robot
from stages import motion as motion_stage
from tests.conftest import ROOT

DOC_PATH = "processed/robots/g1/motion_nominal.npz"


@pytest.fixture(scope="module")
def g1_walks():
    """Two IK walks of G1 (straight; turning by 60°) with their sole targets: known truth for the FK replay."""
    robot = load_robot("g1", robots_dir=ROOT / "robots")
    out = {}
    for gait, turn in zip(GAITS, (0.0, np.pi / 3)):
        tg = example_walk(robot, steps=3, turn_rad=turn)
        res = solve_ik(robot, tg)
        assert res.time_scale == 1.0
        out[gait] = (res.t, res.q, tg)
    return robot, out


def _loader():
    """The loader block of docs/formats.md, as a user would paste it."""
    text = (ROOT / "docs" / "formats.md").read_text(encoding="utf-8")
    section = text[text.index("motion_<gait>.npz"):]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    assert len(code.strip().splitlines()) <= 20 and DOC_PATH in code
    return code


def _soles_by_fk(robot, clip):
    model = robot.model
    ids = {n: model.getJointId(n) for n in clip["joint_names"]}
    out = {"left": [], "right": []}
    for i in range(len(clip["root_pos"])):
        q = pin.neutral(model)
        q[:3], q[3:7] = clip["root_pos"][i], clip["root_quat_xyzw"][i]
        for j, n in enumerate(clip["joint_names"]):
            q[model.joints[ids[n]].idx_q] = clip["joint_pos"][i, j]
        for s, M in robot.sole_placements(q).items():
            out[s].append(M.translation.copy())
    return {s: np.array(v) for s, v in out.items()}


@pytest.mark.parametrize("rate", [50.0, 30.0])
def test_motion_stage_round_trips_the_soles(g1_walks, tmp_path, rate):
    robot, walks = g1_walks
    rf = RobotFolder.of(tmp_path, "g1")
    for gait, (t, q, _) in walks.items():
        rf.walk(gait).write_npz({"t": t, "q": q})
    assert motion_stage.cli(["-q", "--robot", "g1", "--robots", str(ROOT / "robots"), "--out", str(tmp_path),
                             "--rate", str(rate)]) == 0
    code = _loader().replace(DOC_PATH, str(rf.motion("nominal").path))
    env: dict = {}
    exec(compile(code, "docs/formats.md", "exec"), env)
    assert env["knee"].shape == (len(env["clip"]["t"]),)
    for gait, (t, q, tg) in walks.items():
        clip = env["load_motion"](rf.motion(gait).path)
        assert clip["fps"] == rate and str(clip["robot"]) == "g1" and str(clip["gait"]) == gait
        n = len(clip["t"])
        assert n == int(np.floor((t[-1] - t[0]) * rate + 1e-9)) + 1
        assert clip["joint_pos"].shape == (n, len(clip["joint_names"])) == clip["joint_vel"].shape
        assert clip["body_pos_w"].shape == (n, len(clip["body_names"]), 3)
        assert np.allclose(np.linalg.norm(clip["root_quat_xyzw"], axis=1), 1.0)
        assert np.allclose(clip["body_quat_w"][..., 0], clip["body_quat_xyzw"][..., 3])
        soles = _soles_by_fk(robot, clip)
        for side, target in (("left", tg.left_foot), ("right", tg.right_foot)):
            want = np.column_stack([np.interp(clip["t"], t, target[:, k]) for k in range(3)])
            assert np.abs(soles[side] - want).max() < 1e-3          # [m]
        # the links' velocities are their positions' derivative (central differences of the clip)
        dp = np.gradient(clip["body_pos_w"], 1.0 / rate, axis=0)
        assert np.abs(dp[2:-2] - clip["body_lin_vel_w"][2:-2]).max() < 0.05 * max(1.0, np.abs(dp).max())


def test_motion_clip_at_the_walk_samples_is_the_walk(g1_walks):
    """At the walk's own rate the clip's frames are the walk's configurations, bit for bit."""
    robot, walks = g1_walks
    t, q, _ = walks["nominal"]
    clip = motion_clip(robot.model, t, q, 1.0 / (t[1] - t[0]))
    assert np.array_equal(clip["root_pos"], q[:, :3]) and np.array_equal(clip["joint_pos"], q[:, 7:])


def test_motion_stage_refuses_a_bad_rate_and_a_missing_walk(tmp_path, capsys):
    robots = ["--robot", "g1", "--robots", str(ROOT / "robots"), "--out", str(tmp_path)]
    assert motion_stage.cli([*robots, "--rate", "0"]) == 2
    assert "error: --rate: 0 is not a positive number" in capsys.readouterr().err
    assert motion_stage.cli(robots) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and "walk_nominal.npz" in err[0]
    assert not any(tmp_path.rglob("motion_*.npz"))
