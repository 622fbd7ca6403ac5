"""The feet as the kinematic detectors see them: each foot's heel and toe markers (with the stand-ins of
:mod:`pipeline.gait.feet`), the ground's and the walker's speed, and the speed of the slowest point of the sole.

Frame: the progression frame (x forward, y left, z up) of a preprocessed trial; positions [m], speeds [m/s],
relative to the ground (on a treadmill the belt, moving backward at :func:`belt_speed`).
"""
from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np

from pipeline.errors import MissingLandmarkError
from pipeline.gait.events.base import _nan_gradient
from pipeline.gait.feet import STAND_INS, stand_in
from pipeline.gait.preprocess import body_centre
from pipeline.io.landmarks import resolve
from pipeline.trial import SIDES, Trial

log = logging.getLogger(__name__)
_LETTER = {"left": "L", "right": "R"}


@dataclass
class FootMarkers:
    """The markers of one foot the kinematic detectors use, ``[T, 3]`` [m], and the landmark each stands for."""

    side: str
    heel: np.ndarray
    toe: np.ndarray
    heel_from: str
    toe_from: str
    notes: list[str] = field(default_factory=list)


def _landmarks(trial: Trial) -> dict[str, int]:
    seen = np.isfinite(trial.markers).any(axis=(0, 2)) if trial.markers.size else np.zeros(0, bool)
    idx = resolve(trial.marker_names, trial.meta.get("landmarks", {}), seen)
    return {k: i for k, i in idx.items() if seen[i]}


def foot_markers(trial: Trial, side: str) -> FootMarkers:
    """Heel and toe trajectories of ``side``, with fall-backs.

    The heel is ``LHEE``/``RHEE`` (or an alias), else the ankle, else the toe; the toe is ``LTOE``/``RTOE``,
    else the ankle, else the heel (:data:`pipeline.gait.feet.STAND_INS`; a marker counts only if it has data).
    Each fall-back is listed in ``notes`` (:func:`landmark_notes` logs them).

    Raises
    ------
    MissingLandmarkError
        None of heel, ankle and toe has data on that side.
    """
    s = _LETTER[side]
    idx = _landmarks(trial)
    picks = {}
    notes = []
    for part, order in STAND_INS.items():
        found = stand_in(idx, side, part)
        if found is None:
            others = " or ".join(s + o for o in order[1:])
            raise MissingLandmarkError(trial.source or None,
                                       f"landmark {s}{part} not found (nor {others}, or an alias): no {side} foot "
                                       f"marker to detect gait events from; name it in the manifest's landmarks "
                                       f"table")
        if found != s + part:
            notes.append(f"{side} foot: landmark {s}{part} missing, using {found} "
                         f"({trial.marker_names[idx[found]]}) instead")
        picks[part] = found
    return FootMarkers(side, trial.markers[:, idx[picks["HEE"]]], trial.markers[:, idx[picks["TOE"]]],
                       picks["HEE"], picks["TOE"], notes)


def landmark_notes(trial: Trial) -> list[str]:
    """The landmark fall-backs the kinematic detectors use on this trial, one line each, logged (info)."""
    notes = [n for side in SIDES for n in foot_markers(trial, side).notes]
    for n in notes:
        log.info("%s: %s", trial.source or "trial", n)
    return notes


# -- ground and walking speed ---------------------------------------------------------------------------------

def belt_speed(trial: Trial) -> float:
    """Speed [m/s] at which the ground moves backward (−x) under the subject: 0 overground.

    On a treadmill (``trial.meta["treadmill"]``) a foot on the belt moves backward at belt speed; the estimate
    is minus the median forward velocity of the heels over the frames where each heel is in the lowest 30 %
    of its heights (mid-stance), both feet pooled.
    """
    if not trial.meta.get("treadmill"):
        return 0.0
    vx = []
    for side in SIDES:
        heel = foot_markers(trial, side).heel
        v = _nan_gradient(heel[:, 0], trial.point_rate)
        z = heel[:, 2]
        ok = np.isfinite(z) & np.isfinite(v)
        if ok.sum() > 10:
            low = ok & (z <= np.percentile(z[ok], 30))
            vx.append(v[low])
    if not vx:
        return 0.0
    speed = float(-np.median(np.concatenate(vx)))
    return max(speed, 0.0)


def walking_speed(trial: Trial, belt: float | None = None) -> float:
    """Walking speed [m/s]: the belt speed on a treadmill, else the median forward speed of the body centre."""
    belt = belt_speed(trial) if belt is None else belt
    if trial.meta.get("treadmill"):
        return belt
    centre = body_centre(trial)[0][:, 0]
    v = _nan_gradient(centre, trial.point_rate)
    return float(np.nanmedian(v)) if np.isfinite(v).any() else float("nan")


def _rest_score(p: np.ndarray, rate: float, belt: float, h_thr: float, v_thr: float) -> np.ndarray:
    """Per frame, max(horizontal speed / ``h_thr``, |vertical speed| / ``v_thr``) of marker ``p`` [T, 3] relative
    to the ground (which moves at −``belt`` m/s along x): below 1 the marker rests. NaN where it is missing."""
    v = _nan_gradient(p, rate)
    return np.fmax(np.hypot(v[:, 0] + belt, v[:, 1]) / h_thr, np.abs(v[:, 2]) / v_thr)


def sole_speed(foot: FootMarkers, rate: float, belt: float = 0.0, sole_z: float = 0.0,
               margin_m: float = 0.03) -> np.ndarray:
    """Per frame, the speed [m/s] of the slowest point of the foot's sole, relative to the ground.

    The foot is taken as a rigid body moving in the sagittal (x-z) plane, its motion fitted to the heel and toe
    markers: translation of the heel plus the rotation rate that explains the toe's velocity relative to the
    heel. The sole is the segment at height ``sole_z`` [m] from ``margin_m`` behind the heel to ``margin_m``
    ahead of the toe; the lateral speed is interpolated between heel and toe. A foot rolling over its heel or
    its toe has a sole point at rest (the pivot) even though both markers move, which is what lets a heel
    strike, a flat-foot landing and a push-off all read as "on the ground".
    """
    h, t = foot.heel, foot.toe
    vh, vt = _nan_gradient(h, rate), _nan_gradient(t, rate)
    vh[:, 0] += belt
    vt[:, 0] += belt
    r = t - h
    with np.errstate(invalid="ignore", divide="ignore"):
        w = ((vt[:, 2] - vh[:, 2]) * r[:, 0] - (vt[:, 0] - vh[:, 0]) * r[:, 2]) / (r[:, 0] ** 2 + r[:, 2] ** 2)
    sign = np.sign(np.nanmedian(r[:, 0])) or 1.0

    def velocity(x: np.ndarray) -> np.ndarray:  # sagittal velocity of the sole point at (x, sole_z)
        dx, dz = x - h[:, 0], sole_z - h[:, 2]
        return np.stack([vh[:, 0] - w * dz, vh[:, 2] + w * dx], axis=1)

    va, vb = velocity(h[:, 0] - sign * margin_m), velocity(t[:, 0] + sign * margin_m)
    ya, yb = vh[:, 1], vt[:, 1]
    d, dy = vb - va, yb - ya
    with np.errstate(invalid="ignore", divide="ignore"):
        den = np.sum(d * d, axis=1) + dy ** 2
        s = np.clip(-(np.sum(va * d, axis=1) + ya * dy) / np.where(den > 0, den, 1.0), 0.0, 1.0)
    v = va + s[:, None] * d
    return np.sqrt(np.sum(v * v, axis=1) + (ya + s * dy) ** 2)


def _sole_height(trial: Trial, feet: list[FootMarkers]) -> float:
    """Height [m] of the sole line: 2 cm below the 2nd percentile of all heel and toe marker heights."""
    z = np.concatenate([np.concatenate([f.heel[:, 2], f.toe[:, 2]]) for f in feet])
    z = z[np.isfinite(z)]
    return float(np.percentile(z, 2)) - 0.02 if len(z) else 0.0
