"""Foot-velocity event detection after Ghoussayni et al. (2004) and O'Connor et al. (2007) (source
``"velocity"``): a foot is on the ground while its heel or its toe (or, ``points="sole"``, the slowest point
of its sole) is slower than a threshold that scales with the walking speed, speeds relative to the ground.

O'Connor CM, Thorpe SK, O'Malley MJ, Vaughan CL (2007). Automatic detection of gait events using kinematic
data. Gait & Posture 25(3):469-474.
Ghoussayni S, Stevens C, Durham S, Ewins D (2004). Assessment and validation of a simple automated method for
the detection of gait events and intervals. Gait & Posture 20(3):266-272.
"""
from __future__ import annotations

import numpy as np

from pipeline.errors import InputError
from pipeline.gait.events.base import Detection, _crossing, _detection, _require_progression
from pipeline.gait.events.markers import (_rest_score, _sole_height, belt_speed, foot_markers, sole_speed,
                                          walking_speed)
from pipeline.runs import runs as _runs
from pipeline.trial import SIDES, Trial


def _foot_runs(q_on: np.ndarray, q_off: np.ndarray, rate: float, min_contact_s: float, min_swing_s: float,
               edge_s: float = 0.04):
    """Contacts of a foot from its rest scores (below 1: at rest): strike where ``q_on`` drops below 1, off
    where ``q_off`` rises above 1. Yields (strike index or None, off index or None), fractional marker frames.

    Swings shorter than ``min_swing_s`` [s] are bridged, contacts shorter than ``min_contact_s`` dropped. At the
    edges of the recording and of marker gaps (where the filtered data are least reliable): a contact cut by
    an edge gives no event on that side and must last ``edge_s`` [s]; a strike needs the foot seen in the air
    for ``edge_s`` before it, an off for ``edge_s`` after it.
    """
    n = len(q_on)
    known = np.isfinite(q_on) & np.isfinite(q_off)
    with np.errstate(invalid="ignore"):
        contact = known & ((q_on < 1) | (q_off < 1))
    starts, ends = _runs(contact)
    runs: list[list[int]] = []
    for a, b in zip(starts, ends):
        if runs and a - runs[-1][1] < min_swing_s * rate and known[runs[-1][1]:a].all():
            runs[-1][1] = b
        else:
            runs.append([int(a), int(b)])
    edge = max(2, int(np.ceil(edge_s * rate)))
    unknown = np.flatnonzero(~known)

    def air(i: int, j: int) -> bool:  # frames [i, j) all known: the foot was seen in the air there
        return 0 <= i and j <= n and not ((unknown >= i) & (unknown < j)).any()

    for a, b in runs:
        cut = a == 0 or b == n or not known[a - 1] or not known[min(b, n - 1)]
        if b - a < (edge if cut else min_contact_s * rate):
            continue
        with np.errstate(invalid="ignore"):
            rest_on, rest_off = q_on[a:b] < 1, q_off[a:b] < 1
        on_idx = a + int(np.argmax(rest_on)) if rest_on.any() else a
        off_idx = a + int(np.flatnonzero(rest_off)[-1]) + 1 if rest_off.any() else b
        strike = _crossing(q_on, on_idx, 1.0) if on_idx > 0 and air(on_idx - edge, on_idx) else None
        off = _crossing(q_off, off_idx, 1.0) if off_idx < n and air(off_idx, off_idx + edge) else None
        yield strike, off


def detect_velocity(trial: Trial, strike_fraction: float = 0.35, off_fraction: float = 1.0,
                    strike_vertical_fraction: float = 0.175, off_vertical_fraction: float = 0.5,
                    points: str = "markers", min_threshold_m_s: float = 0.02, min_contact_s: float = 0.1,
                    min_swing_s: float = 0.1) -> list[Detection]:
    """Foot-velocity event detection (after Ghoussayni et al. 2004; O'Connor et al. 2007); source ``"velocity"``.

    Speeds are relative to the ground: on a treadmill the belt, moving backward at :func:`belt_speed`.
    Thresholds scale with the walking speed v (:func:`walking_speed`) and never go below ``min_threshold_m_s``
    [m/s]: horizontal ``strike_fraction`` × v and vertical ``strike_vertical_fraction`` × v for the strike,
    ``off_fraction`` × v and ``off_vertical_fraction`` × v for the off.

    ``points="markers"``
        A marker rests while its horizontal speed is below the horizontal threshold and its vertical speed
        below the vertical one (a marker still coming down has not landed, however slowly it moves forward,
        which matters for shuffling gait); the foot is on the ground while its heel *or* its toe rests. Foot strike is
        when the first of them comes to rest, foot off when the last one leaves: a heel-toe landing strikes on
        the heel, a flat-foot (robot-like) one on whichever lands first, a push-off ends on the toe.
    ``points="sole"``
        The foot is on the ground while the slowest point of its sole (:func:`sole_speed`, the pivot of a
        rigid foot fitted to heel and toe) is slower than the threshold.

    Crossings are interpolated between frames. Swings shorter than ``min_swing_s`` [s] are bridged and contacts
    shorter than ``min_contact_s`` [s] dropped; a contact under way at the start (end) of the recording or next
    to a marker gap gives no strike (off), and a strike (off) needs the foot seen in the air for 40 ms before
    (after) it (:func:`_foot_runs`).
    """
    _require_progression(trial)
    if points not in ("markers", "sole"):
        raise ValueError(f"points must be 'markers' or 'sole', got {points!r}")
    rate = trial.point_rate
    belt = belt_speed(trial)
    speed = walking_speed(trial, belt)
    if not np.isfinite(speed) or speed <= 0:
        raise InputError(trial.source or None, "cannot tell the walking speed (no forward motion of the body and "
                                               "no treadmill belt); the velocity method needs it")
    floor = min_threshold_m_s
    thresholds = {"on": (max(strike_fraction * speed, floor), max(strike_vertical_fraction * speed, floor)),
                  "off": (max(off_fraction * speed, floor), max(off_vertical_fraction * speed, floor))}
    feet = [foot_markers(trial, side) for side in SIDES]
    sole_z = _sole_height(trial, feet) if points == "sole" else 0.0
    out = []
    for foot in feet:
        q = {}
        if points == "sole":
            speed_sole = sole_speed(foot, rate, belt, sole_z)
            q = {k: speed_sole / thr[0] for k, thr in thresholds.items()}
        else:
            for k, (h_thr, v_thr) in thresholds.items():
                # np.minimum: NaN where either marker is missing, so that no event is timed on one marker
                # alone when the other (which might have landed first) is not seen
                q[k] = np.minimum(*(_rest_score(p, rate, belt, h_thr, v_thr) for p in (foot.heel, foot.toe)))
        for strike, off in _foot_runs(q["on"], q["off"], rate, min_contact_s, min_swing_s):
            if strike is not None:
                out.append(_detection(trial, trial.start_time_s + strike / rate, foot.side, "foot_strike", "velocity"))
            if off is not None:
                out.append(_detection(trial, trial.start_time_s + off / rate, foot.side, "foot_off", "velocity"))
    return sorted(out)

