"""Leg inverse kinematics for the online controller (thesis ch. 7.2.2: "the outputs of the DMP are converted,
through an inverse kinematics algorithm, to the desired joint trajectories").

Targets are the two sole placements in the pelvis' heading frame (:mod:`pipeline.transfer.robot`: the root frame
turned by the fixed ``Robot.heading_rotation``, x forward, y left, z up, whatever the URDF's root axes; the root
frame itself when it faces forward): position [m] and yaw [rad] about its z axis, the sole flat in it (the trunk
is upright in the demonstration). The solve places the heading frame at the world origin, so the returned
configuration's root has the orientation ``heading_rotation`` (the robot faces world +x, as in ``q_nominal``). Each leg's 6 joints are solved by damped Newton steps on Pinocchio's frame Jacobian, warm
started from the previous solution (targets move a few millimetres per control step, so 2-4 iterations reach
1e-6 m); joint limits are enforced by clipping. The locked joints keep their values.
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from pipeline.transfer.robot import Robot

SIDES = ("left", "right")


class LegIK:
    """Feet in the heading frame → joint configuration (heading frame at the origin of the returned ``q``)."""

    def __init__(self, robot: Robot, *, damping: float = 1e-8, tol: float = 1e-6, max_iter: int = 8):
        self.robot = robot
        self.model = robot.model
        self.data = robot.model.createData()
        self.damping, self.tol, self.max_iter = float(damping), float(tol), int(max_iter)
        q = robot.q_nominal.copy()
        # free flyer such that the heading frame is the identity: world coordinates are heading coordinates (the
        # root frame at the rotation heading_rotation; at the identity when the root faces forward)
        M_ff = robot.model.frames[robot.root_frame_id].placement.inverse()
        if not robot.heading_aligned:
            M_ff = pin.SE3(robot.heading_rotation, np.zeros(3)) * M_ff
        q[:7] = pin.SE3ToXYZQUAT(M_ff)
        self.q = q
        self.lo = robot.model.lowerPositionLimit
        self.hi = robot.model.upperPositionLimit
        self.worst_error_m = 0.0

    def solve(self, targets: dict) -> np.ndarray:
        """``targets``: {side: (position (3,) [m], yaw [rad])} in the heading frame; returns the configuration (a
        copy) with the heading frame at the origin. The largest residual position error seen so far is kept in :attr:`worst_error_m`."""
        model, data, q = self.model, self.data, self.q
        goals = {s: pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.0, float(yaw)), np.asarray(p, float))
                 for s, (p, yaw) in targets.items()}
        for _ in range(self.max_iter):
            pin.forwardKinematics(model, data, q)
            pin.updateFramePlacements(model, data)
            worst = 0.0
            errs = {}
            for s, M in goals.items():
                fid = self.robot.sole_frame_ids[s]
                e = pin.log6(data.oMf[fid].actInv(M)).vector
                errs[s] = e
                worst = max(worst, float(np.abs(e).max()))
            if worst < self.tol:
                break
            pin.computeJointJacobians(model, data, q)
            for s, e in errs.items():
                fid = self.robot.sole_frame_ids[s]
                vi = self.robot.leg_v_idx[s]
                J = pin.getFrameJacobian(model, data, fid, pin.LOCAL)[:, vi]
                dq = np.linalg.solve(J.T @ J + self.damping * np.eye(6), J.T @ e)
                qi = self.robot.leg_q_idx[s]
                q[qi] = np.clip(q[qi] + dq, self.lo[qi], self.hi[qi])
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        for s, M in goals.items():
            err = float(np.linalg.norm(data.oMf[self.robot.sole_frame_ids[s]].translation - M.translation))
            self.worst_error_m = max(self.worst_error_m, err)
        return q.copy()

    def root_to_floor(self, q: np.ndarray, on_floor: tuple = SIDES) -> np.ndarray:
        """``q`` with the free flyer moved so that the mean of the ``on_floor`` soles is at z = 0 (x, y 0)."""
        pin.forwardKinematics(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        c = np.mean([self.data.oMf[self.robot.sole_frame_ids[s]].translation for s in on_floor], axis=0)
        out = q.copy()
        out[:3] = q[:3] - c
        return out
