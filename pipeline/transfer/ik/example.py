"""A synthetic walking plan for tests and benchmarks (:func:`example_walk`), not the pipeline's plan."""
from __future__ import annotations

import math

import numpy as np

from pipeline.transfer.ik.targets import IKTargets
from pipeline.transfer.robot import Robot


def example_walk(robot: Robot, *, steps: int = 4, step_length: float | None = None, rate_hz: float = 100.0,
                 t_single: float = 0.5, t_double: float = 0.125, t_start: float = 0.6, t_end: float = 0.6,
                 clearance: float | None = None, turn_rad: float = 0.0) -> IKTargets:
    """A synthetic walking plan for tests and benchmarks (not the pipeline's plan from the human data).

    From the nominal stance (soles where ``robot.q_nominal`` puts them): ``steps`` steps, right foot first, each
    new foothold ``step_length`` [m] (default 0.15 × leg length) ahead of the previous one along the path; the
    last step closes the feet side by side. The path turns by ``turn_rad`` in all, evenly over the steps, and
    each foothold's yaw is the path heading there. Swing feet: minimum-jerk in x, y and yaw, a height
    ``clearance · 64 τ³ (1 - τ)³`` (default clearance 0.03 × leg length). Timing [s]: ``t_start`` standing then
    shifting the CoP onto the left foot, ``t_single`` per single support, ``t_double`` per double support (20 %
    of a step by default), ``t_end`` back to the middle. The CoP moves from heel to toe (± 0.1 foot length) under
    the stance foot and smoothly across in double support; the CoG is :func:`~pipeline.transfer.lipm.cog_from_cop`
    of it (finite plan) at the nominal CoM height, which is also ``cog_z``.
    """
    from pipeline.transfer.lipm import cog_from_cop

    if steps < 1:
        raise ValueError("steps must be ≥ 1")
    L = 0.15 * robot.leg_length_m if step_length is None else float(step_length)
    h = 0.03 * robot.leg_length_m if clearance is None else float(clearance)
    soles = robot.sole_placements(robot.q_nominal)
    pl, pr = soles["left"].translation.copy(), soles["right"].translation.copy()
    half_w = 0.5 * float(np.linalg.norm((pl - pr)[:2]))
    z_com = float(robot.com(robot.q_nominal)[2])
    dt = 1.0 / rate_hz

    # footholds: (side, position, yaw) per step, along a path of constant curvature
    heading = np.linspace(0.0, turn_rad, steps + 1)
    mid = np.zeros((steps + 1, 2))
    mid[0] = 0.5 * (pl + pr)[:2]
    for i in range(1, steps + 1):
        adv = L if i < steps else 0.0
        ang = 0.5 * (heading[i - 1] + heading[i])
        mid[i] = mid[i - 1] + adv * np.array([math.cos(ang), math.sin(ang)])
    # foot i lands at the path point i (the closing step lands beside the previous one)
    feet = {"left": [(pl.copy(), 0.0)], "right": [(pr.copy(), 0.0)]}
    order = []
    for i in range(1, steps + 1):
        side = "right" if i % 2 == 1 else "left"
        sign = 1.0 if side == "left" else -1.0
        psi = heading[i]
        along = mid[i] if i < steps else mid[i - 1]
        pos = np.array([along[0] - sign * half_w * math.sin(psi), along[1] + sign * half_w * math.cos(psi), 0.0])
        feet[side].append((pos, psi))
        order.append(side)

    def mj(tau):  # minimum-jerk profile 0 → 1
        return tau**3 * (10 - 15 * tau + 6 * tau**2)

    segs = [("double", t_start)]
    for i in range(steps):
        segs.append(("left" if order[i] == "right" else "right", t_single))
        segs.append(("double", t_double if i < steps - 1 else t_end))
    n_seg = [max(1, int(round(T * rate_hz))) for _, T in segs]
    n = int(sum(n_seg))
    t = np.arange(n) * dt
    LF, RF = np.empty((n, 3)), np.empty((n, 3))
    LY, RY = np.empty(n), np.empty(n)
    cop = np.empty((n, 2))
    support = np.empty(n, dtype=object)
    cur = {"left": 0, "right": 0}   # index of each foot's current foothold
    hl = 0.1 * robot.foot_length_m

    def foot_point(side, x_local):
        pos, psi = feet[side][cur[side]]
        return pos[:2] + x_local * np.array([math.cos(psi), math.sin(psi)])

    k = 0
    prev_cop = 0.5 * (pl + pr)[:2]
    step_i = 0
    for (kind, _), ns in zip(segs, n_seg):
        tau = (np.arange(ns) + 1) / ns
        if kind == "double":
            if step_i == 0:
                target = foot_point("left", -hl)                     # onto the first stance foot
            elif step_i == steps:
                target = 0.5 * (foot_point("left", 0.0) + foot_point("right", 0.0))
            else:
                target = foot_point(order[step_i - 1], -hl)          # onto the foot that just landed
            s_ = mj(tau)[:, None]
            cop[k:k + ns] = prev_cop + s_ * (target - prev_cop)
            prev_cop = target
            for side, F, Y in (("left", LF, LY), ("right", RF, RY)):
                pos, psi = feet[side][cur[side]]
                F[k:k + ns], Y[k:k + ns] = pos, psi
            support[k:k + ns] = "double"
        else:
            stance, swing = kind, order[step_i]
            a = foot_point(stance, -hl)
            b = foot_point(stance, hl)
            s_ = mj(tau)[:, None]
            cop[k:k + ns] = a + s_ * (b - a)
            prev_cop = b
            p0, y0 = feet[swing][cur[swing]]
            p1, y1 = feet[swing][cur[swing] + 1]
            s1 = mj(tau)
            SF, SY = (LF, LY) if swing == "left" else (RF, RY)
            SF[k:k + ns, :2] = p0[:2] + s1[:, None] * (p1[:2] - p0[:2])
            SF[k:k + ns, 2] = h * 64 * tau**3 * (1 - tau) ** 3
            SY[k:k + ns] = y0 + s1 * (y1 - y0)
            F, Y = (LF, LY) if stance == "left" else (RF, RY)
            pos, psi = feet[stance][cur[stance]]
            F[k:k + ns], Y[k:k + ns] = pos, psi
            support[k:k + ns] = stance
            cur[swing] += 1
            step_i += 1
        k += ns
    cog = cog_from_cop(t, cop, z_com)
    return IKTargets(t=t, left_foot=LF, right_foot=RF, left_yaw=LY, right_yaw=RY, cog_xy=cog.pos,
                     cog_z=np.full(n, z_com), support=support.astype(str))
