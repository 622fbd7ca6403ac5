"""The switchable balance layer (issue 21, pipeline/validate/pybullet_check/balance.py): off, the open-loop check
is untouched; on, its ankle admittance moves the stance ankles the way the CoP error asks, by the statics of a
foot (a CoP shift (Δx, Δy) is an ankle torque f·(−Δy, Δx)); and it runs in the PyBullet check beside the open
loop. The walk: the default robot's nominal walk built by the stages in a temporary folder (conftest's
``g1_walk_folder``)."""
from __future__ import annotations

import numpy as np
import pytest

from pipeline.validate.pybullet_check.balance import Balance, BalanceState


@pytest.fixture(scope="module")
def walk(g1_walk_folder):
    from pipeline.io.robot_files import load_walk

    return load_walk(g1_walk_folder / "g1", "nominal")


def _state(robot, walk, layer):
    joints = [n for s in ("left", "right") for n in robot.leg_joints[s]]
    return BalanceState(layer, robot, walk["t"] - walk["t"][0], walk["q"], joints, ("left", "right"), 1e-3), joints


def test_ankle_admittance_follows_the_statics_of_the_foot(g1_robot, walk):
    """A measured CoP 20 mm behind and 10 mm right of the target, in single support on the left foot, for one
    1 ms step: each left ankle joint of world axis a turns by dt·g·(a_y e_x − a_x e_y) (toe-down for a pitch
    axis along +y, to move the CoP forward), with g its gain (pitch or roll, by the axis); the swing ankle and
    every other joint stay; with both gains at zero nothing moves."""
    g1, w = g1_robot, walk
    k = int(np.flatnonzero(w["support"] == "left")[len(np.flatnonzero(w["support"] == "left")) // 2])
    t = float(w["t"][k] - w["t"][0])
    target = np.asarray(w["cop"][k, :2], dtype=float)
    for gains in ((5.0, 5.0), (0.0, 5.0), (0.0, 0.0)):
        st, joints = _state(g1, w, Balance(ankle_pitch_gain=gains[0], ankle_roll_gain=gains[1], error_lowpass_s=0.0,
                                          foot_force_gain=0.0))
        st.sole = {"left": np.asarray(w["left"][k, :2]), "right": np.asarray(w["right"][k, :2])}
        st.sole_ref = {s: np.tile(st.sole[s], (len(w["t"]), 1)) for s in ("left", "right")}   # no drift
        weight = 300.0
        for _ in range(10):   # CoP 20 mm behind and 10 mm right of the target, under the whole weight
            st.mom.append((target + np.array([-0.02, -0.01])) * weight)
            st.fz.append(weight)
        d = st.offsets(t, target, {"left": True, "right": False}, weight)
        for side in ("left", "right"):
            for c in st.ankles[side]:
                a = st.axes[c][k]
                pitch = abs(a[1]) >= abs(a[0])
                gain = gains[0] if pitch else gains[1]
                want = 1e-3 * gain * (a[1] * 0.02 - a[0] * 0.01) if side == "left" else 0.0
                assert d[c] == pytest.approx(want, rel=1e-9, abs=1e-15), (joints[c], gains)
        others = [c for c in range(len(joints)) if all(c not in v for v in st.ankles.values())]
        assert np.all(d[others] == 0.0)


def test_foot_force_control_lifts_the_overloaded_foot_by_its_leg_jacobian(g1_robot, walk):
    """Kajita's foot force difference control: in double support with the CoP aimed at midway between the soles
    (half the load each) but the whole weight on the left foot, one 1 ms step sets the feet's height difference
    to dt·K·(1 − deadband) (left up); the left leg's offsets raise its sole by half of it and the right's lower
    its own by as much, orientation kept (Pinocchio's sole Jacobian at the planned configuration); within the
    deadband nothing moves."""
    import pinocchio as pin

    g1, w = g1_robot, walk
    k = int(np.flatnonzero(w["support"] == "double")[len(np.flatnonzero(w["support"] == "double")) // 2])
    t = float(w["t"][k] - w["t"][0])
    layer = Balance(ankle_roll_gain=0.0, foot_force_gain=0.1, foot_force_deadband=0.15)
    weight = 300.0
    for split, want_z in (((weight, 0.0), 1e-3 * 0.1 * (1.0 - 0.15)), ((0.55 * weight, 0.45 * weight), 0.0)):
        st, joints = _state(g1, w, layer)
        soles = np.array([w["left"][k, :2], w["right"][k, :2]], dtype=float)
        st.sole = {"left": soles[0], "right": soles[1]}
        st.sole_ref = {s: np.tile(st.sole[s], (len(w["t"]), 1)) for s in ("left", "right")}   # no drift
        mid = soles.mean(axis=0)
        for _ in range(10):
            st.mom.append(mid * weight)
            st.fz.append(weight)
            st.fz_feet.append(np.array(split))
        d = st.offsets(t, mid, {"left": True, "right": True}, weight)
        assert st.z_diff == pytest.approx(want_z, rel=1e-9, abs=1e-15)
        qk = np.array(w["q"][k], dtype=float)
        pin.computeJointJacobians(g1.model, st.data, qk)
        pin.updateFramePlacements(g1.model, st.data)
        for side, sign in (("left", 0.5), ("right", -0.5)):
            J = pin.getFrameJacobian(g1.model, st.data, g1.sole_frame_ids[side], pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            cols = [joints.index(n) for n in g1.leg_joints[side]]
            move = J[:, g1.leg_v_idx[side]] @ d[cols]
            assert move == pytest.approx(np.array([0, 0, sign * want_z, 0, 0, 0]), abs=1e-12), side
        others = [c for c in range(len(joints)) if all(c not in v for v in st.legs.values())]
        assert np.all(d[others] == 0.0)


def test_the_layer_runs_beside_the_open_loop_which_it_leaves_unchanged(g1_robot, walk):
    """Off (the default), run_check is the thesis' open loop: the same figures as a call that never heard of the
    layer; on, the run records its settings and differs (the ankles move)."""
    from pipeline.validate.pybullet_check import run_check

    g1, w = g1_robot, walk
    n = int(np.searchsorted(w["t"], w["t"][0] + 2.5))     # the first steps: the layer acts in single support
    args = (g1, w["t"][:n], w["q"][:n])
    kw = dict(support=w["support"][:n], cop_ref=w["cop"][:n], record_every=50)
    open_loop = run_check(*args, **kw)
    again = run_check(*args, **kw, balance=None)
    strip = lambda r: {k: v for k, v in r.items() if k not in ("wall_s", "realtime_factor", "series")}
    assert strip(open_loop) == strip(again) and "balance" not in open_loop["settings"]
    # and every recorded series to the bit
    assert open_loop["series"].keys() == again["series"].keys()
    for k, v in open_loop["series"].items():
        a, b = np.asarray(v), np.asarray(again["series"][k])
        assert a.shape == b.shape and a.tobytes() == b.tobytes(), k
    on = run_check(*args, **kw, balance=Balance())
    assert on["settings"]["balance"]["ankle_roll_gain"] == Balance().ankle_roll_gain
    assert on["tracking_leg_rms_rad"] != open_loop["tracking_leg_rms_rad"]
    with pytest.raises(ValueError, match="planned CoP"):
        run_check(*args, support=w["support"][:n], balance=Balance())


def test_under_the_controller_the_layer_reads_its_plan_from_each_command(g1_robot, walk):
    """The online layer (the ch. 7 controller's: OnlineBalanceState) given one planned configuration, placed at the
    world's origin with no turn, is the check's layer at that sample: the same planned soles and sole lifts, and
    the same offsets from the same measurements. Turned by a yaw (the same plan, the robot facing +y), a CoP error
    along its heading moves the ankles as the unturned error along x does: the error is read in the plan's
    frame."""
    from pipeline.validate.pybullet_check.balance import OnlineBalanceState

    g1, w = g1_robot, walk
    joints = [n for s in ("left", "right") for n in g1.leg_joints[s]]
    sides = ("left", "right")
    k = int(np.flatnonzero(w["support"] == "left")[len(np.flatnonzero(w["support"] == "left")) // 2])
    t = float(w["t"][k] - w["t"][0])
    qk = np.array(w["q"][k], dtype=float)
    layer = Balance(ankle_pitch_gain=5.0, ankle_roll_gain=5.0, error_lowpass_s=0.0, foot_force_gain=0.1)
    check, _ = _state(g1, w, layer)
    online = OnlineBalanceState(layer, g1, joints, sides, 1e-3)
    online.plan(qk, np.zeros(2), 0.0, {"left": True, "right": False}, 0.01)
    for s in sides:
        assert online._sole_ref(s, t) == pytest.approx(check.sole_ref[s][check._index(t)], abs=1e-12)
        assert online._lift_at(s, 0) == pytest.approx(check.lift[s][check._index(t)], abs=1e-12)
    for c in check.ankle_ids:
        assert online._axis(c, 0) == pytest.approx(check.axes[c][check._index(t)], abs=1e-12)

    weight, on = 300.0, {"left": True, "right": False}
    soles = np.array([w["left"][k, :2], w["right"][k, :2]], dtype=float)
    target = np.asarray(w["cop"][k, :2], dtype=float)

    def offsets(state, error, turn=np.eye(2)):
        for _ in range(10):   # the whole weight on the stance foot, the CoP off the target by ``error``
            state.measure((target + turn @ error) * weight, weight, None, soles @ turn.T, (weight, 0.0))
        return state.offsets(t, target, on, weight)

    # the check's own sole_ref is sampled at the plan's times: both layers see no drift at sample k
    check.sole_ref = {s: np.tile(check.sole_ref[s][check._index(t)], (len(w["t"]), 1)) for s in sides}
    err = np.array([-0.02, -0.01])
    assert offsets(online, err) == pytest.approx(offsets(check, err), abs=1e-15)
    assert np.abs(online.delta).max() > 0

    yaw = np.pi / 2
    R = np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])
    turned = OnlineBalanceState(layer, g1, joints, sides, 1e-3)
    turned.plan(qk, np.zeros(2), yaw, on, 0.01)   # the same plan, facing +y: its soles turned with it
    target_turned = R @ target
    for _ in range(10):
        turned.measure((target_turned + R @ err) * weight, weight, None, soles @ R.T, (weight, 0.0))
    d = turned.offsets(t, target_turned, on, weight)
    ankles = [c for cols in online.ankles.values() for c in cols]
    assert d[ankles] == pytest.approx(online.delta[ankles], abs=1e-12)


def test_step_adjustment_follows_the_dcm_error_along_the_heading(g1_robot, walk):
    """Under the controller the layer changes both legs' step length by step_gain × the measured DCM's error
    along the heading (measured minus planned, the stance feet where the plan has them), bounded by
    step_max_m: ahead of the plan longer steps, behind it shorter; a sideways error alone changes nothing; the
    heading is the measured pelvis' (turned by 90°, an error along +y is along the heading). Nothing before the
    first measurement."""
    from pipeline.validate.pybullet_check.balance import OnlineBalanceState

    g1, w = g1_robot, walk
    joints = [n for s in ("left", "right") for n in g1.leg_joints[s]]
    sides = ("left", "right")
    k = int(np.flatnonzero(w["support"] == "left")[0]) + 5
    qk = np.array(w["q"][k], dtype=float)

    class Legs:   # the controller's side of it: which legs are in stance, the task and the demonstration's
        def __init__(self, nominal=0.2, right=None):
            self.gait = type("Gait", (), {"nominal": {"step_length": nominal}})
            self.task = {"left": {"step_length": nominal}, "right": {"step_length": right or nominal}}

        @staticmethod
        def in_stance(side):
            return side == "left"

    def offsets(error, yaw=0.0, layer=Balance(step_gain=1.5, step_max_m=0.05), legs=Legs(), drift=(0.0, 0.0)):
        st = OnlineBalanceState(layer, g1, joints, sides, 1e-3)
        assert st.step_offsets(legs) == {"left": {}, "right": {}}
        st.plan(qk, np.zeros(2), yaw, {"left": True, "right": False}, 0.01)
        # the stance foot ``drift`` from where the plan has it, the other one on it; the CoM moving at 0.1 m/s
        st.sole = {s: st._ref_sole[s] + np.asarray(drift) * (s == "left") for s in sides}
        st.cd = np.array([0.1, 0.0, 0.0])
        st.prev_c = np.r_[st._xi + np.asarray(error, dtype=float) + drift - st.cd[:2] / st.omega, 0.6]
        return st.step_offsets(legs)

    def length(out):
        assert out["left"] == out["right"]
        return out["left"]["step_length"]

    assert length(offsets((0.02, 0.0))) == pytest.approx(0.03, abs=1e-12)
    assert length(offsets((-0.02, 0.0))) == pytest.approx(-0.03, abs=1e-12)
    assert length(offsets((0.2, 0.0))) == pytest.approx(0.05, abs=1e-12)
    assert length(offsets((-0.2, 0.0))) == pytest.approx(-0.05, abs=1e-12)
    assert length(offsets((0.0, 0.03))) == pytest.approx(0.0, abs=1e-12)
    assert length(offsets((0.0, 0.02), yaw=np.pi / 2)) == pytest.approx(0.03, abs=1e-12)
    # the error is the DCM's relative to the stance foot: a foot that has slid by as much carries it along
    assert length(offsets((0.02, 0.0), drift=(0.05, -0.01))) == pytest.approx(0.03, abs=1e-12)
    # on top of a planner's step length too, and never a negative step
    assert length(offsets((-0.2, 0.0), legs=Legs(nominal=0.03))) == pytest.approx(-0.03, abs=1e-12)
    out = offsets((-0.2, 0.0), legs=Legs(right=0.01))
    assert out["left"]["step_length"] == pytest.approx(-0.05) and out["right"]["step_length"] == pytest.approx(-0.01)
