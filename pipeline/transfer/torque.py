"""The joint torques a walk asks of the robot's motors: inverse dynamics with the feet's contact wrenches
(Pinocchio's RNEA; the floating base's six equations give the wrenches).

For each sample, with ``v`` and ``a`` the central differences of :func:`pipeline.transfer.multibody.joint_velocities`:

1. ``τ = RNEA(q, v, a)`` [nv]: the generalised forces of the motion with no contact; its first six rows are
   the wrench the floor must supply (the base is not actuated).
2. The floor's total wrench, from the centroidal momentum rate (the same as the multibody ZMP's,
   :mod:`pipeline.transfer.multibody`): ``f = m (c̈ + g e_z)``, ``n_O = L̇_G + c × f`` (world frame, about the
   origin).
3. Its split between the feet on the floor. In single support the stance foot carries it all (exact: six
   equations, six unknowns). In double support the split follows the motion's own ZMP ``p``: with ``s`` the
   position of ``p`` along the segment from the left sole centre to the right (projected, clipped to [0, 1]),
   the left foot carries ``(1 − s) f`` through its sole centre and the right ``s f`` through its own, so
   their centres of pressure combine to ``p`` (Kajita et al.'s ankle-torque distribution), and what moment
   remains (the ZMP off that segment, the yaw moment) is shared in the same ratio. This is the split a
   position-controlled walk with a ZMP reference realises; a friction-cone QP would choose among the wrenches
   that the feet can carry, but no split changes the single-support torques, where the ankles bind.
4. The joint torques: ``τ − Σ J_iᵀ F_i`` (``J_i`` the sole frame's Jacobian in world-aligned axes, ``F_i``
   the foot's wrench at the sole centre); their base rows are zero up to the finite differences.

Units: N m for revolute joints (N for prismatic), seconds; world frame (x forward, y left, z up).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from pipeline.transfer.multibody import joint_velocities

SIDES = ("left", "right")
OVER_SHARE = 0.9   # the first reported band: samples over 90 % of a joint's effort


@dataclass
class Torques:
    """Inverse-dynamics torques of a walk: ``tau`` [N, n] at the one-DoF joints ``joints`` (names) with their
    URDF ``effort`` [n] (N m); ``base_residual`` [N], the largest base-row residual (N or N m) of the split
    (zero but for finite differences); ``wrenches`` [N, 2, 6] the feet's wrenches (force, moment at the sole
    centre, world axes; left, right)."""

    tau: np.ndarray
    joints: list
    effort: np.ndarray
    base_residual: np.ndarray
    wrenches: np.ndarray

    def shares(self) -> np.ndarray:
        """|τ| / effort [N, n] (NaN for a joint without a positive effort limit)."""
        eff = np.where(self.effort > 0, self.effort, np.nan)
        return np.abs(self.tau) / eff

    def peak(self) -> tuple[str, float, int]:
        """The joint, share and sample of the largest |τ| / effort."""
        s = self.shares()
        if not np.isfinite(s).any():
            return "", 0.0, -1
        k, j = np.unravel_index(int(np.nanargmax(s)), s.shape)
        return self.joints[j], float(s[k, j]), int(k)

    def summary(self) -> dict:
        """Per joint: the peak |τ| as a share of the effort and the shares of samples over 90 % and 100 %; the
        binding joint and the walk's peak."""
        s = self.shares()
        per = {}
        for j, name in enumerate(self.joints):
            col = s[:, j]
            if np.isfinite(col).any():
                per[name] = {"peak_share": float(np.nanmax(col)), "over_90": float(np.mean(col > OVER_SHARE)),
                             "over_100": float(np.mean(col > 1.0)), "peak_nm": float(np.abs(self.tau[:, j]).max()),
                             "effort_nm": float(self.effort[j])}
        joint, peak, _ = self.peak()
        return {"joints": per, "peak_joint": joint, "peak_share": peak,
                "base_residual_max": float(self.base_residual.max()) if self.base_residual.size else 0.0}


def one_dof_joints(model: pin.Model) -> tuple[list, np.ndarray]:
    """Names and velocity indices of the model's one-DoF joints (the free flyer excluded)."""
    names, iv = [], []
    for j in range(1, model.njoints):
        if model.joints[j].nv == 1:
            names.append(model.names[j])
            iv.append(model.joints[j].idx_v)
    return names, np.array(iv, dtype=int)


def split_wrench(f: np.ndarray, n_o: np.ndarray, soles: np.ndarray, on: np.ndarray) -> np.ndarray:
    """The floor's total wrench (force ``f`` [3], moment ``n_o`` [3] about the world origin) shared between the
    feet on the floor (``on`` [2] bool, ``soles`` [2, 3] sole centres): each foot's [force, moment about its
    sole centre] [2, 6] (module docstring, step 3). No foot on the floor: zeros."""
    out = np.zeros((2, 6))
    if not on.any():
        return out
    alpha = np.array(on, float)
    if on.all():
        p = np.array([-n_o[1], n_o[0]]) / f[2] if f[2] > 0 else soles[:, :2].mean(axis=0)
        d = soles[1, :2] - soles[0, :2]
        s = float(np.clip((p - soles[0, :2]) @ d / max(float(d @ d), 1e-12), 0.0, 1.0))
        alpha = np.array([1.0 - s, s])
    rest = n_o - sum(np.cross(soles[i], alpha[i] * f) for i in range(2))
    for i in range(2):
        out[i, :3] = alpha[i] * f
        out[i, 3:] = alpha[i] * rest
    return out


def inverse_dynamics(model: pin.Model, q: np.ndarray, dt: float, sole_frames: list, on: np.ndarray,
                     va: tuple | None = None) -> Torques:
    """Joint torques of the trajectory ``q`` [N, nq] sampled every ``dt`` [s] with the feet on the floor
    where ``on`` [N, 2] (left, right) says; ``sole_frames`` the two sole frame ids (module docstring). ``va``:
    its velocities and accelerations where the caller has them (as :func:`joint_velocities` gives them), else
    computed."""
    q = np.asarray(q, float)
    n = len(q)
    data = model.createData()
    v, a = joint_velocities(model, q, dt) if va is None else va
    mass = float(pin.computeTotalMass(model))
    g = -np.asarray(model.gravity.linear, float)
    names, iv = one_dof_joints(model)
    tau = np.empty((n, len(iv)))
    residual = np.empty(n)
    wrenches = np.empty((n, 2, 6))
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    for k in range(n):
        dh = pin.computeCentroidalMomentumTimeVariation(model, data, q[k], v[k], a[k]).vector
        f = dh[:3] + mass * g
        n_o = dh[3:] + np.cross(data.com[0], f)
        t_k = pin.rnea(model, data, q[k], v[k], a[k]).copy()
        pin.computeJointJacobians(model, data, q[k])
        pin.updateFramePlacements(model, data)
        soles = np.array([data.oMf[fid].translation for fid in sole_frames])
        wrenches[k] = split_wrench(f, n_o, soles, np.asarray(on[k], bool))
        for i, fid in enumerate(sole_frames):
            if on[k, i]:
                t_k -= pin.getFrameJacobian(model, data, fid, lwa).T @ wrenches[k, i]
        tau[k] = t_k[iv]
        residual[k] = float(np.abs(t_k[:6]).max())
    return Torques(tau=tau, joints=names, effort=np.asarray(model.effortLimit, float)[iv],
                   base_residual=residual, wrenches=wrenches)


def walk_torques(robot, t: np.ndarray, q: np.ndarray, support, va: tuple | None = None) -> Torques:
    """:func:`inverse_dynamics` of a walk on ``robot`` with its support phases (``"left"``, ``"right"``,
    ``"double"`` [N]) and sample times ``t`` [s] (uniform); ``va`` as there."""
    t = np.asarray(t, float)
    dt = float((t[-1] - t[0]) / (len(t) - 1))
    return inverse_dynamics(robot.model, q, dt, [robot.sole_frame_ids[x] for x in SIDES], feet_on_floor(support),
                            va)


def feet_on_floor(support) -> np.ndarray:
    """``[N, 2]`` bool (left, right) of a support sequence (``"left"``, ``"right"``, ``"double"`` [N])."""
    s = np.asarray(support).astype(str)
    return np.column_stack([s != "right", s != "left"])
