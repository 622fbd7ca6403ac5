"""PyBullet check (DESIGN §8): the harness runs, reports its metrics, is deterministic, a standing G1 stays up,
a fall is a result, and the G1 walks the short example plan (measured: it does, with box soles)."""
from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

pytest.importorskip("pybullet")

from pipeline.transfer.ik import example_walk, solve_ik  # noqa: E402
from pipeline.transfer.robot import load_robot  # noqa: E402
from pipeline.validate.pybullet_check import TINY_MASS_KG, run_check, write_sim_urdf  # noqa: E402

KEYS = {"fell", "fall_time_s", "fall_reason", "duration_s", "simulated_s", "distance_m", "plan_distance_m",
        "distance_ratio", "mean_speed_mps", "plan_speed_mps", "root_err_rms_m", "root_err_final_m",
        "pelvis_height_m", "pelvis_height_min_m", "pelvis_height_final_m", "tilt_max_deg", "cop_rms_m",
        "cop_max_m", "cop_samples", "slip", "slip_max_m", "slip_yaw_max_deg", "tracking_rms_rad",
        "tracking_max_rad", "tracking_leg_rms_rad", "saturation_fraction", "saturated_joints",
        "realtime_factor", "wall_s", "settings"}


@pytest.fixture(scope="module")
def robot():
    return load_robot("g1")


@pytest.fixture(scope="module")
def walk(robot):
    tg = example_walk(robot, steps=2)
    ik = solve_ik(robot, tg)
    acc = np.gradient(np.gradient(tg.cog_xy, tg.t, axis=0), tg.t, axis=0)
    cop = tg.cog_xy - tg.cog_z[:, None] / 9.81 * acc   # LIPM ZMP of the planned CoG
    return ik, cop


@pytest.fixture(scope="module")
def walk_result(robot, walk):
    ik, cop = walk
    return run_check(robot, ik.t, ik.q, support=ik.support, cop_ref=cop)


def test_sim_urdf_copy(robot, tmp_path):
    path, tiny = write_sim_urdf(robot, tmp_path, box_soles=True)
    root = ET.parse(path).getroot()
    links = {ln.attrib["name"]: ln for ln in root.findall("link")}
    assert set(tiny) >= {"imu_in_torso", "imu_in_pelvis"}   # no <inertial> in the G1 URDF
    for n in tiny:
        assert float(links[n].find("inertial/mass").attrib["value"]) == TINY_MASS_KG
    for side in ("left", "right"):
        cols = links[robot.config["feet"][side]["frame"]].findall("collision")
        assert len(cols) == 1
        size = [float(x) for x in cols[0].find("geometry/box").attrib["size"].split()]
        assert size[:2] == pytest.approx(list(robot.contact_size_m))     # [feet] contact_size_m of g1.toml
        assert size[0] >= robot.foot_length_m and size[1] >= robot.foot_width_m
    assert not any(m.attrib["filename"].startswith("package://") for m in root.iter("mesh"))


def test_standing_still_does_not_fall(robot):
    t = np.arange(201) * 0.01
    q = np.tile(robot.q_nominal, (t.size, 1))
    res = run_check(robot, t, q)
    assert not res["fell"]
    assert res["fall_time_s"] is None
    z0 = robot.q_nominal[2]
    assert abs(res["pelvis_height_m"] - z0) < 0.03
    assert abs(res["pelvis_height_min_m"] - z0) < 0.03 and abs(res["pelvis_height_final_m"] - z0) < 0.03
    assert res["tilt_max_deg"] < 2.0
    assert res["distance_m"] < 0.01
    assert res["cop_rms_m"] is None
    assert res["settings"]["mass_kg"] == pytest.approx(robot.mass, abs=0.05)   # no 1 kg phantom links


def test_walk_metrics(walk_result):
    res = walk_result
    assert KEYS <= set(res)
    assert res["simulated_s"] > 0 and res["realtime_factor"] > 0
    assert res["plan_distance_m"] > 0.05
    assert res["cop_rms_m"] is not None and res["cop_samples"] > 0
    assert len(res["slip"]) >= 3 and all({"side", "start_s", "end_s", "slip_m", "yaw_deg"} <= set(s)
                                         for s in res["slip"])
    assert 0.0 <= res["saturation_fraction"] <= 1.0
    assert np.isfinite(res["tracking_rms_rad"])


def test_g1_walks_the_short_example(walk_result):
    # Measured (box soles, kp 0.1, kd 1, 1 kHz): no fall, ~100 % of the planned distance, slip < 1 mm.
    res = walk_result
    assert not res["fell"]
    assert res["distance_ratio"] == pytest.approx(1.0, abs=0.1)
    assert res["slip_max_m"] < 0.005
    assert res["tilt_max_deg"] < 5.0
    assert res["cop_rms_m"] < 0.06


def test_deterministic(robot, walk, walk_result):
    ik, cop = walk
    again = run_check(robot, ik.t, ik.q, support=ik.support, cop_ref=cop)
    for k in KEYS - {"realtime_factor", "wall_s"}:
        assert again[k] == walk_result[k], k


def test_fall_is_a_result(robot):
    q0 = robot.q_nominal.copy()
    M = pin.XYZQUATToSE3(q0[:7])
    M.rotation = pin.rpy.rpyToMatrix(0.0, 1.2, 0.0) @ M.rotation   # 69° forward: it cannot stand
    M.translation = M.translation + np.array([0.0, 0.0, 0.05])
    q0[:7] = pin.SE3ToXYZQUAT(M)
    t = np.arange(101) * 0.01
    res = run_check(robot, t, np.tile(q0, (t.size, 1)), settle_s=0.0)
    assert res["fell"] is True
    assert res["fall_time_s"] is not None and res["fall_time_s"] < 1.0
    assert res["fall_reason"] in ("pelvis height", "trunk tilt", "non-foot contact")


def test_unphysical_inertia_becomes_a_sphere_and_icub_stands(tmp_path):
    """iCub's URDF has zero inertia tensors (right leg, wrists, neck): the simulation copy gives each such link
    the inertia of a solid sphere of its mass (2/5 m r², water's density), every other link keeps its own, and
    the robot then stands still in PyBullet (with the zeros it flew off the floor within 50 ms)."""
    from pipeline.validate.pybullet_check import sim_world, sphere_inertia

    icub = load_robot("icub")
    path, _ = write_sim_urdf(icub, tmp_path)
    src = {ln.attrib["name"]: ln for ln in ET.parse(icub.urdf_path).getroot().findall("link")}
    for ln in ET.parse(path).getroot().findall("link"):
        i = ln.find("inertial")
        m = float(i.find("mass").attrib["value"])
        moments = [float(i.find("inertia").attrib[k]) for k in ("ixx", "iyy", "izz")]
        assert min(moments) > 0 and sorted(moments)[0] + sorted(moments)[1] >= sorted(moments)[2] * (1 - 1e-6)
        orig = src[ln.attrib["name"]].find("inertial")
        zero = orig is not None and orig.find("inertia") is not None and \
            max(abs(float(v)) for v in orig.find("inertia").attrib.values()) < 1e-12
        if zero and m > 0.01:
            assert moments == pytest.approx([sphere_inertia(m)] * 3, rel=1e-6)
    assert sphere_inertia(1.0) == pytest.approx(0.4 * (3 / (4 * np.pi * 1000.0)) ** (2 / 3))
    q = icub.q_nominal.copy()
    q[2] -= min(icub.frame_placement(q, icub.model.getFrameId(icub.config["feet"][s]["frame"])).translation[2]
                for s in ("left", "right"))           # soles on the floor
    with sim_world(icub, q) as world:
        z0 = world.root_pose().translation.copy()
        for _ in range(300):
            world.p.stepSimulation(physicsClientId=world.cid)
        assert np.linalg.norm(world.root_pose().translation - z0) < 0.01   # [m] after 0.3 s


def test_the_simulated_robot_is_rendered(robot, walk, walk_result, tmp_path):
    """The run's series holds the simulated robot as Pinocchio configurations (its root where PyBullet measured
    it, its joints near the commanded ones), and drawn with its meshes it moves from frame to frame; the same
    run, the same bytes (issue 20)."""
    from PIL import Image, ImageSequence

    from pipeline.validate.render import write_walk_renders

    ser = walk_result["series"]
    q = ser["q"]
    assert q.shape == (len(ser["t"]), robot.model.nq) and np.all(np.isfinite(q))
    root = np.array([robot.frame_placement(qk, robot.root_frame_id).translation for qk in q[::20]])
    assert np.allclose(root, ser["root"][::20], atol=1e-6)
    ik, _ = walk
    planned = np.array([np.interp(ser["t"], ik.t - ik.t[0], ik.q[:, i]) for i in range(7, robot.model.nq)]).T
    assert np.sqrt(np.mean((q[:, 7:] - planned) ** 2)) < 0.05          # [rad] the servos track the plan
    for name in ("a", "b"):
        write_walk_renders(robot, ser["t"], q, tmp_path / f"{name}.png", tmp_path / f"{name}.gif",
                           support=ser["support"], zmp=ser["cop"], max_frames=6)
    assert (tmp_path / "a.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "a.gif").read_bytes() == (tmp_path / "b.gif").read_bytes()
    assert (tmp_path / "a.png").read_bytes() == (tmp_path / "b.png").read_bytes()
    frames = [np.asarray(f.convert("RGB"), int) for f in ImageSequence.Iterator(Image.open(tmp_path / "a.gif"))]
    assert len(frames) == 6
    assert all(np.abs(a - b).sum() > 0 for a, b in zip(frames, frames[1:]))   # the robot moves


def test_trunk_angles_are_in_the_heading_frame_for_a_turned_root():
    """iCub's root frame faces backward (x back, y right; q_nominal turns it by 180° about z): standing still, the
    check's trunk roll, pitch and yaw are those of its heading frame, about zero, not a yaw of 180°."""
    icub = load_robot("icub")
    assert not icub.heading_aligned
    q = icub.q_nominal.copy()
    q[2] -= min(icub.frame_placement(q, icub.model.getFrameId(icub.config["feet"][s]["frame"])).translation[2]
                for s in ("left", "right"))           # soles on the floor
    t = np.arange(0.0, 0.3, 0.01)
    res = run_check(icub, t, np.tile(q, (t.size, 1)), settle_s=0.1, record_every=10)
    rpy = np.asarray(res["series"]["root_rpy_deg"])
    assert not res["fell"] and rpy.shape[1] == 3 and np.abs(rpy).max() < 5.0
