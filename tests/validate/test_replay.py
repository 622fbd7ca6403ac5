"""Kinematic replay (pipeline.validate.replay, DESIGN §8, thesis ch. 6.4).

On the G1's example walk solved by ``solve_ik``: foot error ≤ 1 mm, slip ≤ 0.1 mm, no penetration beyond 1 mm, no
joint limit violation, the multibody ZMP inside the support polygon of a slow walk. The multibody ZMP of a static
posture is exactly the CoM's ground projection; the finite-difference accelerations agree with the CoM's; a
joint pushed past its limit and a sunken foot are caught; a 1000-frame replay is finite; snapshots are a PNG.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from pipeline.transfer.ik import example_walk, solve_ik
from pipeline.transfer.robot import example_robot_data_dir, load_robot
from pipeline.validate import CONTACT_TOL_M, draw_snapshots, read_joints_csv, replay_metrics, support_margin

ROOT = Path(__file__).resolve().parents[2]
ROBOTS_DIR = ROOT / "robots"
_CACHE: dict = {}


def _g1():
    if "robot" not in _CACHE:
        import tomllib

        cfg = tomllib.loads((ROBOTS_DIR / "g1.toml").read_text(encoding="utf-8"))
        rel = cfg["robot"]["urdf"].get("file")
        if rel and example_robot_data_dir(rel) is None:
            pytest.skip(f"example-robot-data does not ship {rel}")
        _CACHE["robot"] = load_robot("g1", robots_dir=ROBOTS_DIR)
    return _CACHE["robot"]


def _walk(slow: bool = False):
    key = "slow" if slow else "walk"
    if key not in _CACHE:
        r = _g1()
        tg = example_walk(r, t_single=0.8, t_double=0.25) if slow else example_walk(r)
        res = solve_ik(r, tg)
        assert res.time_scale == 1.0  # the plan's timing is kept, so targets and samples line up
        _CACHE[key] = (r, tg, res, replay_metrics(r, res.t, res.q, targets=tg))
    return _CACHE[key]


# ------------------------------------------------------------------------------------------------ the walk
def test_example_walk_replays_cleanly():
    r, tg, res, m = _walk()
    assert m["foot_pos_err_m"] <= 1e-3
    assert m["slip_m"] <= 1e-4
    assert m["penetration_m"] <= 1e-3
    assert m["position_limit_violations"] == 0 and m["position_limit_margin_rad"] >= 0
    assert m["velocity_limit_violations"] == 0 and m["velocity_limit_margin_rad_s"] >= 0
    # 4 steps → 4 swings (each reaching the planned clearance, 0.03 leg lengths) and 5 + 4 contacts
    assert len(m["swing_clearance"]) == 4
    np.testing.assert_allclose([s["max_sole_z_m"] for s in m["swing_clearance"]], 0.03 * r.leg_length_m, atol=1e-3)
    assert len(m["contacts"]) == 6
    assert np.isfinite(m["zmp"]).all()


def test_zmp_inside_support_polygon_for_slow_walk():
    r, tg, res, m = _walk(slow=True)
    assert m["zmp_outside_frames"] == 0
    assert m["zmp_margin_min_m"] > 0


def test_finite_difference_accelerations_match_the_com():
    """m c̈ from the centroidal momentum rate (manifold differences of q) = second difference of the CoM."""
    r, tg, res, m = _walk()
    c, dt = m["com"], m["dt_s"]
    ddc = (c[2:] - 2 * c[1:-1] + c[:-2]) / dt**2
    data = r.model.createData()
    from pipeline.validate.replay import joint_velocities

    v, a = joint_velocities(r.model, res.q, dt)
    mc = np.array([pin.computeCentroidalMomentumTimeVariation(r.model, data, res.q[k], v[k], a[k]).linear
                   for k in range(1, len(c) - 1)]) / r.mass
    np.testing.assert_allclose(mc, ddc, atol=0.02 * np.abs(ddc).max() + 1e-3)


# ------------------------------------------------------------------------------------------------ exact checks
def test_static_zmp_is_com_projection():
    r = _g1()
    q0 = r.q_nominal.copy()
    q1 = q0.copy()  # a lopsided static posture: lean on one leg, an arm forward
    q1[r.leg_q_idx["left"][r.role_index("hip_roll")]] += 0.05
    q1[r.leg_q_idx["left"][r.role_index("knee")]] += 0.1 * r.knee_flexion_sign["left"]
    if len(r.locked_q_idx):
        q1[r.locked_q_idx[0]] += 0.2
    for q in (q0, q1):
        Q = np.tile(q, (5, 1))
        m = replay_metrics(r, np.arange(5) * 0.01, Q, support=np.array(["double"] * 5))
        com = r.com(q)
        np.testing.assert_allclose(m["zmp"], np.tile(com[:2], (5, 1)), rtol=0, atol=1e-12)
    # nominal: the ZMP is the CoM over the middle of the double-support polygon
    assert m["zmp_margin_min_m"] > 0


def test_support_margin_signs():
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)
    assert support_margin([0.5, 0.5], sq) == pytest.approx(0.5)
    assert support_margin([0.9, 0.5], sq) == pytest.approx(0.1)
    assert support_margin([1.3, 0.5], sq) == pytest.approx(-0.3)
    assert support_margin([2.0, 2.0], sq) == pytest.approx(-np.sqrt(2))


def test_support_margins_match_the_hull_of_each_set():
    """The vectorised margins (all pairs of corners as candidate hull edges) are the per-set ones on the hull of
    Andrew's monotone chain: random quadrilaterals and pairs of rectangles, points inside and outside, a
    collinear heel line and a repeated corner."""
    from pipeline.transfer.robot import _convex_hull
    from pipeline.validate import support_margins

    rng = np.random.default_rng(7)
    n = 300
    rect = np.array([[0.1, 0.05], [-0.1, 0.05], [-0.1, -0.05], [0.1, -0.05]])
    sets = []
    for _ in range(n):
        ang = rng.uniform(-0.5, 0.5, 2)
        off = np.array([[0.0, 0.1], [0.0, -0.1]]) + rng.normal(0, 0.05, (2, 2))
        R = [np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]]) for a in ang]
        sets.append(np.vstack([rect @ R[i].T + off[i] for i in range(2)]))
    C8 = np.array(sets)
    C8[0] = np.vstack([rect + [0, 0.1], rect + [0, -0.1]])       # side by side: heel and toe lines collinear
    C8[1, 5] = C8[1, 4]                                           # a repeated corner
    pts = rng.normal(0, 0.15, (n, 2))
    got8 = support_margins(pts, C8)
    got4 = support_margins(pts, C8[:, :4])
    ref8 = np.array([support_margin(p, _convex_hull(c)) for p, c in zip(pts, C8)])
    ref4 = np.array([support_margin(p, _convex_hull(c)) for p, c in zip(pts, C8[:, :4])])
    assert (ref8 > 0).sum() > 30 and (ref8 < 0).sum() > 30          # both signs are exercised
    np.testing.assert_allclose(got8, ref8, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(got4, ref4, rtol=1e-12, atol=1e-15)
    assert np.isnan(support_margins(np.array([[np.nan, 0.0]]), C8[:1]))[0]


def test_replay_margins_are_the_per_frame_hull_margins():
    """replay_metrics' ZMP margin, frame by frame, against the hull of the corners of the feet on the floor."""
    from pipeline.transfer.robot import _convex_hull

    r, tg, res, m = _walk()
    local = np.column_stack([r.foot_polygon, np.zeros(4)])
    ref = np.empty(tg.n)
    for k in range(tg.n):
        soles = r.sole_placements(res.q[k])
        pts = np.vstack([(soles[s].rotation @ local.T).T[:, :2] + soles[s].translation[:2]
                         for i, s in enumerate(("left", "right")) if m["on_floor"][k, i]])
        ref[k] = support_margin(m["zmp"][k], _convex_hull(pts))
    np.testing.assert_allclose(m["zmp_margin"], ref, rtol=1e-9, atol=1e-12)


def test_violations_are_caught():
    r, tg, res, _ = _walk()
    q = res.q.copy()
    # a knee beyond its upper limit on 3 frames
    ki = r.leg_q_idx["right"][r.role_index("knee")]
    hi = r.model.upperPositionLimit[ki]
    q[100:103, ki] = hi + 0.01
    # the whole robot sunk 5 mm into the floor
    q[:, 2] -= 0.005
    m = replay_metrics(r, res.t, q, targets=tg)
    assert m["position_limit_violations"] == 3
    assert m["position_limit_margin_rad"] == pytest.approx(-0.01, abs=1e-9)
    assert m["position_limit_joint"] == r.leg_joints["right"][r.role_index("knee")]
    assert m["penetration_m"] == pytest.approx(0.005, abs=2e-5)
    assert m["foot_pos_err_m"] >= 0.005 - 1e-5
    assert m["velocity_limit_violations"] > 0  # the jump to the limit and back


def test_support_inferred_from_the_floor():
    r, tg, res, m = _walk()
    m2 = replay_metrics(r, res.t, res.q)  # no targets, no support: contact from the sole corners
    assert len(m2["swing_clearance"]) == 4
    # a swing foot below CONTACT_TOL_M counts as on the floor; the minimum-jerk swing already moves forward
    # there (x and z both start as τ³), so the inferred "slip" is of the order of the tolerance, not zero
    assert m2["slip_m"] <= 3 * CONTACT_TOL_M
    assert np.isnan(m2["foot_pos_err_m"])


# ------------------------------------------------------------------------------------------------ io, speed, figure
def test_read_joints_csv_round_trip(tmp_path):
    from pipeline.io.robot_files import joint_columns

    r, tg, res, m = _walk()
    cols = joint_columns(r.model)
    idx = [r.model.joints[j].idx_q for j in range(2, r.model.njoints) if r.model.joints[j].nq == 1]
    rows = [",".join(cols)] + [",".join(f"{x:.9f}" for x in [t, *q[:7], *q[idx]]) for t, q in zip(res.t, res.q)]
    p = tmp_path / "joints.csv"
    p.write_text("\n".join(rows) + "\n")
    t, q = read_joints_csv(r, p)
    np.testing.assert_allclose(t, res.t, atol=1e-6)
    np.testing.assert_allclose(q, res.q, atol=1e-8)
    m2 = replay_metrics(r, t, q, targets=tg)
    assert abs(m2["zmp_margin_min_m"] - m["zmp_margin_min_m"]) < 1e-4


def test_gait_orientation_sees_a_walk_backward_and_crossed_feet():
    """The example walk goes forward along its feet with the left foot on the left; the same walk played
    backward goes back as far, and with the soles' sides swapped (a gait turned by 180°: feet crossed) every
    frame is crossed."""
    from pipeline.validate.replay import gait_orientation

    r, tg, res, m = _walk()
    assert m["forward_progress_m"] > 0.2 and m["feet_crossed_frames"] == 0 and m["feet_lateral_gap_min_m"] > 0.05
    p, R = m["sole_pos"], np.stack([_sole_rotations(r, qk) for qk in res.q])
    back = gait_orientation(p[::-1], R[::-1])
    assert back["forward_progress_m"] == pytest.approx(-m["forward_progress_m"], abs=1e-9)
    swapped = gait_orientation(p[:, ::-1], R[:, ::-1])
    assert swapped["feet_crossed_frames"] == len(res.t) and swapped["feet_lateral_gap_min_m"] < -0.05


def _sole_rotations(robot, q):
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    return np.stack([data.oMf[robot.sole_frame_ids[s]].rotation for s in ("left", "right")])


def test_thousand_frames():
    """A long trajectory replays (its speed is a benchmark's business, not a test's)."""
    r, tg, res, _ = _walk()
    n = 1000
    s = np.linspace(0, len(res.t) - 1, n)
    Q = np.array([pin.interpolate(r.model, res.q[int(min(x, len(res.t) - 2))], res.q[int(min(x, len(res.t) - 2)) + 1],
                                  float(x - min(int(x), len(res.t) - 2))) for x in s])
    t = np.linspace(res.t[0], res.t[-1], n)
    m = replay_metrics(r, t, Q)
    assert m["n_frames"] == n and np.isfinite(m["zmp_margin"]).all()


def test_snapshots_png(tmp_path):
    r, tg, res, _ = _walk()
    idx = np.linspace(60, len(res.t) - 60, 7).astype(int)
    p = draw_snapshots(r, res.q[idx], tmp_path / "snap" / "walk.png", times=res.t[idx], title="G1 example walk")
    assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert p.stat().st_size > 5000


def test_zmp_agrees_with_rnea_base_wrench():
    """Independent check of the centroidal formula: the contact wrench is the free-flyer part of rnea(q, v, a)
    (local root frame), moved to the world origin; its ZMP is (−n_y / f_z, n_x / f_z)."""
    from pipeline.validate.replay import joint_velocities

    r, tg, res, m = _walk()
    model, data = r.model, r.model.createData()
    v, a = joint_velocities(model, res.q, m["dt_s"])
    zmp = np.empty((len(res.q), 2))
    for k in range(len(res.q)):
        tau = pin.rnea(model, data, res.q[k], v[k], a[k])
        pin.forwardKinematics(model, data, res.q[k])  # rnea leaves data.oMi stale: refresh before reading it
        w = data.oMi[1].act(pin.Force(tau[:3], tau[3:6]))  # wrench about the world origin, world axes
        zmp[k] = (-w.angular[1] / w.linear[2], w.angular[0] / w.linear[2])
    np.testing.assert_allclose(m["zmp"], zmp, rtol=0, atol=1e-9)
