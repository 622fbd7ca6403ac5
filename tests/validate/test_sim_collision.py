"""The simulation copy's collision shapes where the robot's meshes are (pipeline.validate.pybullet_check.urdf):
PyBullet reads a Collada collision mesh without its up axis, so iCub's Y_UP shapes lay turned by 90° about x in
their links (head and chest 9-10 cm too low, thighs 20 cm off); the copy hands it OBJs turned to Z_UP. Romeo's
Z_UP Collada files, read by PyBullet itself, are in place and kept; G1's and Talos' STL files are kept."""
from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

pytest.importorskip("pybullet")
pytest.importorskip("collada")

from pipeline.transfer.robot import load_robot  # noqa: E402
from pipeline.validate.meshes import collada_parts  # noqa: E402
from pipeline.validate.pybullet_check import sim_world, write_sim_urdf  # noqa: E402
from pipeline.validate.pybullet_check.urdf import _resolve_mesh  # noqa: E402
from tests.conftest import ROOT  # noqa: E402

PROBE_HALF_M = 5.0       # half extent of the box probes
PROBE_GAP_M = 3.0        # their faces' distance from the probe centre
MARGIN_M = 1e-3          # PyBullet's collision margin of a URDF mesh hull (its shape is that much larger)


def _fk_extents(robot, q) -> dict[str, np.ndarray]:
    """Link name → world [min, max] (2 × 3, [m]) of its Collada collision meshes read by
    :func:`collada_parts` (up axis applied), placed by Pinocchio FK at ``q`` with each collision's origin and
    scale."""
    urdf = Path(robot.urdf_path)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    out = {}
    for ln in ET.parse(urdf).getroot().findall("link"):
        pts = []
        for col in ln.findall("collision"):
            mesh = col.find("geometry/mesh")
            if mesh is None or not mesh.attrib["filename"].lower().endswith(".dae"):
                continue
            v = np.concatenate([p.vertices for p in collada_parts(_resolve_mesh(mesh.attrib["filename"],
                                                                                urdf.parent))])
            v = v * np.array([float(s) for s in mesh.attrib.get("scale", "1 1 1").split()])
            o = col.find("origin")
            xyz, rpy = ((np.array([float(s) for s in o.attrib.get(k, "0 0 0").split()]) if o is not None
                         else np.zeros(3)) for k in ("xyz", "rpy"))
            M = data.oMf[robot.model.getFrameId(ln.attrib["name"])] * pin.SE3(pin.rpy.rpyToMatrix(rpy), xyz)
            pts.append(v @ M.rotation.T + M.translation)
        if pts:
            P = np.concatenate(pts)
            out[ln.attrib["name"]] = np.array([P.min(axis=0), P.max(axis=0)])
    return out


def _pybullet_extents(world, names, centre) -> dict[str, np.ndarray]:
    """Link name → world [min, max] of its PyBullet collision shapes, exactly (not the broadphase AABB, which
    is padded and rotated with the shape): a big box probe beyond each of the 6 faces of a cube about
    ``centre``; the shape's extreme along that axis is the probe face's position less their closest distance."""
    p, cid = world.p, world.cid
    box = p.createCollisionShape(p.GEOM_BOX, halfExtents=[PROBE_HALF_M] * 3, physicsClientId=cid)
    probes = []
    for ax in range(3):
        for k, s in enumerate((-1.0, 1.0)):
            pos = np.array(centre, float)
            pos[ax] += s * (PROBE_GAP_M + PROBE_HALF_M)
            probes.append((k, ax, s, p.createMultiBody(0, box, basePosition=pos.tolist(), physicsClientId=cid)))
    p.performCollisionDetection(physicsClientId=cid)
    out = {}
    for n in names:
        ext = np.zeros((2, 3))
        for k, ax, s, b in probes:
            cps = p.getClosestPoints(b, world.body, 2 * PROBE_GAP_M, linkIndexB=world.links[n], physicsClientId=cid)
            ext[k, ax] = centre[ax] + s * (PROBE_GAP_M - min(c[8] for c in cps))
        out[n] = ext
    return out


@pytest.mark.parametrize("name", ["icub", "romeo"])
def test_collision_shapes_where_the_meshes_are(name):
    """At the nominal stance, every non-foot link's collision shapes in PyBullet span what its meshes, read
    with their up axis and placed by FK, span (within the 1 mm margin). Before the OBJs, iCub's head top was at
    0.927 m for 1.025 m and its chest 9 cm low; Romeo's (Z_UP) were within the margin as read by PyBullet."""
    robot = load_robot(name, robots_dir=ROOT / "robots")
    q = robot.q_nominal
    ref = _fk_extents(robot, q)
    assert len(ref) >= 20
    with sim_world(robot, q) as world:
        names = [n for n in ref if n in world.links and world.links[n] not in world.foot_side]  # feet: boxes
        got = _pybullet_extents(world, names, centre=[0.0, 0.0, robot.height_m / 2])
    assert len(names) >= len(ref) - 4
    for n in names:
        err = got[n] - ref[n]
        assert np.abs(err).max() < MARGIN_M + 5e-4, (n, err)
        assert np.all(err[0] < 0) and np.all(err[1] > 0), (n, err)           # the margin pads outward
    if name == "icub":
        # the top of the head's shape at the robot's height (1.04 m; 1.025 m with bent knees)
        assert got["head"][1, 2] == pytest.approx(robot.height_m, abs=0.03)


def test_only_collada_meshes_not_z_up_are_converted(tmp_path):
    """G1's and Talos' STL meshes and Romeo's Z_UP Collada meshes stay the files of the URDF (their copies
    are the same text as before the conversion); iCub's Y_UP ones become OBJs beside the copy (one per mesh
    file, the feet's replaced by boxes), named relative to it, with the same bytes when written again."""
    for name in ("g1", "talos", "romeo"):
        robot = load_robot(name, robots_dir=ROOT / "robots")
        folder = tmp_path / name
        folder.mkdir()
        path, _ = write_sim_urdf(robot, folder)
        src = ET.parse(robot.urdf_path).getroot()
        want = {_resolve_mesh(m.attrib["filename"], Path(robot.urdf_path).parent)
                for c in src.iter("collision") for m in c.iter("mesh")}
        got = {m.attrib["filename"] for c in ET.parse(path).getroot().iter("collision") for m in c.iter("mesh")}
        assert got <= want and got, name
        assert sorted(f.name for f in folder.iterdir()) == [path.name], name
    icub = load_robot("icub", robots_dir=ROOT / "robots")
    written = []
    for k in range(2):
        folder = tmp_path / f"icub{k}"
        folder.mkdir()
        path, _ = write_sim_urdf(icub, folder)
        files = {m.attrib["filename"] for c in ET.parse(path).getroot().iter("collision") for m in c.iter("mesh")}
        assert files and all(f.endswith(".obj") and "/" not in f and (folder / f).is_file() for f in files)
        assert len(files) == 26            # 28 meshes, less the two feet's
        written.append({f.name: f.read_bytes() for f in sorted(folder.iterdir())})
    assert written[0] == written[1]
    for n, b in written[0].items():               # one object each: PyBullet makes one hull of it
        assert n.endswith(".urdf") or not any(line.startswith((b"o ", b"g ", b"usemtl")) for line in b.splitlines())
