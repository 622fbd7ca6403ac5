"""Ground reactions of the synthetic subject: total force from the CoM, its split between the feet, each
foot's CoP, and what two force plates measure (progression frame, [N], [N·m], [m]).

- Total ground reaction ``F = m (a_CoM + g ẑ)`` (Newton's second law on the whole body).
- In double support the load passes from the trailing to the leading foot (:func:`_handover`); each foot's
  force acts at its CoP (a point load).
- Each foot's CoP moves along the foot axis, heel (u = 0) to toe tip (u = 1), through knots that give the
  condition's rear / mid / fore dwell times (Table 5-4) and respect the rigid foot: at the heel while the foot
  rolls onto the floor, at or ahead of the metatarsal heads once the heel has risen.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.synth.anthropometry import Body
from pipeline.synth.conditions import Condition
from pipeline.synth.feet import rot_z
from pipeline.synth.schedule import SIDE_SIGN, Schedule

G = 9.81


def cop_knots(cond: Condition, body: Body) -> tuple[np.ndarray, np.ndarray]:
    """(stance fraction, u) knots of the CoP along the foot, u = distance from the heel / foot length."""
    rear, mid, _fore = cond.cop_dwell
    ball = body.ball_x / body.foot_length
    a, b = cond.flat_foot_at, cond.heel_rise_at
    tk = np.array([0.0, a, rear, rear + mid, max(b, rear + mid + 1e-3), 1.0])
    uk = np.array([0.02, 0.08, 1 / 3, 2 / 3, ball + 0.01, 0.92])
    if not np.all(np.diff(tk) > 0):
        raise ValueError(f"CoP dwell times {cond.cop_dwell} clash with the foot roll of condition {cond.name}")
    return tk, uk


def cop_fraction(tau: np.ndarray, cond: Condition, body: Body) -> np.ndarray:
    tk, uk = cop_knots(cond, body)
    return np.interp(tau, tk, uk)


def region_times(u: np.ndarray) -> tuple[float, float, float]:
    """Fractions of samples with the CoP in the rear, mid and fore thirds of the foot."""
    return (float(np.mean(u < 1 / 3)), float(np.mean((u >= 1 / 3) & (u < 2 / 3))), float(np.mean(u >= 2 / 3)))


@dataclass
class FootLoads:
    """Per foot: ground reaction force [T, 3] N, CoP [T, 3] m (NaN off the floor), free moment [T] N·m."""

    force: dict[str, np.ndarray]
    cop: dict[str, np.ndarray]
    free_moment: dict[str, np.ndarray]
    total: np.ndarray
    com_acc: np.ndarray


COM_CUTOFF_HZ = 4.0


def smooth_com(t: np.ndarray, com_segments: np.ndarray) -> np.ndarray:
    """The generated CoM [m]: the segmental CoM low-passed (zero-lag, 4 Hz).

    The rigid-segment model's fastest motions (the foot leaving the floor, the knee snapping straight) would
    put impulses into ``m a_CoM`` that a real body's soft tissue absorbs; low-passing the CoM keeps the
    ground reaction realistic while ``F = m (a + g)`` stays exact for the CoM the truth files publish. The
    difference from the segmental CoM is a few millimetres.
    """
    from scipy.signal import butter, sosfiltfilt

    sos = butter(2, COM_CUTOFF_HZ, fs=1.0 / (t[1] - t[0]), output="sos")
    return sosfiltfilt(sos, com_segments, axis=0, padtype="even")


HANDOVER_SHAPE = 0.3


def _handover(u: np.ndarray) -> np.ndarray:
    """Share of the load on the leading foot over a double support, u = 0 → 1: u − a sin(2πu) / 2π.

    It leaves 0 and reaches 1 with slope 1 − a (a real foot loads at once at contact: a plate crosses 20 N
    within milliseconds) and is smooth in between; a = :data:`HANDOVER_SHAPE`.
    """
    a = HANDOVER_SHAPE
    return u - a * np.sin(2 * np.pi * u) / (2 * np.pi)


def foot_loads(t: np.ndarray, com: np.ndarray, sched: Schedule, cond: Condition, body: Body) -> FootLoads:
    """Foot loads from the generated CoM ``com`` [T, 3] (see :func:`smooth_com`)."""
    dt = t[1] - t[0]
    acc = np.gradient(np.gradient(com, dt, axis=0), dt, axis=0)
    total = body.mass * (acc + np.array([0.0, 0.0, G]))
    T = t.size
    weight = {s: np.zeros(T) for s in ("left", "right")}
    cop = {s: np.full((T, 3), np.nan) for s in ("left", "right")}
    free = {s: np.zeros(T) for s in ("left", "right")}
    for i, side in enumerate(sched.side):
        s, f = sched.strike[i], sched.off[i]
        if not np.isfinite(f):
            f = t[-1] + 1.0
        m = (t >= s) & (t <= f)
        if not m.any():
            continue
        tau = (t[m] - s) / (f - s)
        u = cop_fraction(tau, cond, body)
        lat0, lat1 = cond.cop_lateral
        lateral = SIDE_SIGN[side] * (lat0 + (lat1 - lat0) * u)
        local = np.column_stack([u * body.foot_length, lateral, np.zeros_like(u)])
        cop[side][m] = sched.heel[i] + (rot_z(np.array(sched.yaw[i])) @ local.T).T
        free[side][m] = SIDE_SIGN[side] * 1.5 * np.sin(np.pi * tau)  # small toe-out twisting moment
        # share of the load: rises over the opening double support, falls over the closing one
        prev_off = sched.off[i - 1] if i > 0 else s
        w = np.ones(m.sum())
        rise = t[m] < prev_off
        w[rise] = _handover((t[m][rise] - s) / (prev_off - s))
        nxt = sched.strike[i + 1] if i + 1 < sched.n_steps else np.inf
        fall = t[m] > nxt
        w[fall] = 1.0 - _handover((t[m][fall] - nxt) / (f - nxt))
        weight[side][m] = w
    total_w = weight["left"] + weight["right"]
    if np.any(total_w < 1e-9):
        raise ValueError("a moment with no foot on the floor: the schedule has a flight phase")
    force = {s: total * (weight[s] / total_w)[:, None] for s in weight}
    return FootLoads(force=force, cop=cop, free_moment=free, total=total, com_acc=acc)
