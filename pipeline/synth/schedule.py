"""Footholds and gait events of one synthetic pass, in the progression frame (x forward, y left, z up).

Steps alternate left, right, left…; step ``i`` strikes at ``strike[i]`` with its heel at ``heel[i]``. The foot
that struck at step ``i`` comes off at ``off[i] = strike[i+1] + ds[i+1]`` (the double support that opens at
the next strike) and swings until ``strike[i+2]``. Stride ``k`` (steps ``2k`` and ``2k+1``) draws its cycle time
and length from the condition's means and SDs.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.synth.conditions import Condition

SIDE_SIGN = {"left": 1.0, "right": -1.0}


PASS_SHARE = 0.7  # of a Table 5-3 SD, for the pass-to-pass part; the stride-to-stride part takes the rest


def _draw(rng: np.random.Generator, mean: float, sd: float, n: int, lo: float | None = None,
          pass_z: float | None = None) -> np.ndarray:
    """``n`` values around ``mean``: a pass-level offset plus stride-level scatter, together of SD ``sd``.

    The thesis' SDs pool strides from several trials, so part of the spread is between passes (a subject
    walks each pass at a slightly different pace) and part between strides; both are clipped at 2 SD.
    ``pass_z`` fixes the pass offset (in units of ``PASS_SHARE·sd``) instead of drawing it.
    """
    z = rng.normal() if pass_z is None else pass_z
    pass_part = np.clip(z * PASS_SHARE * sd, -2 * sd, 2 * sd)
    stride_sd = np.sqrt(max(1.0 - PASS_SHARE**2, 0.0)) * sd
    x = np.clip(mean + pass_part + rng.normal(0.0, stride_sd, n), mean - 2 * sd, mean + 2 * sd)
    return np.maximum(x, lo) if lo is not None else x


@dataclass
class Schedule:
    """Per-step arrays (length ``n_steps``); times [s], positions [m], angles [rad]."""

    side: list[str]
    strike: np.ndarray
    off: np.ndarray
    heel: np.ndarray        # [n, 3] heel sole point of the footprint (z = 0)
    yaw: np.ndarray         # footprint heading (toe-out included)
    clearance: np.ndarray   # target heel clearance of the swing that ends at this strike
    cycle_time: np.ndarray  # cycle time of the stride the step belongs to
    stride_length: np.ndarray

    @property
    def n_steps(self) -> int:
        return len(self.side)

    def stance_of(self, side: str) -> list[int]:
        return [i for i, s in enumerate(self.side) if s == side]


def make_schedule(cond: Condition, rng: np.random.Generator, n_strides: int, x0: float = 0.0,
                  t0: float = 0.0, pass_z: dict[str, float] | None = None) -> Schedule:
    """Draw a steady walk of ``n_strides`` strides (2 n_strides + 2 steps, so that every stance is complete).

    ``pass_z`` optionally fixes this pass' offsets (keys cadence, stride, width, clearance; see :func:`_draw`).
    """
    z = pass_z or {}
    n_steps = 2 * n_strides + 2
    cadence = _draw(rng, cond.cadence, cond.cadence_sd, n_strides + 1, pass_z=z.get("cadence"))
    stride = _draw(rng, cond.stride, cond.stride_sd, n_strides + 1, lo=0.2 * cond.stride, pass_z=z.get("stride"))
    width = _draw(rng, cond.step_width, cond.step_width_sd, n_steps, lo=0.04, pass_z=z.get("width"))
    clearance = _draw(rng, cond.clearance, cond.clearance_sd, n_steps, lo=0.4 * cond.clearance,
                      pass_z=z.get("clearance"))
    k = np.arange(n_steps) // 2
    T = 120.0 / cadence[k]
    L = stride[k]
    step_time = T / 2
    strike = t0 + np.concatenate([[0.0], np.cumsum(step_time[:-1])])
    side = ["left" if i % 2 == 0 else "right" for i in range(n_steps)]
    sign = np.array([SIDE_SIGN[s] for s in side])
    # each step advances the heel by half its stride length; laterally the heels sit ±width/2 of the line
    x = x0 + np.concatenate([[0.0], np.cumsum(L[:-1] / 2)])
    heel = np.column_stack([x, sign * width / 2, np.zeros(n_steps)])
    yaw = sign * np.deg2rad(cond.toe_out_deg)  # toe out: left foot turns left (+), right foot right (−)
    # double support varies by about a point of the cycle from stride to stride
    ds = np.clip((cond.stance - 0.5) + rng.normal(0.0, 0.01, n_steps), 0.04, 0.2) * T
    off = np.full(n_steps, np.nan)
    off[:-1] = strike[1:] + ds[1:]
    return Schedule(side=side, strike=strike, off=off, heel=heel, yaw=np.asarray(yaw, float),
                    clearance=clearance, cycle_time=T, stride_length=L)
