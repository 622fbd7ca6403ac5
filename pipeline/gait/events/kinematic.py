"""The marker-only choice for the gait seen in the trial (``kinematic``): :func:`gait_profile` measures how
the foot leaves the ground (peeling off about the toes, as human heel-toe gait does, or lifted as a whole, as
in robot-like flat-foot gait and the synthetic lab's rigid foot) and :data:`KINEMATIC_SETTINGS` holds the
velocity settings for each; Zeni is the fall-back when the walking speed cannot be told.
"""
from __future__ import annotations

import logging

import numpy as np

from pipeline.gait.events.base import (DEFAULT_THRESHOLD_N, Detected, Detection, _crossing, _nan_gradient,
                                       _require_progression)
from pipeline.gait.events.markers import FootMarkers, _sole_height, belt_speed, foot_markers, sole_speed, walking_speed
from pipeline.gait.events.velocity import _foot_runs, detect_velocity
from pipeline.gait.events.zeni import detect_zeni
from pipeline.trial import SIDES, Trial

log = logging.getLogger(__name__)
_MARKER_DETECTORS = {"zeni": detect_zeni, "velocity": detect_velocity}   # what kinematic_settings may choose


# -- the marker-only choice ----------------------------------------------------------------------------------

BRISK_HEEL_TRAVEL_S = 0.03  # heel travel during the roll-off / walking speed [s] below which a foot is lifted whole
ROLL_OFF_FROM, ROLL_OFF_TO = 0.05, 0.5  # roll-off: sole speed from / to these fractions of the walking speed
#: velocity settings per kind of foot lift (see :func:`kinematic_settings`)
KINEMATIC_SETTINGS = {
    # heel-toe human gait: impact at the strike, a long peel-off about the toes at the off. On the labelled
    # real recordings the filtered heel still moves at ~0.35 v when the plate feels the strike and the toe at
    # ~1 v when the plate is let go; thresholds relative to v keep this across 0.2-1.3 m/s and on a treadmill.
    "rolling": {"points": "markers", "strike_fraction": 0.35, "strike_vertical_fraction": 0.175,
                "off_fraction": 1.0, "off_vertical_fraction": 0.5},
    # the foot set down and picked up as a whole (robot-like flat-foot gait, the synthetic lab's rigid foot):
    # the sole's pivot point comes to rest and leaves it smoothly, so low thresholds time the contact.
    "brisk": {"points": "sole", "strike_fraction": 0.06, "off_fraction": 0.15},
}


def _roll_offs(trial: Trial, feet: list[FootMarkers], belt: float, speed: float) -> list[tuple[float, float]]:
    """Per foot off: (roll-off time [s], heel travel [m]) from the slowest sole point leaving 0.05 v to its
    reaching 0.5 v (v the walking speed), heel path length measured relative to the ground."""
    rate = trial.point_rate
    sole_z = _sole_height(trial, feet)
    out = []
    for foot in feet:
        v = sole_speed(foot, rate, belt, sole_z)
        vh = _nan_gradient(foot.heel, rate)
        vh[:, 0] += belt
        heel_speed = np.linalg.norm(vh, axis=1)
        rest = v / (ROLL_OFF_FROM * speed)
        for _, off in _foot_runs(rest, rest, rate, 0.1, 0.1):
            if off is None:
                continue
            i = int(np.ceil(off))
            with np.errstate(invalid="ignore"):
                fast = np.flatnonzero(v[i:i + int(0.4 * rate)] >= ROLL_OFF_TO * speed)
            if not len(fast):
                continue
            end = _crossing(v, i + int(fast[0]), ROLL_OFF_TO * speed)
            grid = np.linspace(off, end, 20)
            travel = np.trapezoid(np.interp(grid, np.arange(len(heel_speed)), heel_speed), grid) / rate
            if np.isfinite(travel):
                out.append(((end - off) / rate, float(travel)))
    return out


def gait_profile(trial: Trial) -> dict:
    """What the markers say about the gait, for choosing a kinematic detector.

    The feature is the *roll-off*: from the moment the slowest point of the sole (:func:`sole_speed`) leaves
    rest (0.05 v, v the walking speed) to the moment it moves at 0.5 v, and how far the heel travels meanwhile,
    divided by v (the time the body takes to walk as far). A human foot peels off about the toes: on the
    labelled real recordings (healthy overground and treadmill walking, Parkinsonian shuffling at 0.16 m/s)
    the roll-off lasts 50-250 ms and the heel, rising since mid-stance, travels 0.06-0.3 v·s. A foot picked up
    as a whole (the synthetic lab's rigid foot, normal and robot-like passes: its heel has finished rolling, or
    not started) leaves within 20-40 ms, the heel travelling 0.01-0.015 v·s. The boundary, 0.03 s, is a factor
    two from both.

    Returns
    -------
    dict
        ``treadmill`` (bool, from preprocessing), ``belt_speed_m_s``, ``walking_speed_m_s``; medians over the
        foot offs of ``roll_off_s`` [s], ``heel_travel_m`` [m] and ``heel_travel_s`` (= heel travel / v [s]),
        None if no off was seen; ``lift``: ``"brisk"`` when ``heel_travel_s`` < 0.03 s over at least two offs,
        else ``"rolling"`` (human gait, also when too few offs were seen to tell); ``n_offs``.
    """
    _require_progression(trial)
    belt = belt_speed(trial)
    speed = walking_speed(trial, belt)
    feet = [foot_markers(trial, side) for side in SIDES]
    rolls = _roll_offs(trial, feet, belt, speed) if np.isfinite(speed) and speed > 0 else []
    roll, travel = (np.median(np.array(rolls), axis=0) if rolls else (None, None))
    rel = None if travel is None else float(travel) / speed

    def r(x):
        return None if x is None else round(float(x), 4)

    return {"treadmill": bool(trial.meta.get("treadmill", False)), "belt_speed_m_s": round(belt, 4),
            "walking_speed_m_s": r(speed) if np.isfinite(speed) else None, "roll_off_s": r(roll),
            "heel_travel_m": r(travel), "heel_travel_s": r(rel),
            "lift": "brisk" if rel is not None and rel < BRISK_HEEL_TRAVEL_S and len(rolls) >= 2 else "rolling",
            "n_offs": len(rolls)}


def kinematic_settings(profile: dict) -> tuple[str, dict]:
    """The detector name and settings :func:`detect_kinematic` uses for a :func:`gait_profile`."""
    if profile.get("walking_speed_m_s") is None or profile["walking_speed_m_s"] <= 0:
        return "zeni", {}
    return "velocity", dict(KINEMATIC_SETTINGS[profile["lift"]])


def detect_kinematic(trial: Trial, profile: dict | None = None) -> list[Detection]:
    """The best marker-only events for this trial's gait.

    The foot-velocity method (:func:`detect_velocity`, speeds relative to the ground, so treadmill trials work
    as they are) with the settings of the trial's kind of foot lift (:func:`gait_profile`,
    :data:`KINEMATIC_SETTINGS`): ``"rolling"`` (human heel-toe gait, the toe peels off over ~0.1-0.25 s) or
    ``"brisk"`` (the foot set down and lifted as a whole, robot-like). Zeni's method is the fall-back when the
    walking speed cannot be told: on the labelled recordings its strikes come 20-45 ms early (the heel is
    farthest ahead of the pelvis before it lands), and 50 ms early on flat-foot gait.
    """
    return run_kinematic(trial, profile=profile).detections



def run_kinematic(trial: Trial, *, threshold_n: float = DEFAULT_THRESHOLD_N, profile: dict | None = None) -> Detected:
    """:func:`detect_kinematic`, with the profile, the detector and the settings it chose (``kinematic``).
    ``threshold_n`` is not used (no plate is read); it is there for the registry's one signature."""
    profile = gait_profile(trial) if profile is None else profile
    name, settings = kinematic_settings(profile)
    log.info("%s: kinematic events by %s %s (foot lift %s: roll-off %s s, heel travel %s m = %s v·s; %s)",
             trial.source or "trial", name, settings, profile["lift"], profile["roll_off_s"], profile["heel_travel_m"],
             profile["heel_travel_s"],
             "treadmill" if profile["treadmill"] else "overground")
    found = _MARKER_DETECTORS[name](trial, **settings)
    return Detected(found, kinematic={"profile": profile, "detector": name, "settings": dict(settings)})
