"""The fall rule of every PyBullet run (the open-loop replay check, :mod:`pipeline.validate.pybullet_check`, and
the online controller's world, :mod:`pipeline.control.sim`): when a robot has fallen, and how long a run goes on
after it.

A robot has fallen when, in this order of precedence, its pelvis (root frame) is below
:data:`FALL_HEIGHT_RATIO` of its height after settling (``"pelvis height"``), its trunk (the root frame's z axis)
tilts more than :data:`FALL_TILT_DEG` from the vertical (``"trunk tilt"``), or a link other than the feet touches
the floor (or a terrain box: ``"non-foot contact"``). A run that stops on a fall goes on for a short while after
it, so that the record shows the fall: :data:`REPLAY_AFTER_FALL_S` in the replay check,
:data:`CONTROLLER_AFTER_FALL_S` in the controller's runs.

Why two after-fall times: none recorded; the replay check (0.2 s) and the chapter 7 controller (0.3 s) were written
apart. They are kept as they are because either changes artifacts: the replay's ``dynamics.json`` (``simulated_s``,
``pelvis_height_min_m``, ``tilt_max_deg``, the saturation share and the series of a walk that falls) and the
experiments' series of the runs that fall (the fall time and its reason do not depend on it). Unify them in a
change that says which artifacts move.
"""
from __future__ import annotations

import math

import numpy as np

FALL_HEIGHT_RATIO = 0.5        # pelvis below this share of its settled height: fallen
FALL_TILT_DEG = 45.0           # trunk tilt [deg] above which the robot has fallen
REPLAY_AFTER_FALL_S = 0.2      # [s] simulated after a fall by the replay check (pipeline.validate.pybullet_check)
CONTROLLER_AFTER_FALL_S = 0.3  # [s] simulated after a fall by the controller's runs (pipeline.control.sim)


def trunk_tilt_deg(R: np.ndarray) -> float:
    """Angle [deg] between the z axis of the rotation ``R`` (root frame in the world) and the world's vertical."""
    return math.degrees(math.acos(min(max(float(R[2, 2]), -1.0), 1.0)))


def fall_reason(pelvis_z: float, standing_z: float, tilt_deg: float, non_foot_contact: bool) -> str | None:
    """Why the robot has fallen (``"pelvis height"``, ``"trunk tilt"``, ``"non-foot contact"``), or None while it
    stands: pelvis height ``pelvis_z`` [m] against its settled height ``standing_z`` [m], trunk tilt [deg], and
    whether a link other than the feet touches the ground."""
    if pelvis_z < FALL_HEIGHT_RATIO * standing_z:
        return "pelvis height"
    if tilt_deg > FALL_TILT_DEG:
        return "trunk tilt"
    if non_foot_contact:
        return "non-foot contact"
    return None
