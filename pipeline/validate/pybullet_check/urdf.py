"""The simulation copy of a robot's URDF (see :mod:`pipeline.validate.pybullet_check`, "URDF copy"): mesh paths
made absolute, massless links given a tiny mass, unphysical inertia tensors replaced by a sphere's, with box
soles each foot's collision geometry replaced by one box on the sole plane, and each Collada collision mesh whose
up axis is not ``Z_UP`` replaced by an OBJ of it turned to ``Z_UP`` (:func:`pipeline.validate.meshes.
write_collision_obj`) beside the copy.

Why the OBJ: PyBullet's importer reads a Collada collision mesh with its nodes' transforms and its unit but not
its up axis (the up-axis matrix is left out in Bullet's ``BulletUrdfImporter``): a ``Y_UP`` file's shape lies
turned by 90° about x in its link; measured on a robot of such files, its head's and chest's shapes 9-10 cm too
low. ``Z_UP`` files are read right (measured: every link's extents within the 1 mm collision margin of the
meshes placed by FK) and are kept, as STL and OBJ files are, so those robots' copies do not change. The hull is
the same kind: one convex hull of all the file's triangles (PyBullet makes one per OBJ object; the OBJ has one).

Units: [m], [kg], [kg m²]; the sole frame is the robot file's ``[feet].<side>`` placement in its foot link.
"""
from __future__ import annotations

import logging
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin

from pipeline.validate.meshes import collada_up_axis, write_collision_obj

log = logging.getLogger(__name__)
TINY_MASS_KG = 1e-3          # mass given to URDF links without inertia (PyBullet would give them 1 kg)
TINY_INERTIA = 1e-7          # [kg m²] their principal moments
SPHERE_DENSITY = 1000.0      # [kg/m³] of the sphere whose inertia replaces a link's unphysical one
SOLE_THICKNESS_M = 0.02      # box sole thickness (its bottom face on the sole plane)
SIDES = ("left", "right")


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
    for ln in links.values():
        for col in ln.findall("collision"):
            mesh = col.find("geometry/mesh")
            if mesh is not None and Path(mesh.attrib.get("filename", "")).suffix.lower() == ".dae" \
                    and collada_up_axis(mesh.attrib["filename"]) != "Z_UP":
                # named relative to the copy (it lies beside it): the copy's text does not depend on the folder
                mesh.attrib["filename"] = write_collision_obj(mesh.attrib["filename"], Path(folder)).name
    out = Path(folder) / (urdf.stem + "_sim.urdf")
    tree.write(out, encoding="utf-8", xml_declaration=True)
    return out, tiny, feet, reshaped

