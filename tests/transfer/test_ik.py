"""Whole-body IK with the CoG-Jacobian of embedded motion (pipeline.transfer.ik, thesis ch. 6.3, 4.4.2).

For each shipped robot, a 4-step walking plan at 100 Hz (footholds 0.15 leg lengths apart, swing arcs of 0.03 leg
lengths, 20 % double support, CoP heel → toe then across, CoG from the LIPM) is solved and checked *independently*
of the solver's own error bookkeeping, by forward kinematics of the full model on the returned configurations:
foot position ≤ 1 mm and orientation ≤ 0.5° on every frame, CoG horizontal error ≤ 1 mm, stance feet still
(≤ 0.1 mm within a contact), joints within their limits, locked joints locked, trunk upright, joint velocities
within the URDF limits after time scaling. The generic floating-base least-squares IK must find the same
configurations. Then the errors a user meets: a foot beyond the leg's reach, a joint limit, malformed targets.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from pipeline.errors import PipelineError
from pipeline.transfer.ik import (IKError, IKTargets, UnreachableError, example_walk, generic_ik, solve_ik)
from pipeline.transfer.lipm import zmp_of
from pipeline.transfer.robot import SIDES, Robot, example_robot_data_dir, load_robot

ROOT = Path(__file__).resolve().parents[2]
ROBOTS_DIR = ROOT / "robots"
ROBOTS = ("g1", "talos", "romeo", "icub")
POS_TOL, ORI_TOL, COG_TOL, DRIFT_TOL = 1e-3, math.radians(0.5), 1e-3, 1e-4

_ROBOTS: dict[str, Robot] = {}
_SOLVED: dict[str, tuple] = {}


def _robot(name: str) -> Robot:
    if name not in _ROBOTS:
        import tomllib

        cfg = tomllib.loads((ROBOTS_DIR / f"{name}.toml").read_text(encoding="utf-8"))
        rel = cfg["robot"]["urdf"].get("file")
        if rel and example_robot_data_dir(rel) is None:
            pytest.skip(f"example-robot-data does not ship {rel}")
        _ROBOTS[name] = load_robot(name, robots_dir=ROBOTS_DIR)
    return _ROBOTS[name]


def _solved(name: str):
    """(robot, plan, solve_ik result) for the default 4-step walk, computed once per robot."""
    if name not in _SOLVED:
        r = _robot(name)
        tg = example_walk(r)
        _SOLVED[name] = (r, tg, solve_ik(r, tg))
    return _SOLVED[name]


def _fk_errors(robot: Robot, tg: IKTargets, q: np.ndarray):
    """Per-frame foot position [m] / orientation [rad] errors (left, right), CoG error xy [m], sole positions,
    root rotation — by FK of the full model, independent of the solver."""
    n = tg.n
    pos_err, ori_err = np.zeros((n, 2)), np.zeros((n, 2))
    cog_err = np.zeros(n)
    soles = np.zeros((n, 2, 3))
    root_R = np.zeros((n, 3, 3))
    targets = ((tg.left_foot, tg.left_yaw), (tg.right_foot, tg.right_yaw))
    for k in range(n):
        M = robot.sole_placements(q[k])
        for s, side in enumerate(SIDES):
            p, yaw = targets[s][0][k], targets[s][1][k]
            soles[k, s] = M[side].translation
            pos_err[k, s] = np.linalg.norm(M[side].translation - p)
            ori_err[k, s] = np.linalg.norm(pin.log3(pin.utils.rotate("z", yaw).T @ M[side].rotation))
        root_R[k] = robot.frame_placement(q[k], robot.root_frame_id).rotation
        cog_err[k] = np.linalg.norm(robot.com(q[k])[:2] - tg.cog_xy[k])
    return pos_err, ori_err, cog_err, soles, root_R


def _contacts(on: np.ndarray):
    """Frame ranges [start, stop) of each contact of a foot (``on``: [N] bool)."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], on.astype(int), [0]])))
    return list(zip(edges[::2], edges[1::2]))


# ------------------------------------------------------------------------------------------------ the plan
def test_example_plan_is_a_walk():
    r = _robot("g1")
    tg = example_walk(r)
    assert tg.n == 356 and tg.dt == pytest.approx(0.01)
    ss = tg.support != "double"
    assert 0.15 < np.mean(tg.support == "double") < 0.5          # start/end stances + 20 % DS per step
    assert set(tg.support[ss]) == {"left", "right"}
    assert tg.right_foot[-1, 0] == pytest.approx(3 * 0.15 * r.leg_length_m)  # 4 steps, the last closes
    swing_z = np.maximum(tg.left_foot[:, 2], tg.right_foot[:, 2])
    assert swing_z.max() == pytest.approx(0.03 * r.leg_length_m, rel=1e-3)
    # the CoG is the LIPM's answer to the CoP: its ZMP lies under the stance foot in single support
    zmp = zmp_of(tg.t, tg.cog_xy, tg.cog_z)
    for k in np.flatnonzero(ss)[5:-5]:
        foot = tg.left_foot[k] if tg.support[k] == "left" else tg.right_foot[k]
        assert abs(zmp[k, 1] - foot[1]) < r.foot_width_m / 2


# ------------------------------------------------------------------------------------------------ done criteria
@pytest.mark.parametrize("name", ROBOTS)
def test_walk_meets_every_target(name):
    r, tg, res = _solved(name)
    n = tg.n
    assert res.q.shape == (n, r.model.nq) and res.v.shape == (n, r.model.nv)
    pos_err, ori_err, cog_err, soles, root_R = _fk_errors(r, tg, res.q)
    assert pos_err.max() <= POS_TOL, f"{name}: foot position error {pos_err.max() * 1e3:.3f} mm"
    assert ori_err.max() <= ORI_TOL, f"{name}: foot orientation error {math.degrees(ori_err.max()):.3f}°"
    assert cog_err.max() <= COG_TOL, f"{name}: CoG error {cog_err.max() * 1e3:.3f} mm"
    # the solver's own figures agree with the independent FK
    assert np.allclose(res.foot_pos_err, pos_err, atol=1e-9) and np.allclose(res.cog_err, cog_err, atol=1e-9)
    # stance feet still within each contact
    on = tg.on_floor()
    for s in range(2):
        for a, b in _contacts(on[:, s]):
            drift = np.linalg.norm(soles[a:b, s] - soles[a, s], axis=1).max()
            assert drift <= DRIFT_TOL, f"{name}: {SIDES[s]} foot drifts {drift * 1e3:.4f} mm in frames {a}-{b}"
    assert np.nanmax(res.stance_drift()) <= DRIFT_TOL
    # trunk upright (roll = pitch = 0 relative to the nominal root frame), yaw following the feet (0 here)
    R0 = r.frame_placement(r.q_nominal, r.root_frame_id).rotation
    tilt = np.array([np.linalg.norm(pin.log3(R0.T @ R)) for R in root_R])
    assert tilt.max() < 1e-4
    # joints within their limits, locked joints locked
    lo, hi = r.model.lowerPositionLimit, r.model.upperPositionLimit
    legs = np.concatenate([r.leg_q_idx["left"], r.leg_q_idx["right"]])
    assert np.all(res.q[:, legs] >= lo[legs] - 1e-12) and np.all(res.q[:, legs] <= hi[legs] + 1e-12)
    others = np.setdiff1d(np.arange(7, r.model.nq), legs)
    assert np.array_equal(res.q[:, others], np.tile(r.q_nominal[others], (n, 1)))
    # joint velocities within the URDF limits (after time scaling, if any)
    vlegs = np.concatenate([r.leg_v_idx["left"], r.leg_v_idx["right"]])
    vmax = r.model.velocityLimit[vlegs]
    assert np.all(np.abs(res.v[:, vlegs]) <= vmax)
    fwd = np.abs(np.diff(res.q[:, legs], axis=0)) / np.diff(res.t)[:, None]
    assert np.all(fwd <= vmax)
    assert res.time_scale >= 1.0
    # base limb: the stance leg in single support, switching at each support change
    ss = tg.support != "double"
    assert np.array_equal(res.base_limb[ss], tg.support[ss])
    assert res.iterations[1:].mean() < 3  # warm-started Newton: about one step per frame


@pytest.mark.parametrize("name", ROBOTS)
def test_generic_ik_agrees(name):
    r, tg, res = _solved(name)
    gen = generic_ik(r, tg)
    assert np.abs(gen.q - res.q).max() < 1e-3
    assert gen.foot_pos_err.max() <= POS_TOL and gen.cog_err.max() <= COG_TOL
    # converged tightly, both methods find the same configurations (the 18 tasks fix the 18 DoF)
    a, b = solve_ik(r, tg, tol=1e-10), generic_ik(r, tg, tol=1e-10)
    assert np.abs(a.q - b.q).max() < 1e-6
    c = solve_ik(r, tg, tol=1e-10, reuse=False)   # plain Newton: the gain recomputed at every iteration
    assert np.abs(c.q - a.q).max() < 1e-6


@pytest.mark.parametrize("name", ROBOTS)
def test_embedded_motion_gain_inverts_the_task_jacobian(name):
    """Eqs. 6.21-6.31 as implemented: the gain K maps desired motions (base foot, other foot, CoG, body
    orientation; world frame) to the velocity that produces exactly them, i.e. K = J_task⁻¹ (undamped)."""
    from pipeline.transfer import ik

    r = _robot(name)
    prep = ik._prepared(r)
    m, d = prep.model, prep.data
    rng = np.random.default_rng(3)
    q = prep.q0.copy()
    q[7:] = np.clip(q[7:] + rng.normal(0.0, 0.1, 12), prep.lo + 0.05, prep.hi - 0.05)
    q[:3] = (0.3, -0.2, 0.7)                                               # root anywhere, tilted
    q[3:7] = pin.Quaternion(pin.rpy.rpyToMatrix(0.05, -0.04, 0.6)).coeffs()
    pin.computeJointJacobians(m, d, q)
    pin.updateFramePlacements(m, d)
    Jc = pin.jacobianCenterOfMass(m, d, q, False).copy()
    for base in (0, 1):
        fb, fs = prep.sole[base], prep.sole[1 - base]
        Jb = pin.getFrameJacobian(m, d, fb, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        Js = pin.getFrameJacobian(m, d, fs, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        Jroot = pin.getJointJacobian(m, d, 1, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[3:]
        J_task = np.vstack([Jb, Js, Jc, Jroot])                            # 18 × 18
        K = np.zeros((m.nv, 18))
        cb, cs = prep.cols[base], prep.cols[1 - base]
        ik._embedded_gain(Jb[:, cb], Js[:, cs], Jc, cb, cs, d.oMf[fb].translation, d.oMf[fs].translation,
                          d.com[0], d.oMi[1].translation, d.oMi[1].rotation, 1e-14, K, ik._GainWork())
        assert np.abs(J_task @ K - np.eye(18)).max() < 1e-6


def test_turning_walk_anywhere_in_the_world():
    """A curved walk, moved and turned in the world: feet follow their headings, the trunk the mean yaw."""
    r = _robot("g1")
    tg = example_walk(r, turn_rad=0.4)
    psi, off = 1.0, np.array([2.0, -3.0, 0.0])
    Rz = pin.utils.rotate("z", psi)
    moved = IKTargets(t=tg.t, left_foot=tg.left_foot @ Rz.T + off, right_foot=tg.right_foot @ Rz.T + off,
                      left_yaw=tg.left_yaw + psi, right_yaw=tg.right_yaw + psi,
                      cog_xy=tg.cog_xy @ Rz[:2, :2].T + off[:2], cog_z=tg.cog_z, support=tg.support)
    res = solve_ik(r, moved)
    pos_err, ori_err, cog_err, _, root_R = _fk_errors(r, moved, res.q)
    assert pos_err.max() <= POS_TOL and ori_err.max() <= ORI_TOL and cog_err.max() <= COG_TOL
    assert np.nanmax(res.stance_drift()) <= DRIFT_TOL
    yaw = np.array([math.atan2(R[1, 0], R[0, 0]) for R in root_R])
    assert np.abs(np.angle(np.exp(1j * (yaw - moved.trunk_yaw())))).max() < 1e-4
    assert moved.left_yaw[-1] == pytest.approx(psi + 0.4)


def test_time_scaling_when_a_velocity_limit_would_be_exceeded():
    """A fast plan for Romeo (hip pitch limit 2.09 rad/s): slowed uniformly in time (thesis ch. 4.4.2)."""
    r = _robot("romeo")
    tg = example_walk(r, t_single=0.35, t_double=0.0875)
    res = solve_ik(r, tg)
    raw = solve_ik(r, tg, time_scaling=False)
    assert raw.time_scale == 1.0 and raw.velocity_ratio > 1.0
    assert res.time_scale == pytest.approx(raw.velocity_ratio, rel=1e-6) and res.time_scale > 1.1
    assert any("slowed uniformly in time" in note and res.limiting_joint in note for note in res.notes)
    assert np.array_equal(res.q, raw.q)                                  # same path ...
    assert res.t[-1] - res.t[0] == pytest.approx(res.time_scale * (tg.t[-1] - tg.t[0]))  # ... more time
    vlegs = np.concatenate([r.leg_v_idx["left"], r.leg_v_idx["right"]])
    legs = np.concatenate([r.leg_q_idx["left"], r.leg_q_idx["right"]])
    vmax = r.model.velocityLimit[vlegs]
    assert np.all(np.abs(res.v[:, vlegs]) <= vmax)
    assert np.all(np.abs(np.diff(res.q[:, legs], axis=0)) / res.dt <= vmax)
    assert np.abs(raw.v[:, vlegs]).max(axis=0).max() > vmax.min()


# ------------------------------------------------------------------------------------------------ bad input
@pytest.mark.parametrize("name", ["g1", "talos"])
def test_unreachable_plan_is_one_line(name):
    r = _robot(name)
    tg = example_walk(r, step_length=1.0 * r.leg_length_m)  # a stride of two leg lengths
    with pytest.raises(UnreachableError) as exc:
        solve_ik(r, tg)
    msg = str(exc.value)
    assert isinstance(exc.value, PipelineError) and "\n" not in msg
    assert msg.startswith("frame ") and "foot out of reach" in msg and "beyond the leg's reach" in msg
    with pytest.raises(UnreachableError):
        generic_ik(r, tg)


def test_joint_limit_is_respected_and_named():
    """Romeo's ankle dorsiflexes only to 30°: a high, long flat-footed swing asks for more."""
    r = _robot("romeo")
    tg = example_walk(r, step_length=0.18 * r.leg_length_m, clearance=0.06 * r.leg_length_m)
    with pytest.raises(IKError) as exc:
        solve_ik(r, tg)
    msg = str(exc.value)
    assert "\n" not in msg and "position limits" in msg and "AnklePitch" in msg


def test_malformed_targets():
    r = _robot("g1")
    tg = example_walk(r)
    good = dict(t=tg.t, left_foot=tg.left_foot, right_foot=tg.right_foot, left_yaw=tg.left_yaw,
                right_yaw=tg.right_yaw, cog_xy=tg.cog_xy, cog_z=tg.cog_z, support=tg.support)
    with pytest.raises(IKError, match="left_foot must have shape"):
        IKTargets(**{**good, "left_foot": tg.left_foot[:, :2]})
    sup = tg.support.copy()
    sup[7] = "flying"
    with pytest.raises(IKError, match="support at frame 7 is 'flying'"):
        IKTargets(**{**good, "support": sup})
    bad = tg.cog_xy.copy()
    bad[9, 1] = np.nan
    with pytest.raises(IKError, match="cog_xy is not finite at frame 9"):
        IKTargets(**{**good, "cog_xy": bad})
    slide = tg.left_foot.copy()
    slide[20:, 0] += np.arange(tg.n - 20) * 1e-3    # the left foot slides while standing
    with pytest.raises(IKError, match="left foot target moves 1.00 mm at frame 21"):
        IKTargets(**{**good, "left_foot": slide})
    with pytest.raises(IKError, match="uniform step"):
        IKTargets(**{**good, "t": tg.t ** 1.01})
