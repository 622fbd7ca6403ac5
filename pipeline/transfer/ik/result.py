"""The IK's output (:class:`IKResult`), the diagnosis of a frame that does not converge, and the assembly of a
result from the solved frames (errors per side, joint limits, time scaling, velocities)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from pipeline.transfer.ik.model import _base_limb, _Prepared, _rz
from pipeline.transfer.ik.targets import FAIL_POS_M, FAIL_ROT_RAD, IKError, IKTargets, UnreachableError
from pipeline.transfer.ik.time_scaling import time_scale
from pipeline.transfer.robot import SIDES, Robot


@dataclass
class IKResult:
    """The solved trajectory and how well it meets the targets.

    Attributes
    ----------
    method
        ``"cog-jacobian"`` (:func:`solve_ik`) or ``"generic"`` (:func:`generic_ik`).
    t
        Sample times [s], ``[N]``, after time scaling: ``t0 + time_scale · (t_plan - t0)``.
    dt
        Sample step of ``t`` [s].
    q
        Configurations of the full model (``robot.model.nq``), ``[N, nq]``; locked joints at their values.
    v
        Velocities (``robot.model.nv``), ``[N, nv]``, central differences of ``q`` over ``t`` (``pin.difference``;
        one-sided at the ends); zero for the locked joints.
    time_scale
        The uniform time-stretch factor s ≥ 1 applied to meet the joint velocity limits (1: none needed).
    velocity_ratio
        Largest leg joint speed / URDF velocity limit of the unscaled solution (frame-to-frame differences).
    limiting_joint
        The joint where ``velocity_ratio`` occurs.
    base_limb
        ``[N]`` ``"left"``/``"right"``: the base limb of eqs. 6.21-6.31 at each frame (for ``generic_ik``: the
        same choice, although that method has none).
    foot_pos, cog
        Achieved sole centres ``[N, 2, 3]`` (left, right) and CoM ``[N, 3]`` [m].
    foot_pos_err, foot_ori_err
        ``[N, 2]`` (left, right): distance to the target [m] and rotation angle to ``Rz(yaw)`` [rad].
    cog_err, cog_z_err
        ``[N]``: horizontal CoG error (norm of x, y) and vertical error [m].
    trunk_err
        ``[N]``: rotation angle of the root away from its upright target [rad].
    iterations
        ``[N]``: Newton iterations used per frame.
    at_position_limit
        ``[N]`` bool: a leg joint sits at its position limit (clipped there) in that frame.
    support
        The targets' support array (for :meth:`stance_drift`).
    leg_joints
        Names of the 12 leg joints, in the order the reduced model (and ``q``) holds them.
    notes
        One-line messages for the report (time scaling, joints at limits).
    """

    method: str
    t: np.ndarray
    dt: float
    q: np.ndarray
    v: np.ndarray
    time_scale: float
    velocity_ratio: float
    limiting_joint: str
    base_limb: np.ndarray
    foot_pos: np.ndarray
    cog: np.ndarray
    foot_pos_err: np.ndarray
    foot_ori_err: np.ndarray
    cog_err: np.ndarray
    cog_z_err: np.ndarray
    trunk_err: np.ndarray
    iterations: np.ndarray
    at_position_limit: np.ndarray
    support: np.ndarray
    leg_joints: list
    notes: list = field(default_factory=list)

    def stance_drift(self) -> np.ndarray:
        """``[N, 2]`` (left, right): how far [m] each foot on the floor has moved since its contact began (NaN
        while the foot is in the air)."""
        on = np.column_stack([self.support != "right", self.support != "left"])
        out = np.full(on.shape, np.nan)
        for s in range(2):
            start = None
            for k in range(on.shape[0]):
                if on[k, s]:
                    if start is None:
                        start = k
                    out[k, s] = np.linalg.norm(self.foot_pos[k, s] - self.foot_pos[start, s])
                else:
                    start = None
        return out

    def summary(self) -> dict:
        """Worst values over the trajectory: foot position [m] and orientation [deg] errors, horizontal and
        vertical CoG error [m], trunk tilt [deg], stance drift [m], iterations, time scale."""
        return {
            "foot_pos_err_m": float(self.foot_pos_err.max()),
            "foot_ori_err_deg": float(np.degrees(self.foot_ori_err.max())),
            "cog_err_m": float(self.cog_err.max()),
            "cog_z_err_m": float(self.cog_z_err.max()),
            "trunk_err_deg": float(np.degrees(self.trunk_err.max())),
            "stance_drift_m": float(np.nanmax(self.stance_drift())),
            "iterations_mean": float(self.iterations.mean()),
            "iterations_max": int(self.iterations.max()),
            "time_scale": float(self.time_scale),
            "velocity_ratio": float(self.velocity_ratio),
        }


def _check_frame(robot: Robot, prep: _Prepared, tg: IKTargets, k: int, q: np.ndarray, E: np.ndarray) -> None:
    """Raise the one-line error for a frame that did not converge, unless its errors are within the failure
    thresholds (:data:`FAIL_POS_M`, :data:`FAIL_ROT_RAD`)."""
    pos = max(np.linalg.norm(E[0:3]), np.linalg.norm(E[6:9]), np.linalg.norm(E[12:15]))
    rot = max(np.linalg.norm(E[3:6]), np.linalg.norm(E[9:12]), np.linalg.norm(E[15:18]))
    if pos <= FAIL_POS_M and rot <= FAIL_ROT_RAD:
        return
    m, d = prep.model, prep.data
    pin.forwardKinematics(m, d, q)
    where = f"frame {k} (t = {tg.t[k]:.2f} s)"
    targets = (tg.left_foot[k], tg.right_foot[k])
    yaws = (tg.left_yaw[k], tg.right_yaw[k])
    for s, side in enumerate(SIDES):
        ankle = targets[s] + _rz(np.array(yaws[s])) @ prep.ankle_offset[side]
        dist = float(np.linalg.norm(ankle - d.oMi[prep.hip_joint[s]].translation))
        if dist > prep.reach[side]:
            excess = dist - prep.reach[side]
            raise UnreachableError(f"{where}: {side} foot out of reach: its ankle would be {dist:.4f} m from the "
                                   f"hip, {max(1e3 * excess, 0.01):.2f} mm beyond the leg's reach {prep.reach[side]:.4f} m",
                                   frame=k, joints=[(f"{side} leg", dist, "reach")], residual_m=excess)
    b = int(_base_limb(tg.support)[k])
    eb, es = (E[0:6], E[6:12])
    el, er = (eb, es) if b == 0 else (es, eb)
    detail = (f"left foot {1e3 * np.linalg.norm(el[:3]):.1f} mm / {math.degrees(np.linalg.norm(el[3:])):.2f}°, "
              f"right foot {1e3 * np.linalg.norm(er[:3]):.1f} mm / {math.degrees(np.linalg.norm(er[3:])):.2f}°, "
              f"CoG {1e3 * np.linalg.norm(E[12:15]):.1f} mm, trunk {math.degrees(np.linalg.norm(E[15:18])):.2f}°")
    legs = q[7:]
    at = np.flatnonzero((legs <= prep.lo + 1e-9) | (legs >= prep.hi - 1e-9))
    lim = ""
    joints = [(prep.joint_names[i], float(legs[i]), "lower" if legs[i] <= prep.lo[i] + 1e-9 else "upper") for i in at]
    if at.size:
        lim = "; at their position limits: " + ", ".join(f"{n} {v:+.3f} rad ({w} limit)" for n, v, w in joints)
    raise IKError(f"{where}: the IK does not reach the plan ({detail}){lim}", frame=k, joints=joints,
                  residual_m=float(pos))


def _finish(robot, prep, tg, method, Q, E_all, P_all, C_all, base, iters, time_scaling,
            velocity_margin, tol) -> IKResult:
    """Errors per side, joint-limit flags, time scaling (ch. 4.4.2), velocities and the :class:`IKResult`.
    ``Q`` holds reduced configurations, ``E_all`` the 18 task errors per frame in the order (base foot, other
    foot, CoG, trunk), ``P_all`` the achieved soles (left, right), ``C_all`` the achieved CoM."""
    n = tg.n
    dt = tg.dt
    # errors per side
    eb_p, eb_r = np.linalg.norm(E_all[:, 0:3], axis=1), np.linalg.norm(E_all[:, 3:6], axis=1)
    es_p, es_r = np.linalg.norm(E_all[:, 6:9], axis=1), np.linalg.norm(E_all[:, 9:12], axis=1)
    left_is_base = base == 0
    foot_pos_err = np.column_stack([np.where(left_is_base, eb_p, es_p), np.where(left_is_base, es_p, eb_p)])
    foot_ori_err = np.column_stack([np.where(left_is_base, eb_r, es_r), np.where(left_is_base, es_r, eb_r)])
    cog_err = np.linalg.norm(E_all[:, 12:14], axis=1)
    cog_z_err = np.abs(E_all[:, 14])
    trunk_err = np.linalg.norm(E_all[:, 15:18], axis=1)

    legs = Q[:, 7:]
    at_limit = np.any((legs <= prep.lo + 1e-9) | (legs >= prep.hi - 1e-9), axis=1)
    notes = []
    short = np.einsum("ij,ij->i", E_all, E_all) >= tol * tol
    if short.any():
        notes.append(f"{int(short.sum())} of {n} frames stop short of the tolerance {tol:g} (within the accepted "
                     f"{FAIL_POS_M * 1e3:g} mm / {math.degrees(FAIL_ROT_RAD):g}°)")
    if at_limit.any():
        notes.append(f"{int(at_limit.sum())} of {n} frames have a leg joint at its position limit")

    # --- ch. 4.4.2: uniform time scaling where a joint velocity limit would be exceeded
    scale, vr, joint, scale_notes = time_scale(legs, dt, tg.t, prep.vel_limit, prep.joint_names,
                                               enabled=time_scaling, velocity_margin=velocity_margin)
    notes += scale_notes
    t = tg.t[0] + scale * (tg.t - tg.t[0])
    dts = scale * dt

    # --- velocities: central differences on the manifold, one-sided at the ends
    m = prep.model
    Vr = np.zeros((n, m.nv))
    if n > 1:
        fwd = np.array([pin.difference(m, Q[k], Q[k + 1]) for k in range(n - 1)]) / dts
        Vr[0], Vr[-1] = fwd[0], fwd[-1]
        Vr[1:-1] = 0.5 * (fwd[:-1] + fwd[1:])
    V = np.zeros((n, robot.model.nv))
    V[:, :6] = Vr[:, :6]
    V[:, prep.v_idx_full] = Vr[:, 6:]
    return IKResult(
        method=method, t=t, dt=dts, q=prep.to_full(robot, Q), v=V, time_scale=scale, velocity_ratio=vr,
        limiting_joint=joint, base_limb=np.where(base == 0, "left", "right"), foot_pos=P_all, cog=C_all,
        foot_pos_err=foot_pos_err, foot_ori_err=foot_ori_err, cog_err=cog_err, cog_z_err=cog_z_err,
        trunk_err=trunk_err, iterations=iters, at_position_limit=at_limit, support=tg.support.copy(),
        leg_joints=list(prep.joint_names), notes=notes)
