"""pipeline.validate.render: the robot drawn with its URDF meshes, the support polygon and the ZMP projected
where the floor is drawn; the same walk gives the same bytes."""
from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pybullet")

from pipeline.transfer.robot import load_robot  # noqa: E402
from pipeline.validate.render import (GIF_COLOURS, SIZE, ZMP_RGB, MeshScene, _projector, render_walk,  # noqa: E402
                                      support_polygon, write_gif)
from tests.conftest import ROOT  # noqa: E402


@pytest.fixture(scope="module")
def g1():
    return load_robot("g1", robots_dir=ROOT / "robots")


def test_the_robot_its_polygon_and_zmp_on_the_floor(g1):
    q = g1.q_nominal
    poly = support_polygon(g1, q, "double")
    soles = [M.translation[:2] for M in g1.sole_placements(q).values()]
    mid = np.mean(soles, axis=0)
    assert len(poly) >= 4 and all(np.all(np.min(poly, 0) <= s) and np.all(s <= np.max(poly, 0)) for s in soles)
    with MeshScene(g1) as scene:
        img = scene.image(q, polygon=poly, zmp=mid)
        bare = scene.image(q)
        root = np.asarray(q[:3])
        view, proj = scene.camera(np.array([root[0], root[1], 0.55 * g1.height_m]))
    assert img.shape == (SIZE[1], SIZE[0], 3) and img.dtype == np.uint8
    u, v = (int(round(c)) for c in _projector(view, proj, *SIZE)((mid[0], mid[1], 0.0)))
    assert tuple(img[v, u]) == ZMP_RGB                         # the dot is where the ZMP projects
    # the robot is drawn: the frame differs from the empty floor around the feet
    diff = np.abs(bare.astype(int) - img.astype(int)).sum(axis=2)
    assert diff.sum() > 0 and (bare[:, :, 0] < 120).sum() > 1000   # dark meshes on a light floor


def test_same_walk_same_bytes(g1, tmp_path):
    q = np.repeat(g1.q_nominal[None], 3, axis=0)
    q[1, 0] += 0.05
    support = np.array(["double"] * 3)
    for name in ("a.gif", "b.gif"):
        write_gif(render_walk(g1, q, [0, 1, 2], support=support, zmp=np.zeros((3, 2))), tmp_path / name, 4)
    assert (tmp_path / "a.gif").read_bytes() == (tmp_path / "b.gif").read_bytes()
    assert (tmp_path / "a.gif").read_bytes()[:6] == b"GIF89a"
    # one palette of at most GIF_COLOURS for every frame (the page's size, issue 20), and every frame kept
    from PIL import Image, ImageSequence

    frames = [np.asarray(f.convert("RGB")) for f in ImageSequence.Iterator(Image.open(tmp_path / "a.gif"))]
    assert len(frames) == 3
    assert len(np.unique(np.concatenate([f.reshape(-1, 3) for f in frames]), axis=0)) <= GIF_COLOURS


def test_icub_upright_in_its_colours():
    """iCub's Collada meshes are Y_UP and its URDF colours every link black: PyBullet's own importer drew it black
    (every pixel of the robot below 50), in pieces out of place (the drawing 0.55 as wide as tall, its top below
    0.9 m). Converted (pipeline.validate.meshes), the robot is drawn in the files' blue-greys from the floor to
    the projection of its head (measured: 8 % of its pixels dark, 0.24 as wide as tall)."""
    icub = load_robot("icub", robots_dir=ROOT / "robots")
    q = icub.q_nominal
    hidden = q.copy()
    hidden[2] -= 5.0                                       # under the floor: the empty scene, the same camera
    with MeshScene(icub) as scene:
        img, bare = scene.image(q), scene.image(hidden)
        view, proj = scene.camera(np.array([q[0], q[1], 0.55 * icub.height_m]))
    robot = np.abs(img.astype(int) - bare.astype(int)).sum(axis=2) > 30
    rows, cols = np.nonzero(robot.any(axis=1))[0], np.nonzero(robot.any(axis=0))[0]
    assert robot.sum() > 5000
    assert (img[robot].max(axis=1) < 50).mean() < 0.3                  # coloured, not black
    to_px = _projector(view, proj, *SIZE)
    # its top between the projections of 0.95 and 1.05 of its height above the pelvis (bent knees: 0.987),
    # its bottom at the soles' (the feet reach forward, towards the camera: a few pixels lower)
    assert to_px((q[0], q[1], 1.05 * icub.height_m))[1] < rows.min() < to_px((q[0], q[1], 0.95 * icub.height_m))[1]
    soles = [to_px(M.translation)[1] for M in icub.sole_placements(q).values()]
    assert max(soles) - 2 <= rows.max() <= max(soles) + 15
    assert np.ptp(cols) < 0.4 * np.ptp(rows)
