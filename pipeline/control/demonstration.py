"""The controller's single demonstration (thesis ch. 7.2.2, Fig. 7.2): the robot's own validated walk of ch. 6.

Ch. 7 learns the feet in the hip frame from the robot's walk produced by the ch. 6 transfer (the CoG-Jacobian
IK), so that the balance of that walk is *in* the learned primitives. Here that walk is ``walk_nominal.npz``
(:func:`pipeline.transfer.generate.generate_walk`: LIPM CoG, CoG-Jacobian IK, dynamics filter), which walks in
PyBullet open loop. Its soles in the pelvis' heading frame (:func:`feet_relative_to_pelvis`), by forward kinematics, are cut into steady strides at
the left strikes (the left leg's phase crossing a whole turn in the fully ramped part) and fitted by
:meth:`pipeline.dmp.gait_dmp.GaitDMP.fit` (rhythmic and discrete primitives, eqs. 4.1-4.4). Frames: the heading frame
(the root frame turned by ``Robot.heading_rotation``), x forward, y left, z up [m]; time [s].
"""
from __future__ import annotations

import numpy as np

from pipeline.errors import DataError
from pipeline.dmp.canonical import TWO_PI
from pipeline.dmp.gait_dmp import GaitDMP, fit_from_feet
from pipeline.transfer.robot import Robot, feet_relative_to_pelvis


def fit_control_gait(robot: Robot, walk: dict, *, samples: int = 200) -> tuple[GaitDMP, dict]:
    """Fit the controller's :class:`GaitDMP` on a walk (arrays of a ``walk/1`` artifact: ``t``, ``q``,
    ``phases``, ``support``, ``cop``; ``cadence`` [steps/min] of its task). Returns (model, stride)."""
    t = np.asarray(walk["t"], float)
    q = np.asarray(walk["q"], float)
    phases = np.asarray(walk["phases"], float)
    cadence = float(walk["cadence"])
    cycle = 120.0 / cadence
    cop = np.asarray(walk["cop"], float)
    feet = feet_relative_to_pelvis(robot, q, cop)
    c = phases[:, 0] / TWO_PI
    # left strikes: whole turns of the left phase, strictly inside the steady part (two cycles of ramps at
    # the start and one at the end are excluded by steady_stride's trim)
    k = np.nonzero(np.floor(c[1:] + 1e-9) > np.floor(c[:-1] + 1e-9))[0] + 1
    frac = (np.floor(c[k] + 1e-9) - c[k - 1]) / np.maximum(c[k] - c[k - 1], 1e-12)
    strikes = t[k - 1] + frac * (t[k] - t[k - 1])
    whole = np.floor(c[k] + 1e-9)
    steady = strikes[(whole >= 2) & (whole <= np.floor(c.max()) - 2)]
    if steady.size < 3:
        raise DataError(None, f"the walk has {steady.size} steady strides, at least 3 are needed")
    return fit_from_feet({"t": t, "left": feet["left"], "right": feet["right"], "cop": feet["cop"][:, :2],
                          "support": np.asarray(walk["support"]).astype(str)}, cycle, left_strikes=steady,
                         samples=samples)
