"""The reduced 18-DoF model the IK solves on (free-flyer + 12 leg joints) and the helpers both solvers share.

Every joint that is not a leg joint is locked at its ``q_nominal`` value (``pin.buildReducedModel``, which keeps
the whole-body mass and CoM). :func:`_prepared` builds the reduced model once per :class:`Robot`.
"""
from __future__ import annotations

import weakref

import numpy as np
import pinocchio as pin

from pipeline.transfer.ik.targets import IKTargets
from pipeline.transfer.robot import SIDES, Robot

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_MAX_STEP = 0.3         # largest step (norm of v·1 s) of one Newton iteration while far from the solution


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
