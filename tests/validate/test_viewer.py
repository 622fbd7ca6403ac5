"""pipeline.validate.viewer: the walk's interactive 3D viewer is one self-contained HTML page (no URL loads),
holds every visual geometry of the robot once and one animation key per frame, gives the same bytes for the same
walk, and draws the robot in headless Chromium without a network."""
from __future__ import annotations

import base64
import json
import re
import shutil
import subprocess

import numpy as np
import pytest

pytest.importorskip("meshcat")

import umsgpack  # noqa: E402

from pipeline.transfer.robot import load_robot  # noqa: E402
from pipeline.validate.viewer import MAX_FACES, ZMP_NODE, frame_indices, visual_model, write_viewer  # noqa: E402
from tests.conftest import ROOT  # noqa: E402


@pytest.fixture(scope="module")
def g1():
    return load_robot("g1", robots_dir=ROOT / "robots")


def _walk(robot):
    """A 1.2 s walk sampled at 100 Hz: the robot slides forward at 0.3 m/s and swings one joint."""
    t = np.arange(120) * 0.01
    q = np.repeat(robot.q_nominal[None], len(t), axis=0)
    q[:, 0] += 0.3 * t
    q[:, 7 + 3] += 0.4 * np.sin(2 * np.pi * t)
    return t, q


@pytest.fixture(scope="module")
def page(g1, tmp_path_factory):
    t, q = _walk(g1)
    path = tmp_path_factory.mktemp("viewer") / "walk_viewer.html"
    n = write_viewer(g1, t, q, path, zmp=q[:, :2], title="G1 test walk")
    return path, n, t


def _packets(text: str) -> list[dict]:
    arr = re.search(r"var packets = (\[.*?\]);", text, re.S).group(1)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in json.loads(arr)]


def test_self_contained_page(page):
    path, _, _ = page
    text = path.read_text(encoding="utf-8")
    assert text.startswith("<!DOCTYPE html>") and "MeshCat.Viewer" in text and len(text) > 800_000
    # nothing is loaded from elsewhere: no external script, style or fetch (namespace URIs inside three.js are
    # strings, not loads)
    assert not re.search(r"<(script|link|img|iframe)[^>]+(src|href)\s*=", text, re.I)
    assert not re.search(r"""(fetch|import|url)\s*\(\s*['"]?(https?:)?//""", text, re.I)
    assert "@import" not in text


def test_every_visual_geometry_and_one_key_per_frame(page, g1):
    path, n, t = page
    frames, rate = frame_indices(t)
    assert n == len(frames) == 30 and rate == pytest.approx(25.0)
    cmds = _packets(path.read_text(encoding="utf-8"))
    names = [go.name for go in visual_model(g1).geometryObjects]
    objects = {c["path"] for c in cmds if c["type"] == "set_object"}
    assert {f"/meshcat/robot/visuals/{g}" for g in names} <= objects
    meshes = [c for c in cmds if c["type"] == "set_object" and "/visuals/" in c["path"]]
    assert len(meshes) == len({c["path"] for c in meshes}) == len(names)     # each mesh embedded once
    faces = []
    for c in meshes:                                               # G1's STL meshes: indexed, decimated
        (geom,) = c["object"]["geometries"]
        assert geom["type"] == "BufferGeometry"
        faces.append(len(geom["data"]["index"]["array"].data) // 12)    # 3 uint32 per triangle
    # at most MAX_FACES a mesh, but for one the decimator cannot take that far (measured: 126 k of 290 k in all)
    assert min(faces) > 0 and sum(f > MAX_FACES for f in faces) <= 1 and sum(faces) <= len(names) * MAX_FACES
    assert path.stat().st_size < 6_000_000                          # G1's STL files alone are 14.5 MB
    (anim,) = [c for c in cmds if c["type"] == "set_animation"]
    clips = {a["path"]: a["clip"] for a in anim["animations"]}
    assert set(clips) == {f"/meshcat/robot/visuals/{g}" for g in names} | {f"/meshcat/{ZMP_NODE}"}
    for clip in clips.values():
        assert clip["fps"] == pytest.approx(25.0)
        for track in clip["tracks"]:
            assert [k["time"] for k in track["keys"]] == list(range(n))
    # the pelvis moves 0.3 m/s forward: its position track follows the walk's root
    pelvis = next(c for p, c in clips.items() if "pelvis" in p)
    x = np.array([k["value"][0] for k in next(tr for tr in pelvis["tracks"] if tr["name"] == ".position")["keys"]])
    assert x[-1] - x[0] == pytest.approx(0.3 * (t[frames[-1]] - t[0]), abs=1e-3)


def test_same_walk_same_bytes(page, g1, tmp_path):
    path, _, _ = page
    t, q = _walk(g1)
    again = tmp_path / "again.html"
    write_viewer(g1, t, q, again, zmp=q[:, :2], title="G1 test walk")
    assert again.read_bytes() == path.read_bytes()


@pytest.mark.skipif(shutil.which("chromium") is None, reason="chromium is not installed")
def test_chromium_offline_draws_the_robot(page, tmp_path):
    """Headless Chromium, every connection sent to a closed port: the WebGL canvas (software GL) is drawn, and
    the robot is in it: light grey meshes, a colour that meshcat's empty scene (a blue gradient, a grey grid,
    the axes) does not have (measured: 0 such pixels in the empty scene, about 550 with G1 at 480 × 360)."""
    from PIL import Image

    path, _, _ = page
    shot = tmp_path / "shot.png"
    subprocess.run([shutil.which("chromium"), "--headless", "--no-sandbox", "--use-gl=angle", "--use-angle=swiftshader",
                    "--enable-unsafe-swiftshader", "--proxy-server=127.0.0.1:9", "--proxy-bypass-list=<-loopback>",
                    "--window-size=480,360", "--virtual-time-budget=3000", f"--screenshot={shot}", path.as_uri()],
                   check=True, capture_output=True, timeout=120)
    img = np.asarray(Image.open(shot).convert("RGB"), int)
    assert img.shape[:2] == (360, 480) and img.std() > 10            # drawn: not one flat colour
    scene = img[30:]                                                 # below meshcat's "Open Controls" bar
    light_grey = (scene.min(axis=2) > 150) & (np.ptp(scene, axis=2) < 30)
    assert light_grey.sum() > 200, light_grey.sum()


def _first_frame_points(cmds: list[dict]) -> np.ndarray:
    """World points of every embedded visual mesh at the animation's first key (its position, quaternion and
    scale tracks, as three.js composes them)."""
    from scipy.spatial.transform import Rotation

    (anim,) = [c for c in cmds if c["type"] == "set_animation"]
    clips = {a["path"]: a["clip"] for a in anim["animations"]}
    pts = []
    for c in cmds:
        if c["type"] == "set_object" and "/visuals/" in c["path"]:
            (geom,) = c["object"]["geometries"]
            v = np.frombuffer(geom["data"]["attributes"]["position"]["array"].data, np.float32).reshape(-1, 3)
            key = {tr["name"]: tr["keys"][0]["value"] for tr in clips[c["path"]]["tracks"]}
            v = v * np.asarray(key.get(".scale", [1.0, 1.0, 1.0]))
            pts.append(v @ Rotation.from_quat(key[".quaternion"]).as_matrix().T + np.asarray(key[".position"]))
    return np.concatenate(pts)


@pytest.mark.parametrize("name", ["icub", "romeo"])
def test_collada_robots_embedded_upright_in_their_colours(name, tmp_path):
    """iCub's and Romeo's meshes are Collada files. Embedded as their files, meshcat's three.js loader drew iCub
    (Y_UP) tiny and turned, and Romeo's page was 20.8 MB (a 16 s walk). Now each is an indexed mesh with the
    file's colours per vertex, decimated like an STL: the robot at its first key stands on the floor at its
    height (bent knees: iCub 1.026 of 1.04 m, Romeo 1.363 of 1.40), and the page is small (measured on a 16 s
    walk: iCub 10.3 → 3.6 MB, Romeo 20.8 → 5.7 MB)."""
    robot = load_robot(name, robots_dir=ROOT / "robots")
    t, q = _walk(robot)
    path = tmp_path / f"{name}_viewer.html"
    write_viewer(robot, t, q, path)
    cmds = _packets(path.read_text(encoding="utf-8"))
    meshes = [c for c in cmds if c["type"] == "set_object" and "/visuals/" in c["path"]]
    assert len(meshes) == len(visual_model(robot).geometryObjects)
    for c in meshes:
        (geom,) = c["object"]["geometries"]
        (mat,) = c["object"]["materials"]
        assert geom["type"] == "BufferGeometry" and "color" in geom["data"]["attributes"] and mat["vertexColors"]
        rgb = np.frombuffer(geom["data"]["attributes"]["color"]["array"].data, np.float32)
        assert rgb.min() >= 0.0 and rgb.max() <= 1.0
    pts = _first_frame_points(cmds)
    assert pts[:, 2].min() == pytest.approx(0.0, abs=0.005)
    assert 0.96 * robot.height_m < np.ptp(pts[:, 2]) < 1.01 * robot.height_m
    assert path.stat().st_size < 8_000_000
