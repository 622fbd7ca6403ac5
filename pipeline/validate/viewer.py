"""An interactive 3D viewer of a walk in one self-contained HTML file (issue 20): the robot's URDF visual meshes,
animated along the walk, drawn by meshcat's three.js viewer; opens offline in a browser, no server.

How: Pinocchio's :class:`~pinocchio.visualize.MeshcatVisualizer` loads the robot's visual model into a
``meshcat.Visualizer`` whose window is a :class:`Recorder` (it keeps each command's msgpack packet instead of
sending it to a meshcat server); the walk becomes a ``meshcat.animation.Animation`` (one key per frame and visual
geometry: its placement by Pinocchio FK of the visual model, as ``MeshcatVisualizer.display`` computes it); the
page embeds meshcat's bundled ``main.min.js`` and replays the packets (base64 msgpack →
``viewer.handle_command_bytearray``), as meshcat's own ``static_html`` does. The animation controls (play, time
scrubbing) are meshcat's; the multibody ZMP, where given, is a red dot on the floor.

Size: each mesh is embedded once, as an indexed triangle mesh decimated to :data:`MAX_FACES` triangles
(quadric error decimation, fast-simplification; it stops earlier on a mesh of many small pieces: the default robot's
pelvis contour keeps 8.9 k of 19 k; the default robot's 35 meshes: 290 k triangles, 14.5 MB of STL → 126 k triangles,
2.3 MB). An STL/OBJ mesh takes its URDF colour; a Collada mesh is first read as coloured parts, its own node
transforms, unit and up axis applied (:mod:`pipeline.validate.meshes`; embedded as their files, meshcat's three.js
loader drew Y_UP meshes tiny and turned), and keeps the file's colours as vertex colours (a robot with 30
Collada files, 16 s walk: 20.8 → 5.7 MB). The animation holds only transforms, at most :data:`FPS` frames per
second of the walk, in single-precision floats. Same walk, same bytes: meshcat's random object UUIDs are
renumbered in order of appearance.

Frame: world of DESIGN §3 (x forward, y left, z up, floor z = 0, meshcat's own convention); lengths [m], time [s].
"""
from __future__ import annotations

import base64
import functools
import json
import uuid
from pathlib import Path

import numpy as np
import pinocchio as pin

from pipeline.io.artifacts import sha256_file, write_text
from pipeline.validate.meshes import collada_parts, decimate, decimated_parts

FPS = 25.0                  # animation frames per walk second, at most
MAX_FACES = 4000            # triangles per embedded mesh, at most: a link still reads as itself when turned
ROOT_NODE = "robot"         # the robot's node in the meshcat tree: /meshcat/robot/visuals/<geometry>
ZMP_NODE = "walk/zmp"
ZMP_RGB = 0xD72828
ZMP_RADIUS_M = 0.015


class Recorder:
    """A meshcat window that records: ``send`` keeps the lowered command as its msgpack packet (what a meshcat
    server would forward to the browser), with UUIDs renumbered so that the same scene gives the same bytes."""

    def __init__(self):
        self.packets: list[bytes] = []
        self.commands: list[dict] = []    # the lowered commands, for inspection
        self._uuids: dict[str, str] = {}

    def send(self, command) -> None:
        import umsgpack

        data = self._renumber(command.lower())
        self.commands.append(data)
        # single precision: the animation's keys are Python floats (float64 by default), 1e-7 relative is plenty
        self.packets.append(umsgpack.packb(data, force_float_precision="single"))

    def _renumber(self, data):
        found: list[str] = []

        def collect(x):
            if isinstance(x, dict):
                if isinstance(x.get("uuid"), str):
                    found.append(x["uuid"])
                for v in x.values():
                    collect(v)
            elif isinstance(x, list):
                for v in x:
                    collect(v)
        collect(data)
        for u in found:
            self._uuids.setdefault(u, str(uuid.UUID(int=len(self._uuids) + 1)))

        def swap(x):
            if isinstance(x, dict):
                return {k: swap(v) for k, v in x.items()}
            if isinstance(x, list):
                return [swap(v) for v in x]
            return self._uuids.get(x, x) if isinstance(x, str) else x
        return swap(data)


def visual_model(robot) -> pin.GeometryModel:
    """The robot's visual geometry (its URDF ``<visual>`` elements), mesh files resolved below the URDF's
    ancestors (``package://<pkg>/...`` where ``<pkg>`` is one of them); a copy of the one read first in this
    process for the same model and URDF file (a stage draws several walks of one robot)."""
    return _visual_model(robot.model, str(robot.urdf_path), sha256_file(robot.urdf_path)).copy()


@functools.lru_cache(maxsize=8)
def _visual_model(model: pin.Model, urdf: str, digest: str) -> pin.GeometryModel:
    """:func:`visual_model`'s geometry, cached by the model object and the URDF file's sha256 (``digest``)."""
    del digest  # the cache key
    return pin.buildGeomFromUrdf(model, urdf, pin.GeometryType.VISUAL,
                                 package_dirs=[str(p) for p in Path(urdf).parents])


def decimated_mesh(path: str, max_faces: int = MAX_FACES):
    """The mesh file at ``path`` (STL, OBJ) as a meshcat triangle mesh decimated towards ``max_faces`` triangles,
    its vertices merged (indexed: about a third of an STL's bytes before any decimation)."""
    import meshcat.geometry as mg

    return mg.TriangularMeshGeometry(*_decimated_file(sha256_file(path), str(path), max_faces))


@functools.lru_cache(maxsize=512)
def _decimated_file(digest: str, path: str, max_faces: int) -> tuple[np.ndarray, np.ndarray]:
    """:func:`decimated_mesh`'s arrays, cached by the file's sha256 (``digest``): every walk a stage draws shares
    them (read-only)."""
    import trimesh

    del digest  # the cache key
    mesh = trimesh.load(path, force="mesh")
    v, f = decimate(mesh.vertices, mesh.faces, max_faces)
    v.flags.writeable = f.flags.writeable = False
    return v, f


def decimated_collada(path: str, max_faces: int = MAX_FACES):
    """The Collada file at ``path`` as a meshcat mesh (geometry and material) in the file's frame with z up [m]:
    its coloured parts (:func:`~pipeline.validate.meshes.collada_parts`) decimated towards ``max_faces`` triangles
    in all and drawn in their colours (per-vertex colours, Phong shading)."""
    import meshcat.geometry as mg

    v, f, rgb = _decimated_collada(sha256_file(path), str(path), max_faces)
    return mg.Mesh(mg.TriangularMeshGeometry(v, f, color=rgb), mg.MeshPhongMaterial(vertexColors=True))


@functools.lru_cache(maxsize=512)
def _decimated_collada(digest: str, path: str, max_faces: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`decimated_collada`'s vertices, faces and vertex colours, cached by the file's sha256 (read-only)."""
    del digest  # the cache key
    parts = decimated_parts(collada_parts(path), max_faces)
    offsets = np.cumsum([0] + [len(p.vertices) for p in parts])[:-1]
    v = np.concatenate([p.vertices for p in parts]).astype(np.float32)
    f = np.concatenate([p.faces + o for p, o in zip(parts, offsets)])
    rgb = np.concatenate([np.tile(np.asarray(p.rgba[:3], np.float32), (len(p.vertices), 1)) for p in parts])
    for a in (v, f, rgb):
        a.flags.writeable = False
    return v, f, rgb


def _visualizer(robot, vmodel: pin.GeometryModel, max_faces: int):
    """Pinocchio's MeshcatVisualizer, but a mesh goes in decimated (:func:`decimated_mesh`,
    :func:`decimated_collada`) rather than as its file's bytes."""
    from pinocchio.visualize import MeshcatVisualizer

    class Decimating(MeshcatVisualizer):
        def loadMeshFromFile(self, geometry_object):
            suffix = Path(geometry_object.meshPath).suffix.lower()
            if suffix in (".stl", ".obj"):
                return decimated_mesh(geometry_object.meshPath, max_faces)
            if suffix == ".dae":
                return decimated_collada(geometry_object.meshPath, max_faces)
            return super().loadMeshFromFile(geometry_object)
    return Decimating(robot.model, None, vmodel)


def frame_indices(t: np.ndarray, fps: float = FPS) -> tuple[np.ndarray, float]:
    """Indices of the samples of ``t`` [s] kept at ≤ ``fps``, and the animation's frame rate [Hz] they give."""
    dt = float(t[1] - t[0]) if len(t) > 1 else 1.0 / fps
    every = max(int(np.ceil(1.0 / (fps * dt) - 1e-9)), 1)
    return np.arange(0, len(t), every), 1.0 / (every * dt)


def record_walk(robot, t: np.ndarray, q: np.ndarray, *, zmp: np.ndarray | None = None, fps: float = FPS,
                max_faces: int = MAX_FACES) -> tuple[Recorder, int]:
    """The meshcat commands of the walk ``q`` (N × nq, Pinocchio configurations at times ``t`` [s]) with its
    ``zmp`` (N × 2, on the floor) where given, and the number of animation frames."""
    import meshcat
    from meshcat.animation import Animation
    import meshcat.geometry as mg

    rec = Recorder()
    vis = meshcat.Visualizer(window=rec)
    vmodel = visual_model(robot)
    viz = _visualizer(robot, vmodel, max_faces)
    viz.initViewer(viewer=vis)
    viz.loadViewerModel(rootNodeName=ROOT_NODE)
    viz.display(np.asarray(q[0], float))
    frames, rate = frame_indices(np.asarray(t, float), fps)
    has_zmp = zmp is not None
    if has_zmp:
        vis[ZMP_NODE].set_object(mg.Sphere(ZMP_RADIUS_M), mg.MeshLambertMaterial(color=ZMP_RGB))
    _camera(vis, robot, np.asarray(q)[frames, :3])

    anim = Animation(default_framerate=rate)
    # the placements by FK of the visual model, as MeshcatVisualizer.display does, but rigid: display folds a
    # mesh's scale into the matrix, and a mirrored mesh (scale −1 on an axis) has no quaternion; its scale is a
    # track of its own, so three.js composes position, rotation and scale as the URDF says
    data, gdata = robot.model.createData(), pin.GeometryData(vmodel)
    for k, i in enumerate(frames):
        pin.forwardKinematics(robot.model, data, np.asarray(q[i], float))
        pin.updateGeometryPlacements(robot.model, data, vmodel, gdata)
        with anim.at_frame(vis, k) as frame:
            for g, go in enumerate(vmodel.geometryObjects):
                node = frame[viz.getViewerNodeName(go, pin.GeometryType.VISUAL)]
                node.set_transform(_rounded(gdata.oMg[g].homogeneous))
                if k in (0, len(frames) - 1) and not np.allclose(go.meshScale, 1.0):
                    node.set_property("scale", "vector3", [float(s) for s in go.meshScale])
            if has_zmp and np.all(np.isfinite(zmp[i])):
                T = np.eye(4)
                T[:2, 3] = np.round(zmp[i][:2], 4)
                T[2, 3] = ZMP_RADIUS_M * 0.5
                frame[ZMP_NODE].set_transform(T)
    # looping, so that the page keeps walking; the controls pause and scrub it
    vis.set_animation(anim, play=True, repetitions=1_000_000)
    return rec, len(frames)


def _rounded(T: np.ndarray) -> np.ndarray:
    """A rigid transform with its translation rounded to 0.1 mm (the keys compress no better, but they stay
    readable and stable to the last float bit across platforms)."""
    T = np.array(T, float)
    T[:3, 3] = np.round(T[:3, 3], 4)
    return T


def _camera(vis, robot, root: np.ndarray) -> None:
    """The default camera: it looks at the middle of the walk from the front left, far enough to see all of it."""
    mid = 0.5 * (root.min(axis=0) + root.max(axis=0))
    span = float(np.ptp(root[:, 0])) if len(root) else 0.0
    d = max(2.5 * float(robot.height_m), 0.9 * span)
    # the orbit controls look at the world origin (meshcat's viewer has no camera-target command), so the
    # scene, not the camera, moves: the middle of the walk to the origin (the floor grid stays, it is uniform)
    centre = np.eye(4)
    centre[:2, 3] = np.round(-mid[:2], 4)
    vis.set_transform(centre)
    off = d * np.array([0.35, -0.90, 0.30]) + np.array([0.0, 0.0, 0.5 * float(robot.height_m)])
    # meshcat's camera sits below a node rotated to three.js' y-up axes: (x, y, z) world is (x, z, -y) there
    vis["/Cameras/default/rotated/<object>"].set_property("position", [float(off[0]), float(off[2]), float(-off[1])])


PAGE = """<!DOCTYPE html>
<html lang="en">
<head><meta charset="utf-8"><title>{title}</title>
<style>body {{ margin: 0; }} #meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}</style>
</head>
<body>
<div id="meshcat-pane"></div>
<script>
{mainjs}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
// decoded and handled in order, synchronously: meshcat's static_html fetches each packet as a data: URL, whose
// promises may settle out of order (the animation before its meshes)
var packets = {packets};
for (var i = 0; i < packets.length; i++) {{
  var bin = atob(packets[i]), bytes = new Uint8Array(bin.length);
  for (var j = 0; j < bin.length; j++) {{ bytes[j] = bin.charCodeAt(j); }}
  viewer.handle_command_bytearray(bytes);
}}
</script>
</body>
</html>
"""


def page_html(packets: list[bytes], title: str) -> str:
    """One HTML page: meshcat's viewer script inline and the recorded packets replayed into it."""
    import html

    import meshcat

    mainjs = (Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js").read_text(encoding="utf-8")
    b64 = json.dumps([base64.b64encode(p).decode("ascii") for p in packets], separators=(",", ":"))
    return PAGE.format(title=html.escape(title), mainjs=mainjs, packets=b64)


def write_viewer(robot, t: np.ndarray, q: np.ndarray, path: Path, *, zmp: np.ndarray | None = None,
                 title: str = "", fps: float = FPS) -> int:
    """The walk's viewer page written atomically to ``path``; returns the number of animation frames."""
    rec, n = record_walk(robot, t, q, zmp=zmp, fps=fps)
    write_text(Path(path), page_html(rec.packets, title or f"{robot.display_name}: walk"))
    return n
