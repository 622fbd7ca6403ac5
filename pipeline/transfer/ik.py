"""Whole-body inverse kinematics with the CoG-Jacobian of embedded motion (DESIGN §6, thesis ch. 6.3, 4.4.2).

Given a walking plan — where each sole is, which feet are on the floor, where the CoG must be (from the LIPM of
ch. 6.2, :func:`pipeline.transfer.lipm.cog_from_cop`) — :func:`solve_ik` finds, frame by frame, the robot
configurations that realise it: the stance foot stays put, the swing foot follows its planned pose, the CoG
follows its trajectory, the trunk stays upright and every locked joint stays at its value. :func:`generic_ik`
solves the same targets with a plain floating-base weighted least-squares IK, as an independent cross-check and
as the benchmark's baseline.

Frames and units
----------------
World frame of DESIGN §3: x forward, y left, z up, floor z = 0; lengths [m], angles [rad], time [s].
Pinocchio conventions (see :mod:`pipeline.transfer.robot`): ``q`` has the free-flyer first (position, then the
unit quaternion x, y, z, w), ``v`` its spatial velocity in the root joint's *local* frame first.

Tasks (the 18 equations per frame, for the 18 active degrees of freedom: free-flyer + 12 leg joints)
--------------------------------------------------------------------------------------------------
- each sole frame (``Robot.sole_frame_ids``): position = the target sole centre, orientation = ``Rz(yaw)``
  (sole flat: roll = pitch = 0, x axis along the heading);
- whole-body CoM: ``(cog_xy, cog_z)`` — the CoG is a 3-D task as in eqs. 6.26-6.29; ``cog_z`` is the CoG height
  of the LIPM plan (``CoGTrajectory.height``), *not* the pelvis height;
- root joint (pelvis) orientation = ``Rz(ψ) R0`` with ``R0`` its orientation in ``Robot.q_nominal`` (upright, a
  pure yaw) and ``ψ`` the circular mean of the two foot yaws ("trunk upright, yaw follows the feet");
- every joint that is not a leg joint is locked at its ``q_nominal`` value: the model is reduced around them
  (``pin.buildReducedModel``), which keeps the whole-body mass and CoM (the locked bodies' inertias are merged
  into their parents).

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

Time scaling (thesis ch. 4.4.2)
-------------------------------
After solving, the leg joint speeds are the frame-to-frame differences ``|q_k+1 - q_k| / Δt``. If one exceeds the
URDF's ``velocityLimit`` (times ``1 - velocity_margin``), the whole trajectory is slowed *uniformly*: time is
stretched by the constant factor ``s`` that brings the largest ratio to 1 (the thesis' "scaled in time by an
appropriate constant", which keeps the path and slows every joint alike). :attr:`IKResult.time_scale` is ``s``
and :attr:`IKResult.notes` says so. Note: the slowed CoG no longer satisfies the LIPM at the new timing (the ZMP
moves toward the CoG as the accelerations drop by ``s²``); a caller that needs dynamic consistency re-plans
the CoG with the stretched timing.

Errors
------
:class:`UnreachableError` (a :class:`PipelineError`) when a frame cannot be solved because a foot target lies
beyond the leg's reach, e.g. ``frame 85 (t = 0.85 s): right foot out of reach: its ankle would be 0.667 m from
the hip, beyond the leg's reach 0.656 m`` (the ankle — the origin of the leg's last joint, fixed in the foot —
at the target sole pose, measured from the hip-pitch joint where the solver gave up; the reach is that distance
with the leg straight); :class:`IKError` for malformed targets or any other frame that does not converge within
:data:`FAIL_POS_M` / :data:`FAIL_ROT_RAD` (the message names the task errors and any joint at a position limit).
Frames that stop short of ``tol`` but within those thresholds are accepted (their errors are in the result).
"""
from __future__ import annotations

import math
import weakref
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
from scipy.linalg.lapack import dposv

from pipeline.errors import PipelineError
from pipeline.transfer.robot import SIDES, Robot

__all__ = ["IKError", "UnreachableError", "IKTargets", "IKResult", "solve_ik", "generic_ik", "example_walk"]

SUPPORTS = ("left", "right", "double")
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
FAIL_POS_M = 1e-3       # a frame whose position errors stay above this [m] after max_iter is a failure
FAIL_ROT_RAD = math.radians(0.5)  # ... or whose orientation errors stay above this [rad]
STANCE_TOL_M = 1e-4     # largest frame-to-frame motion [m] of a foot target while that foot is on the floor
_CHORD_RATE = 0.1       # solve_ik(reuse=True) recomputes its gain when a step shrinks the error by less than this
_MAX_STEP = 0.3         # largest step (norm of v·1 s) of one Newton iteration while far from the solution


class IKError(PipelineError):
    """The IK targets are malformed, or a frame of the plan cannot be solved.

    ``frame`` (index) and ``joints`` (the leg joints at a position limit there: name, value [rad], "lower" or
    "upper") say where and what bound it, for a caller that adapts the plan (:mod:`pipeline.transfer.fit`)."""

    def __init__(self, problem: str, *, frame: int | None = None, joints: list | None = None):
        super().__init__(None, problem)
        self.frame = frame
        self.joints = list(joints or [])


class UnreachableError(IKError):
    """A foot target is beyond the reach of its leg."""


# ------------------------------------------------------------------------------------------------ targets
@dataclass
class IKTargets:
    """What the robot must do, in the world frame, sampled at a uniform step Δt.

    Attributes
    ----------
    t
        Sample times [s], ``[N]``, uniform.
    left_foot, right_foot
        Sole centre positions [m], ``[N, 3]`` (z = 0 on the floor).
    left_yaw, right_yaw
        Sole headings [rad], ``[N]``: the soles are flat (roll = pitch = 0), their x axis at this yaw.
    cog_xy
        CoG (x, y) [m], ``[N, 2]``, from the LIPM plan.
    cog_z
        CoG height [m], ``[N]`` (the LIPM's ``z_COM``; a constant plan uses the nominal CoM height).
    support
        ``[N]`` strings ``"left"``, ``"right"`` (the foot on the floor in single support) or ``"double"``. A foot
        on the floor must have a constant target during its contact; this is where it is held.
    """

    t: np.ndarray
    left_foot: np.ndarray
    right_foot: np.ndarray
    left_yaw: np.ndarray
    right_yaw: np.ndarray
    cog_xy: np.ndarray
    cog_z: np.ndarray
    support: np.ndarray

    def __post_init__(self):
        self.t = np.asarray(self.t, dtype=float)
        n = self.t.size
        if self.t.ndim != 1 or n < 2:
            raise IKError(f"IK targets: t must be a 1-D array of at least 2 times [s], got shape {self.t.shape}")
        shapes = {"left_foot": (n, 3), "right_foot": (n, 3), "left_yaw": (n,), "right_yaw": (n,),
                  "cog_xy": (n, 2), "cog_z": (n,)}
        for name, shape in shapes.items():
            a = np.asarray(getattr(self, name), dtype=float)
            if a.shape != shape:
                raise IKError(f"IK targets: {name} must have shape {shape} to match t, got {a.shape}")
            if not np.all(np.isfinite(a)):
                k = int(np.argwhere(~np.isfinite(a.reshape(n, -1)))[0, 0])
                raise IKError(f"IK targets: {name} is not finite at frame {k}")
            setattr(self, name, a)
        if not np.all(np.isfinite(self.t)):
            raise IKError("IK targets: t is not finite")
        dt = (self.t[-1] - self.t[0]) / (n - 1)
        if not dt > 0 or np.max(np.abs(np.diff(self.t) - dt)) > 1e-6 * dt:
            raise IKError("IK targets: t must be increasing with a uniform step")
        sup = np.asarray(self.support).astype(str)
        if sup.shape != (n,):
            raise IKError(f"IK targets: support must have shape ({n},) to match t, got {sup.shape}")
        bad = ~np.isin(sup, SUPPORTS)
        if bad.any():
            k = int(np.argmax(bad))
            raise IKError(f"IK targets: support at frame {k} is {str(sup[k])!r}, not one of {', '.join(SUPPORTS)}")
        self.support = sup
        on = self.on_floor()
        for s, (side, feet) in enumerate((("left", self.left_foot), ("right", self.right_foot))):
            still = on[1:, s] & on[:-1, s]          # consecutive frames of one contact
            step = np.linalg.norm(np.diff(feet, axis=0), axis=1)
            bad = still & (step > STANCE_TOL_M)
            if bad.any():
                k = int(np.argmax(bad)) + 1
                raise IKError(f"IK targets: the {side} foot target moves {1e3 * step[k - 1]:.2f} mm at frame {k} "
                              f"while that foot is on the floor (support {str(sup[k])!r}); a foot on the floor is held")

    @property
    def n(self) -> int:
        """Number of frames."""
        return self.t.size

    @property
    def dt(self) -> float:
        """Sample step Δt [s]."""
        return float((self.t[-1] - self.t[0]) / (self.t.size - 1))

    def trunk_yaw(self) -> np.ndarray:
        """Target root yaw ψ [rad], ``[N]``: the circular mean of the two foot yaws."""
        return np.arctan2(np.sin(self.left_yaw) + np.sin(self.right_yaw),
                          np.cos(self.left_yaw) + np.cos(self.right_yaw))

    def on_floor(self) -> np.ndarray:
        """``[N, 2]`` bool: whether the left (column 0) and right (column 1) foot is on the floor."""
        return np.column_stack([self.support != "right", self.support != "left"])


# ------------------------------------------------------------------------------------------------ result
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


# ------------------------------------------------------------------------------------------------ model prep
class _Prepared:
    """The reduced 18-DoF model of a robot and the index maps between it and the full model (cached)."""

    def __init__(self, robot: Robot):
        full = robot.model
        leg_names = robot.leg_joints["left"] + robot.leg_joints["right"]
        lock = [j for j in range(2, full.njoints) if full.names[j] not in leg_names]
        self.model = pin.buildReducedModel(full, lock, robot.q_nominal)
        m = self.model
        self.data = m.createData()
        # the reduced model's joints are the free-flyer then the 12 leg joints (1 DoF each): q[7 + i], v[6 + i]
        self.joint_names = [m.names[j] for j in range(2, m.njoints)]
        self.q_idx_full = np.array([full.joints[full.getJointId(nm)].idx_q for nm in self.joint_names])
        self.v_idx_full = np.array([full.joints[full.getJointId(nm)].idx_v for nm in self.joint_names])
        self.v_idx = np.array([m.joints[m.getJointId(nm)].idx_v for nm in leg_names])  # left leg, right leg
        # per side: columns of the leg in v (a slice when contiguous, as for every shipped robot)
        self.cols = []
        for s in range(2):
            idx = self.v_idx[6 * s:6 * s + 6]
            contiguous = np.array_equal(idx, np.arange(idx[0], idx[0] + 6))
            self.cols.append(slice(int(idx[0]), int(idx[0]) + 6) if contiguous else idx)
        self.sole = [m.getFrameId(full.frames[robot.sole_frame_ids[s]].name) for s in SIDES]
        self.q0 = self.to_reduced(robot.q_nominal)
        self.lo = m.lowerPositionLimit[7:].copy()
        self.hi = m.upperPositionLimit[7:].copy()
        unbounded = self.lo > self.hi
        self.lo[unbounded], self.hi[unbounded] = -np.inf, np.inf
        vl = full.velocityLimit[self.v_idx_full].astype(float)
        self.vel_limit = np.where((vl > 0) & np.isfinite(vl), vl, np.inf)
        # hips (hip-pitch joint origins) and each leg's reach, for the diagnosis of a failed frame
        hp = robot.role_index("hip_pitch")
        self.hip_joint = [m.getJointId(robot.leg_joints[s][hp]) for s in SIDES]
        self.reach, self.ankle_offset = _reach(robot)
        self.R0 = pin.Quaternion(self.q0[3:7]).normalized().matrix()  # nominal root orientation (a pure yaw)

    def to_reduced(self, q_full: np.ndarray) -> np.ndarray:
        return np.concatenate([q_full[:7], q_full[self.q_idx_full]])

    def to_full(self, robot: Robot, Q: np.ndarray) -> np.ndarray:
        out = np.tile(robot.q_nominal, (Q.shape[0], 1))
        out[:, :7] = Q[:, :7]
        out[:, self.q_idx_full] = Q[:, 7:]
        return out


_PREPARED: "weakref.WeakKeyDictionary[Robot, _Prepared]" = weakref.WeakKeyDictionary()


def _prepared(robot: Robot) -> _Prepared:
    """The reduced model of ``robot``, built once per Robot object (a robot's model never changes after loading)."""
    p = _PREPARED.get(robot)
    if p is None:
        p = _PREPARED[robot] = _Prepared(robot)
    return p


def _reach(robot: Robot) -> tuple[dict, dict]:
    """Each leg's reach: ``({side: reach [m]}, {side: ankle offset in the sole frame [m]})``.

    The *ankle* is the origin of the leg's last joint, a point fixed in the foot (its offset from the sole centre
    is read at ``q_nominal``); the reach is its distance from the hip-pitch joint origin with the leg straight
    (every leg joint at 0). A foot target whose ankle point lies farther than that from the hip cannot be
    reached with the sole flat at that pose.
    """
    hp = robot.role_index("hip_pitch")
    offsets = {}
    soles = robot.sole_placements(robot.q_nominal)
    for s in SIDES:
        ankle = robot.data.oMi[robot.model.getJointId(robot.leg_joints[s][-1])]
        offsets[s] = (soles[s].inverse() * ankle).translation.copy()
    q = robot.q_nominal.copy()
    for s in SIDES:
        q[robot.leg_q_idx[s]] = 0.0
    robot.sole_placements(q)
    reach = {}
    for s in SIDES:
        hip = robot.data.oMi[robot.model.getJointId(robot.leg_joints[s][hp])].translation
        ankle = robot.data.oMi[robot.model.getJointId(robot.leg_joints[s][-1])].translation
        reach[s] = float(np.linalg.norm(ankle - hip))
    return reach, offsets


def _rz(yaw: np.ndarray) -> np.ndarray:
    """Rotations about z, ``[N, 3, 3]``."""
    c, s = np.cos(yaw), np.sin(yaw)
    R = np.zeros(yaw.shape + (3, 3))
    R[..., 0, 0], R[..., 0, 1], R[..., 1, 0], R[..., 1, 1], R[..., 2, 2] = c, -s, s, c, 1.0
    return R


def _base_limb(support: np.ndarray) -> np.ndarray:
    """``[N]`` 0 (left) / 1 (right): the stance leg in single support; in double support the previous base (at
    the start, the first single support's stance leg; left when there is none)."""
    n = support.size
    base = np.empty(n, dtype=int)
    ss = np.flatnonzero(support != "double")
    cur = 0 if ss.size == 0 else (0 if support[ss[0]] == "left" else 1)
    for k in range(n):
        if support[k] == "left":
            cur = 0
        elif support[k] == "right":
            cur = 1
        base[k] = cur
    return base


def _initial_guess(prep: _Prepared, tg: IKTargets) -> np.ndarray:
    """q_nominal moved rigidly (yaw + translation) so that its sole midpoint and heading match frame 0."""
    m, d = prep.model, prep.data
    q = prep.q0.copy()
    pin.framesForwardKinematics(m, d, q)
    mid0 = 0.5 * (d.oMf[prep.sole[0]].translation + d.oMf[prep.sole[1]].translation)
    mid1 = 0.5 * (tg.left_foot[0] + tg.right_foot[0])
    psi = float(tg.trunk_yaw()[0])
    Rz = _rz(np.array(psi))
    M = pin.SE3(Rz, mid1 - Rz @ mid0)
    root = M * pin.SE3(pin.Quaternion(q[3:7]).normalized().matrix(), q[:3])
    q[:3] = root.translation
    q[3:7] = pin.Quaternion(root.rotation).coeffs()
    q[2] += tg.cog_z[0] - pin.centerOfMass(m, d, q)[2]
    return q


# ------------------------------------------------------------------------------------------------ solve_ik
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
            E[0:3] = pbd - pb
            E[3:6] = log3(Rbd @ Mb.rotation.T)
            E[6:9] = psd - ps
            E[9:12] = log3(Rsd @ Ms.rotation.T)
            E[12:15] = cd - c
            E[15:18] = log3(Rod @ Mo.rotation.T)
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
            np.clip(legs, lo, hi, out=legs)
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


# ------------------------------------------------------------------------------------------------ generic_ik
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


# ------------------------------------------------------------------------------------------------ shared parts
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
                                   frame=k, joints=[(f"{side} leg", dist, "reach")])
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
    raise IKError(f"{where}: the IK does not reach the plan ({detail}){lim}", frame=k, joints=joints)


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
    if n > 1:
        speed = np.abs(np.diff(legs, axis=0)) / dt  # [N-1, 12] frame-to-frame joint speeds [rad/s]
        ratio = speed / ((1.0 - velocity_margin) * prep.vel_limit)
        kk, jj = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
        vr, joint = float(ratio[kk, jj]), prep.joint_names[jj]
    else:
        vr, joint, kk, jj = 0.0, "", 0, 0
    scale = 1.0
    if time_scaling and vr > 1.0:
        scale = vr * (1.0 + 1e-9)  # the largest ratio becomes 1 - 1e-9, not 1 + rounding
        lim = prep.vel_limit[jj]
        notes.append(f"joint velocity limit: {joint} would reach {speed[kk, jj]:.2f} rad/s (URDF limit "
                     f"{lim:.2f} rad/s) at t = {tg.t[kk]:.2f} s; the trajectory is slowed uniformly in time by a "
                     f"factor {scale:.3f} (thesis ch. 4.4.2) — re-plan the CoG for the new timing if the LIPM "
                     f"must hold exactly")
    elif vr > 1.0:
        notes.append(f"joint velocity limit exceeded: {joint} at {vr:.2f} × its URDF limit (time scaling off)")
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


# ------------------------------------------------------------------------------------------------ a test plan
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
