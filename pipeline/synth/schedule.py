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


def _draw(rng: np.random.Generator, mean: float, sd: float, n: int, lo: float | None = None) -> np.ndarray:
    x = np.clip(rng.normal(mean, sd, n), mean - 1.5 * sd, mean + 1.5 * sd)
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
                  t0: float = 0.0) -> Schedule:
    """Draw a steady walk of ``n_strides`` strides (2 n_strides + 2 steps, so that every stance is complete)."""
    n_steps = 2 * n_strides + 2
    cadence = _draw(rng, cond.cadence, cond.cadence_sd, n_strides + 1)
    stride = _draw(rng, cond.stride, cond.stride_sd, n_strides + 1, lo=0.2 * cond.stride)
    width = _draw(rng, cond.step_width, cond.step_width_sd, n_steps, lo=0.04)
    clearance = _draw(rng, cond.clearance, cond.clearance_sd, n_steps, lo=0.4 * cond.clearance)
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
    ds = (cond.stance - 0.5) * T
    off = np.full(n_steps, np.nan)
    off[:-1] = strike[1:] + ds[1:]
    return Schedule(side=side, strike=strike, off=off, heel=heel, yaw=np.asarray(yaw, float),
                    clearance=clearance, cycle_time=T, stride_length=L)
