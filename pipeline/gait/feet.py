"""Which marker stands for a foot landmark that the file lacks: the one home of the heel (and toe) fall-back.

No heel marker (``LHEE``/``RHEE`` or an alias, :mod:`pipeline.io.landmarks`): the ankle stands in, else the toe;
no toe marker: the ankle, else the heel (:data:`STAND_INS`). The gait events (:func:`pipeline.gait.events.
foot_markers`), the stride parameters (:func:`heel_point`) and the strides stage's note (:func:`heel_fallback_note`)
all take the stand-in from :func:`stand_in`; each passes its own landmark index (the events count a marker only if
it has data, the others any marker of the file). The CoP footprint (:func:`pipeline.gait.cop.footprint`) needs the
heel itself (its heel→toe axis), so it takes no stand-in.

The foot's geometry (the pose filter's rigid foot, the demonstration's sole) needs a heel *point*: where the
file has none with data, :func:`foot_landmark` places one on the foot's ankle and toe markers
(:func:`virtual_heel`).

Positions [m], ``[T, 3]``, in the trial's frame.
"""
from __future__ import annotations

import logging

import numpy as np

from pipeline.io.landmarks import landmark, resolve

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


def _has_data(trial, name: str) -> bool:
    idx = resolve(trial.marker_names, trial.meta.get("landmarks", {}), np.isfinite(trial.markers).any(axis=(0, 2)))
    return name in idx and bool(np.isfinite(trial.markers[:, idx[name], :]).any())


def virtual_heel(ankle: np.ndarray, toe: np.ndarray) -> np.ndarray:
    """``[T, 3]`` a heel point carried by the foot's ankle and toe markers ``[T, 3]``, in the progression frame
    (x forward, z up: the ingested trial's). In the sagittal plane (x, z) it is a rigid body with the two
    markers: on the frame where the foot lies flattest (its ankle→toe axis most level), it lies
    :data:`HEEL_BEHIND_ANKLE` × the ankle→toe span behind the ankle, at the toe marker's height; so it rises
    with the foot's pitch at heel-off and lies on the floor with the toe in flat stance. Laterally it is on the
    foot's midline, the toe marker's (the ankle marker is on the lateral malleolus)."""
    d = (toe - ankle)[:, [0, 2]]                                           # sagittal: forward, up
    span = np.linalg.norm(d, axis=1)
    ok = np.isfinite(span) & (span > 1e-6)
    if not ok.any():
        return np.full_like(ankle, np.nan)
    a = d / np.where(ok, span, np.nan)[:, None]                            # ankle → toe, unit
    n = np.column_stack([-a[:, 1], a[:, 0]])                               # ⟂ a, upward when a points forward
    k = int(np.nanargmin(np.where(ok, np.abs(a[:, 1]), np.nan)))           # the flattest frame
    flat = np.array([-HEEL_BEHIND_ANKLE * d[k, 0], d[k, 1]])              # heel − ankle there (x, z)
    alpha, beta = float(flat @ a[k]), float(flat @ n[k])
    xz = ankle[:, [0, 2]] + alpha * a + beta * n
    return np.column_stack([xz[:, 0], toe[:, 1], xz[:, 1]])


def foot_landmark(trial, side: str, part: str) -> np.ndarray:
    """``[T, 3]`` of ``side``'s heel (``part`` "HEE") or toe ("TOE") for the foot's geometry (the pose
    filter's foot, the demonstration's sole): the marker where the file has it with data; a heel it lacks is
    :func:`virtual_heel` of its ankle and toe markers (one printed line). Raises MissingLandmarkError where
    neither is possible (the error names the missing marker)."""
    s = _LETTER[side]
    if part == "HEE" and not _has_data(trial, s + "HEE") and _has_data(trial, s + "ANK") and _has_data(trial, s + "TOE"):
        key = (id(trial), side)
        if key not in _TOLD:
            _TOLD.add(key)
            log.info("%s: no %sHEE marker with data: the heel placed from %sANK and %sTOE (the foot's ankle-toe "
                     "axis, %.1f × its span behind the ankle, at the toe's height)", trial.source or "trial", s, s, s,
                     HEEL_BEHIND_ANKLE)
        return virtual_heel(landmark(trial, s + "ANK"), landmark(trial, s + "TOE"))
    return landmark(trial, s + part)


_TOLD: set = set()
