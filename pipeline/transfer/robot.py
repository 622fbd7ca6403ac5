"""Humanoid robots: a URDF plus ``robots/<name>.toml``, loaded with Pinocchio (DESIGN §6, thesis ch. 6.1.1).

Everything the pipeline knows about a particular robot lives in its TOML file (the schema is documented in
the header comments of the default robot's file in ``robots/``); this module knows no robot by name.
:func:`load_robot` reads the configuration, resolves the URDF, builds a floating-base Pinocchio model (meshes
are not loaded), checks every frame and joint the configuration names, and computes the nominal standing
configuration ``q_nominal``.

Notation
--------
- World frame as in DESIGN §3: x forward, y left, z up, the floor is z = 0. Angles [rad], lengths [m].
- ``q`` (size ``model.nq``) and ``v`` (size ``model.nv``) are Pinocchio configuration and velocity vectors. The
  free-flyer comes first: ``q[0:3]`` the root joint position [m], ``q[3:7]`` its orientation as a unit
  quaternion (x, y, z, w); ``v[0:6]`` its spatial velocity.
- Leg joint roles: ``hip_yaw``, ``hip_roll``, ``hip_pitch``, ``knee``, ``ankle_pitch``, ``ankle_roll``. Each
  robot lists its 6 leg joints per side in the URDF's own order (hip → ankle) and names the role of each place.
- The *sole* of a foot is the point at the centre of the foot's support rectangle, on the ground, with the
  axes of the configured foot frame (x toward the toes, z out of the sole once the foot is flat). The loader adds
  one operational frame per sole to the model (:attr:`Robot.sole_frame_ids`).
- Every joint that is not a leg joint is *locked* while walking (ch. 6.1.1: trunk upright, arms vertically
  aligned at the sides): at its value in the ``[locked]`` table, or at 0 when the table does not list it.

Nominal posture
---------------
``q_nominal`` holds the legs at the ``[posture]`` values, the locked joints at their values, the root frame
upright (a pure yaw, chosen so that the soles' x axes point along world +x on average), both soles on the
floor (z = 0) and the midpoint of the two sole centres at the world origin. The loader refuses a posture that
leaves a sole tilted (more than :data:`FLAT_TOL_RAD`) while the root is upright, or the two soles at
different heights (more than :data:`LEVEL_TOL_M`): the trunk-upright, feet-flat stance is the thesis'
starting point, and a configuration that cannot produce it is wrong.

Heading frame
-------------
A URDF's root frame need not have x forward and y left (some robots' pelvis frames have x backward and y to the
right). The *heading frame* is the root frame turned by the fixed rotation :attr:`Robot.heading_rotation` (the root
frame's orientation in ``q_nominal``, a pure yaw) so that it coincides with the world's axes in ``q_nominal``: x
forward (the soles' mean x axis), y left, z up, wherever the URDF's root axes point. Positions "relative to the
pelvis" (:func:`feet_relative_to_pelvis`, ``feet.npz``, the gait DMPs, the online controller's targets) are
heading-frame coordinates. For a root frame that already faces forward the rotation is the identity and the
heading frame is the root frame itself (:attr:`Robot.heading_aligned`: then no rotation is applied at all).

Pitfall: stale placements
-------------------------
Pinocchio's dynamics algorithms (``rnea``, ``computeGeneralizedGravity``, ``nonLinearEffects``, ``crba``)
work in local frames and leave ``data.oMi`` as it was (checked with Pinocchio 4.1: after ``rnea(q2)`` the
placements still belong to the previous ``forwardKinematics(q1)``), and nothing but ``updateFramePlacements``
(or ``framesForwardKinematics``) refreshes ``data.oMf``. Never read placements after a dynamics call: run
``pin.forwardKinematics(model, data, q)`` then ``pin.updateFramePlacements(model, data)`` first. The helpers
here (:meth:`Robot.sole_placements`, :meth:`Robot.frame_placement`, :meth:`Robot.com`) always do, on
``Robot.data``; they overwrite its contents, so keep your own ``model.createData()`` for anything that must
survive a helper call.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import pinocchio as pin

from pipeline.errors import PipelineError

try:  # Python ≥ 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib  # type: ignore[no-redef]

SIDES = ("left", "right")
LEG_ROLES = ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
FLAT_TOL_RAD = 2e-3  # largest sole tilt [rad] accepted in q_nominal (0.11°)
LEVEL_TOL_M = 1e-3  # largest height difference [m] between the two soles accepted in q_nominal
_LIMIT_TOL = 1e-9  # [rad] slack on joint limits (values written at a limit)
ERD_PACKAGE = "example-robot-data"


class RobotConfigError(PipelineError):
    """A robot configuration is missing, malformed, or names a URDF, frame or joint that does not exist."""


# ------------------------------------------------------------------------------------------------ URDF lookup
def example_robot_data_dir(subpath: str = "") -> Path | None:
    """The ``robots`` folder of the installed example-robot-data package that holds ``subpath`` (any file or
    folder below it; default: the first such folder found), or ``None``.

    example-robot-data ≥ 4.4 ships only the models (its Python loaders moved to ``example-robot-data-loaders``).
    When the loaders are importable, their ``getModelPath(subpath)`` decides; otherwise the folder is searched
    the way ``getModelPath`` itself does: ``<entry>/../../../share/example-robot-data/robots`` for every entry of
    ``sys.path`` (pip/cmeel wheels put it under ``site-packages/cmeel.prefix``, conda and robotpkg under the
    prefix). Nothing is copied: the URDF is read where the package installed it.
    """
    try:  # the optional Python loaders
        import example_robot_data  # type: ignore[import-not-found]

        return Path(example_robot_data.getModelPath(subpath)).resolve()
    except Exception:  # noqa: BLE001 - not installed, or an old/new API: fall back to the file search
        pass
    for entry in sys.path:
        if not entry:
            continue
        cand = (Path(entry) / ".." / ".." / ".." / "share" / "example-robot-data" / "robots").resolve()
        if cand.is_dir() and (cand / subpath).exists():
            return cand
    return None


def _package_version(dist: str) -> str:
    try:
        from importlib.metadata import version

        return version(dist)
    except Exception:  # noqa: BLE001
        return "?"


# ------------------------------------------------------------------------------------------------ the robot
class Robot:
    """A humanoid loaded from its configuration: the Pinocchio model and what walking needs of it.

    Build it with :func:`load_robot`. Attributes (all read-only by convention):

    name, display_name
        The configuration's file stem (what ``ROBOT=<name>`` selects) and ``[robot].name`` (for display).
    config_path, urdf_path, config
        The TOML file, the URDF it resolved to, and the parsed configuration (a dict).
    model, data
        Pinocchio model with a free-flyer root joint, and a data for it (used by the helpers, see the module
        docstring on stale placements).
    root_frame_id
        Frame id of ``[robot].root_frame`` (the pelvis), rigidly attached to the free-flyer.
    sole_frame_ids
        ``{side: frame id}`` of the operational sole frames the loader added (names ``"<side>_sole_centre"``).
    leg_joints, leg_roles
        ``{side: [6 joint names]}`` in the URDF's order hip → ankle, and the role of each of the 6 places.
    leg_q_idx, leg_v_idx
        ``{side: int array (6,)}``: indices of the leg joints in q and in v.
    knee_flexion_sign
        ``{side: ±1}``: the sign of a knee value that flexes the knee (the shank swings backward).
    locked_joints, locked_values, locked_q_idx, locked_v_idx
        Every non-leg joint (names), the value it is held at [rad], its index in q and in v (for an unbounded
        revolute joint, q holds (cos, sin) from that index on: use :meth:`lock` to write the values).
    active_v_idx
        Indices in v of what moves while walking: the 6 free-flyer velocities then the 12 leg joints.
    q_nominal
        The nominal bent-knee standing configuration (module docstring).
    heading_rotation, heading_aligned
        (3, 3) rotation of the root frame in the world at ``q_nominal`` (a pure yaw): a vector's root-frame
        coordinates ``v`` are ``heading_rotation @ v`` in the heading frame (module docstring); ``heading_aligned``:
        it is exactly the identity (the root frame faces world +x), and the heading frame is the root frame.
    foot_length_m, foot_width_m, foot_polygon
        Support rectangle of one foot [m] and its 4 corners (x, y) in the sole frame, counter-clockwise: where the
        plans keep the CoP.
    contact_size_m
        (length, width) [m] of the box sole the PyBullet simulations give each foot, centred on the sole
        (``[feet] contact_size_m``; default the support rectangle).
    height_m, leg_length_m, hip_width_m
        Scaling quantities from the configuration (ch. 6.1.1 rules 1 and 2); :meth:`measure` recomputes the last
        two from the model.
    massless_bodies
        Joints whose moving body has zero mass in the URDF (a simulator may invent inertia for them).
    """

    def __init__(self, *, name: str, display_name: str, config_path: Path, urdf_path: Path,
                 config: dict, model: pin.Model, root_frame_id: int, sole_frame_ids: dict[str, int],
                 leg_joints: dict[str, list[str]], leg_roles: tuple[str, ...],
                 locked: dict[str, float], posture: dict[str, float], foot_length_m: float,
                 foot_width_m: float, height_m: float, leg_length_m: float, hip_width_m: float,
                 contact_size_m: tuple[float, float] | None = None):
        self.name = name
        self.display_name = display_name
        self.config_path = config_path
        self.urdf_path = urdf_path
        self.config = config
        self.model = model
        self.data = model.createData()
        self.root_frame_id = root_frame_id
        self.sole_frame_ids = dict(sole_frame_ids)
        self.leg_joints = {s: list(v) for s, v in leg_joints.items()}
        self.leg_roles = tuple(leg_roles)
        self.foot_length_m = float(foot_length_m)
        self.foot_width_m = float(foot_width_m)
        hl, hw = self.foot_length_m / 2, self.foot_width_m / 2
        self.foot_polygon = np.array([[-hl, -hw], [hl, -hw], [hl, hw], [-hl, hw]])
        self.contact_size_m = tuple(contact_size_m) if contact_size_m is not None else (self.foot_length_m,
                                                                                     self.foot_width_m)
        self.height_m = float(height_m)
        self.leg_length_m = float(leg_length_m)
        self.hip_width_m = float(hip_width_m)

        jid = model.getJointId
        self.leg_q_idx = {s: np.array([model.joints[jid(n)].idx_q for n in leg_joints[s]]) for s in SIDES}
        self.leg_v_idx = {s: np.array([model.joints[jid(n)].idx_v for n in leg_joints[s]]) for s in SIDES}
        self.locked_joints = list(locked)
        self.locked_values = np.array([locked[n] for n in self.locked_joints], dtype=float)
        self.locked_q_idx = np.array([model.joints[jid(n)].idx_q for n in self.locked_joints], dtype=int)
        self.locked_v_idx = np.array([model.joints[jid(n)].idx_v for n in self.locked_joints], dtype=int)
        self.active_v_idx = np.concatenate([np.arange(6), self.leg_v_idx["left"], self.leg_v_idx["right"]])
        self.massless_bodies = [model.names[j] for j in range(1, model.njoints) if model.inertias[j].mass <= 0.0]

        q = pin.neutral(model)
        self.lock(q)
        for s in SIDES:
            for n, i in zip(leg_joints[s], self.leg_q_idx[s]):
                q[i] = posture.get(n, 0.0)
        self._q_posture = q.copy()  # root at the origin; placed by _place_on_floor
        self.knee_flexion_sign = {s: self._knee_sign(s) for s in SIDES}
        self.q_nominal = self._place_on_floor(q)
        self.heading_rotation = self.frame_placement(self.q_nominal, root_frame_id).rotation.copy()
        self.heading_aligned = bool(np.array_equal(self.heading_rotation, np.eye(3)))

    # -------------------------------------------------------------------------------------------- helpers
    @property
    def mass(self) -> float:
        """Total mass of the model [kg]."""
        return float(pin.computeTotalMass(self.model))

    def role_index(self, role: str) -> int:
        """Place (0…5) of a leg role (``"knee"``…) in :attr:`leg_joints`, :attr:`leg_q_idx`, :attr:`leg_v_idx`."""
        return self.leg_roles.index(role)

    def lock(self, q: np.ndarray) -> np.ndarray:
        """Write the locked joints' values into ``q`` (in place) and return it."""
        for n, val in zip(self.locked_joints, self.locked_values):
            j = self.model.joints[self.model.getJointId(n)]
            if j.nq == 1:
                q[j.idx_q] = val
            else:  # unbounded revolute: (cos, sin)
                q[j.idx_q:j.idx_q + 2] = (math.cos(val), math.sin(val))
        return q

    def frame_placement(self, q: np.ndarray, frame: int | str) -> pin.SE3:
        """World placement of a frame (id or name) at configuration ``q``; runs forward kinematics first."""
        fid = self.model.getFrameId(frame) if isinstance(frame, str) else frame
        pin.forwardKinematics(self.model, self.data, q)
        return pin.updateFramePlacement(self.model, self.data, fid).copy()

    def heading_placement(self, root: pin.SE3) -> pin.SE3:
        """World placement of the heading frame (module docstring) given the root frame's world placement
        ``root``: ``root`` turned by ``heading_rotation``⁻¹ (``root`` itself when :attr:`heading_aligned`)."""
        if self.heading_aligned:
            return root
        return root * pin.SE3(self.heading_rotation.T, np.zeros(3))

    def sole_placements(self, q: np.ndarray) -> dict[str, pin.SE3]:
        """``{side: world placement of the sole frame}`` at ``q``; runs forward kinematics first."""
        pin.forwardKinematics(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        return {s: self.data.oMf[fid].copy() for s, fid in self.sole_frame_ids.items()}

    def com(self, q: np.ndarray) -> np.ndarray:
        """Whole-body centre of mass [m] in the world frame at ``q``."""
        return np.array(pin.centerOfMass(self.model, self.data, q, False))

    def foot_corners(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """``{side: (4, 3) array}``: the world positions of each foot's support-rectangle corners at ``q``."""
        out = {}
        for s, M in self.sole_placements(q).items():
            local = np.column_stack([self.foot_polygon, np.zeros(4)])
            out[s] = local @ M.rotation.T + M.translation
        return out

    def support_polygon(self, q: np.ndarray, sides: tuple[str, ...] = SIDES) -> np.ndarray:
        """Convex hull (counter-clockwise, (n, 2) x-y array) of the given feet's rectangles at ``q``."""
        corners = self.foot_corners(q)
        return _convex_hull(np.vstack([corners[s][:, :2] for s in sides]))

    def measure(self) -> dict[str, float]:
        """Quantities recomputed from the model, to check (or write) the configuration's scaling values.

        With the legs straight (every leg joint at 0, locked joints at their values, root frame upright):
        ``leg_length_m`` is the height of the hip-pitch joint origin above the sole plane, mean of both sides;
        ``hip_width_m`` the lateral distance between the two ankle-roll joint origins (where the straight legs
        stand, i.e. the robot's hip breadth for the lateral scaling rule); ``mass_kg`` the total mass.
        """
        q = self._q_posture.copy()
        for s in SIDES:
            q[self.leg_q_idx[s]] = 0.0
        q = self._place_on_floor(q, check=False)
        soles = self.sole_placements(q)
        hp, ar = self.role_index("hip_pitch"), self.role_index("ankle_roll")
        heights, ankles = [], {}
        for s in SIDES:
            hip = self.data.oMi[self.model.getJointId(self.leg_joints[s][hp])].translation
            ankles[s] = self.data.oMi[self.model.getJointId(self.leg_joints[s][ar])].translation.copy()
            heights.append(float((soles[s].rotation.T @ (hip - soles[s].translation))[2]))
        lateral = soles["left"].rotation.T @ (ankles["left"] - ankles["right"])
        return {"leg_length_m": float(np.mean(heights)), "hip_width_m": float(abs(lateral[1])),
                "mass_kg": self.mass}

    def __repr__(self) -> str:
        return (f"Robot({self.name!r}, {self.display_name!r}, nq={self.model.nq}, mass={self.mass:.2f} kg, "
                f"height={self.height_m} m, leg_length={self.leg_length_m} m)")

    # ------------------------------------------------------------------------------------------- internals
    def _knee_sign(self, side: str) -> int:
        """+1 if a positive knee value swings the shank backward (flexion), -1 otherwise; legs straight."""
        q = self._q_posture.copy()
        for s in SIDES:
            q[self.leg_q_idx[s]] = 0.0
        k, a = self.role_index("knee"), self.role_index("ankle_roll")
        ankle = self.model.getJointId(self.leg_joints[side][a])
        fwd = self.frame_placement(q, self.sole_frame_ids[side]).rotation[:, 0]
        p0 = self.data.oMi[ankle].translation.copy()
        q[self.leg_q_idx[side][k]] += 1e-3
        pin.forwardKinematics(self.model, self.data, q)
        d = self.data.oMi[ankle].translation - p0
        return 1 if float(d @ fwd) < 0.0 else -1

    def _place_on_floor(self, q: np.ndarray, check: bool = True) -> np.ndarray:
        """``q`` with its free-flyer set: root frame upright (yaw only), soles on z = 0, their midpoint at x=y=0."""
        model = self.model
        q = q.copy()
        # Put the root *frame* at the identity: the free-flyer joint sits at the inverse of the frame's placement.
        M_joint = model.frames[self.root_frame_id].placement.inverse()
        q[:7] = pin.SE3ToXYZQUAT(M_joint)
        soles = self.sole_placements(q)
        heading = np.mean([np.exp(1j * math.atan2(M.rotation[1, 0], M.rotation[0, 0])) for M in soles.values()])
        Rz = pin.utils.rotate("z", -float(np.angle(heading)))
        M_joint = pin.SE3(Rz, np.zeros(3)) * M_joint
        q[:7] = pin.SE3ToXYZQUAT(M_joint)
        soles = self.sole_placements(q)
        if check:
            for s, M in soles.items():
                tilt = math.acos(max(-1.0, min(1.0, float(M.rotation[2, 2]))))
                if tilt > FLAT_TOL_RAD:
                    raise RobotConfigError(self.config_path, (
                        f"[posture] leaves the {s} sole tilted by {math.degrees(tilt):.2f}° with the root frame "
                        f"upright (tolerance {math.degrees(FLAT_TOL_RAD):.2f}°); set the ankle_pitch/ankle_roll "
                        "values so that the sole is flat"))
            dz = float(soles["left"].translation[2] - soles["right"].translation[2])
            if abs(dz) > LEVEL_TOL_M:
                raise RobotConfigError(self.config_path, (
                    f"[posture] puts the left sole {dz * 1000:+.1f} mm above the right one; both soles must "
                    "rest on the floor"))
        mid = 0.5 * (soles["left"].translation + soles["right"].translation)
        M_joint = pin.SE3(np.eye(3), -mid) * M_joint
        q[:7] = pin.SE3ToXYZQUAT(M_joint)
        return q


def feet_relative_to_pelvis(robot, q: np.ndarray, cop_world: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """Soles [N, 3] (and the CoP [N, 3] if given) [m] in the heading frame of the pelvis (the root frame turned to
    x forward, y left, z up: module docstring; the root frame itself for most robots), by forward kinematics."""
    out = {"left": np.empty((len(q), 3)), "right": np.empty((len(q), 3))}
    cop = np.empty((len(q), 3)) if cop_world is not None else None
    for k, qk in enumerate(q):
        root = robot.heading_placement(robot.frame_placement(qk, robot.root_frame_id))
        soles = robot.sole_placements(qk)
        for s in out:
            out[s][k] = root.actInv(soles[s].translation)
        if cop is not None:
            cop[k] = root.actInv(np.array([cop_world[k, 0], cop_world[k, 1], 0.0]))
    if cop is not None:
        out["cop"] = cop
    return out


def _convex_hull(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull of 2-D points (Andrew's monotone chain)."""
    pts = sorted(map(tuple, np.asarray(points, dtype=float)))
    if len(pts) <= 2:
        return np.array(pts)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


# ------------------------------------------------------------------------------------------------ the loader
def load_robot(name_or_path: str | Path, robots_dir: str | Path = "robots") -> Robot:
    """Load a robot from ``<robots_dir>/<name>.toml`` (``name_or_path="<name>"``) or from a TOML file path.

    A value ending in ``.toml`` or containing a path separator is a file; anything else is a robot name looked
    up in ``robots_dir`` (relative to the working directory, like every path a stage is given).

    Raises
    ------
    RobotConfigError
        One line naming the configuration file and the problem: no such robot, unreadable TOML, a missing
        key, a URDF that does not exist (or that example-robot-data does not ship), a frame or joint the URDF
        lacks, leg joints out of kinematic order, values outside joint limits, a posture whose soles are not
        flat.
    """
    text = str(name_or_path)
    if text.endswith(".toml") or "/" in text or "\\" in text:
        cfg_path = Path(text)
        if not cfg_path.is_file():
            raise RobotConfigError(cfg_path, "robot configuration file does not exist")
    else:
        cfg_path = Path(robots_dir) / f"{text}.toml"
        if not cfg_path.is_file():
            known = sorted(p.stem for p in Path(robots_dir).glob("*.toml")) if Path(robots_dir).is_dir() else []
            raise RobotConfigError(cfg_path, (
                f"no configuration for robot {text!r} (known robots in {robots_dir}: "
                f"{', '.join(known) if known else 'none'})"))
    try:
        cfg = tomllib.loads(cfg_path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise RobotConfigError(cfg_path, f"cannot read the file ({exc})") from None
    except tomllib.TOMLDecodeError as exc:
        raise RobotConfigError(cfg_path, f"not valid TOML: {exc}") from None
    return _build(cfg_path, cfg)


class _Cfg:
    """Typed access to the parsed TOML, raising :class:`RobotConfigError` with the key's dotted name."""

    def __init__(self, path: Path, cfg: dict):
        self.path, self.cfg = path, cfg

    def err(self, problem: str) -> RobotConfigError:
        return RobotConfigError(self.path, problem)

    def get(self, key: str, kind: type | tuple, default: Any = ...) -> Any:
        node: Any = self.cfg
        for part in key.split("."):
            if not isinstance(node, Mapping) or part not in node:
                if default is not ...:
                    return default
                raise self.err(f"missing key {key}")
            node = node[part]
        kinds = kind if isinstance(kind, tuple) else (kind,)
        if float in kinds and isinstance(node, int) and not isinstance(node, bool):
            node = float(node)
        if not isinstance(node, kinds) or isinstance(node, bool) and bool not in kinds:
            names = " or ".join(k.__name__ for k in kinds)
            raise self.err(f"{key} must be a {names}, not {node!r}")
        return node

    def number(self, key: str, default: Any = ..., positive: bool = False) -> float:
        val = self.get(key, float, default)
        if val is None or not math.isfinite(val) or (positive and val <= 0):
            raise self.err(f"{key} must be a {'positive ' if positive else ''}finite number, not {val!r}")
        return float(val)

    def vector(self, key: str, n: int, default: Any = ...) -> np.ndarray:
        val = self.get(key, list, default)
        try:
            arr = np.array(val, dtype=float)
        except (TypeError, ValueError):
            arr = np.zeros(0)
        if arr.shape != (n,) or not np.all(np.isfinite(arr)):
            raise self.err(f"{key} must be a list of {n} numbers, not {val!r}")
        return arr


def _resolve_urdf(c: _Cfg) -> Path:
    src = c.get("robot.urdf", dict)
    if "path" in src:
        p = Path(c.get("robot.urdf.path", str)).expanduser()
        if not p.is_absolute():
            p = c.path.parent / p
        if not p.is_file():
            raise c.err(f"URDF {p} (robot.urdf.path) does not exist")
        return p
    package = c.get("robot.urdf.package", str)
    rel = c.get("robot.urdf.file", str)
    if package != ERD_PACKAGE:
        raise c.err(f"robot.urdf.package {package!r} is not supported (use {ERD_PACKAGE!r} or robot.urdf.path)")
    base = example_robot_data_dir()
    if base is None:
        raise c.err(f"{ERD_PACKAGE} is not installed (pip install {ERD_PACKAGE}), so URDF {rel} cannot be found")
    p = (example_robot_data_dir(rel) or base) / rel
    if not p.is_file():
        raise c.err(f"{ERD_PACKAGE} {_package_version(ERD_PACKAGE)} at {base} does not ship {rel}")
    return p


def _build(cfg_path: Path, cfg: dict) -> Robot:
    c = _Cfg(cfg_path, cfg)
    urdf = _resolve_urdf(c)
    try:
        model = pin.buildModelFromUrdf(str(urdf), pin.JointModelFreeFlyer())
    except Exception as exc:  # noqa: BLE001 - Pinocchio raises plain RuntimeError/ValueError
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise c.err(f"cannot build a model from URDF {urdf}: {first}") from None
    where = f"the URDF {urdf.name}"

    # --- root frame
    root = c.get("robot.root_frame", str)
    if not model.existFrame(root):
        raise c.err(f"robot.root_frame {root!r} is not a frame of {where}")
    root_id = model.getFrameId(root)
    if model.frames[root_id].parentJoint != 1:
        raise c.err(f"robot.root_frame {root!r} is not rigidly attached to the floating base of {where}")

    # --- legs
    roles = c.get("legs.roles", list)
    if not all(isinstance(r, str) for r in roles) or sorted(roles) != sorted(LEG_ROLES):
        raise c.err(f"legs.roles must name each of {', '.join(LEG_ROLES)} once, not {roles!r}")
    legs: dict[str, list[str]] = {}
    seen: set[str] = set()
    for s in SIDES:
        names = c.get(f"legs.{s}", list)
        if len(names) != 6 or not all(isinstance(n, str) for n in names):
            raise c.err(f"legs.{s} must list the 6 leg joints hip → ankle, not {names!r}")
        for n in names:
            if not model.existJointName(n):
                raise c.err(f"legs.{s} joint {n!r} is not a joint of {where}")
            j = model.joints[model.getJointId(n)]
            if j.nq != 1 or j.nv != 1:
                raise c.err(f"legs.{s} joint {n!r} is not a one-degree-of-freedom joint ({j.shortname()})")
            if n in seen:
                raise c.err(f"leg joint {n!r} is listed twice")
            seen.add(n)
        ids = [model.getJointId(n) for n in names]
        for prev, cur, name in zip(ids, ids[1:], names[1:]):
            if prev not in _ancestors(model, cur):
                raise c.err(f"legs.{s} is not in hip → ankle order: {name!r} does not follow "
                            f"{model.names[prev]!r} in the kinematic chain of {where}")
        legs[s] = list(names)

    # --- feet
    foot_len = c.number("feet.length_m", positive=True)
    foot_wid = c.number("feet.width_m", positive=True)
    contact = c.vector("feet.contact_size_m", 2, default=[foot_len, foot_wid])
    if contact[0] < foot_len or contact[1] < foot_wid:
        raise c.err(f"feet.contact_size_m {contact.tolist()} must contain the support rectangle "
                    f"[{foot_len}, {foot_wid}] (the plans keep the CoP inside that)")
    sole_ids: dict[str, int] = {}
    for s in SIDES:
        frame = c.get(f"feet.{s}.frame", str)
        if not model.existFrame(frame):
            raise c.err(f"feet.{s}.frame {frame!r} is not a frame of {where}")
        offset = c.vector(f"feet.{s}.sole_offset_m", 3, default=[0.0, 0.0, 0.0])
        rpy = c.vector(f"feet.{s}.sole_rpy_rad", 3, default=[0.0, 0.0, 0.0])
        parent = model.frames[model.getFrameId(frame)]
        local = parent.placement * pin.SE3(pin.rpy.rpyToMatrix(rpy), offset)
        name = f"{s}_sole_centre"
        while model.existFrame(name):
            name += "_"
        sole_ids[s] = model.addFrame(pin.Frame(name, parent.parentJoint, model.getFrameId(frame), local,
                                               pin.FrameType.OP_FRAME))

    # --- locked joints: every non-leg joint, at its [locked] value or 0
    table = c.get("locked", dict, default={})
    for n in table:
        if not model.existJointName(n) or model.getJointId(n) == 1:
            raise c.err(f"[locked] joint {n!r} is not a joint of {where}")
        if n in seen:
            raise c.err(f"[locked] joint {n!r} is a leg joint; leg joints move while walking")
    locked: dict[str, float] = {}
    for j in range(2, model.njoints):
        n = model.names[j]
        if n in seen:
            continue
        jm = model.joints[j]
        if jm.nv != 1 or jm.nq not in (1, 2):
            if n in table:
                raise c.err(f"[locked] joint {n!r} has {jm.nv} degrees of freedom; only 1-DoF joints can be listed")
            continue  # left at Pinocchio's neutral value
        listed = n in table
        val = _number(c, table[n], f"[locked] {n!r}") if listed else 0.0
        if jm.nq == 1:
            _check_limits(c, model, j, val, "[locked]" if listed else "[locked] (omitted, so held at 0)")
        locked[n] = val

    _effort_overrides(c, model, legs, roles, where)

    # --- posture
    ptable = c.get("posture", dict)
    posture: dict[str, float] = {}
    explicit: dict[str, float] = {}
    for key, raw in ptable.items():
        val = _number(c, raw, f"[posture] {key!r}")
        if key in LEG_ROLES:
            for s in SIDES:
                posture.setdefault(legs[s][roles.index(key)], val)
        elif key in seen:
            explicit[key] = val
        else:
            raise c.err(f"[posture] key {key!r} is neither a leg role ({', '.join(LEG_ROLES)}) nor a leg joint")
    posture.update(explicit)
    for n, val in posture.items():
        _check_limits(c, model, model.getJointId(n), val, "[posture]")

    return Robot(
        name=cfg_path.stem, display_name=c.get("robot.name", str), config_path=cfg_path, urdf_path=urdf,
        config=cfg, model=model, root_frame_id=root_id, sole_frame_ids=sole_ids, leg_joints=legs,
        leg_roles=tuple(roles), locked=locked, posture=posture, foot_length_m=foot_len, foot_width_m=foot_wid,
        contact_size_m=(float(contact[0]), float(contact[1])), height_m=c.number("robot.height_m", positive=True), leg_length_m=c.number("robot.leg_length_m", positive=True),
        hip_width_m=c.number("robot.hip_width_m", positive=True))


def _effort_overrides(c: _Cfg, model: pin.Model, legs: dict, roles: list, where: str) -> None:
    """Apply the optional ``[effort]`` table to ``model.effortLimit``: a role's (both legs) or a joint's motor
    torque [N m], replacing the URDF's (the inverse dynamics' shares and the PyBullet servos use it)."""
    for key, raw in c.get("effort", dict, default={}).items():
        if isinstance(raw, bool) or not isinstance(raw, (int, float)) or not math.isfinite(raw) or raw <= 0:
            raise c.err(f"[effort] {key!r} must be a positive torque [N m], not {raw!r}")
        if key in LEG_ROLES:
            names = [legs[s][roles.index(key)] for s in SIDES]
        elif model.existJointName(key) and model.getJointId(key) > 1:
            names = [key]
        else:
            raise c.err(f"[effort] key {key!r} is neither a leg role ({', '.join(LEG_ROLES)}) nor a joint of {where}")
        for n in names:
            model.effortLimit[model.joints[model.getJointId(n)].idx_v] = float(raw)


def _number(c: _Cfg, raw: Any, what: str) -> float:
    if isinstance(raw, bool) or not isinstance(raw, (int, float)) or not math.isfinite(raw):
        raise c.err(f"{what} must be a finite number [rad], not {raw!r}")
    return float(raw)


def _ancestors(model: pin.Model, j: int) -> set[int]:
    out = set()
    while j > 0:
        j = model.parents[j]
        out.add(j)
    return out


def _check_limits(c: _Cfg, model: pin.Model, j: int, val: float, what: str) -> None:
    i = model.joints[j].idx_q
    lo, hi = float(model.lowerPositionLimit[i]), float(model.upperPositionLimit[i])
    if lo > hi:  # URDF without limits (continuous): nothing to check
        return
    if not (lo - _LIMIT_TOL <= val <= hi + _LIMIT_TOL):
        raise c.err(f"{what} value {val:+.4f} rad of joint {model.names[j]!r} is outside its limits "
                    f"[{lo:+.4f}, {hi:+.4f}] rad")
