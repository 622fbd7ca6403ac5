"""Inverse dynamics of a walk with the feet's contact wrenches (pipeline/transfer/torque.py), against analytic
cases: a static stance on one leg, the split of a double support, and the floating base's equations."""
from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from pipeline.transfer.robot import load_robot
from pipeline.transfer.torque import split_wrench, walk_torques
from tests.conftest import ROOT


@pytest.fixture(scope="module")
def g1():
    return load_robot("g1", robots_dir=ROOT / "robots")


def _held_moment(robot, q, joint: str) -> float:
    """The moment about ``joint``'s axis of the weight of everything the joint holds up when the foot below it
    stands on the floor: the whole robot but the joint's own subtree (the foot side), m g × its lever arm."""
    model, data = robot.model, robot.model.createData()
    jid = model.getJointId(joint)
    pin.centerOfMass(model, data, q)       # subtree masses, and CoMs in each joint's own frame
    total_m, total_c = float(data.mass[0]), data.com[0].copy()
    sub_m, sub_c = float(data.mass[jid]), data.oMi[jid].act(data.com[jid])
    m, c = total_m - sub_m, (total_m * total_c - sub_m * sub_c) / (total_m - sub_m)
    pin.computeJointJacobians(model, data, q)
    axis = pin.getJointJacobian(model, data, jid, pin.ReferenceFrame.WORLD)[3:, model.joints[jid].idx_v]
    p = data.oMi[jid].translation
    weight = m * np.asarray(model.gravity.linear)
    return float(np.cross(c - p, weight) @ axis)


@pytest.mark.parametrize("side", ["left", "right"])
def test_a_static_stance_on_one_leg_loads_its_ankle_by_the_weight_times_the_lever(g1, side):
    """Standing still on one foot in the nominal posture (the CoM between the feet, 12 cm beside the stance
    ankle): the stance ankle's roll and pitch torques are the held weight × its lever arm within 1 %; the
    swing ankle carries only its own foot."""
    n = 21
    q = np.repeat(g1.q_nominal[None], n, axis=0)
    tq = walk_torques(g1, np.arange(n) * 0.01, q, [side] * n)
    assert tq.base_residual.max() < 1e-8
    for role in ("ankle_roll", "ankle_pitch"):
        joint = g1.leg_joints[side][g1.leg_roles.index(role)]
        expected = abs(_held_moment(g1, g1.q_nominal, joint))
        got = np.abs(tq.tau[:, tq.joints.index(joint)])
        assert expected > 1.0                                  # a real lever, not a zero against a zero
        assert np.allclose(got, expected, rtol=0.01)
    other = "right" if side == "left" else "left"
    swing = g1.leg_joints[other][g1.leg_roles.index("ankle_roll")]
    assert np.abs(tq.tau[:, tq.joints.index(swing)]).max() < 1.0   # a foot's own weight, about its axis


def test_double_support_splits_by_the_zmp():
    """The floor's wrench shared between two soles: a ZMP at the left sole loads the left foot alone, one at
    the midpoint each foot by half, and the parts always sum to the whole."""
    soles = np.array([[0.0, 0.1, 0.0], [0.0, -0.1, 0.0]])
    f = np.array([0.0, 0.0, 300.0])
    for zmp_y, left_share in ((0.1, 1.0), (0.0, 0.5), (-0.05, 0.25)):
        n_o = np.cross([0.02, zmp_y, 0.0], f)     # the whole force at the ZMP
        w = split_wrench(f, n_o, soles, np.array([True, True]))
        assert w[0, 2] == pytest.approx(left_share * 300.0)
        total_n = sum(np.cross(soles[i], w[i, :3]) + w[i, 3:] for i in range(2))
        assert np.allclose(w[:, :3].sum(axis=0), f) and np.allclose(total_n, n_o)
    assert np.array_equal(split_wrench(f, np.zeros(3), soles, np.array([False, False])), np.zeros((2, 6)))


def test_a_moving_walk_satisfies_the_base_equations(g1):
    """A swaying double stance (the pelvis moving sideways, the IK solving the legs): the feet's wrenches
    cancel RNEA's base rows up to the finite differences, and the shares are finite."""
    from pipeline.transfer.ik import IKTargets, solve_ik

    n = 120
    t = np.arange(n) * 0.01
    zero = np.zeros(n)
    soles = g1.sole_placements(g1.q_nominal)
    feet = {s: np.repeat(soles[s].translation[None], n, axis=0) for s in ("left", "right")}
    com0 = g1.com(g1.q_nominal)
    cog_y = 0.03 * np.sin(2 * np.pi * t / t[-1]) ** 2
    tg = IKTargets(t=t, left_foot=feet["left"], right_foot=feet["right"], left_yaw=zero, right_yaw=zero,
                   cog_xy=np.column_stack([np.full(n, com0[0]), com0[1] + cog_y]), cog_z=np.full(n, com0[2]),
                   support=np.array(["double"] * n))
    res = solve_ik(g1, tg, time_scaling=False)
    tq = walk_torques(g1, res.t, res.q, tg.support)
    weight = g1.mass * 9.81
    assert tq.base_residual.max() < 1e-6 * weight
    assert np.isfinite(tq.shares()[:, tq.effort > 0]).all()
    assert tq.wrenches[:, :, 2].sum(axis=1) == pytest.approx(weight, rel=0.02)


def test_the_configs_effort_table_replaces_the_urdfs(g1, tmp_path):
    """``[effort]`` by role sets both legs' motors, by joint name one; anything else is one config error."""
    from pipeline.transfer.robot import RobotConfigError

    text = (ROOT / "robots" / "g1.toml").read_text()
    (tmp_path / "g1.toml").write_text(text + "\n[effort]\nankle_pitch = 17.5\nleft_knee_joint = 60.0\n")
    weak = load_robot("g1", robots_dir=tmp_path)
    effort = lambda r, n: float(r.model.effortLimit[r.model.joints[r.model.getJointId(n)].idx_v])  # noqa: E731
    for side in ("left", "right"):
        assert effort(weak, g1.leg_joints[side][g1.leg_roles.index("ankle_pitch")]) == 17.5
    assert effort(weak, "left_knee_joint") == 60.0 and effort(weak, "right_knee_joint") == effort(g1, "right_knee_joint")
    n = 11
    q = np.repeat(g1.q_nominal[None], n, axis=0)
    ankle = g1.leg_joints["left"][g1.leg_roles.index("ankle_pitch")]
    shares = [walk_torques(r, np.arange(n) * 0.01, q, ["left"] * n).summary()["joints"][ankle]["peak_share"]
              for r in (g1, weak)]
    assert shares[1] == pytest.approx(2 * shares[0] * effort(g1, ankle) / 35.0)
    (tmp_path / "g1.toml").write_text(text + "\n[effort]\nelbow_of_the_moon = 3.0\n")
    with pytest.raises(RobotConfigError, match="elbow_of_the_moon"):
        load_robot("g1", robots_dir=tmp_path)
