"""Rigid-hindfoot kinematics of the synthetic subject (progression frame, [m], [rad]).

The foot is one rigid body (heel to metatarsal heads; the toes are flexible and carry no marker). Its pose is
the heel sole point ``H`` plus heading ``yaw`` and pitch ``theta`` (toe up positive): a point ``p`` of the foot
frame is at ``H + Rz(yaw) Ry(-theta) p``. In stance the foot never slips: it rolls about the heel from the
strike pitch to flat, stays flat, then rolls about the ball (the metatarsal heads, which stay put) up to the
foot-off pitch. The swing joins foot off to the next strike with quintic Hermite curves that match position,
velocity and acceleration at both ends, plus a heel-lift bump scaled to the stride's clearance.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.synth.anthropometry import Body
from pipeline.synth.conditions import Condition
from pipeline.synth.schedule import Schedule


def rot_z(a: np.ndarray) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    z, o = np.zeros_like(a), np.ones_like(a)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)


def rot_y(a: np.ndarray) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    z, o = np.zeros_like(a), np.ones_like(a)
    return np.stack([np.stack([c, z, s], -1), np.stack([z, o, z], -1), np.stack([-s, z, c], -1)], -2)


def rot_x(a: np.ndarray) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    z, o = np.zeros_like(a), np.ones_like(a)
    return np.stack([np.stack([o, z, z], -1), np.stack([z, c, -s], -1), np.stack([z, s, c], -1)], -2)


def foot_rotation(yaw: np.ndarray, pitch: np.ndarray) -> np.ndarray:
    return rot_z(yaw) @ rot_y(-pitch)


@dataclass
class FootTrack:
    """One foot over the time grid ``t``: heel sole point [T, 3], yaw and pitch [T], in-stance mask [T]."""

    heel: np.ndarray
    yaw: np.ndarray
    pitch: np.ndarray
    stance: np.ndarray

    def rotation(self) -> np.ndarray:
        return foot_rotation(self.yaw, self.pitch)

    def point(self, local: np.ndarray) -> np.ndarray:
        """World trajectory [T, 3] of a point given in the foot frame."""
        return self.heel + self.rotation() @ local


def _smooth(x: np.ndarray) -> np.ndarray:
    """Quintic smoothstep on [0, 1]: zero velocity and acceleration at both ends."""
    x = np.clip(x, 0.0, 1.0)
    return x**3 * (10 - 15 * x + 6 * x * x)


def _stance_pose(t, s: float, f: float, heel0: np.ndarray, yaw: float, cond: Condition, body: Body):
    """Heel point, pitch of a stance foot at times ``t`` in [s, f] (vectorised)."""
    tau = np.clip((np.asarray(t, float) - s) / (f - s), 0.0, 1.0)
    th0, th1 = np.deg2rad(cond.strike_pitch_deg), np.deg2rad(cond.off_pitch_deg)
    a, b = cond.flat_foot_at, cond.heel_rise_at
    # quintic smoothsteps: the foot lands and lifts with no spin, so stance and swing join smoothly (C²)
    pitch = np.where(tau < a, th0 * (1 - _smooth(tau / a)), 0.0)
    pitch = np.where(tau > b, th1 * _smooth((tau - b) / (1 - b)), pitch)
    heel = np.repeat(heel0[None, :], tau.size, axis=0)
    roll_ball = tau > b
    if roll_ball.any():
        ball_local = np.array([body.ball_x, 0.0, 0.0])
        ball_world = heel0 + rot_z(np.array(yaw)) @ ball_local
        R = foot_rotation(np.full(roll_ball.sum(), yaw), pitch[roll_ball])
        heel[roll_ball] = ball_world - R @ ball_local
    return heel, pitch


def _hermite5(p0, v0, a0, p1, v1, a1, D, s):
    """Quintic Hermite on s ∈ [0, 1] over duration D [s]; p, v, a arrays of shape [..., k]."""
    s = s[:, None]
    h0 = 1 - 10 * s**3 + 15 * s**4 - 6 * s**5
    h1 = s - 6 * s**3 + 8 * s**4 - 3 * s**5
    h2 = 0.5 * s**2 - 1.5 * s**3 + 1.5 * s**4 - 0.5 * s**5
    h3 = 10 * s**3 - 15 * s**4 + 6 * s**5
    h4 = -4 * s**3 + 7 * s**4 - 3 * s**5
    h5 = 0.5 * s**3 - s**4 + 0.5 * s**5
    return h0 * p0 + h1 * D * v0 + h2 * D**2 * a0 + h3 * p1 + h4 * D * v1 + h5 * D**2 * a1


def _state(fn, t: float, eps: float = 1e-4):
    """Value, first and second derivative of a pose function at ``t`` by central differences."""
    a, b, c = fn(t - eps), fn(t), fn(t + eps)
    return b, (c - a) / (2 * eps), (c - 2 * b + a) / eps**2


def _bump(s: np.ndarray, peak: float) -> np.ndarray:
    """s^p (1-s)^q with its maximum 1 at ``peak``; p, q ≥ 3 keep the ends' velocity and acceleration intact."""
    if peak <= 0.5:
        p, q = 3.0, 3.0 * (1 - peak) / peak
    else:
        p, q = 3.0 * peak / (1 - peak), 3.0
    b = s**p * (1 - s) ** q
    return b / (peak**p * (1 - peak) ** q)


def foot_track(t: np.ndarray, sched: Schedule, side: str, cond: Condition, body: Body) -> tuple[FootTrack, list]:
    """Track of one foot over ``t`` (which must lie between its first strike and its last foot off).

    Returns the track and, per swing, ``(step index at landing, actual clearance [m])``.
    """
    steps = sched.stance_of(side)
    T = t.size
    heel = np.full((T, 3), np.nan)
    yaw = np.full(T, np.nan)
    pitch = np.full(T, np.nan)
    stance = np.zeros(T, bool)
    hee_local = body.foot_points_local()["HEE"]
    swings = []

    def pose_fn(i):
        def fn(tt):
            h, p = _stance_pose(np.atleast_1d(tt), sched.strike[i], sched.off[i], sched.heel[i], sched.yaw[i], cond, body)
            return np.concatenate([h[0], [sched.yaw[i], p[0]]])
        return fn

    for j, i in enumerate(steps):
        s, f = sched.strike[i], sched.off[i]
        if np.isnan(f):
            f = np.inf
        m = (t >= s) & (t <= f)
        if m.any():
            h, p = _stance_pose(t[m], s, f if np.isfinite(f) else s + 1.0, sched.heel[i], sched.yaw[i], cond, body)
            heel[m], pitch[m], yaw[m], stance[m] = h, p, sched.yaw[i], True
        if j + 1 >= len(steps) or not np.isfinite(sched.off[i]):
            continue
        nxt = steps[j + 1]
        t_off, t_on = sched.off[i], sched.strike[nxt]
        m = (t > t_off) & (t < t_on)
        if not m.any():
            continue
        D = t_on - t_off
        x0, v0, a0 = _state(pose_fn(i), t_off - 1e-4)
        x1, v1, a1 = _state(pose_fn(nxt), t_on + 1e-4)
        s_ = (t[m] - t_off) / D
        base = _hermite5(x0, v0, a0, x1, v1, a1, D, s_)
        Rw = foot_rotation(base[:, 3], base[:, 4])
        hee_z = base[:, 2] + (Rw @ hee_local)[:, 2]
        target = sched.clearance[nxt] + hee_local[2]
        bump = _bump(s_, cond.clearance_peak_at)
        lo, hi = 0.0, 2.0
        if hee_z.max() < target:
            for _ in range(60):  # the peak height is monotonic in the bump's scale
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if (hee_z + mid * bump).max() < target else (lo, mid)
        else:
            hi = 0.0
        base[:, 2] += hi * bump
        # late-swing reach and retraction: the heel passes its landing point and comes back onto it
        base[:, 0] += cond.swing_reach * _bump(s_, 0.8)
        heel[m], yaw[m], pitch[m] = base[:, :3], base[:, 3], base[:, 4]
        swings.append((nxt, float((base[:, 2] + (foot_rotation(base[:, 3], base[:, 4]) @ hee_local)[:, 2]).max()
                                  - hee_local[2])))
    if np.isnan(heel).any():
        raise ValueError(f"{side} foot undefined on part of the time grid; widen the schedule")
    return FootTrack(heel=heel, yaw=yaw, pitch=pitch, stance=stance), swings
