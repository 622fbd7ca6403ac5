"""Which marker stands for a foot landmark that the file lacks: the one home of the heel (and toe) fall-back.

No heel marker (``LHEE``/``RHEE`` or an alias, :mod:`pipeline.io.landmarks`): the ankle stands in, else the toe;
no toe marker: the ankle, else the heel (:data:`STAND_INS`). The gait events (:func:`pipeline.gait.events.
foot_markers`), the stride parameters (:func:`heel_point`) and the strides stage's note (:func:`heel_fallback_note`)
all take the stand-in from :func:`stand_in`; each passes its own landmark index (the events count a marker only if
it has data, the others any marker of the file). The CoP footprint (:func:`pipeline.gait.cop.footprint`) needs the
heel itself (its heel→toe axis), so it takes no stand-in.

The foot's geometry (the pose filter's rigid foot, the demonstration's sole) needs a heel *point*, and the leg
an ankle: where the file has none with data, :func:`foot_landmark` places the heel on the foot's ankle and toe
markers (:func:`virtual_heel`), the ankle on its heel and toe markers (:func:`virtual_ankle`).

Positions [m], ``[T, 3]``, in the trial's frame.
"""
from __future__ import annotations

import logging

import numpy as np

from pipeline.io.anthropometry import DEFAULT_HEIGHT_M
from pipeline.io.landmarks import has_data, landmark, resolve

log = logging.getLogger(__name__)

#: per foot landmark, the landmarks that stand for it, in order of preference (the landmark itself first)
STAND_INS = {"HEE": ("HEE", "ANK", "TOE"), "TOE": ("TOE", "ANK", "HEE")}
_LETTER = {"left": "L", "right": "R"}


def stand_in(present, side: str, part: str = "HEE") -> str | None:
    """The canonical landmark (``"LHEE"``, ``"LANK"``, …) that stands for ``part`` (``"HEE"`` or ``"TOE"``) of
    ``side``'s foot among the landmarks ``present`` (a container of canonical names); None when none is."""
    s = _LETTER[side]
    return next((s + o for o in STAND_INS[part] if s + o in present), None)


def heel_landmark(trial, side: str) -> str | None:
    """The canonical landmark that stands for ``side``'s heel in ``trial`` (any marker of the file), or None."""
    return stand_in(resolve(trial.marker_names, trial.meta.get("landmarks", {})), side, "HEE")


def heel_point(trial, side: str) -> np.ndarray:
    """``[T, 3]`` trajectory [m] of ``side``'s heel, or of its stand-in (:func:`heel_landmark`).

    Raises
    ------
    MissingLandmarkError
        Neither heel, ankle nor toe on that side (the error names the heel).
    """
    name = heel_landmark(trial, side)
    return landmark(trial, name if name is not None else _LETTER[side] + "HEE")


def heel_fallback_note(trial, side: str) -> str | None:
    """One line saying which marker the stride measures stand on when ``side`` has no heel marker (None when it
    has one): ``no LHEE marker: heel position, step length and width and clearance measured on LANK``."""
    s = _LETTER[side]
    name = heel_landmark(trial, side)
    if name == s + "HEE":
        return None
    used = name if name is not None else s + "TOE"
    return f"no {s}HEE marker: heel position, step length and width and clearance measured on {used}"


#: the heel marker lies behind the ankle marker by this share of the ankle→toe marker span, along the walk (a
#: foot's lateral malleolus sits about a quarter of its length from the heel, the second metatarsal head about
#: three quarters, which gives 0.5; Plug-in Gait trials of three labs give 0.44-0.53: docs/decisions.md)
HEEL_BEHIND_ANKLE = 0.45


def virtual_heel(ankle: np.ndarray, toe: np.ndarray) -> np.ndarray:
    """``[T, 3]`` a heel point carried by the foot's ankle and toe markers ``[T, 3]``, in the progression frame
    (x forward, z up: the ingested trial's). In the sagittal plane (x, z) it is a rigid body with the two
    markers: on the frame where the foot lies flattest (its ankle→toe axis most level), it lies
    :data:`HEEL_BEHIND_ANKLE` × the ankle→toe span behind the ankle, at the toe marker's height; so it rises
    with the foot's pitch at heel-off and lies on the floor with the toe in flat stance. Laterally it is on the
    foot's midline, the toe marker's (the ankle marker is on the lateral malleolus)."""
    f = HEEL_BEHIND_ANKLE
    xz = _sagittal_rigid(ankle, toe, lambda a, t: (a[0] - f * (t[0] - a[0]), t[1]))
    return np.column_stack([xz[:, 0], toe[:, 1], xz[:, 1]])


#: the lateral malleolus' height above the floor / stature (Drillis & Contini), and its marker's distance from
#: the foot's midline / stature (half the ankle's width, 0.040 of the stature, and a marker's radius)
MALLEOLUS_HEIGHT_PER_STATURE = 0.039
MALLEOLUS_LATERAL_PER_STATURE = 0.024


def _sagittal_rigid(base: np.ndarray, tip: np.ndarray, point_at_flat) -> np.ndarray:
    """``[T, 2]`` (x, z) of a point rigid with the segment ``base`` → ``tip`` ``[T, 3]`` in the sagittal plane,
    placed by ``point_at_flat(base_xz, tip_xz)`` on the frame where the segment is most level."""
    d = (tip - base)[:, [0, 2]]
    span = np.linalg.norm(d, axis=1)
    ok = np.isfinite(span) & (span > 1e-6)
    if not ok.any():
        return np.full((len(base), 2), np.nan)
    a = d / np.where(ok, span, np.nan)[:, None]
    n = np.column_stack([-a[:, 1], a[:, 0]])
    k = int(np.nanargmin(np.where(ok, np.abs(a[:, 1]), np.nan)))
    rel = np.asarray(point_at_flat(base[k, [0, 2]], tip[k, [0, 2]]), float) - base[k, [0, 2]]
    alpha, beta = float(rel @ a[k]), float(rel @ n[k])
    return base[:, [0, 2]] + alpha * a + beta * n


def virtual_ankle(heel: np.ndarray, toe: np.ndarray, stature_m: float, side: str) -> np.ndarray:
    """``[T, 3]`` a lateral-malleolus point carried by the heel and toe markers (a protocol without ankle
    markers: BTS' Davis set), in the progression frame: rigid with them in the sagittal plane, on the flattest
    frame at the point the heel lies :data:`HEEL_BEHIND_ANKLE` behind (along the walk), at
    :data:`MALLEOLUS_HEIGHT_PER_STATURE` × the stature above the floor; laterally
    :data:`MALLEOLUS_LATERAL_PER_STATURE` × the stature out of the foot's midline."""
    f = HEEL_BEHIND_ANKLE
    height = MALLEOLUS_HEIGHT_PER_STATURE * stature_m
    xz = _sagittal_rigid(heel, toe, lambda h, t: ((h[0] + f * t[0]) / (1 + f), height))
    out = MALLEOLUS_LATERAL_PER_STATURE * stature_m * (1.0 if side == "left" else -1.0)
    return np.column_stack([xz[:, 0], 0.5 * (heel[:, 1] + toe[:, 1]) + out, xz[:, 1]])


def foot_landmark(trial, side: str, part: str) -> np.ndarray:
    """``[T, 3]`` of ``side``'s heel (``part`` "HEE"), ankle ("ANK") or toe ("TOE") for the foot's and the
    leg's geometry (the pose filter's foot and joint centres, the demonstration's sole): the marker where the
    file has it with data; a heel it lacks is :func:`virtual_heel` of its ankle and toe markers, an ankle it
    lacks :func:`virtual_ankle` of its heel and toe markers (one line in the trial's log and on the console).
    Raises MissingLandmarkError where neither is possible (the error names the missing marker)."""
    s = _LETTER[side]
    if part == "HEE" and not has_data(trial, s + "HEE") and has_data(trial, s + "ANK") and has_data(trial, s + "TOE"):
        _tell(trial, f"no {s}HEE marker with data: the heel placed from {s}ANK and {s}TOE (the foot's "
                           f"ankle-toe axis, {HEEL_BEHIND_ANKLE:g} × its span behind the ankle, at the toe's height)")
        return virtual_heel(landmark(trial, s + "ANK"), landmark(trial, s + "TOE"))
    if part == "ANK" and not has_data(trial, s + "ANK") and has_data(trial, s + "HEE") and has_data(trial, s + "TOE"):
        h = float(trial.subject_height_m) if np.isfinite(trial.subject_height_m) else DEFAULT_HEIGHT_M
        _tell(trial, f"no {s}ANK marker with data: the ankle placed from {s}HEE and {s}TOE (at "
                           f"{MALLEOLUS_HEIGHT_PER_STATURE:g} × the stature above the floor, beside the foot)")
        return virtual_ankle(landmark(trial, s + "HEE"), landmark(trial, s + "TOE"), h, side)
    return landmark(trial, s + part)


def _tell(trial, line: str) -> None:
    """Record ``line`` in the trial's log and print it, once per trial."""
    if line not in trial.log:
        trial.note(line)
        log.info("%s: %s", trial.source or "trial", line)
