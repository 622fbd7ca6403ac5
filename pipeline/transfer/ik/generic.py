"""The generic IK: a plain floating-base weighted (damped) least-squares Newton loop on the full model.

It solves the same :class:`IKTargets` as :func:`pipeline.transfer.ik.solve_ik` without the CoG-Jacobian's
elimination: an independent cross-check, and the baseline the benchmarks (``bench/bench_ik.py``) compare against.
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from pipeline.transfer.ik.model import _MAX_STEP, LWA, _base_limb, _initial_guess, _prepared, _rz
from pipeline.transfer.ik.result import IKResult, _check_frame, _finish
from pipeline.transfer.ik.targets import IKTargets
from pipeline.transfer.robot import Robot


def generic_ik(robot: Robot, targets: IKTargets, *, damping: float = 1e-6, tol: float = 1e-5, max_iter: int = 20,
               max_iter_first: int = 100, weights=(1.0, 1.0, 1.0, 1.0), time_scaling: bool = True,
               velocity_margin: float = 0.0) -> IKResult:
    """The same targets by a plain floating-base weighted least-squares IK on the *full* model (cross-check).

    Per frame, from the previous frame's solution: Newton steps ``Δv = (Jᵀ W J + λ² I)⁻¹ Jᵀ W e`` over the 18
    active velocities (``Robot.active_v_idx``), with J the stacked ``LOCAL_WORLD_ALIGNED`` Jacobians of both soles
    (6 + 6 rows), the CoM (3) and the root frame's orientation (3), e the task errors as in :func:`solve_ik`,
    ``W = diag(weights)`` per task (left foot, right foot, CoM, trunk) and λ² = damping + ‖e‖²; no base limb, no
    elimination, no reduced model, no warm-start extrapolation. With the 18 tasks all satisfiable it converges to
    the same configurations as :func:`solve_ik`. Parameters, result and errors as :func:`solve_ik`.
    """
    prep = _prepared(robot)
    model = robot.model
    data = model.createData()
    n = targets.n
    act = robot.active_v_idx
    nv = model.nv
    fl, fr, froot = robot.sole_frame_ids["left"], robot.sole_frame_ids["right"], robot.root_frame_id
    pin.framesForwardKinematics(model, data, robot.q_nominal)
    R0_frame = data.oMf[froot].rotation.copy()
    RL, RR = _rz(targets.left_yaw), _rz(targets.right_yaw)
    RO = _rz(targets.trunk_yaw()) @ R0_frame
    TC = np.column_stack([targets.cog_xy, targets.cog_z])
    w = np.repeat(np.asarray(weights, dtype=float), [6, 6, 3, 3])
    base = _base_limb(targets.support)
    lo, hi = prep.lo, prep.hi
    legq = prep.q_idx_full  # the leg joints' places in the full q, in the reduced model's order (lo, hi)

    q = robot.q_nominal.copy()
    qr0 = _initial_guess(prep, targets)
    q[:7] = qr0[:7]
    Q = np.empty((n, prep.model.nq))
    E_all = np.empty((n, 18))
    P_all = np.empty((n, 2, 3))
    C_all = np.empty((n, 3))
    iters = np.zeros(n, dtype=int)
    J = np.zeros((18, len(act)))
    e = np.zeros(18)
    for k in range(n):
        limit = max_iter_first if k == 0 else max_iter
        it = 0
        while True:
            pin.computeJointJacobians(model, data, q)
            pin.updateFramePlacements(model, data)
            c = pin.centerOfMass(model, data, q, False)
            ML, MR, MO = data.oMf[fl], data.oMf[fr], data.oMf[froot]
            e[0:3] = targets.left_foot[k] - ML.translation
            e[3:6] = pin.log3(RL[k] @ ML.rotation.T)
            e[6:9] = targets.right_foot[k] - MR.translation
            e[9:12] = pin.log3(RR[k] @ MR.rotation.T)
            e[12:15] = TC[k] - c
            e[15:18] = pin.log3(RO[k] @ MO.rotation.T)
            e2 = float(e @ e)
            if e2 < tol * tol or it >= limit:
                break
            it += 1
            J[0:6] = pin.getFrameJacobian(model, data, fl, LWA)[:, act]
            J[6:12] = pin.getFrameJacobian(model, data, fr, LWA)[:, act]
            J[12:15] = pin.jacobianCenterOfMass(model, data, q, False)[:, act]
            J[15:18] = pin.getFrameJacobian(model, data, froot, LWA)[3:, act]
            JtW = J.T * w
            H = JtW @ J + (damping + e2) * np.eye(len(act))
            step = np.linalg.solve(H, JtW @ e)
            vfull = np.zeros(nv)
            vfull[act] = step
            if e2 > 1e-4:
                norm = float(np.linalg.norm(vfull))
                if norm > _MAX_STEP:
                    vfull *= _MAX_STEP / norm
            q = pin.integrate(model, q, vfull)
            q[legq] = np.clip(q[legq], lo, hi)
        iters[k] = it
        qr = prep.to_reduced(q)
        Q[k] = qr
        b = base[k]
        # errors in the (base, swing) order solve_ik records
        eb, es = (e[0:6], e[6:12]) if b == 0 else (e[6:12], e[0:6])
        E_all[k] = np.concatenate([eb, es, e[12:18]])
        P_all[k, 0], P_all[k, 1] = ML.translation, MR.translation
        C_all[k] = c
        if e2 >= tol * tol:
            _check_frame(robot, prep, targets, k, qr, E_all[k])
    return _finish(robot, prep, targets, "generic", Q, E_all, P_all, C_all, base, iters, time_scaling,
                   velocity_margin, tol)
