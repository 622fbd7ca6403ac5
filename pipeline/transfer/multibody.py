"""The ZMP of the full multibody model along a joint trajectory (DESIGN §8; thesis eq. 6.1 without the LIPM's
simplifications).

Velocities and accelerations are central differences on the configuration manifold
(:func:`joint_velocities`); the ZMP is the point of the floor (z = 0) where the contact wrench that sustains the
centroidal momentum rate has no horizontal moment (derivation in :mod:`pipeline.validate.replay`):

    p_x = −n_O,y / f_z,   p_y = n_O,x / f_z,   f = m (c̈ + g e_z),  n_O = L̇_G + c × f,

with ``m c̈`` and ``L̇_G`` the linear and angular parts of ``pin.computeCentroidalMomentumTimeVariation``. World
frame (x forward, y left, z up), metres, seconds.
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin


def joint_velocities(model: pin.Model, q: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """``(v [N, nv], a [N, nv])``: central differences on the configuration manifold.

    ``v_k = (d⁺_k − d⁻_k) / 2Δt``, ``a_k = (d⁺_k + d⁻_k) / Δt²`` with ``d± = pin.difference(q_k, q_k±1)``; at the
    ends ``v`` is one-sided and ``a`` copied from the neighbour.
    """
    n = len(q)
    v, a = np.zeros((n, model.nv)), np.zeros((n, model.nv))
    if n < 2:
        return v, a
    fwd = np.array([pin.difference(model, q[k], q[k + 1]) for k in range(n - 1)])  # d⁺_k, at q_k
    bwd = np.array([pin.difference(model, q[k], q[k - 1]) for k in range(1, n)])   # d⁻_k, at q_k (k ≥ 1)
    v[0], v[-1] = fwd[0] / dt, -bwd[-1] / dt
    if n >= 3:
        dp, dm = fwd[1:], bwd[:-1]  # samples 1 … n-2
        v[1:-1] = (dp - dm) / (2 * dt)
        a[1:-1] = (dp + dm) / dt**2
        a[0], a[-1] = a[1], a[-2]
    return v, a


def multibody_zmp(model: pin.Model, q: np.ndarray, dt: float, data: pin.Data | None = None,
                  on_sample=None, frames=()) -> dict:
    """ZMP ``[N, 2]`` and CoM ``[N, 3]`` of the multibody model along ``q`` ``[N, nq]`` sampled every ``dt`` [s].

    One pass over the samples: ``pin.computeCentroidalMomentumTimeVariation(model, data, q, v, a)`` runs the
    forward kinematics of (q, v, a) itself (``data.oMi`` is then valid) and gives the centroidal momentum rate.
    ``frames`` (optional frame ids): their world placements are returned as ``"frames"`` ``[N, len(frames), 4, 4]``
    (homogeneous matrices, the same numbers as ``data.oMf``). ``on_sample(k, data)`` (optional) is called after
    ``pin.updateFramePlacements`` of sample ``k`` (every placement valid), so a caller can read frames without a
    second pass. Returns ``{"zmp", "com", "v", "a"}`` (and ``"frames"``); NaN ZMP where ``f_z ≤ 0`` (free fall).
    """
    q = np.asarray(q, dtype=float)
    n = len(q)
    data = model.createData() if data is None else data
    v, a = joint_velocities(model, q, dt)
    mass = float(pin.computeTotalMass(model))
    gz = -float(model.gravity.linear[2])
    com = np.empty((n, 3))
    dh = np.empty((n, 6))   # m c̈, L̇_G per sample
    frames = list(frames)
    placements = np.empty((n, len(frames), 4, 4))
    cmtv, upd_frame, upd_frames = (pin.computeCentroidalMomentumTimeVariation, pin.updateFramePlacement,
                                   pin.updateFramePlacements)
    com0 = data.com[0]      # a view of the whole-body CoM in data (the algorithm rewrites it in place)
    for k in range(n):
        dh[k] = cmtv(model, data, q[k], v[k], a[k]).vector
        com[k] = com0
        for i, fid in enumerate(frames):
            placements[k, i] = upd_frame(model, data, fid).homogeneous
        if on_sample is not None:
            upd_frames(model, data)
            on_sample(k, data)
    # the wrench's arithmetic on every sample at once (the same operations, element by element, as per sample)
    f = dh[:, :3] + mass * gz * np.array([0.0, 0.0, 1.0])
    n_o = dh[:, 3:] + np.cross(com, f)
    zmp = np.full((n, 2), np.nan)
    up = f[:, 2] > 0
    zmp[up, 0] = -n_o[up, 1] / f[up, 2]
    zmp[up, 1] = n_o[up, 0] / f[up, 2]
    out = {"zmp": zmp, "com": com, "v": v, "a": a}
    if frames:
        out["frames"] = placements
    return out
