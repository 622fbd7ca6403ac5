"""The IK's input — where the soles, the CoG and the trunk must be, frame by frame — and its errors.

See :mod:`pipeline.transfer.ik` for the frames, units and the tasks the targets define.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pipeline.errors import PipelineError

SUPPORTS = ("left", "right", "double")
FAIL_POS_M = 1e-3       # a frame whose position errors stay above this [m] after max_iter is a failure
FAIL_ROT_RAD = math.radians(0.5)  # ... or whose orientation errors stay above this [rad]
STANCE_TOL_M = 1e-4     # largest frame-to-frame motion [m] of a foot target while that foot is on the floor


class IKError(PipelineError):
    """The IK targets are malformed, or a frame of the plan cannot be solved.

    ``frame`` (index) and ``joints`` (the leg joints at a position limit there: name, value [rad], "lower" or
    "upper") say where and what bound it, and ``residual_m`` how far the frame stayed from its targets [m] (the
    largest position error, or the distance beyond the leg's reach), for a caller that adapts the plan
    (:mod:`pipeline.transfer.fit`)."""

    def __init__(self, problem: str, *, frame: int | None = None, joints: list | None = None,
                 residual_m: float = float("nan")):
        super().__init__(None, problem)
        self.frame = frame
        self.joints = list(joints or [])
        self.residual_m = float(residual_m)


class UnreachableError(IKError):
    """A foot target is beyond the reach of its leg."""


@dataclass
class IKTargets:
    """What the robot must do, in the world frame, sampled at a uniform step Δt.

    Attributes
    ----------
    t
        Sample times [s], ``[N]``, uniform.
    left_foot, right_foot
        Sole centre positions [m], ``[N, 3]`` (z = 0 on the floor).
    left_yaw, right_yaw
        Sole headings [rad], ``[N]``: the soles are flat (roll = pitch = 0), their x axis at this yaw.
    cog_xy
        CoG (x, y) [m], ``[N, 2]``, from the LIPM plan.
    cog_z
        CoG height [m], ``[N]`` (the LIPM's ``z_COM``; a constant plan uses the nominal CoM height).
    support
        ``[N]`` strings ``"left"``, ``"right"`` (the foot on the floor in single support) or ``"double"``. A foot
        on the floor must have a constant target during its contact; this is where it is held.
    """

    t: np.ndarray
    left_foot: np.ndarray
    right_foot: np.ndarray
    left_yaw: np.ndarray
    right_yaw: np.ndarray
    cog_xy: np.ndarray
    cog_z: np.ndarray
    support: np.ndarray

    def __post_init__(self):
        self.t = np.asarray(self.t, dtype=float)
        n = self.t.size
        if self.t.ndim != 1 or n < 2:
            raise IKError(f"IK targets: t must be a 1-D array of at least 2 times [s], got shape {self.t.shape}")
        shapes = {"left_foot": (n, 3), "right_foot": (n, 3), "left_yaw": (n,), "right_yaw": (n,),
                  "cog_xy": (n, 2), "cog_z": (n,)}
        for name, shape in shapes.items():
            a = np.asarray(getattr(self, name), dtype=float)
            if a.shape != shape:
                raise IKError(f"IK targets: {name} must have shape {shape} to match t, got {a.shape}")
            if not np.all(np.isfinite(a)):
                k = int(np.argwhere(~np.isfinite(a.reshape(n, -1)))[0, 0])
                raise IKError(f"IK targets: {name} is not finite at frame {k}")
            setattr(self, name, a)
        if not np.all(np.isfinite(self.t)):
            raise IKError("IK targets: t is not finite")
        dt = (self.t[-1] - self.t[0]) / (n - 1)
        if not dt > 0 or np.max(np.abs(np.diff(self.t) - dt)) > 1e-6 * dt:
            raise IKError("IK targets: t must be increasing with a uniform step")
        sup = np.asarray(self.support).astype(str)
        if sup.shape != (n,):
            raise IKError(f"IK targets: support must have shape ({n},) to match t, got {sup.shape}")
        bad = ~np.isin(sup, SUPPORTS)
        if bad.any():
            k = int(np.argmax(bad))
            raise IKError(f"IK targets: support at frame {k} is {str(sup[k])!r}, not one of {', '.join(SUPPORTS)}")
        self.support = sup
        on = self.on_floor()
        for s, (side, feet) in enumerate((("left", self.left_foot), ("right", self.right_foot))):
            still = on[1:, s] & on[:-1, s]          # consecutive frames of one contact
            step = np.linalg.norm(np.diff(feet, axis=0), axis=1)
            bad = still & (step > STANCE_TOL_M)
            if bad.any():
                k = int(np.argmax(bad)) + 1
                raise IKError(f"IK targets: the {side} foot target moves {1e3 * step[k - 1]:.2f} mm at frame {k} "
                              f"while that foot is on the floor (support {str(sup[k])!r}); a foot on the floor is held")

    @property
    def n(self) -> int:
        """Number of frames."""
        return self.t.size

    @property
    def dt(self) -> float:
        """Sample step Δt [s]."""
        return float((self.t[-1] - self.t[0]) / (self.t.size - 1))

    def trunk_yaw(self) -> np.ndarray:
        """Target root yaw ψ [rad], ``[N]``: the circular mean of the two foot yaws."""
        return np.arctan2(np.sin(self.left_yaw) + np.sin(self.right_yaw),
                          np.cos(self.left_yaw) + np.cos(self.right_yaw))

    def on_floor(self) -> np.ndarray:
        """``[N, 2]`` bool: whether the left (column 0) and right (column 1) foot is on the floor."""
        return np.column_stack([self.support != "right", self.support != "left"])
