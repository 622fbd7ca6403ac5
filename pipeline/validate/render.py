"""The robot drawn with its own geometry (issue 20): a walk replayed on the robot's URDF meshes in PyBullet's
software renderer (``ER_TINY_RENDERER``, headless, about 0.2 s per 480×360 frame), with the support polygon
(outline) and the multibody ZMP (dot) drawn on the floor; the ch. 7 experiments' boxes (blocks, stairs, walls) in
the scene and their pushes as an arrow at the CoM.

The walk is kinematic: each frame puts the robot at its configuration (Pinocchio ``q``: free flyer, then the
joints) without simulating; the camera looks at the pelvis from the front left, at a distance proportional to
the robot's height, and follows it along x. The overlay projects world points with the renderer's own view and
projection matrices, so it lies where the floor is drawn. Output: a GIF animation and a PNG of snapshots; same
walk, same bytes (a software renderer, no clock).

Frames: world of DESIGN §3 (x forward, y left, z up, floor z = 0); lengths [m].
"""
from __future__ import annotations

import contextlib
import os
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

from pipeline.io.artifacts import write_bytes

SIZE = (480, 360)            # frame width, height [px]
GIF_FPS, GIF_FRAMES = 4, 80  # the animation: 4 frames per walk second, at most 80 (0.2 s of rendering each)
GIF_SIZE = (400, 300)        # its frames [px]: 70 % of the snapshots' bytes per frame, the robot still clear
SHOTS = 4                    # instants in the snapshots PNG
GIF_COLOURS = 64             # shaded meshes, the floor's checks, the overlay: 64 shared colours show no banding
SUPPORT_RGB = (30, 150, 60)
ZMP_RGB = (215, 40, 40)
TERRAIN_RGB = (205, 140, 45)    # boxes the robot may stand on (ochre)
OBSTACLE_RGB = (40, 150, 140)   # boxes it must not touch (teal: not the floor's blue checks)
PUSH_RGB = (200, 30, 200)       # the push arrow (magenta: no mesh, floor or box is)


@contextlib.contextmanager
def _quiet_c_output():
    """Standard output and error of C code (PyBullet's importer) to /dev/null for the block."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        yield
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in (*saved, devnull):
            os.close(fd)


class MeshScene:
    """A PyBullet DIRECT world with the floor, the robot's URDF (its visual meshes) and ``boxes`` (dicts of
    an experiment's ``boxes``: ``centre_m``, ``size_m`` full extents, ``terrain``; world frame [m]), for rendering
    only.

    The robot is loaded from a copy of its URDF in a temporary folder that lives as long as the scene, its Collada
    meshes converted to coloured OBJ parts (:func:`pipeline.validate.meshes.write_render_urdf`: PyBullet's own
    Collada importer drew Y_UP meshes out of place, in their URDF colour over the files' own); STL and OBJ meshes
    are drawn from their files."""

    def __init__(self, robot, size: tuple[int, int] = SIZE, boxes=()):
        import tempfile

        import pybullet as p
        import pybullet_data

        from pipeline.validate.meshes import write_render_urdf

        self.p, self.robot, self.size = p, robot, size
        self._tmp = tempfile.TemporaryDirectory(prefix="render_")
        urdf = write_render_urdf(robot.urdf_path, Path(self._tmp.name))
        self.cid = p.connect(p.DIRECT)
        p.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=self.cid)
        with _quiet_c_output():   # the URDF importer prints a warning per link without inertia, on the terminal
            p.loadURDF("plane.urdf", physicsClientId=self.cid)
            self.body = p.loadURDF(str(urdf), [0, 0, 1], physicsClientId=self.cid)
        self.joints = {}
        for j in range(p.getNumJoints(self.body, physicsClientId=self.cid)):
            info = p.getJointInfo(self.body, j, physicsClientId=self.cid)
            if info[2] in (p.JOINT_REVOLUTE, p.JOINT_PRISMATIC):
                self.joints[info[1].decode()] = j
        dyn = p.getDynamicsInfo(self.body, -1, physicsClientId=self.cid)
        # PyBullet places the base by its inertial frame; Pinocchio's free flyer is the base link's frame
        self.base_inertial = pin.XYZQUATToSE3(np.r_[dyn[3], dyn[4]])
        model = robot.model
        self.qidx = {model.names[j]: model.joints[j].idx_q for j in range(2, model.njoints)
                     if model.joints[j].nq == 1 and model.names[j] in self.joints}
        for b in boxes:
            self.add_box(b)

    def add_box(self, box: dict) -> int:
        """A visual-only box (no collision: nothing is simulated) in :data:`TERRAIN_RGB` or
        :data:`OBSTACLE_RGB`; returns its body id."""
        p, cid = self.p, self.cid
        rgb = TERRAIN_RGB if box.get("terrain", True) else OBSTACLE_RGB
        vis = p.createVisualShape(p.GEOM_BOX, halfExtents=[0.5 * float(v) for v in box["size_m"]],
                                  rgbaColor=[c / 255 for c in rgb] + [1.0], physicsClientId=cid)
        return p.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=-1, baseVisualShapeIndex=vis,
                                 basePosition=[float(v) for v in box["centre_m"]], physicsClientId=cid)

    def close(self) -> None:
        self.p.disconnect(physicsClientId=self.cid)
        self._tmp.cleanup()

    def __enter__(self) -> "MeshScene":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def pose(self, q: np.ndarray) -> None:
        """Put the robot at configuration ``q``."""
        M = pin.XYZQUATToSE3(np.asarray(q[:7], float)) * self.base_inertial
        self.p.resetBasePositionAndOrientation(self.body, M.translation.tolist(),
                                               pin.Quaternion(M.rotation).coeffs().tolist(), physicsClientId=self.cid)
        for name, iq in self.qidx.items():
            self.p.resetJointState(self.body, self.joints[name], float(q[iq]), 0.0, physicsClientId=self.cid)

    def camera(self, target: np.ndarray) -> tuple[list, list]:
        """View and projection matrices looking at ``target`` (world) from the front left."""
        d = 1.5 * float(self.robot.height_m)
        eye = np.asarray(target, float) + d * np.array([0.35, -0.90, 0.22])
        view = self.p.computeViewMatrix(eye.tolist(), list(map(float, target)), [0, 0, 1])
        proj = self.p.computeProjectionMatrixFOV(45.0, self.size[0] / self.size[1], 0.05, 30.0)
        return view, proj

    def image(self, q: np.ndarray, *, polygon: np.ndarray | None = None, zmp: np.ndarray | None = None,
              push: np.ndarray | None = None, com: np.ndarray | None = None) -> np.ndarray:
        """The robot at ``q`` (H × W × 3 uint8), with the support ``polygon`` (K × 2, on the floor) and the
        ``zmp`` (x, y) drawn over it, and a ``push`` (x, y) [N] on the CoM ``com`` (world) as an arrow ending
        there, labelled with its force (its length is fixed: the label gives the size)."""
        from PIL import Image, ImageDraw

        self.pose(q)
        root = np.asarray(q[:3], float)
        view, proj = self.camera(np.array([root[0], root[1], 0.55 * float(self.robot.height_m)]))
        w, h = self.size
        _, _, rgba, _, _ = self.p.getCameraImage(w, h, view, proj, renderer=self.p.ER_TINY_RENDERER,
                                                 physicsClientId=self.cid)
        img = Image.fromarray(np.asarray(rgba, np.uint8).reshape(h, w, 4)[..., :3])
        draw = ImageDraw.Draw(img)
        to_px = _projector(view, proj, w, h)
        if polygon is not None and len(polygon) >= 3:
            pts = [to_px((x, y, 0.002)) for x, y in polygon]
            draw.line(pts + [pts[0]], fill=SUPPORT_RGB, width=2)
        if zmp is not None and np.all(np.isfinite(zmp)):
            u, v = to_px((zmp[0], zmp[1], 0.002))
            draw.ellipse([u - 4, v - 4, u + 4, v + 4], fill=ZMP_RGB)
        if push is not None and com is not None and np.hypot(*push[:2]) > 0:
            _arrow(draw, to_px, np.asarray(com, float), np.asarray(push[:2], float), 0.3 * float(self.robot.height_m))
        return np.asarray(img)


def _arrow(draw, to_px, head: np.ndarray, force: np.ndarray, length: float) -> None:
    """An arrow of ``length`` [m] along ``force`` (x, y) [N] ending at the world point ``head``, with its
    magnitude written at its tail."""
    d = np.r_[force / np.hypot(*force), 0.0]
    tail = head - length * d
    (u0, v0), (u1, v1) = to_px(tail), to_px(head)
    draw.line([(u0, v0), (u1, v1)], fill=PUSH_RGB, width=4)
    a = np.arctan2(v1 - v0, u1 - u0)
    wings = [(u1 - 12 * np.cos(a + s), v1 - 12 * np.sin(a + s)) for s in (0.5, -0.5)]
    draw.polygon([(u1, v1), *wings], fill=PUSH_RGB)
    draw.text((u0 - 10, v0 - 14), f"{np.hypot(*force):.0f} N", fill=PUSH_RGB)


def _projector(view, proj, w: int, h: int):
    """World point → pixel (u, v) with PyBullet's column-major view and projection matrices."""
    m = np.asarray(proj, float).reshape(4, 4).T @ np.asarray(view, float).reshape(4, 4).T

    def to_px(p):
        c = m @ np.array([p[0], p[1], p[2], 1.0])
        x, y = c[0] / c[3], c[1] / c[3]
        return float((x + 1.0) * 0.5 * w), float((1.0 - y) * 0.5 * h)
    return to_px


def support_polygon(robot, q: np.ndarray, support: str) -> np.ndarray:
    """The support polygon (convex hull, counter-clockwise, on the floor) of the soles in contact at ``q``:
    ``support`` ``"left"``, ``"right"`` or ``"double"``."""
    from scipy.spatial import ConvexHull

    half = 0.5 * np.asarray(robot.contact_size_m, float)
    corners = np.array([[half[0], half[1]], [-half[0], half[1]], [-half[0], -half[1]], [half[0], -half[1]]])
    pts = []
    for side, M in robot.sole_placements(q).items():
        if support in (side, "double"):
            for c in corners:
                pts.append((M.rotation @ np.array([c[0], c[1], 0.0]) + M.translation)[:2])
    pts = np.asarray(pts)
    return pts[ConvexHull(pts).vertices] if len(pts) >= 3 else pts


def render_walk(robot, q: np.ndarray, frames, *, support=None, zmp=None, size: tuple[int, int] = SIZE,
                boxes=(), push=None, com=None, scene: MeshScene | None = None) -> list[np.ndarray]:
    """The images of the walk ``q`` at frame indices ``frames`` (``size`` pixels), each with its support polygon
    (from the per-frame ``support`` labels) and ``zmp`` (N × 2) where given, among the ``boxes``
    (:class:`MeshScene`), with the ``push`` (N × 2) [N] at the ``com`` (N × 3) where given and not zero.
    ``scene``: a scene of this robot with these boxes already loaded, drawn in instead of a new one."""
    if scene is None:
        with MeshScene(robot, size, boxes) as own:
            return render_walk(robot, q, frames, support=support, zmp=zmp, size=size, push=push, com=com,
                               scene=own)
    out = []
    kept, scene.size = scene.size, size
    try:
        for k in frames:
            poly = support_polygon(robot, q[k], str(support[k])) if support is not None else None
            out.append(scene.image(q[k], polygon=poly, zmp=None if zmp is None else zmp[k],
                                   push=None if push is None else push[k], com=None if com is None else com[k]))
    finally:
        scene.size = kept
    return out


def write_gif(images: list[np.ndarray], path: Path, fps: float, colors: int = GIF_COLOURS) -> None:
    """An animated GIF of ``images`` (H × W × 3 uint8) at ``fps``, looping, written atomically: one palette of
    ``colors`` (median cut over a sample of the frames, no dither) for every frame, so that Pillow's optimiser
    stores only what changes from one frame to the next."""
    import io

    from PIL import Image

    sample = np.concatenate(list(images[::max(len(images) // 8, 1)]), axis=0)
    palette = Image.fromarray(sample).quantize(colors=colors, method=Image.Quantize.MEDIANCUT,
                                               dither=Image.Dither.NONE)
    frames = [Image.fromarray(im).quantize(palette=palette, dither=Image.Dither.NONE) for im in images]
    buf = io.BytesIO()
    frames[0].save(buf, format="GIF", save_all=True, append_images=frames[1:], duration=int(round(1000 / fps)),
                   loop=0, optimize=True)
    write_bytes(path, buf.getvalue())


def write_snapshots(images: list[np.ndarray], path: Path, columns: int = 4) -> None:
    """The images side by side (``columns`` per row) as one PNG, written atomically."""
    import io

    from PIL import Image

    h, w = images[0].shape[:2]
    rows = int(np.ceil(len(images) / columns))
    sheet = Image.new("RGB", (w * min(columns, len(images)), h * rows), (255, 255, 255))
    for i, im in enumerate(images):
        sheet.paste(Image.fromarray(im), ((i % columns) * w, (i // columns) * h))
    buf = io.BytesIO()
    sheet.save(buf, format="PNG", optimize=False)
    write_bytes(path, buf.getvalue())


def write_walk_renders(robot, t: np.ndarray, q: np.ndarray, png: Path, gif: Path, *, support=None, zmp=None,
                       boxes=(), push=None, com=None, fps: float = GIF_FPS, max_frames: int = GIF_FRAMES,
                       shots: int = SHOTS) -> None:
    """The walk ``q`` at times ``t`` [s] drawn with the robot's meshes: ``shots`` snapshots, evenly spread, in
    ``png`` and an animation at ``fps`` frames per walk second (at most ``max_frames``, from the start, of
    :data:`GIF_SIZE`) in ``gif``, each frame with its support polygon (``support`` labels) and the ``zmp`` (or
    CoP) dot (N × 2), among the ``boxes`` and with the ``push`` arrow at the ``com`` (:func:`render_walk`).

    With a push, its first sample is one of the snapshots (the nearest of the evenly spread ones moves there) and
    a frame of the animation (its frames are shifted to it), so that a push shorter than a frame still shows."""
    picks = np.linspace(0, len(t) - 1, shots).round().astype(int)
    every = max(int(round(1.0 / (fps * (t[1] - t[0])))), 1)
    first = 0
    if push is not None and (on := np.nonzero(np.hypot(*np.asarray(push, float).T[:2]) > 0)[0]).size:
        first = int(on[0]) % every
        picks[np.argmin(np.abs(picks - on[0]))] = on[0]
        picks = np.unique(picks)
    anim = np.arange(first, len(t), every)[:max_frames]
    with MeshScene(robot, SIZE, boxes) as scene:        # one scene for both: loading the robot takes ~0.8 s
        extra = {"push": push, "com": com, "scene": scene}
        shots_img = render_walk(robot, q, picks, support=support, zmp=zmp, **extra)
        anim_img = render_walk(robot, q, anim, support=support, zmp=zmp, size=GIF_SIZE, **extra)
    write_snapshots(shots_img, png)
    write_gif(anim_img, gif, fps)
