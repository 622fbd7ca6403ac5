"""Which marker stands for a foot landmark that the file lacks: the one home of the heel (and toe) fall-back.

No heel marker (``LHEE``/``RHEE`` or an alias, :mod:`pipeline.io.landmarks`): the ankle stands in, else the toe;
no toe marker: the ankle, else the heel (:data:`STAND_INS`). The gait events (:func:`pipeline.gait.events.
foot_markers`), the stride parameters (:func:`heel_point`) and the strides stage's note (:func:`heel_fallback_note`)
all take the stand-in from :func:`stand_in`; each passes its own landmark index (the events count a marker only if
it has data, the others any marker of the file). The CoP footprint (:func:`pipeline.gait.cop.footprint`) needs the
heel itself (its heel→toe axis), so it takes no stand-in.

Positions [m], ``[T, 3]``, in the trial's frame.
"""
from __future__ import annotations

import numpy as np

from pipeline.io.landmarks import landmark, resolve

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
