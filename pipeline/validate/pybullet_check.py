"""Dynamic check of a joint trajectory in PyBullet (DESIGN §8): does the robot walk it, open loop?

:func:`run_check` replays ``q(t)`` (the IK result, Pinocchio free-flyer configurations) on the robot's URDF in a
PyBullet DIRECT-mode world (a plane at z = 0) with joint position servos, and measures what happens. A robot
that falls is a *result* (``fell: True`` and when), never an exception.

Modelling choices
-----------------
- **URDF copy.** The robot's URDF is rewritten into a temporary folder before loading: mesh file names
  (``package://<pkg>/...`` or relative) become absolute paths, links without ``<inertial>`` or with zero mass
  get a tiny mass (:data:`TINY_MASS_KG`, inertia :data:`TINY_INERTIA`) — PyBullet would otherwise give them
  1 kg each (the default robot has 6 such sensor frames: 6 kg of invented mass) —, a link whose inertia tensor
  is not physical (not positive definite, or its principal moments break the triangle inequality: one
  example-robot-data URDF has 0 for its right leg, wrists and neck) gets that of a solid sphere of its mass at
  the density of water (:func:`sphere_inertia`; PyBullet integrated the zeros into a robot that flew off the
  floor in 50 ms, before a step), and, with ``box_soles``, the
  collision geometry of each foot (the link ``[feet].<side>.frame`` of the robot file and every link welded to it
  by fixed joints, e.g. an ankle link carrying the foot mesh) is replaced by one box: the robot file's
  ``[feet] contact_size_m`` (default its support rectangle ``length_m × width_m``; or ``sole_size``),
  :data:`SOLE_THICKNESS_M` thick, its bottom face on the sole plane, centred on the sole frame.
  Measured on the default robot: its four 5 mm contact spheres let the stance foot yaw; a box of the same extent holds.
  Loaded with ``URDF_USE_INERTIA_FROM_FILE``; self-collision off (PyBullet's default).
- **Control.** Every one-DoF joint (legs and locked joints alike) is a PyBullet ``POSITION_CONTROL`` servo
  tracking ``q(t)`` linearly interpolated at the simulation rate, with the feed-forward velocity of the
  trajectory, ``force`` = the URDF effort limit, ``positionGain`` ``kp`` (default 0.1) and ``velocityGain``
  ``kd`` (default 1.0). PyBullet's servo is a velocity constraint ``v* = kp·e_q/Δt + kd·e_v`` solved with a
  torque bound: ``kp = 0.1`` corrects 10 % of a position error per step (a 10 ms time constant at 1 kHz) — a stiff
  servo limited by the motor's effort, like a well-tuned position-controlled humanoid. Open loop: nothing
  corrects the root's drift: no postural feedback, as in the thesis' experiments.
- **Time.** ``dt`` = 1 ms physics and control step (``numSubSteps`` = ``substeps`` inside it),
  ``solver_iterations`` = 100 (PyBullet's default is 50), gravity 9.81. The first pose is held ``settle_s``
  (0.5 s) before the trajectory starts; every time reported is trajectory time (``t - t[0]``), settling excluded.
- **Contact.** Lateral friction ``friction`` (1.0) on the plane and the robot, no rolling friction; the feet get
  the torsional friction of their loaded sole patch, ``spinningFriction = friction ×`` :func:`patch_radius`
  (PyBullet's few contact points alone let the stance foot yaw). Every link of a foot counts as that foot.
  The world is set up by :func:`sim_world` (also for callers that drive the robot themselves).

Measurements (keys of the returned dict; SI units, angles in degrees where the key says ``_deg``)
-------------------------------------------------------------------------------------------------
``fell``, ``fall_time_s``, ``fall_reason``
    Fall: pelvis height below 50 % of its height after settling, trunk (root frame z axis) tilt above 45°, or a
    link other than the feet touching the plane. ``fall_time_s`` is trajectory time, ``None`` if upright.
``duration_s``, ``simulated_s``
    Length of the trajectory, and how much of it was simulated (up to the fall + :data:`AFTER_FALL_S`).
``distance_m``, ``plan_distance_m``, ``distance_ratio``, ``mean_speed_mps``, ``plan_speed_mps``
    Horizontal root displacement from the trajectory start to its end (or to the fall), the plan's, their ratio,
    and both divided by the time elapsed. ``root_err_rms_m``, ``root_err_final_m``: horizontal distance between
    the simulated and planned root, RMS and at the end.
``pelvis_height_m`` (after settling), ``pelvis_height_min_m``, ``pelvis_height_final_m``, ``tilt_max_deg``
``cop_rms_m``, ``cop_max_m``, ``cop_rms_filtered_m``, ``cop_samples``
    CoP of the foot contact forces with the plane (normal-force weighted contact points, impulses averaged over
    ``cop_window_s``) against ``cop_ref`` (``[N, 2]`` at ``t``, interpolated), over the steps where the feet carry
    ≥ 20 % of the weight; ``cop_rms_filtered_m`` after a :data:`COP_LOWPASS_HZ` zero-lag low-pass of both;
    ``None`` without ``cop_ref``.
``slip``, ``slip_max_m``, ``slip_yaw_max_deg``
    One entry per stance (a foot's contiguous on-floor interval of ``support``, ``[N]`` of ``"left"``, ``"right"``,
    ``"double"``; without it, contiguous intervals where the foot carries ≥ 5 % of the weight): side, start and
    end [s], the largest horizontal displacement [m] and yaw change [deg] of the sole from the interval's start.
``tracking_rms_rad``, ``tracking_max_rad``, ``tracking_leg_rms_rad``
    Joint position error (commanded − simulated), RMS over joints and steps, worst sample, legs only RMS.
``saturation_fraction``, ``saturated_joints``
    Share of (joint, step) samples at ≥ 99 % of the effort limit; the joints that saturate at all (name → share).
``realtime_factor``, ``wall_s``
    Simulated seconds per wall-clock second, and the wall time of the run.
``settings``
    The modelling parameters used (for the report).
``series``
    Time series every ``record_every`` steps: ``t``, ``root``, ``root_plan``, ``root_rpy_deg``, ``cop``,
    ``cop_ref``, ``fz_n``, ``fz_bw`` (left, right), ``sole`` (x, y, yaw per foot), ``support`` (when given).
"""
from __future__ import annotations

import math
import tempfile
import time
import xml.etree.ElementTree as ET
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import logging

import numpy as np
import pinocchio as pin

from pipeline.filters import lowpass_runs
from pipeline.runs import run_list

log = logging.getLogger(__name__)
TINY_MASS_KG = 1e-3          # mass given to URDF links without inertia (PyBullet would give them 1 kg)
TINY_INERTIA = 1e-7          # [kg m²] their principal moments
SPHERE_DENSITY = 1000.0      # [kg/m³] of the sphere whose inertia replaces a link's unphysical one


def sphere_inertia(mass_kg: float) -> float:
    """Principal moment [kg m²] of a solid sphere of ``mass_kg`` at :data:`SPHERE_DENSITY`: 2/5 m r²."""
    r = (3.0 * mass_kg / (4.0 * math.pi * SPHERE_DENSITY)) ** (1.0 / 3.0)
    return 0.4 * mass_kg * r * r


def _physical(inertia: ET.Element) -> bool:
    """Whether a URDF ``<inertia>`` is positive definite with principal moments that can form a body."""
    g = lambda k: float(inertia.attrib.get(k, 0.0))
    I = np.array([[g("ixx"), g("ixy"), g("ixz")], [g("ixy"), g("iyy"), g("iyz")], [g("ixz"), g("iyz"), g("izz")]])
    ev = np.linalg.eigvalsh(I)
    return bool(ev[0] > 1e-12 and ev[0] + ev[1] >= ev[2] * (1.0 - 1e-6))
SOLE_THICKNESS_M = 0.02      # box sole thickness (its bottom face on the sole plane)
AFTER_FALL_S = 0.2           # how long the simulation goes on after a fall is detected
FALL_HEIGHT_RATIO = 0.5
FALL_TILT_DEG = 45.0
SIDES = ("left", "right")
COP_LOWPASS_HZ = 10.0       # zero-lag low-pass applied to measured and reference CoP for cop_rms_filtered_m


# ----------------------------------------------------------------------------------------------- URDF copy
def _resolve_mesh(filename: str, urdf_dir: Path) -> str:
    if filename.startswith("package://"):
        rest = filename[len("package://"):]
        pkg, _, sub = rest.partition("/")
        for anc in [urdf_dir, *urdf_dir.parents]:
            for cand in (anc / pkg / sub, anc / sub):
                if cand.is_file():
                    return str(cand)
            if anc.name == pkg and (anc / sub).is_file():
                return str(anc / sub)
        return filename
    p = Path(filename)
    return filename if p.is_absolute() else str((urdf_dir / p).resolve())


def _fmt(v) -> str:
    return " ".join(f"{float(x):.9g}" for x in v)


def _sole_local(robot, side: str) -> pin.SE3:
    """Sole placement in its foot link frame (the robot file's offset and rpy)."""
    f = robot.config["feet"][side]
    off = np.array(f.get("sole_offset_m", [0.0, 0.0, 0.0]), dtype=float)
    rpy = np.array(f.get("sole_rpy_rad", [0.0, 0.0, 0.0]), dtype=float)
    return pin.SE3(pin.rpy.rpyToMatrix(rpy), off)


def _welded_links(root) -> dict[str, set[str]]:
    """Link name → the set of links rigidly connected to it through fixed joints (itself included)."""
    adj: dict[str, set[str]] = {}
    for j in root.findall("joint"):
        if j.attrib.get("type") == "fixed":
            a, b = j.find("parent").attrib["link"], j.find("child").attrib["link"]
            adj.setdefault(a, set()).add(b)
            adj.setdefault(b, set()).add(a)
    out = {}
    for start in adj:
        seen, todo = {start}, [start]
        while todo:
            for nb in adj[todo.pop()]:
                if nb not in seen:
                    seen.add(nb)
                    todo.append(nb)
        out[start] = seen
    return out


def write_sim_urdf(robot, folder: Path, *, box_soles: bool = True,
                   sole_size: tuple[float, float] | None = None) -> tuple[Path, list[str]]:
    """Write the simulation copy of ``robot.urdf_path`` into ``folder`` (module docstring). Returns its path and
    the names of the links that were given :data:`TINY_MASS_KG`."""
    path, tiny, _, _ = _write_sim_urdf(robot, folder, box_soles=box_soles, sole_size=sole_size)
    return path, tiny


def _write_sim_urdf(robot, folder: Path, *, box_soles: bool, sole_size) -> tuple[Path, list[str], dict, list[str]]:
    """:func:`write_sim_urdf`, plus each side's foot links (the sole link and the links welded to it) and the
    links given a sphere's inertia."""
    urdf = Path(robot.urdf_path)
    tree = ET.parse(urdf)
    root = tree.getroot()
    for mesh in root.iter("mesh"):
        if "filename" in mesh.attrib:
            mesh.attrib["filename"] = _resolve_mesh(mesh.attrib["filename"], urdf.parent)
    links = {ln.attrib["name"]: ln for ln in root.findall("link")}
    tiny, reshaped = [], []
    for name, ln in links.items():
        inert = ln.find("inertial")
        mass = inert.find("mass") if inert is not None else None
        if inert is None or mass is None or float(mass.attrib.get("value", 0.0)) <= 0.0:
            if inert is not None:
                ln.remove(inert)
            ET.SubElement(ln, "inertial").extend([
                ET.Element("origin", xyz="0 0 0", rpy="0 0 0"),
                ET.Element("mass", value=f"{TINY_MASS_KG:g}"),
                ET.Element("inertia", ixx=f"{TINY_INERTIA:g}", ixy="0", ixz="0", iyy=f"{TINY_INERTIA:g}",
                           iyz="0", izz=f"{TINY_INERTIA:g}")])
            tiny.append(name)
        elif inert.find("inertia") is None or not _physical(inert.find("inertia")):
            i = sphere_inertia(float(mass.attrib["value"]))
            old = inert.find("inertia")
            if old is not None:
                inert.remove(old)
            ET.SubElement(inert, "inertia", ixx=f"{i:.9g}", ixy="0", ixz="0", iyy=f"{i:.9g}", iyz="0", izz=f"{i:.9g}")
            reshaped.append(name)
    if reshaped:
        log.warning("%s: links %s have no physical inertia tensor; the simulation gives each that of a solid "
                    "sphere of its mass", urdf.name, ", ".join(reshaped))
    # the foot is every link welded to the sole link by fixed joints (e.g. an ankle link carrying the foot mesh,
    # a sole frame link, force-sensor links): with box soles all their collision shapes give way to the box
    welded = _welded_links(root)
    frames = {side: robot.config["feet"][side]["frame"] for side in SIDES}
    feet = {side: welded.get(f, {f}) for side, f in frames.items()}
    if box_soles:
        L, W = sole_size if sole_size is not None else robot.contact_size_m
        for side in SIDES:
            frame = robot.config["feet"][side]["frame"]
            if frame not in links:
                raise ValueError(f"box_soles: feet.{side}.frame {frame!r} is not a link of {urdf.name}")
            ln = links[frame]
            for name in sorted(feet[side]):
                for c in links[name].findall("collision"):
                    links[name].remove(c)
            M = _sole_local(robot, side) * pin.SE3(np.eye(3), np.array([0.0, 0.0, SOLE_THICKNESS_M / 2]))
            rpy = pin.rpy.matrixToRpy(M.rotation)
            col = ET.SubElement(ln, "collision", name=f"{side}_box_sole")
            ET.SubElement(col, "origin", xyz=_fmt(M.translation), rpy=_fmt(rpy))
            ET.SubElement(ET.SubElement(col, "geometry"), "box", size=_fmt([L, W, SOLE_THICKNESS_M]))
    out = Path(folder) / (urdf.stem + "_sim.urdf")
    tree.write(out, encoding="utf-8", xml_declaration=True)
    return out, tiny, feet, reshaped


# ----------------------------------------------------------------------------------------------- the world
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

    def root_pose(self) -> pin.SE3:
        pos, orn = self.p.getBasePositionAndOrientation(self.body, physicsClientId=self.cid)
        return _se3(pos, orn) * self.base_inertial.inverse() * self.root_local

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
                effort[info[1].decode()] = float(info[10])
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


# ----------------------------------------------------------------------------------------------- helpers
def _se3(pos, orn) -> pin.SE3:
    x, y, z, w = orn
    return pin.SE3(pin.Quaternion(w, x, y, z).toRotationMatrix(), np.array(pos, dtype=float))


def _yaw(R: np.ndarray) -> float:
    return math.atan2(R[1, 0], R[0, 0])


def _rms(x) -> float | None:
    x = np.asarray(x, dtype=float)
    return float(np.sqrt(np.mean(x ** 2))) if x.size else None


def patch_radius(length: float, width: float, n: int = 101) -> float:
    """Mean distance [m] from the centre of a uniformly loaded ``length × width`` rectangle: the lever arm of its
    torsional friction (M = μ F · this), given to PyBullet as the feet's ``spinningFriction`` / μ. PyBullet's box
    contact is a few points whose lateral friction alone let the stance foot yaw (about 20° on the default
    robot); a real sole is a loaded patch."""
    x = (np.arange(n) + 0.5) / n - 0.5
    X, Y = np.meshgrid(length * x, width * x)
    return float(np.mean(np.hypot(X, Y)))


def _windowed_cop(mom, fz, w: int, fz_min: float) -> np.ndarray:
    """CoP [N, 2] of the contact impulses over a centred window of ``w`` steps (NaN where the mean normal force is
    below ``fz_min``). PyBullet's rigid contacts shift the load between a sole's corners (and between the feet
    in double support) from one step to the next, so the instantaneous CoP jumps across the foot while the
    robot is steady; the impulse-weighted mean over a few milliseconds is the physical CoP."""
    k = np.ones(w) / w
    m = np.column_stack([np.convolve(mom[:, i], k, mode="same") for i in range(2)])
    f = np.convolve(fz, k, mode="same")
    out = np.full_like(m, np.nan)
    ok = f > fz_min
    out[ok] = m[ok] / f[ok, None]
    return out


def _series(ts, every, root, rpy, cop, fz, sole, root_plan, cop_ref, weight, support=None) -> dict:
    """Time series of the run, one sample every ``every`` steps (for plots and ``dynamics.npz``)."""
    k = np.arange(0, len(ts), max(int(every), 1))
    out = {"t": ts[k], "root": root[k], "root_rpy_deg": np.degrees(rpy[k]), "cop": cop[k], "fz_n": fz[k],
           "fz_bw": fz[k] / weight, "sole": sole[k], "root_plan": root_plan[k]}
    if cop_ref is not None:
        out["cop_ref"] = cop_ref[k]
    if support is not None:
        out["support"] = support[k]
    return out


# ----------------------------------------------------------------------------------------------- the check
def run_check(robot, t, q, *, support=None, cop_ref=None, dt: float = 1e-3, substeps: int = 1,
              box_soles: bool = True, sole_size: tuple[float, float] | None = None,
              kp: float = 0.1, kd: float = 1.0, friction: float = 1.0, solver_iterations: int = 100,
              settle_s: float = 0.5, stop_on_fall: bool = True, record_every: int = 10,
              spinning_friction: float | None = None, cop_window_s: float = 0.01) -> dict:
    """Replay ``q(t)`` in PyBullet and measure it (module docstring for the model and every returned key).

    Parameters
    ----------
    robot
        From :func:`pipeline.transfer.robot.load_robot`.
    t, q
        ``[N]`` times [s] (increasing) and ``[N, nq]`` Pinocchio configurations (free flyer first, x y z qx qy qz
        qw); the root pose of ``q[0]`` places the robot, the root of later frames is only the plan compared to.
    support
        Optional ``[N]`` ``"left"``/``"right"``/``"double"``: which foot the plan has on the floor (for slip).
    cop_ref
        Optional ``[N, 2]`` (or ``[N, 3]``) planned CoP [m], world frame.
    dt, substeps, solver_iterations
        Physics/control step [s], PyBullet sub-steps per step, constraint-solver iterations.
    box_soles, sole_size
        Replace the foot collision by a box (default size: the robot file's support rectangle).
    kp, kd
        PyBullet ``positionGain``/``velocityGain`` of every joint servo; forces are the URDF effort limits.
    friction
        Lateral friction coefficient of the plane and the robot's links.
    spinning_friction
        Torsional friction of the feet (default ``friction`` × :func:`patch_radius` of the sole rectangle).
    cop_window_s, record_every
        Averaging window [s] of the measured CoP; the time series keeps one step in ``record_every``.
    settle_s
        How long the first pose is held before the trajectory starts.
    stop_on_fall
        Stop :data:`AFTER_FALL_S` after a fall (otherwise simulate the whole trajectory).
    """
    import pybullet as p

    t = np.asarray(t, dtype=float)
    q = np.asarray(q, dtype=float)
    if t.ndim != 1 or q.ndim != 2 or q.shape != (t.size, robot.model.nq) or t.size < 2:
        raise ValueError(f"run_check: t must be [N] and q [N, {robot.model.nq}], got {t.shape} and {q.shape}")
    model = robot.model
    t_rel = t - t[0]
    T = float(t_rel[-1])
    joints = [model.names[j] for j in range(2, model.njoints) if model.joints[j].nq == 1]
    qidx = np.array([model.joints[model.getJointId(n)].idx_q for n in joints])
    Qj = q[:, qidx]
    Vj = np.gradient(Qj, t_rel, axis=0)
    leg_set = set(robot.leg_joints["left"]) | set(robot.leg_joints["right"])
    sole_local = {s: _sole_local(robot, s) for s in SIDES}
    foot_links = {s: robot.config["feet"][s]["frame"] for s in SIDES}
    sup = None if support is None else np.asarray(support).astype(str)
    if sup is not None and sup.shape != t.shape:
        raise ValueError(f"run_check: support must be [N] = {t.shape}, got {sup.shape}")
    cref = None if cop_ref is None else np.asarray(cop_ref, dtype=float)[:, :2]

    wall0 = time.perf_counter()
    with sim_world(robot, q[0], dt=dt, substeps=substeps, solver_iterations=solver_iterations,
                   box_soles=box_soles, sole_size=sole_size) as world:
        cid, plane, body, tiny, sphere = world.cid, world.plane, world.body, world.tiny_links, world.sphere_links
        missing = [n for n in joints if n not in world.joints]
        if missing:
            raise ValueError(f"run_check: joints {missing} of the model are not movable joints of the URDF")
        pb_idx = [world.joints[n] for n in joints]
        forces = np.array([world.effort[n] if world.effort[n] > 0 else 1e3 for n in joints])
        foot_idx = {s: world.links[foot_links[s]] for s in SIDES}
        foot_side = world.foot_side
        foot_set = set(foot_side)
        total_mass = world.mass_kg
        weight = total_mass * 9.81
        for j in range(-1, p.getNumJoints(body, physicsClientId=cid)):
            p.changeDynamics(body, j, lateralFriction=friction, rollingFriction=0.0, spinningFriction=0.0,
                             physicsClientId=cid)
        p.changeDynamics(plane, -1, lateralFriction=friction, physicsClientId=cid)
        if spinning_friction is None:
            spinning_friction = friction * patch_radius(*(sole_size if sole_size is not None else
                                                         robot.contact_size_m))
        for s_ in SIDES:
            p.changeDynamics(body, foot_idx[s_], spinningFriction=spinning_friction, physicsClientId=cid)

        root_pose = world.root_pose

        def sole_pose(side) -> pin.SE3:
            st = p.getLinkState(body, foot_idx[side], computeForwardKinematics=True, physicsClientId=cid)
            return _se3(st[4], st[5]) * sole_local[side]

        def command(qt, vt):
            p.setJointMotorControlArray(body, pb_idx, p.POSITION_CONTROL, targetPositions=qt.tolist(),
                                        targetVelocities=vt.tolist(), forces=forces.tolist(),
                                        positionGains=[kp] * len(pb_idx), velocityGains=[kd] * len(pb_idx),
                                        physicsClientId=cid)

        # settle in the first pose
        zero_v = np.zeros(len(joints))
        for _ in range(int(round(settle_s / dt))):
            command(Qj[0], zero_v)
            p.stepSimulation(physicsClientId=cid)
        h0 = float(root_pose().translation[2])

        n_steps = int(math.floor(T / dt + 1e-9)) + 1
        ts = np.arange(n_steps) * dt
        Qc = np.column_stack([np.interp(ts, t_rel, Qj[:, i]) for i in range(len(joints))])
        Vc = np.column_stack([np.interp(ts, t_rel, Vj[:, i]) for i in range(len(joints))])
        root_plan = np.column_stack([np.interp(ts, t_rel, q[:, i]) for i in range(3)])
        sup_k = None
        if sup is not None:
            sup_k = sup[np.clip(np.searchsorted(t_rel, ts + 1e-12, side="right") - 1, 0, t.size - 1)]

        rec_root = np.full((n_steps, 3), np.nan)
        rec_tilt = np.full(n_steps, np.nan)
        rec_qerr = np.full((n_steps, len(joints)), np.nan)
        rec_tau = np.full((n_steps, len(joints)), np.nan)
        rec_mom = np.zeros((n_steps, 2))              # Σ f_n (x, y) of the foot contacts, per step
        rec_fzt = np.zeros(n_steps)                   # Σ f_n of the foot contacts, per step
        rec_fz = np.zeros((n_steps, 2))
        rec_sole = np.full((n_steps, 2, 3), np.nan)   # x, y, yaw per foot
        rec_rpy = np.full((n_steps, 3), np.nan)
        fell, fall_k, reason = False, None, None
        last = n_steps - 1
        for k in range(n_steps):
            command(Qc[k], Vc[k])
            p.stepSimulation(physicsClientId=cid)

            Mr = root_pose()
            rec_root[k] = Mr.translation
            rec_rpy[k] = pin.rpy.matrixToRpy(Mr.rotation)
            rec_tilt[k] = math.degrees(math.acos(float(np.clip(Mr.rotation[2, 2], -1.0, 1.0))))
            js = p.getJointStates(body, pb_idx, physicsClientId=cid)
            rec_qerr[k] = Qc[k] - np.array([s_[0] for s_ in js])
            rec_tau[k] = [s_[3] for s_ in js]
            num, fz_tot, non_foot = np.zeros(2), 0.0, False
            for c in p.getContactPoints(bodyA=body, bodyB=plane, physicsClientId=cid):
                link, fn, pos = c[3], c[9], c[6]
                if link in foot_set:
                    num += fn * np.array(pos[:2])
                    fz_tot += fn
                    rec_fz[k, foot_side[link]] += fn
                elif fn > 0.0 or c[8] < 0.0:
                    non_foot = True
            rec_mom[k], rec_fzt[k] = num, fz_tot
            for i, s in enumerate(SIDES):
                Ms = sole_pose(s)
                rec_sole[k, i] = (*Ms.translation[:2], _yaw(Ms.rotation))
            if not fell:
                why = None
                if Mr.translation[2] < FALL_HEIGHT_RATIO * h0:
                    why = "pelvis height"
                elif rec_tilt[k] > FALL_TILT_DEG:
                    why = "trunk tilt"
                elif non_foot:
                    why = "non-foot contact"
                if why:
                    fell, fall_k, reason = True, k, why
                    if stop_on_fall:
                        last = min(n_steps - 1, k + int(round(AFTER_FALL_S / dt)))
            if k >= last:
                break
        wall = time.perf_counter() - wall0

    n_sim = last + 1
    rec_cop = _windowed_cop(rec_mom, rec_fzt, max(int(round(cop_window_s / dt)), 1), 0.2 * weight)
    sl = slice(0, n_sim)
    end_k = fall_k if fell else n_sim - 1   # travel measured to the fall (or the end)
    disp = rec_root[end_k, :2] - rec_root[0, :2]
    plan_disp = q[-1, :2] - q[0, :2]
    t_end = max(ts[end_k], 1e-9)
    dist, plan_dist = float(np.linalg.norm(disp)), float(np.linalg.norm(plan_disp))
    root_err = np.linalg.norm(rec_root[:end_k + 1, :2] - root_plan[:end_k + 1, :2], axis=1)

    # CoP against the reference
    cop_rms = cop_max = cop_rms_f = None
    cop_n = int(np.sum(~np.isnan(rec_cop[:end_k + 1, 0])))
    if cref is not None:
        ref = np.column_stack([np.interp(ts[:end_k + 1], t_rel, cref[:, i]) for i in range(2)])
        ok = ~np.isnan(rec_cop[:end_k + 1, 0])
        e = np.linalg.norm(rec_cop[:end_k + 1][ok] - ref[ok], axis=1)
        cop_rms, cop_max = _rms(e), (float(e.max()) if e.size else None)
        ef = np.linalg.norm(lowpass_runs(rec_cop[:end_k + 1], 1.0 / dt, COP_LOWPASS_HZ, what="CoP")
                            - lowpass_runs(ref, 1.0 / dt, COP_LOWPASS_HZ, what="CoP"), axis=1)
        cop_rms_f = _rms(ef[np.isfinite(ef)])

    # slip per stance
    slips = []
    for i, s in enumerate(SIDES):
        if sup_k is not None:
            on = sup_k[:end_k + 1] != ("right" if s == "left" else "left")
        else:
            on = rec_fz[:end_k + 1, i] > 0.05 * weight
        for a, b in run_list(on, inclusive=True):
            xy = rec_sole[a:b + 1, i, :2] - rec_sole[a, i, :2]
            dyaw = np.angle(np.exp(1j * (rec_sole[a:b + 1, i, 2] - rec_sole[a, i, 2])))
            slips.append({"side": s, "start_s": float(ts[a]), "end_s": float(ts[b]),
                          "slip_m": float(np.linalg.norm(xy, axis=1).max()),
                          "yaw_deg": float(np.degrees(np.abs(dyaw).max()))})

    qerr = rec_qerr[:end_k + 1]
    leg_cols = [i for i, n in enumerate(joints) if n in leg_set]
    sat = np.abs(rec_tau[sl]) >= 0.99 * forces[None, :]
    sat_share = sat.mean(axis=0)
    return {
        "fell": bool(fell),
        "fall_time_s": None if not fell else float(ts[fall_k]),
        "fall_reason": reason,
        "duration_s": T,
        "simulated_s": float(ts[n_sim - 1]),
        "distance_m": dist,
        "plan_distance_m": plan_dist,
        "distance_ratio": dist / plan_dist if plan_dist > 1e-9 else None,
        "mean_speed_mps": float(dist / t_end),
        "plan_speed_mps": plan_dist / T if T > 0 else 0.0,
        "root_err_rms_m": _rms(root_err),
        "root_err_final_m": float(root_err[-1]),
        "pelvis_height_m": h0,
        "pelvis_height_min_m": float(np.nanmin(rec_root[sl, 2])),
        "pelvis_height_final_m": float(rec_root[n_sim - 1, 2]),
        "tilt_max_deg": float(np.nanmax(rec_tilt[sl])),
        "cop_rms_m": cop_rms,
        "cop_max_m": cop_max,
        "cop_rms_filtered_m": cop_rms_f,
        "cop_samples": cop_n,
        "slip": slips,
        "slip_max_m": max((s_["slip_m"] for s_ in slips), default=0.0),
        "slip_yaw_max_deg": max((s_["yaw_deg"] for s_ in slips), default=0.0),
        "tracking_rms_rad": _rms(qerr),
        "tracking_max_rad": float(np.abs(qerr).max()),
        "tracking_leg_rms_rad": _rms(qerr[:, leg_cols]),
        "saturation_fraction": float(sat.mean()),
        "saturated_joints": {n: float(v) for n, v in zip(joints, sat_share) if v > 0},
        "realtime_factor": float((n_sim * dt + settle_s) / wall) if wall > 0 else None,
        "wall_s": float(wall),
        "series": _series(ts[:n_sim], record_every, rec_root[sl], rec_rpy[sl], rec_cop[sl], rec_fz[sl], rec_sole[sl],
                          root_plan[sl], None if cref is None else np.column_stack(
                              [np.interp(ts[:n_sim], t_rel, cref[:, i]) for i in range(2)]), weight,
                          None if sup_k is None else sup_k[sl]),
        "settings": {"dt": dt, "substeps": int(substeps), "solver_iterations": int(solver_iterations),
                     "kp": kp, "kd": kd, "friction": friction, "spinning_friction": float(spinning_friction),
                     "cop_window_s": cop_window_s, "cop_lowpass_hz": COP_LOWPASS_HZ, "box_soles": bool(box_soles),
                     "sole_size_m": list(sole_size) if sole_size is not None else list(robot.contact_size_m),
                     "settle_s": settle_s, "tiny_mass_links": tiny, "sphere_inertia_links": sphere,
                     "mass_kg": float(total_mass)},
    }
