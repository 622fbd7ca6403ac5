"""The regression check of the issue: G1's default DMP gait, a few strides in PyBullet, open loop — it walks
(no fall), travels the planned distance within 10 %, and no stance foot slips more than 1 cm."""
from __future__ import annotations

import pytest

pytest.importorskip("pybullet")

from pipeline.transfer.generate import generate_walk  # noqa: E402
from pipeline.transfer.robot import load_robot  # noqa: E402
from pipeline.validate.pybullet_check import patch_radius, run_check  # noqa: E402


def test_g1_walks_a_few_strides_in_pybullet(g1_gait):
    robot = load_robot("g1")
    w = generate_walk(robot, g1_gait, strides=3)
    r = run_check(robot, w.t, w.q, support=w.support, cop_ref=w.cop)
    assert not r["fell"], f"fell at {r['fall_time_s']} s ({r['fall_reason']})"
    assert 0.9 <= r["distance_ratio"] <= 1.1
    assert r["slip_max_m"] <= 0.01
    assert r["tilt_max_deg"] < 5.0
    assert r["cop_rms_m"] is not None and r["cop_rms_filtered_m"] is not None
    assert r["series"]["t"].size > 100


def test_patch_radius_of_a_square():
    # mean distance from the centre of a unit square: (√2 + ln(1 + √2)) / 6
    assert patch_radius(1.0, 1.0, n=401) == pytest.approx(0.3826, abs=1e-3)
