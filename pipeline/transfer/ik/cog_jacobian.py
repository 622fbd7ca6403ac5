""":func:`solve_ik`: whole-body IK by the CoG-Jacobian with embedded motion (thesis ch. 6.3, eqs. 6.6-6.31).

The frames, units, tasks and errors are those of :mod:`pipeline.transfer.ik`.

The CoG-Jacobian with embedded motion (thesis eqs. 6.6-6.31, Choi et al. 2007) — how the equations map to code
----------------------------------------------------------------------------------------------------------
Limbs: 1 = the base limb (the stance leg; in double support the leg that was the base before — the other foot is
then *held*, i.e. its desired motion is its fixed pose), 2 = the other leg, 3 = the upper body, which is locked
(no active joint, so its J_c3 = 0 and it moves with the body centre). The body centre ``o`` is the root joint.
For a limb j, ``J_j`` (6×6) is the thesis' ``Y_o ᵒJ_j``: the columns of the limb's joints in Pinocchio's
``LOCAL_WORLD_ALIGNED`` frame Jacobian of its sole (world axes, linear part at the sole point); ``J_cj`` (3×6) the
limb's columns of ``pin.jacobianCenterOfMass`` (world axes), i.e. eq. 6.8 ``R_o Σ_k μ_j,k ∂ᵒc_j,k/∂q_j`` with the
mass influence coefficients of eq. 6.9 (eqs. 6.6, 6.10: ``data.com[0]``). Velocities are world-frame twists
``ẏ = (l̇, ω)``; ``[a×]`` is eq. 6.14 (``pin.skew``).

- eq. 6.16/6.17: ``ẏ_j = Y_j⁻¹ ẏ_o + J_j q̇_j`` with ``Y_j⁻¹ = [[I, -[r_j×]], [0, I]]``, ``r_j = l_j - l_o``.
  Hence ``Y_j = [[I, +[r_j×]], [0, I]]``, which is the form eq. 6.23 uses. (Eq. 6.19 prints ``-[r_j×]`` under
  the name ``Y_j`` and eq. 6.22 follows it; the derivation of 6.16-6.17 fixes the sign used here.)
- eq. 6.22: ``Y_21 = Y_2⁻¹ Y_1 = [[I, [(l_1 - l_2)×]], [0, I]]`` (the twist at sole 1 moved to sole 2).
- eq. 6.23: ``ẏ_o = Y_1 (ẏ_1 - J_1 q̇_1)``; the root velocity is then ``v[0:6] = (R_oᵀ l̇_o, R_oᵀ ω_o)``.
- eq. 6.21 / 6.31: ``q̇_2 = J_2⁺ (ẏ_2 - Y_21 ẏ_1) + J_2⁺ Y_21 J_1 q̇_1``.
- eq. 6.25, 6.28: ``J_fsem = -J_v1 + [l_c1×] J_ω1 + J_c1 + J_c2 J_2⁺ Y_21 J_1``, ``l_c1 = c - l_1``.
- eq. 6.27 / 6.30: ``ċ_fsem,d = ċ_d - (l̇_1 + ω_1 × l_c1) - J_c2 J_2⁺ (ẏ_2,d - Y_21 ẏ_1,d)``. The thesis sets
  ``ẏ_1 = 0`` (the base foot is fixed); the terms in ``ẏ_1`` are kept so that a drift of the base foot is corrected
  in closed loop (below).
- eq. 6.29: ``q̇_1,d = [J_fsem; -J_ω1]⁺ [ċ_fsem,d; ω_o,d - ω_1,d]`` (the body-orientation row from
  ``ω_o = ω_1 - J_ω1 q̇_1``, eq. 6.23).

All of it is linear in the desired motions ``e = [ẏ_1, ẏ_2, ċ, ω_o]`` (18 numbers), so :func:`_embedded_gain`
evaluates the chain above once for the 18 unit motions and returns the 18 × 18 gain ``K`` with ``v = K e``.

Closed loop and damping. The velocity-level relations are used as a Newton iteration on positions: per frame the
"desired velocities" are the task errors (position error; ``log3(R_d Rᵀ)`` for an orientation, the world-frame
rotation vector that takes the current frame to the target), ``v = K e`` is applied with ``pin.integrate`` and
the errors recomputed from the kinematics, until their norm is below ``tol`` (default 1e-5, m and rad). This
removes the drift that integrating eq. 6.29 open loop accumulates. Every pseudo-inverse is a damped
(singularity-robust) one, ``A⁺ = Aᵀ (A Aᵀ + λ² I)⁻¹`` with ``λ² = damping + ‖e‖²`` (Levenberg-Marquardt style,
Sugihara 2011: tiny at convergence, large when a target is far or out of reach). Each frame starts from the
previous solution extrapolated by its last increment. By default (``reuse=True``) ``K`` is kept from iteration
to iteration and frame to frame — a chord-Newton iteration — and recomputed at the current configuration when
the base limb changes or a step shrinks the error by less than a factor 10; ``reuse=False`` recomputes it at
every iteration. Leg joints are clipped to their URDF limits after every step.

Time scaling (thesis ch. 4.4.2) follows the solution: :mod:`pipeline.transfer.ik.time_scaling`.
"""
from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
from numpy._core.umath import clip as _clip   # np.clip's own ufunc, without its argument checks (~4 µs a call)
from scipy.linalg.lapack import dposv

from pipeline.transfer.ik.model import _MAX_STEP, LWA, _base_limb, _initial_guess, _prepared, _rz
from pipeline.transfer.ik.result import IKResult, _check_frame, _finish
from pipeline.transfer.ik.targets import IKTargets
from pipeline.transfer.robot import Robot

_CHORD_RATE = 0.1       # solve_ik(reuse=True) recomputes its gain when a step shrinks the error by less than this


class _GainWork:
    """Preallocated work arrays of :func:`_embedded_gain` (their constant blocks written once)."""

    def __init__(self):
        self.Y21 = np.eye(6)                    # eq. 6.22, skew block written per call
        self.B = np.zeros((6, 24))              # [Y_21 J_1 | ∂(ẏ_2 - Y_21 ẏ_1)/∂e]
        self.B[:, 12:18] = np.eye(6)
        self.G = np.zeros((3, 6))               # [-I | [l_c1×]]: base-foot twist → rigid CoM velocity (6.25)
        self.G[:, :3] = -np.eye(3)
        self.M = np.zeros((6, 6))               # [J_fsem; -J_ω1] (eq. 6.29)
        self.R = np.zeros((6, 18))              # ∂[ċ_fsem,d; ω_o,d - ω_1,d]/∂e
        self.R[3:, 15:18] = np.eye(3)
        self.R[3:, 3:6] = -np.eye(3)
        self.I3 = np.eye(3)
        self.I6 = np.eye(6)


def _embedded_gain(J1, J2, Jc, cb, cs, pb, ps, c, po, Ro, lam2, K, w: _GainWork) -> None:
    """The CoG-Jacobian with embedded motion as a linear map, written into ``K`` (18 × 18): ``v = K e``.

    ``e`` stacks the desired motions (here: task errors) ``[ẏ_1 (6), ẏ_2 (6), ċ (3), ω_o (3)]`` of the base
    foot, the other foot, the CoG and the body centre, world frame; ``v`` is the reduced model's velocity.
    ``J1``, ``J2``: the limbs' 6 × 6 Jacobians (columns ``cb``, ``cs`` of the soles' LOCAL_WORLD_ALIGNED frame
    Jacobians); ``Jc``: the 3 × 18 CoM Jacobian; ``pb``, ``ps``, ``c``, ``po``: base sole, other sole, CoM and
    root positions; ``Ro`` the root rotation; ``lam2`` the damping λ² of both pseudo-inverses. Each block is the
    thesis equation named in the comment, applied to all 18 unit desired motions at once.
    """
    Y21, B, G, M, R = w.Y21, w.B, w.G, w.M, w.R
    Jw1 = J1[3:]
    # eq. 6.22: Y_21; B = [Y_21 J_1 | S_2 - Y_21 S_1] (S_j picks ẏ_j out of e)
    Y21[:3, 3:] = pin.skew(pb - ps)
    np.matmul(Y21, J1, out=B[:, 0:6])
    np.negative(Y21, out=B[:, 6:12])
    # eqs. 6.21/6.31: W = J_2⁺ B = [P | Pe], damped J_2⁺ = J_2ᵀ (J_2 J_2ᵀ + λ² I)⁻¹
    A = J2 @ J2.T
    A.flat[::7] += lam2
    W = J2.T @ dposv(A, B)[1]
    P, Pe = W[:, :6], W[:, 6:]
    # eq. 6.28: J_fsem = -J_v1 + [l_c1×] J_ω1 + J_c1 + J_c2 J_2⁺ Y_21 J_1, l_c1 = c - l_1; row block -J_ω1 (6.29)
    G[:, 3:] = pin.skew(c - pb)
    Jc2 = Jc[:, cs]
    M[:3] = Jc[:, cb] + G @ J1 + Jc2 @ P
    np.negative(Jw1, out=M[3:])
    # eqs. 6.27/6.30: ċ_fsem,d = ċ_d - (l̇_1 + ω_1 × l_c1) - J_c2 J_2⁺ (ẏ_2,d - Y_21 ẏ_1,d); orientation ω_o - ω_1
    np.negative(Jc2 @ Pe, out=R[:3])
    R[:3, 0:6] += G
    R[:3, 12:15] += w.I3
    # eq. 6.29: q̇_1 = [J_fsem; -J_ω1]⁺ [ċ_fsem,d; ω_o,d - ω_1,d] (damped)
    A = M @ M.T
    A.flat[::7] += lam2
    D1 = M.T @ dposv(A, R)[1]
    # eq. 6.31: q̇_2 = J_2⁺ (ẏ_2 - Y_21 ẏ_1) + J_2⁺ Y_21 J_1 q̇_1
    K[cs] = Pe + P @ D1
    K[cb] = D1
    # eq. 6.23: ẏ_o = Y_1 (ẏ_1 - J_1 q̇_1), Y_1 = [[I, [r_1×]], [0, I]]; in the root frame: v[0:6] = R_oᵀ ẏ_o
    U = J1 @ D1
    np.negative(U, out=U)
    U[:, 0:6] += w.I6
    RoT = Ro.T
    K[3:6] = RoT @ U[3:]
    K[0:3] = RoT @ (U[:3] + pin.skew(pb - po) @ U[3:])


def solve_ik(robot: Robot, targets: IKTargets, *, damping: float = 1e-6, tol: float = 1e-5, max_iter: int = 20,
             max_iter_first: int = 100, reuse: bool = True, time_scaling: bool = True,
             velocity_margin: float = 0.0) -> IKResult:
    """Joint trajectories for a walking plan by the CoG-Jacobian with embedded motion (module docstring).

    Parameters
    ----------
    robot
        From :func:`pipeline.transfer.robot.load_robot`.
    targets
        The plan (:class:`IKTargets`), world frame.
    damping
        Base damping λ₀² of the singularity-robust pseudo-inverses (λ² = λ₀² + ‖e‖²).
    tol
        A frame has converged when the norm of its 18 task errors (m and rad) is below this.
    max_iter, max_iter_first
        Newton iterations allowed per frame, and for the first frame (which starts from q_nominal).
    reuse
        Keep the gain of eqs. 6.21-6.31 from one iteration (and frame) to the next while it still contracts the
        error fast (by 1/:data:`_CHORD_RATE` per step) and the base limb is unchanged: a chord-Newton iteration,
        about twice as fast; ``False`` recomputes it at every iteration (plain Newton). Both converge to the
        same configurations, checked against the true kinematics at every iteration.
    time_scaling
        Slow the trajectory in time where a URDF joint velocity limit would be exceeded (ch. 4.4.2).
    velocity_margin
        Keep joint speeds below ``(1 - velocity_margin)`` × the URDF limit when scaling.

    Raises
    ------
    UnreachableError
        A frame whose foot target is beyond its leg's reach (one-line message with the frame and distances).
    IKError
        A frame that does not converge for another reason (message names the task errors and any joint at a
        position limit).
    """
    prep = _prepared(robot)
    m, d = prep.model, prep.data
    n = targets.n
    base = _base_limb(targets.support)
    feet_p = np.stack([targets.left_foot, targets.right_foot], axis=1)            # [N, 2, 3]
    feet_R = np.stack([_rz(targets.left_yaw), _rz(targets.right_yaw)], axis=1)  # [N, 2, 3, 3]
    ar = np.arange(n)
    TPb, TPs = feet_p[ar, base], feet_p[ar, 1 - base]
    TRb, TRs = feet_R[ar, base], feet_R[ar, 1 - base]
    TC = np.column_stack([targets.cog_xy, targets.cog_z])
    TRo = _rz(targets.trunk_yaw()) @ prep.R0

    Q = np.empty((n, m.nq))
    E_all = np.empty((n, 18))
    P_all = np.empty((n, 2, 3))
    C_all = np.empty((n, 3))
    iters = np.zeros(n, dtype=int)

    # bound names and preallocated work arrays: the loop below creates as few Python objects as it can
    jcom, getJ, updF, integrate, difference, log3 = (pin.jacobianCenterOfMass, pin.getFrameJacobian,
                                                     pin.updateFramePlacement, pin.integrate, pin.difference,
                                                     pin.log3)
    oMi = d.oMi
    lo, hi = prep.lo, prep.hi
    tol2 = tol * tol
    slow2 = _CHORD_RATE ** 2
    E = np.zeros(18)
    # views of E's blocks, written in place (a slice assignment from a temporary costs twice as much)
    E_pb, E_rb, E_ps, E_rs, E_c, E_ro = E[0:3], E[3:6], E[6:9], E[9:12], E[12:15], E[15:18]
    subtract = np.subtract
    K = np.zeros((m.nv, 18))
    work = _GainWork()
    frames, cols = prep.sole, prep.cols

    q = _initial_guess(prep, targets)
    q_prev = None
    k_base = -1      # base limb K was computed for (-1: no K yet)
    for k in range(n):
        b = int(base[k])
        fb, fs = frames[b], frames[1 - b]
        cb, cs = cols[b], cols[1 - b]
        pbd, psd, Rbd, Rsd, cd, Rod = TPb[k], TPs[k], TRb[k], TRs[k], TC[k], TRo[k]
        if q_prev is not None:  # warm start: previous solution + its last increment
            q_new = integrate(m, q, difference(m, q_prev, q))
            q_prev, q = q, q_new
        limit = max_iter_first if k == 0 else max_iter
        it = 0
        e2_last = math.inf
        while True:
            # --- kinematics at q: FK, joint Jacobians, CoM and its Jacobian (eqs. 6.6-6.10), sole placements
            jcom(m, d, q, False)
            Mb, Ms, Mo = updF(m, d, fb), updF(m, d, fs), oMi[1]
            pb, ps, c = Mb.translation, Ms.translation, d.com[0]
            # --- task errors = desired motions ẏ_1,d, ẏ_2,d, ċ_d, ω_o,d of this Newton step
            subtract(pbd, pb, out=E_pb)
            E_rb[:] = log3(Rbd @ Mb.rotation.T)
            subtract(psd, ps, out=E_ps)
            E_rs[:] = log3(Rsd @ Ms.rotation.T)
            subtract(cd, c, out=E_c)
            E_ro[:] = log3(Rod @ Mo.rotation.T)
            e2 = E @ E
            if e2 < tol2 or it >= limit:
                break
            if not reuse or k_base != b or e2 > slow2 * e2_last:
                # (re)compute the gain of eqs. 6.21-6.31 at q: new support, or the last step contracted too little
                _embedded_gain(getJ(m, d, fb, LWA)[:, cb], getJ(m, d, fs, LWA)[:, cs], d.Jcom, cb, cs, pb, ps,
                               c, Mo.translation, Mo.rotation, damping + e2, K, work)
                k_base = b
            dv = K @ E
            if e2 > 1e-4:  # far from the solution (first frame, unreachable target): limit the step
                norm = math.sqrt(dv @ dv)
                if norm > _MAX_STEP:
                    dv *= _MAX_STEP / norm
            q = integrate(m, q, dv)
            legs = q[7:]
            _clip(legs, lo, hi, out=legs)
            e2_last = e2
            it += 1
        if q_prev is None:
            q_prev = q
        iters[k] = it
        Q[k] = q
        E_all[k] = E
        P_all[k, b] = pb
        P_all[k, 1 - b] = ps
        C_all[k] = c
        if e2 >= tol2:
            _check_frame(robot, prep, targets, k, q, E)
    return _finish(robot, prep, targets, "cog-jacobian", Q, E_all, P_all, C_all, base, iters, time_scaling,
                   velocity_margin, tol)
