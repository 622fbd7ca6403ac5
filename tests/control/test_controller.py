"""The online controller without the simulator: leg IK, the learned demonstration, contact → phase reset
(eq. 7.1), the turn's geometry, perception noise, bisection."""
from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from pipeline.control.controller import ControllerSettings, GaitController
from pipeline.control.demonstration import fit_control_gait
from pipeline.control.leg_ik import LegIK
from pipeline.control.perception import Perception
from pipeline.control.sim import Box, lead_in
from pipeline.dmp.canonical import TWO_PI
from pipeline.validate.sweep import bisect


@pytest.fixture(scope="module")
def control_gait(g1_robot, g1_walk):
    return fit_control_gait(g1_robot, g1_walk)[0]


def test_leg_ik_inverts_forward_kinematics(g1_robot):
    ik = LegIK(g1_robot)
    q = ik.q.copy()
    rng = np.random.default_rng(3)
    for s in ("left", "right"):
        q[g1_robot.leg_q_idx[s]] += rng.normal(0.0, 0.08, 6)
    data = g1_robot.model.createData()
    pin.forwardKinematics(g1_robot.model, data, q)
    pin.updateFramePlacements(g1_robot.model, data)
    targets = {}
    for s in ("left", "right"):
        M = data.oMf[g1_robot.sole_frame_ids[s]]
        # a flat sole with a yaw: rebuild the target from position and yaw only
        yaw = math.atan2(M.rotation[1, 0], M.rotation[0, 0])
        targets[s] = (M.translation.copy(), yaw)
    # reach flat targets first (the random pose tilts the soles), then check the solved pose meets them
    sol = LegIK(g1_robot, max_iter=30).solve(targets)
    pin.forwardKinematics(g1_robot.model, data, sol)
    pin.updateFramePlacements(g1_robot.model, data)
    for s, (p, yaw) in targets.items():
        M = data.oMf[g1_robot.sole_frame_ids[s]]
        assert np.linalg.norm(M.translation - p) < 1e-6
        assert abs(math.atan2(M.rotation[1, 0], M.rotation[0, 0]) - yaw) < 1e-6
        assert abs(M.rotation[2, 2] - 1.0) < 1e-9          # flat



def test_leg_ik_targets_are_in_the_heading_frame_for_a_turned_root():
    """On a robot whose root frame has x backward and y to the right (turned 180° about z in q_nominal), the IK
    reaches the feet of a configuration as :func:`feet_relative_to_pelvis` gives them (x forward, y left, flat
    soles at their yaw in that frame) and returns the robot facing world +x with its legs back at that
    configuration: the controller's hand-over from a walk is continuous. With targets read as root-frame
    coordinates the soles were asked to face backward, out of the legs' reach (0.58 m of error, 2.3 rad jumps)."""
    from pipeline.transfer.robot import feet_relative_to_pelvis, load_robot

    robot = load_robot("icub")
    assert not robot.heading_aligned
    q = robot.q_nominal.copy()
    rng = np.random.default_rng(5)
    for s in ("left", "right"):
        q[robot.leg_q_idx[s]] += rng.normal(0.0, 0.05, 6)
    feet = feet_relative_to_pelvis(robot, q[None])
    H = robot.heading_placement(robot.frame_placement(q, robot.root_frame_id))
    soles = robot.sole_placements(q)
    targets = {}
    for s in ("left", "right"):
        R = H.rotation.T @ soles[s].rotation
        targets[s] = (feet[s][0], math.atan2(R[1, 0], R[0, 0]))
    assert targets["left"][0][1] > 0.0 > targets["right"][0][1]
    ik = LegIK(robot, max_iter=30)
    sol = ik.solve(targets)
    assert ik.worst_error_m < 1e-6
    # the returned configuration: heading frame at the origin, the robot facing world +x as in q_nominal
    M_root = robot.frame_placement(sol, robot.root_frame_id)
    assert np.allclose(M_root.rotation, robot.heading_rotation, atol=1e-12)
    assert np.allclose(M_root.translation, 0.0, atol=1e-12)
    back = feet_relative_to_pelvis(robot, sol[None])
    got = robot.sole_placements(sol)
    for s in ("left", "right"):
        assert np.linalg.norm(back[s][0] - targets[s][0]) < 1e-6
        assert abs(math.atan2(got[s].rotation[1, 0], got[s].rotation[0, 0]) - targets[s][1]) < 1e-6
        assert got[s].rotation[0, 0] > 0.99, "sole toward world +x"
        # the random legs tilt the soles a little, the IK keeps them flat: the same legs up to that
        assert np.abs(sol[robot.leg_q_idx[s]] - q[robot.leg_q_idx[s]]).max() < 0.2

def test_controller_replays_the_demonstration(g1_robot, g1_walk, control_gait):
    """After the hand-over the commanded feet follow the walk's own feet in the root frame (mm)."""
    from pipeline.transfer.robot import feet_relative_to_pelvis

    c = GaitController(g1_robot, control_gait, ControllerSettings())
    li = lead_in(g1_walk, 4.0)
    k0 = len(li.q) - 1
    c.start_walking(li.past_strike_s)
    ref = feet_relative_to_pelvis(g1_robot, g1_walk["q"][k0:k0 + 201])
    err = []
    for k in range(201):
        if k:
            c.step()
        err.append(max(np.linalg.norm(c.out[s] - ref[s][k]) for s in ("left", "right")))
    assert np.sqrt(np.mean(np.square(err))) < 2e-3
    assert max(err) < 5e-3


def _in_swing(c, side, phase):
    i = 0 if side == "left" else 1
    c.gait.osc.phases[i] += (phase - c.leg_phase(side)) % TWO_PI


def test_early_contact_resets_the_phase_on_time_contact_does_not(g1_robot, control_gait):
    w = g1_robot.mass * 9.81
    for early, expect_reset in ((0.5, True), (0.02, False)):
        c = GaitController(g1_robot, control_gait, ControllerSettings(contact_phase=0.0, early_margin=0.1))
        c.start_walking()
        c.sense([w, 0.0])                                   # right foot in the air, left on the floor
        while not (c.phi_off + 0.1 < c.leg_phase("right") < c.phi_off + 0.5):
            c.step()
            c.sense([w, 0.0])                               # arms the right foot's next contact
        while c.leg_phase("right") < TWO_PI - early:
            c.step()
            c.sense([w, 0.0])
        before = c.leg_phase("right")
        c.sense([0.5 * w, 0.5 * w])                         # the right foot lands
        assert len(c.contacts) == 1 and c.contacts[0].reset is expect_reset
        assert c.contacts[0].phase == pytest.approx(before - TWO_PI, abs=1e-9)
        if expect_reset:
            assert c.leg_phase("right") == pytest.approx(0.0, abs=1e-9)
        else:
            assert c.leg_phase("right") == pytest.approx(before)


def test_reset_waits_for_the_delay(g1_robot, control_gait):
    c = GaitController(g1_robot, control_gait, ControllerSettings(contact_phase=0.0, reset_delay_s=0.05))
    c.start_walking()
    c.gait.osc.reset("right", 0.0, 0.05)
    ph0 = c.gait.osc.phases[1]
    c.step()                                                 # 10 ms: not yet
    assert c.gait.osc.phases[1] > ph0
    for _ in range(5):
        c.step()
    # reset at 50 ms, then 10 ms of flow at the nominal rate
    assert c.leg_phase("right") == pytest.approx(TWO_PI * 0.01 / c.gait.osc.period, abs=0.05)


def test_turn_yaw_follows_the_foot_advance(g1_robot, control_gait):
    c = GaitController(g1_robot, control_gait, ControllerSettings())
    c.start_walking()
    c.curvature = 0.5
    for _ in range(150):
        c.step()
    for s in ("left", "right"):
        x0 = c.gait.rhythmic[f"{s}_foot"].baseline[0]
        assert c.out_yaw[s] == pytest.approx(0.5 * (c.out[s][0] - x0))
    # the outer (right) leg's step is longer by 2 κ w of the step length
    sl = {s: c._leg_parameters(s, 1.0, 1.0)["foot_amplitude"][0] for s in ("left", "right")}
    w = c.task["left"]["lateral_offset"]
    assert sl["right"] / sl["left"] == pytest.approx((1 + 0.5 * w) / (1 - 0.5 * w))


def test_perception_is_seeded_and_noisy_at_sigma():
    box = Box("b", (1.0, 0.0, 0.02), (0.3, 0.2, 0.04))
    a, b = Perception(0.01, seed=1), Perception(0.01, seed=1)
    assert a.estimate(box) == b.estimate(box)
    assert Perception(0.01, seed=2).estimate(box) != a.estimate(box)
    assert Perception(0.0).estimate(box).centre == pytest.approx(box.centre)
    errs = np.array([np.asarray(Perception(0.01, seed=s).estimate(box).centre[:2]) - box.centre[:2]
                     for s in range(300)])
    assert errs.std() == pytest.approx(0.01, rel=0.15)


def test_bisect_finds_a_threshold_either_way():
    up = bisect(lambda v: v <= 0.37, 0.0, 1.0, 12)
    assert up["last_ok"] == pytest.approx(0.37, abs=1e-3) and up["bounded"]
    down = bisect(lambda v: v >= 0.6, 1.0, 0.0, 12)
    assert down["last_ok"] == pytest.approx(0.6, abs=1e-3)
    assert bisect(lambda v: False, 0.0, 1.0)["last_ok"] is None
    assert bisect(lambda v: True, 0.0, 1.0)["bounded"] is False


def test_task_offsets_add_to_the_directives_and_leave_the_walk_alone_when_empty(g1_robot, control_gait):
    """The balance layer's step adjustment reaches the gait through ``task_offsets``: a leg's offset is the same
    as that much more of its task parameter, and zero offsets step as without any (the same commands, to the
    bit)."""
    def walk(n=60, **setup):
        c = GaitController(g1_robot, control_gait, ControllerSettings())
        c.start()
        c.start_walking()   # steady walking: the step length is past its start ramp
        for k, v in setup.items():
            setattr(c, k, v) if k != "task" else c.set_task(**v)
        return np.array([c.step() for _ in range(n)])

    plain = walk()
    assert np.array_equal(walk(task_offsets={"left": {"step_length": 0.0}, "right": {"step_length": 0.0}}), plain)
    d = 0.03
    longer = dict(control_gait.nominal)
    by_offset = walk(task_offsets={"left": {"step_length": d}, "right": {"step_length": d}})
    by_task = walk(task={"step_length": float(longer["step_length"]) + d})
    assert np.allclose(by_offset, by_task, atol=1e-12) and not np.allclose(by_offset, plain, atol=1e-6)
