"""The replay's measure of the soles at the floor (pipeline/validate/replay.py, ``sole_floor_speed``): a foot
that leaves the floor moving is seen moving there; one that stands still is not."""
from __future__ import annotations

import numpy as np
import pytest

from pipeline.transfer.ik import IKTargets, solve_ik
from pipeline.transfer.robot import load_robot
from pipeline.validate.replay import replay_metrics
from tests.conftest import ROOT

DT = 0.01


@pytest.fixture(scope="module")
def g1():
    return load_robot("g1", robots_dir=ROOT / "robots")


def _stepping(robot, lift_speed_mps: float):
    """Standing 0.3 s, then the left sole goes forward at ``lift_speed_mps`` from its first swing sample
    (0.4 s, up and down a sine of 4 cm), then standing: the IK's trajectory and its support."""
    soles = robot.sole_placements(robot.q_nominal)
    left, right = soles["left"].translation.copy(), soles["right"].translation.copy()
    n0, m = 30, 40
    n = 2 * n0 + m + 1
    u = np.linspace(0.0, 1.0, m + 1)
    lf = np.repeat(left[None], n, axis=0)
    lf[n0:n0 + m + 1, 0] += lift_speed_mps * m * DT * u
    lf[n0:n0 + m + 1, 2] += 0.04 * np.sin(np.pi * u)
    lf[n0 + m:, 0] = lf[n0 + m, 0]
    support = np.array(["double"] * n, dtype=object)
    support[n0 + 1:n0 + m] = "right"
    com = robot.com(robot.q_nominal)
    zero = np.zeros(n)
    tg = IKTargets(t=np.arange(n) * DT, left_foot=lf, right_foot=np.repeat(right[None], n, axis=0), left_yaw=zero,
                   right_yaw=zero, cog_xy=np.repeat(com[None, :2], n, axis=0), cog_z=np.full(n, com[2]),
                   support=support.astype(str))
    res = solve_ik(robot, tg, time_scaling=False)
    return res, tg.support


def test_a_sole_leaving_the_floor_moving_is_measured_at_its_speed(g1):
    res, support = _stepping(g1, 0.25)
    m = replay_metrics(g1, res.t, res.q, support=support)
    assert m["sole_floor_speed_side"] == "left"
    # forward 0.25 m/s and up (down) 0.04 π / 0.4 s: the swing's speed at its ends, seen on the samples on the
    # floor next to them (the lift-off at 0.30 s, the touch-down at 0.70 s)
    assert m["sole_floor_speed_max_mps"] == pytest.approx(np.hypot(0.25, 0.04 * np.pi / 0.4), rel=0.05)
    assert min(abs(m["sole_floor_speed_t_s"] - 0.30), abs(m["sole_floor_speed_t_s"] - 0.70)) < 0.011


def test_soles_standing_still_are_at_rest(g1):
    n = 30
    q = np.repeat(g1.q_nominal[None], n, axis=0)
    m = replay_metrics(g1, np.arange(n) * DT, q, support=["double"] * n)
    assert m["sole_floor_speed_max_mps"] == 0.0 and m["sole_floor_speed"].shape == (n, 2)
