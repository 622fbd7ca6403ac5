"""The range of the single demonstration (thesis ch. 6.4, Table 6-1): how far the DMP modulation can stretch the
gait before the robot no longer completes the strides in PyBullet.

Each row of :data:`TABLE_6_1` fixes some task parameters (the thesis' values on Asti, scaled to the robot: lengths
by the leg-length ratio, cadence by its inverse square root — equal Froude number) and raises one (step length or
cadence) by bisection between a value that walks and one that does not. Rows ``1*`` and ``2*`` repeat rows 1-2
with the robot's own cadence (the demonstration's), since the fixed 58 steps/min may not walk at all. A trial value *walks* when the gait can
be generated (IK reachable, LIPM defined) and the dynamic check neither falls nor travels less than
:data:`MIN_DISTANCE_RATIO` of the planned distance. Speed is step length × cadence / 60 at the maximum.

Asti (the thesis' robot) is 1.28 m tall; its leg length is not given, so the per-leg-length columns use
``ASTI_LEG_M`` = 0.53 × 1.28 m (the leg-to-stature ratio of Winter's anthropometry), an estimate. Table 6-1 and
Asti's figures live in :mod:`pipeline.thesis_reference` (re-exported here).
"""
from __future__ import annotations

import logging
import math
from dataclasses import dataclass

from pipeline.thesis_reference import ASTI_HEIGHT_M, ASTI_LEG_M, TABLE_6_1  # noqa: F401 (re-exported)
from pipeline.transfer.generate import generate_walk
from pipeline.transfer.ik import IKError
from pipeline.validate.pybullet_check import run_check

log = logging.getLogger(__name__)
MIN_DISTANCE_RATIO = 0.9

UNITS = {"step_length": "m", "foot_clearance": "m", "cadence": "steps/min", "lateral_sway": "fraction"}


def leg_ratio(robot_leg_m: float) -> float:
    """k = the robot's leg length / Asti's (:data:`ASTI_LEG_M`, an estimate): the factor of :func:`scaled_fixed`."""
    return robot_leg_m / ASTI_LEG_M


def format_fixed(fixed: dict) -> str:
    """A row's fixed values as one cell, ``"cadence=57.54; foot_clearance=0.03556"`` (sweep.csv, the report)."""
    return "; ".join(f"{k}={v:.4g}" for k, v in sorted(fixed.items()))


def scaled_fixed(fixed: dict, robot_leg_m: float) -> dict:
    """The row's fixed values on the robot: lengths × leg ratio, cadence × √(1 / leg ratio)."""
    k = leg_ratio(robot_leg_m)
    out = {}
    for name, v in fixed.items():
        out[name] = v * k if UNITS[name] == "m" else (v / math.sqrt(k) if name == "cadence" else v)
    return out


@dataclass
class TriedValue:
    """One value of the varied parameter tried in the dynamic check: whether the robot walked it, why not, and the
    distance ratio of the run (None when the walk could not be generated)."""

    value: float
    walked: bool
    reason: str
    distance_ratio: float | None = None


def try_value(robot, gait, fixed: dict, varied: str, value: float, strides: int, **check) -> TriedValue:
    """Generate the walk with ``varied = value`` and the fixed parameters, run the dynamic check."""
    task = {k: v for k, v in fixed.items() if k != "lateral_sway"}
    task[varied] = value
    try:
        w = generate_walk(robot, gait, strides=strides, task=task, lateral_sway=fixed.get("lateral_sway", 1.0),
                          velocity_limits="fail")
    except (IKError, ValueError) as e:
        return TriedValue(value, False, f"not generated: {str(e).splitlines()[0][:120]}")
    r = run_check(robot, w.t, w.q, support=w.support, cop_ref=w.cop, **check)
    ratio = r["distance_ratio"]
    if r["fell"]:
        return TriedValue(value, False, f"fell at {r['fall_time_s']:.2f} s ({r['fall_reason']})", ratio)
    if ratio is None or ratio < MIN_DISTANCE_RATIO:
        return TriedValue(value, False, f"distance ratio {ratio}", ratio)
    return TriedValue(value, True, "walked", ratio)


def bisect(ok, lo: float, hi: float, iterations: int = 6) -> dict:
    """Boundary of a predicate on [lo, hi] by bisection, assuming one transition: ``ok(lo)`` true and
    ``ok(hi)`` false. Returns ``last_ok`` (None when ``ok(lo)`` fails; ``hi``, with ``bounded: False``, when
    ``ok(hi)`` holds too) and ``first_bad``. Works for either direction (lo > hi searches a minimum)."""
    if not ok(lo):
        return {"last_ok": None, "first_bad": lo, "bounded": True}
    if ok(hi):
        return {"last_ok": hi, "first_bad": None, "bounded": False}
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        if ok(mid):
            lo = mid
        else:
            hi = mid
    return {"last_ok": lo, "first_bad": hi, "bounded": True}


def bisect_max(robot, gait, fixed: dict, varied: str, lo: float, hi: float, *, strides: int = 10,
               iterations: int = 6, progress=None, **check) -> dict:
    """Largest ``varied`` in [lo, hi] that walks, by bisection (assumes one transition). Returns ``max`` (None when
    even ``lo`` fails; ``hi`` when it walks too, with ``bounded: False``) and every trial; each trial counts on
    ``progress`` (:class:`pipeline.progress.Progress`; at most ``iterations + 2`` trials)."""
    trials = []

    def ok(v):
        tr = try_value(robot, gait, fixed, varied, v, strides, **check)
        trials.append(tr)
        log.info("  %s = %.4g: %s", varied, v, tr.reason)
        if progress is not None:
            progress.update()
        return tr.walked

    b = bisect(ok, lo, hi, iterations)
    return {"max": b["last_ok"], "bounded": b["bounded"], "trials": trials}
