"""A Collada (.dae) mesh as plain coloured triangles, for the two drawings of a walk with the robot's own
geometry (issue 20): PyBullet's renderer (:mod:`pipeline.validate.render`) and the meshcat viewer
(:mod:`pipeline.validate.viewer`); and, as one OBJ, for the simulation's collision shapes
(:mod:`pipeline.validate.pybullet_check.urdf`).

Why: a Collada file carries a node tree, a unit and an up axis, and each consumer reads them its own way; read
as files, a robot's ``Y_UP`` meshes were drawn out of place by PyBullet's importer, in its URDF material (black on
every link) instead of the files' colours, and tiny and turned by meshcat's three.js loader. Here trimesh (pycollada
underneath) reads the file with its nodes' transforms applied, :func:`up_axis_to_z` turns it to ``Z_UP`` as ROS
tools do (``Y_UP``: +90° about x) and its ``<unit>`` scales it to metres; the triangles are grouped by their
material's diffuse colour. A Collada mesh keeps its own colours whatever its URDF ``<material>`` says, as rviz
draws a mesh that carries materials. Textures (images) are not kept: no robot here has any.

Frame: the mesh file's own frame as the URDF ``<mesh>`` places it (before the visual's ``<origin>`` and the
mesh's ``scale``), z up; lengths [m]. Same file bytes, same parts (cached by the file's sha256).
"""
from __future__ import annotations

import functools
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pipeline.io.artifacts import sha256_file

DEFAULT_RGBA = (0.8, 0.8, 0.8, 1.0)    # a triangle set with no material (trimesh's default grey)


@dataclass(frozen=True)
class MeshPart:
    """The triangles of one colour of a mesh file: ``vertices`` (V × 3 [m], float64, the file's frame with z up),
    ``faces`` (F × 3 vertex indices, int64, counter-clockwise seen from outside) and ``rgba`` (each 0…1, the
    material's diffuse colour)."""

    rgba: tuple[float, float, float, float]
    vertices: np.ndarray
    faces: np.ndarray


def up_axis_to_z(up_axis: str) -> np.ndarray:
    """The rotation (3 × 3) from a Collada ``<up_axis>`` frame to Z_UP (COLLADA 1.4 §5-7: Y_UP's right, up, in
    axes are +x, +y, +z, X_UP's -y, +x, +z, Z_UP's +x, +z, -y): Y_UP is +90° about x, X_UP takes x to z and y to
    -x."""
    return {"Z_UP": np.eye(3),
            "Y_UP": np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]),
            "X_UP": np.array([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]])}[up_axis]


def collada_parts(path: str | Path) -> tuple[MeshPart, ...]:
    """The Collada file at ``path`` as :class:`MeshPart` s, one per diffuse colour in order of first appearance
    (scene nodes sorted by name), every node's transform, the unit and the up axis applied (module docstring);
    vertices merged where they coincide within a part."""
    return _collada_parts(sha256_file(path), str(path))


@functools.lru_cache(maxsize=256)
def _collada_parts(digest: str, path: str) -> tuple[MeshPart, ...]:
    import trimesh

    # the unit and the up axis as one linear map after the nodes' transforms (trimesh applies neither)
    unit, up = _asset(digest, path)
    A = unit * up_axis_to_z(up)
    scene = trimesh.load(path, force="scene")
    groups: dict[tuple, list[tuple[np.ndarray, np.ndarray]]] = {}
    for node in sorted(scene.graph.nodes_geometry):
        T, name = scene.graph[node]
        geom = scene.geometry[name]
        if not isinstance(geom, trimesh.Trimesh) or len(geom.faces) == 0:
            continue
        L, t = A @ np.asarray(T, float)[:3, :3], A @ np.asarray(T, float)[:3, 3]
        f = np.asarray(geom.faces, np.int64)
        # a mirroring node turns the triangles inside out: their winding is reversed to keep them facing out
        groups.setdefault(_rgba(geom), []).append((np.asarray(geom.vertices, float) @ L.T + t,
                                                   f[:, ::-1] if np.linalg.det(L) < 0 else f))
    parts = []
    for rgba, pieces in groups.items():
        offsets = np.cumsum([0] + [len(v) for v, _ in pieces])[:-1]
        merged = trimesh.Trimesh(np.concatenate([v for v, _ in pieces]),
                                 np.concatenate([f + o for (_, f), o in zip(pieces, offsets)]), process=True)
        parts.append(MeshPart(rgba, np.asarray(merged.vertices, float), np.asarray(merged.faces, np.int64)))
    return tuple(parts)


def collada_up_axis(path: str | Path) -> str:
    """The Collada file's ``<up_axis>`` (``X_UP``, ``Y_UP`` or ``Z_UP``; COLLADA's default ``Y_UP`` when it has
    none), cached by the file's sha256."""
    return _asset(sha256_file(path), str(path))[1]


@functools.lru_cache(maxsize=256)
def _asset(digest: str, path: str) -> tuple[float, str]:
    """The Collada file's unit [m per file unit] and up axis (pycollada reads its ``<asset>``)."""
    import collada

    del digest  # the cache key: the same bytes at another path, or new bytes at this one, are told apart
    asset = collada.Collada(path, ignore=[collada.common.DaeError]).assetInfo
    return float(asset.unitmeter or 1.0), str(asset.upaxis or "Y_UP")


def write_collision_obj(path: str | Path, folder: Path) -> Path:
    """The Collada file at ``path`` as one OBJ in ``folder`` (which the caller owns), for a collision shape: all
    the triangles of :func:`collada_parts` (the file's frame, z up, [m]) as one object without colours or
    normals, so that PyBullet, which makes one convex hull per OBJ object, makes one hull of them all, as it does
    of a Collada file's triangles. Named by the file's sha256 (its first 16 hex digits, ``<digest>.obj``),
    written once per folder; same file bytes, same OBJ bytes. Returns its path."""
    import trimesh

    full = sha256_file(path)
    obj = Path(folder) / f"{full[:16]}.obj"
    if not obj.is_file():
        parts = _collada_parts(full, str(path))
        offsets = np.cumsum([0] + [len(p.vertices) for p in parts])[:-1]
        mesh = trimesh.Trimesh(np.concatenate([p.vertices for p in parts]),
                               np.concatenate([p.faces + o for p, o in zip(parts, offsets)]), process=False)
        mesh.export(obj, file_type="obj", include_normals=False)
    return obj


def _rgba(geom) -> tuple[float, float, float, float]:
    """A trimesh geometry's one colour (its material's diffuse, or its uniform face colour), each 0…1, rounded to
    1/255 as the file's colours are read."""
    vis = geom.visual
    mat = getattr(vis, "material", None)
    if mat is not None:
        c = mat.main_color
    elif getattr(vis, "kind", None) in ("face", "vertex"):
        c = vis.main_color
    else:
        return DEFAULT_RGBA
    return tuple(round(float(x) / 255.0, 4) for x in np.asarray(c, float)[:4])


def decimate(vertices: np.ndarray, faces: np.ndarray, max_faces: int) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (V × 3, float32) and faces (F × 3) decimated towards ``max_faces`` triangles by quadric error
    decimation (fast-simplification; it may stop above on a mesh of many small pieces), unchanged when fewer."""
    import fast_simplification

    v, f = np.asarray(vertices, np.float32), np.asarray(faces, np.int64)
    if len(f) > max_faces:
        v, f = fast_simplification.simplify(v, f, target_reduction=1.0 - max_faces / len(f))
    return v, f


def decimated_parts(parts: tuple[MeshPart, ...], max_faces: int) -> list[MeshPart]:
    """``parts`` decimated (:func:`decimate`) towards ``max_faces`` triangles in all, each part's share in
    proportion to its triangles (at least one)."""
    total = sum(len(p.faces) for p in parts)
    out = []
    for p in parts:
        v, f = decimate(p.vertices, p.faces, max(int(max_faces * len(p.faces) / max(total, 1)), 1))
        out.append(MeshPart(p.rgba, v, f))
    return out


def write_render_urdf(urdf_path: str | Path, folder: Path) -> Path:
    """A copy of the URDF at ``urdf_path`` in ``folder`` (which the caller owns) for PyBullet's renderer: mesh
    paths made absolute, and each Collada ``<visual>`` mesh replaced by one ``<visual>`` per colour (same origin,
    same scale, an OBJ of :func:`collada_parts` in ``folder`` named by the file's hash, and a ``<material>`` of
    that colour). Other visuals and every ``<collision>`` are kept as they are; returns the copy's path."""
    import trimesh

    from pipeline.validate.pybullet_check.urdf import _resolve_mesh

    urdf = Path(urdf_path)
    folder = Path(folder)
    tree = ET.parse(urdf)
    root = tree.getroot()
    for mesh in root.iter("mesh"):
        if "filename" in mesh.attrib:
            mesh.attrib["filename"] = _resolve_mesh(mesh.attrib["filename"], urdf.parent)
    written: set[str] = set()
    for link in root.findall("link"):
        for k, visual in enumerate(link.findall("visual")):
            mesh = visual.find("geometry/mesh")
            if mesh is None or Path(mesh.attrib.get("filename", "")).suffix.lower() != ".dae":
                continue
            src = mesh.attrib["filename"]
            full = sha256_file(src)
            digest = full[:16]
            at = list(link).index(visual)
            link.remove(visual)
            for i, part in enumerate(_collada_parts(full, src)):
                obj = folder / f"{digest}_{i}.obj"
                if obj.name not in written:
                    trimesh.Trimesh(part.vertices, part.faces, process=False).export(obj, file_type="obj",
                                                                                  include_normals=False)
                    written.add(obj.name)
                new = ET.Element("visual", name=f"{visual.attrib.get('name', link.attrib['name'])}_{k}_{i}")
                if (origin := visual.find("origin")) is not None:
                    new.append(origin)
                m = ET.SubElement(ET.SubElement(new, "geometry"), "mesh", filename=str(obj))
                if "scale" in mesh.attrib:
                    m.attrib["scale"] = mesh.attrib["scale"]
                hexname = "".join(f"{round(c * 255):02x}" for c in part.rgba)
                ET.SubElement(ET.SubElement(new, "material", name=f"collada_{hexname}"), "color",
                              rgba=" ".join(f"{c:.4g}" for c in part.rgba))
                link.insert(at + i, new)
    out = folder / (urdf.stem + "_render.urdf")
    tree.write(out, encoding="utf-8", xml_declaration=True)
    return out
