"""Generation path (thesis ch. 6.1.2): DMP rollout from standing to standing → world targets → LIPM → IK with the
dynamics filter. Invariants of the targets, and the kinematic replay's acceptance figures on G1's default gait."""
from __future__ import annotations

import numpy as np
import pytest

from pipeline.transfer.robot import load_robot
from pipeline.transfer.generate import generate_walk, rollout_from_standing, world_targets
from pipeline.validate.replay import replay_metrics

STRIDES = 2


@pytest.fixture(scope="module")
def robot():
    return load_robot("g1")


@pytest.fixture(scope="module")
def walk(robot, g1_gait):
    return generate_walk(robot, g1_gait, strides=STRIDES)


@pytest.fixture(scope="module")
def replay(robot, walk):
    return replay_metrics(robot, walk.t, walk.q, targets=walk.targets)


def test_rollout_starts_and_ends_at_rest(g1_gait):
    roll = rollout_from_standing(g1_gait, strides=STRIDES, dt=0.01)
    for side in ("left", "right"):
        v = np.diff(roll[side], axis=0) / 0.01
        assert np.abs(v[:3]).max() < 1e-3 and np.abs(v[-3:]).max() < 2e-3     # [m/s]
    assert roll["forward"][0] == 0 and roll["in_place"][0] == 0
    assert roll["forward"][-1] == pytest.approx(0, abs=1e-9) and roll["in_place"][-1] == pytest.approx(0, abs=1e-9)
    assert roll["forward"].max() == pytest.approx(1.0)
    # the legs step between the weight shift and the stop, for at least the full strides
    step_cycles = np.ptp(roll["phases"][roll["stepping"], 0]) / (2 * np.pi)
    assert step_cycles >= STRIDES + 2 - 0.05


def test_world_targets_invariants(walk):
    w = walk.world
    on = np.column_stack([w.support != "right", w.support != "left"])
    for i, feet in enumerate((w.left, w.right)):
        assert np.all(feet[on[:, i], 2] == 0.0)                    # on the floor: z = 0
        assert feet[:, 2].min() > -2e-4                              # the swing foot stays above the floor
        step = np.linalg.norm(np.diff(feet, axis=0), axis=1)
        assert step.max() < 0.03                                     # no jump: < 3 m/s at 100 Hz
    assert np.all(w.support[:50] == "double") and np.all(w.support[-50:] == "double")   # stands at both ends
    n_land = int(np.sum((w.support[1:] == "double") & (w.support[:-1] != "double")))
    assert n_land >= 2 * STRIDES + 2


def test_dynamics_filter_reduces_zmp_error(walk):
    h = walk.zmp_err_rms_m
    assert h[-1] < 0.2 * h[0]
    assert h[-1] < 0.008


def test_replay_acceptance(replay):
    m = replay
    assert m["foot_pos_err_m"] <= 1e-3
    assert m["slip_m"] <= 1e-3
    assert m["penetration_m"] <= 1e-3
    assert m["position_limit_violations"] == 0 and m["velocity_limit_violations"] == 0
    assert m["zmp_outside_frames"] == 0 and m["zmp_margin_min_m"] > 0


def test_modulated_walk_is_longer(robot, g1_gait, walk):
    longer = generate_walk(robot, g1_gait, strides=STRIDES, task={"step_length": 1.2 * g1_gait.nominal["step_length"]})
    d0 = np.linalg.norm(walk.q[-1, :2] - walk.q[0, :2])
    d1 = np.linalg.norm(longer.q[-1, :2] - longer.q[0, :2])
    assert 1.1 * d0 < d1 < 1.3 * d0
    assert longer.task["step_length"] == pytest.approx(1.2 * g1_gait.nominal["step_length"])


def test_world_targets_are_deterministic(g1_gait):
    a = world_targets(rollout_from_standing(g1_gait, strides=1))
    b = world_targets(rollout_from_standing(g1_gait, strides=1))
    assert np.array_equal(a.left, b.left) and np.array_equal(a.cop, b.cop)
