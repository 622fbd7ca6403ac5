"""pipeline.validate.meshes: a Collada mesh read with its up axis and colours. iCub's UPMC meshes are Y_UP: read
raw, its feet point sideways and its head is 10 cm too low (robots/icub.toml); converted, the robot assembled by
Pinocchio FK stands on its soles at its height, each foot under its ankle, in the files' colours."""
from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

pytest.importorskip("collada")

from pipeline.transfer.robot import load_robot  # noqa: E402
from pipeline.validate.meshes import collada_parts, up_axis_to_z, write_render_urdf  # noqa: E402
from pipeline.validate.viewer import visual_model  # noqa: E402
from tests.conftest import ROOT  # noqa: E402


@pytest.fixture(scope="module")
def icub():
    return load_robot("icub", robots_dir=ROOT / "robots")


def test_up_axes_to_z():
    for axis, up in (("X_UP", [1, 0, 0]), ("Y_UP", [0, 1, 0]), ("Z_UP", [0, 0, 1])):
        R = up_axis_to_z(axis)
        assert np.allclose(R @ R.T, np.eye(3)) and np.linalg.det(R) == pytest.approx(1.0)
        assert np.allclose(R @ up, [0, 0, 1])
    # Y_UP's "in" axis (+z, towards the viewer's back) is Z_UP's -y: +90° about x
    assert np.allclose(up_axis_to_z("Y_UP") @ [0, 0, 1], [0, -1, 0])


def _assembled(robot, q):
    """World points of every visual mesh part at ``q`` and, per geometry name, the points in the link frame."""
    vm = visual_model(robot)
    data, gdata = robot.model.createData(), pin.GeometryData(vm)
    pin.framesForwardKinematics(robot.model, data, q)
    pin.updateGeometryPlacements(robot.model, data, vm, gdata)
    world = {}
    for g, go in enumerate(vm.geometryObjects):
        M = gdata.oMg[g]
        v = np.concatenate([p.vertices for p in collada_parts(go.meshPath)]) * go.meshScale
        world[go.meshPath] = v @ M.rotation.T + M.translation
    return world, data


def test_icub_stands_on_its_soles_at_its_height(icub):
    q = icub.q_nominal
    world, data = _assembled(icub, q)
    pts = np.concatenate(list(world.values()))
    # soles on the floor (z = 0 at q_nominal), the top of the head at the robot's height with bent knees
    # (measured 1.026 m of 1.04; the meshes read Y_UP as Z_UP: 0.925 m)
    assert pts[:, 2].min() == pytest.approx(0.0, abs=0.003)
    assert 0.96 * icub.height_m < pts[:, 2].max() < 1.01 * icub.height_m
    for side, short in (("left", "l"), ("right", "r")):
        S = data.oMf[icub.model.getFrameId(icub.config["feet"][side]["frame"])]
        (foot,) = [v for path, v in world.items() if path.endswith(f"icub_{short}_foot.dae")]
        loc = (foot - S.translation) @ S.rotation                        # in the sole frame: x forward, z up
        lo, hi = loc.min(axis=0), loc.max(axis=0)
        # the foot lies along x under the ankle, as the collision mesh does (-0.029…0.127, ±0.030: robots/icub.toml);
        # read raw, it points sideways: y -0.11…0.05, x -0.01…0.05
        assert lo[0] == pytest.approx(-0.028, abs=0.01) and hi[0] == pytest.approx(0.128, abs=0.01)
        assert np.all(np.abs([lo[1], hi[1]]) < 0.035) and lo[2] == pytest.approx(0.0, abs=0.003)


def test_icub_parts_in_the_files_colours(icub):
    parts = [p for go in visual_model(icub).geometryObjects for p in collada_parts(go.meshPath)]
    colours = {p.rgba for p in parts}
    # the files' blue-greys, greys and the feet's yellow (the URDF's material is black for every link); black
    # in the files themselves: 24 of 52 k triangles (measured)
    assert len(colours) >= 4 and (0.64, 0.64, 0.0, 1.0) in {tuple(round(x, 2) for x in c) for c in colours}
    dark = sum(len(p.faces) for p in parts if max(p.rgba[:3]) < 0.1)
    assert dark < 0.01 * sum(len(p.faces) for p in parts)


def test_render_urdf(icub, tmp_path):
    import trimesh

    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir(), b.mkdir()
    path = write_render_urdf(icub.urdf_path, a)
    write_render_urdf(icub.urdf_path, b)
    # same file, same bytes (the copy names its folder)
    assert sorted(p.name for p in a.iterdir()) == sorted(p.name for p in b.iterdir())
    assert all((a / p.name).read_bytes() == p.read_bytes() for p in b.glob("*.obj"))
    assert path.read_text().replace(str(a), str(b)) == (b / path.name).read_text()
    root = ET.parse(path).getroot()
    src = ET.parse(icub.urdf_path).getroot()
    paths = [go.meshPath for go in visual_model(icub).geometryObjects]
    for link in src.findall("link"):
        old = link.findall("visual")
        if not old:
            continue
        (mesh,) = [v.find("geometry/mesh").attrib["filename"] for v in old]
        (new_link,) = [ln for ln in root.findall("link") if ln.attrib["name"] == link.attrib["name"]]
        new = new_link.findall("visual")
        parts = collada_parts(next(p for p in paths if p.endswith(mesh.rsplit("/", 1)[1])))
        # one visual per colour, at the original origin, its OBJ holding that part and its material that colour
        assert len(new) == len(parts)
        for v, part in zip(new, parts):
            assert v.find("origin").attrib == old[0].find("origin").attrib
            obj = trimesh.load(v.find("geometry/mesh").attrib["filename"], force="mesh", process=False)
            assert np.allclose(obj.vertices, part.vertices, atol=1e-6) and len(obj.faces) == len(part.faces)
            rgba = [float(x) for x in v.find("material/color").attrib["rgba"].split()]
            assert np.allclose(rgba, part.rgba, atol=1e-3)
