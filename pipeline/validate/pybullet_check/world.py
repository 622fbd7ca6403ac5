"""The PyBullet world of the dynamic checks (see :mod:`pipeline.validate.pybullet_check`, "Time" and "Contact"): a
DIRECT-mode client with gravity, a plane at z = 0 and the robot's simulation copy (:mod:`.urdf`), standing in a
given configuration; also used by the online controller's world (:mod:`pipeline.control.sim`).

Frames: world x forward, y left, z up, floor z = 0; the robot's root frame as Pinocchio's free flyer.
"""
from __future__ import annotations

import math
import tempfile
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from pipeline.validate.pybullet_check.urdf import SIDES, _write_sim_urdf


@dataclass
class SimWorld:
    """A PyBullet DIRECT world with the plane and the robot's simulation copy (module docstring).

    ``joints``/``effort``: movable joint name → PyBullet joint index / URDF effort limit; ``links``: link name →
    PyBullet link index; ``foot_side``: the link index of every link of a foot (the sole link and the links welded
    to it) → 0 left, 1 right; ``base_inertial``: the base's inertial frame in the base link frame (PyBullet places
    the base by it); ``root_local``: the robot's root frame in the base link frame; ``mass_kg``: PyBullet's total.
    """

    p: Any
    cid: int
    plane: int
    body: int
    tiny_links: list
    sphere_links: list
    joints: dict
    effort: dict
    links: dict
    foot_side: dict
    base_inertial: pin.SE3
    root_local: pin.SE3
    mass_kg: float
    _inertial_inv: pin.SE3 | None = None      # base_inertial.inverse(), computed once

    def root_pose(self) -> pin.SE3:
        pos, orn = self.p.getBasePositionAndOrientation(self.body, physicsClientId=self.cid)
        if self._inertial_inv is None:
            self._inertial_inv = self.base_inertial.inverse()
        return _se3(pos, orn) * self._inertial_inv * self.root_local

    def place(self, M_root: pin.SE3) -> None:
        """Put the robot's root frame at ``M_root`` (world)."""
        Mc = M_root * self.root_local.inverse() * self.base_inertial
        self.p.resetBasePositionAndOrientation(self.body, Mc.translation.tolist(),
                                               pin.Quaternion(Mc.rotation).coeffs().tolist(), physicsClientId=self.cid)


@contextmanager
def sim_world(robot, q0, *, dt: float = 1e-3, substeps: int = 1, solver_iterations: int = 100,
              box_soles: bool = True, sole_size: tuple[float, float] | None = None):
    """Open a :class:`SimWorld` with the robot standing in configuration ``q0`` (Pinocchio, free flyer first):
    gravity 9.81, fixed step ``dt`` [s] with ``substeps``, ``solver_iterations``, deterministic pairs; the
    simulation URDF (:func:`write_sim_urdf`) in a temporary folder, loaded with ``URDF_USE_INERTIA_FROM_FILE``.
    Disconnects and removes the folder on exit."""
    import pybullet as p
    import pybullet_data

    tmp = tempfile.TemporaryDirectory(prefix="pybullet_check_")
    cid = p.connect(p.DIRECT)
    try:
        p.resetSimulation(physicsClientId=cid)
        p.setGravity(0, 0, -9.81, physicsClientId=cid)
        p.setPhysicsEngineParameter(fixedTimeStep=dt, numSubSteps=int(substeps),
                                    numSolverIterations=int(solver_iterations), deterministicOverlappingPairs=1,
                                    physicsClientId=cid)
        p.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=cid)
        plane = p.loadURDF("plane.urdf", physicsClientId=cid)
        sim_urdf, tiny, feet, sphere = _write_sim_urdf(robot, Path(tmp.name), box_soles=box_soles,
                                                       sole_size=sole_size)
        M0 = pin.XYZQUATToSE3(np.asarray(q0, dtype=float)[:7])
        body = p.loadURDF(str(sim_urdf), M0.translation.tolist(), pin.Quaternion(M0.rotation).coeffs().tolist(),
                          flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=cid)
        joints, effort, links = {}, {}, {}
        for j in range(p.getNumJoints(body, physicsClientId=cid)):
            info = p.getJointInfo(body, j, physicsClientId=cid)
            links[info[12].decode()] = j
            if info[2] in (p.JOINT_REVOLUTE, p.JOINT_PRISMATIC):
                joints[info[1].decode()] = j
                name = info[1].decode()
                # the robot's effort (its config's [effort] table may replace the URDF's)
                m = robot.model
                effort[name] = (float(m.effortLimit[m.joints[m.getJointId(name)].idx_v]) if m.existJointName(name)
                                else float(info[10]))
        foot_side = {links[n]: i for i, s in enumerate(SIDES) for n in sorted(feet[s]) if n in links}
        dyn = p.getDynamicsInfo(body, -1, physicsClientId=cid)
        mass = sum(p.getDynamicsInfo(body, j, physicsClientId=cid)[0] for j in range(-1, p.getNumJoints(body, physicsClientId=cid)))
        world = SimWorld(p=p, cid=cid, plane=plane, body=body, tiny_links=tiny, sphere_links=sphere,
                         joints=joints, effort=effort,
                         links=links, foot_side=foot_side, base_inertial=_se3(dyn[3], dyn[4]),
                         root_local=robot.model.frames[robot.root_frame_id].placement, mass_kg=float(mass))
        world.place(M0)
        model = robot.model
        for j in range(2, model.njoints):
            if model.joints[j].nq == 1 and model.names[j] in joints:
                p.resetJointState(body, joints[model.names[j]], float(q0[model.joints[j].idx_q]), 0.0,
                                  physicsClientId=cid)
        yield world
    finally:
        p.disconnect(physicsClientId=cid)
        tmp.cleanup()



def _se3(pos, orn) -> pin.SE3:
    """The SE3 of a PyBullet position and quaternion (x, y, z, w): rotation ``Quaternion.toRotationMatrix()``,
    unnormalised, as ``pin.XYZQUATToSE3`` builds it in one call."""
    return pin.XYZQUATToSE3((*pos, *orn))


def _yaw(R: np.ndarray) -> float:
    return math.atan2(R[1, 0], R[0, 0])



def patch_radius(length: float, width: float, n: int = 101) -> float:
    """Mean distance [m] from the centre of a uniformly loaded ``length × width`` rectangle: the lever arm of its
    torsional friction (M = μ F · this), given to PyBullet as the feet's ``spinningFriction`` / μ. PyBullet's box
    contact is a few points whose lateral friction alone let the stance foot yaw (about 20° on the default
    robot); a real sole is a loaded patch."""
    x = (np.arange(n) + 0.5) / n - 0.5
    X, Y = np.meshgrid(length * x, width * x)
    return float(np.mean(np.hypot(X, Y)))

