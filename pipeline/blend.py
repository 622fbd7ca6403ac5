"""The minimum-jerk blend, shared by the plan's swing (pipeline/transfer/scaling.py), the generation path's
ramps and fades (pipeline/transfer/generate.py) and the controller's start and stop ramps (pipeline/control)."""
from __future__ import annotations

import numpy as np


def quintic(u):
    """Minimum-jerk blend 0 → 1 on u ∈ [0, 1] (zero velocity and acceleration at both ends; clipped outside)."""
    u = np.clip(u, 0.0, 1.0)
    return u * u * u * (10.0 - 15.0 * u + 6.0 * u * u)


def min_jerk(u) -> float:
    """Minimum-jerk ramp 0 → 1 of a scalar u (0 below 0, 1 above 1)."""
    return float(quintic(u))
