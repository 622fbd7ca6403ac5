"""Robot configurations (robots/*.toml) and their loader (pipeline.transfer.robot, DESIGN §6, thesis ch. 6.1.1).

Each shipped robot: loads, legs are 6 joints per side in hip → ankle order with the roles their axes show,
q_nominal stands on flat soles at z = 0 with the root upright, the knees bent, the CoM over the support
polygon, and the scaling values written in the TOML match the model. Then the errors a user meets: a missing
URDF, frame or joint, an unknown robot name — one line naming the configuration file.
"""
from __future__ import annotations

import copy
import io
import math
import re
import tokenize
import tomllib
from importlib.metadata import version
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from pipeline.errors import PipelineError
from pipeline.transfer.robot import (FLAT_TOL_RAD, LEG_ROLES, SIDES, Robot, RobotConfigError,
                                     example_robot_data_dir, feet_relative_to_pelvis, load_robot)

ROOT = Path(__file__).resolve().parents[2]
ROBOTS_DIR = ROOT / "robots"
ROBOTS = ("g1", "talos", "romeo", "icub")


def _config(name: str) -> dict:
    return tomllib.loads((ROBOTS_DIR / f"{name}.toml").read_text(encoding="utf-8"))


def _skip_unless_shipped(cfg: dict) -> None:
    urdf = cfg["robot"]["urdf"]
    if "file" in urdf and example_robot_data_dir(urdf["file"]) is None:
        try:
            v = version("example-robot-data")
        except Exception:  # noqa: BLE001
            v = "(not installed)"
        pytest.skip(f"example-robot-data {v} does not ship {urdf['file']}")


_CACHE: dict[str, Robot] = {}


@pytest.fixture(params=ROBOTS)
def robot(request) -> Robot:
    name = request.param
    _skip_unless_shipped(_config(name))
    if name not in _CACHE:
        _CACHE[name] = load_robot(name, robots_dir=ROBOTS_DIR)
    return _CACHE[name]


def _straight(robot: Robot) -> np.ndarray:
    """q_nominal with every leg joint at 0 (straight legs for the shipped robots); root still upright."""
    q = robot.q_nominal.copy()
    for s in SIDES:
        q[robot.leg_q_idx[s]] = 0.0
    return q


def _joint_axis_world(robot: Robot, q: np.ndarray, name: str) -> np.ndarray:
    m, d = robot.model, robot.model.createData()
    j = m.getJointId(name)
    pin.computeJointJacobians(m, d, q)
    return pin.getJointJacobian(m, d, j, pin.WORLD)[3:, m.joints[j].idx_v]


# --------------------------------------------------------------------------------------------- each robot
def test_every_shipped_config_is_tested():
    assert sorted(p.stem for p in ROBOTS_DIR.glob("*.toml")) == sorted(ROBOTS)


def test_loads_with_free_flyer_and_urdf_from_the_installed_package(robot):
    m = robot.model
    assert m.joints[1].shortname() == "JointModelFreeFlyer"
    assert m.nq == m.nv + 1
    assert robot.urdf_path.is_file()
    if "file" in robot.config["robot"]["urdf"]:  # resolved at run time inside example-robot-data, not copied
        assert robot.urdf_path.resolve().is_relative_to(example_robot_data_dir().resolve())
    assert not robot.urdf_path.resolve().is_relative_to(ROBOTS_DIR.resolve())
    assert not list(ROBOTS_DIR.rglob("*.urdf"))
    assert m.frames[robot.root_frame_id].parentJoint == 1
    assert robot.mass == pytest.approx(robot.config["robot"]["mass_kg"], rel=0.01)
    assert robot.display_name == robot.config["robot"]["name"]


def test_legs_are_six_joints_per_side_in_hip_to_ankle_order(robot):
    m = robot.model
    assert sorted(robot.leg_roles) == sorted(LEG_ROLES)
    for s in SIDES:
        names = robot.leg_joints[s]
        assert len(names) == 6 and all(m.existJointName(n) for n in names)
        ids = [m.getJointId(n) for n in names]
        assert m.parents[ids[0]] == 1, "the first hip joint hangs from the floating base"
        for parent, child in zip(ids, ids[1:]):
            assert m.parents[child] == parent, f"{m.names[child]} is not the child of {m.names[parent]}"
        assert list(robot.leg_q_idx[s]) == [m.joints[j].idx_q for j in ids]
        assert list(robot.leg_v_idx[s]) == [m.joints[j].idx_v for j in ids]
        # the knee and the ankle come after the three hip joints, the ankle last
        roles = list(robot.leg_roles)
        assert set(roles[:3]) == {"hip_yaw", "hip_roll", "hip_pitch"} and roles[3] == "knee"
    assert len(set(robot.leg_joints["left"]) | set(robot.leg_joints["right"])) == 12
    assert len(robot.active_v_idx) == 18 and len(set(robot.active_v_idx)) == 18


def test_leg_roles_match_the_joint_axes(robot):
    """With straight legs, yaw axes are vertical, roll axes point forward, pitch/knee axes sideways (sole frame)."""
    q = _straight(robot)
    soles = robot.sole_placements(q)
    expected = {"hip_yaw": 2, "hip_roll": 0, "hip_pitch": 1, "knee": 1, "ankle_pitch": 1, "ankle_roll": 0}
    for s in SIDES:
        for role, name in zip(robot.leg_roles, robot.leg_joints[s]):
            axis = soles[s].rotation.T @ _joint_axis_world(robot, q, name)
            assert abs(axis[expected[role]]) > 0.95, f"{name} ({role}) has axis {np.round(axis, 3)} in the sole frame"


def test_soles_flat_on_the_floor_and_root_upright_in_q_nominal(robot):
    q = robot.q_nominal
    assert np.linalg.norm(q[3:7]) == pytest.approx(1.0)
    soles = robot.sole_placements(q)
    for s, M in soles.items():
        assert M.translation[2] == pytest.approx(0.0, abs=1e-3), s
        assert M.rotation[2, 2] >= math.cos(FLAT_TOL_RAD), f"{s} sole tilted"  # identity up to a yaw
        assert abs(M.rotation[0, 0]) > 0.99 and M.rotation[0, 0] > 0, "soles point along world +x"
    mid = 0.5 * (soles["left"].translation + soles["right"].translation)
    assert np.allclose(mid, 0.0, atol=1e-9)
    assert soles["left"].translation[1] > soles["right"].translation[1], "left foot on the left (+y)"
    R_root = robot.frame_placement(q, robot.root_frame_id).rotation
    assert R_root[2, 2] == pytest.approx(1.0, abs=1e-12), "root frame upright (pure yaw)"
    assert abs(R_root[0, 0]) > 0.99, "root frame axes along the world's (iCub's root x points backward)"


def test_heading_frame_faces_forward_whatever_the_root_axes(robot):
    """The heading frame (the root frame turned by heading_rotation) coincides with the world in q_nominal, so
    feet relative to the pelvis read x forward, y left: on a root frame with x backward and y right as on one
    of the shipped robots, plain root coordinates put the left foot at -y and would mirror every gait."""
    q = robot.q_nominal
    root = robot.frame_placement(q, robot.root_frame_id)
    assert np.allclose(robot.heading_rotation, root.rotation, atol=0)
    assert robot.heading_aligned == bool(np.array_equal(root.rotation, np.eye(3)))
    assert np.allclose(robot.heading_placement(root).rotation, np.eye(3), atol=1e-12)
    # legs moved, the root as in q_nominal: the heading frame's axes are the world's, so the soles relative to
    # the pelvis are their world offsets from it (x forward, y left)
    q = q.copy()
    for s, d in (("left", 0.15), ("right", -0.1)):
        q[robot.leg_q_idx[s][robot.role_index("hip_pitch")]] += d
    f0 = feet_relative_to_pelvis(robot, q[None])
    root = robot.frame_placement(q, robot.root_frame_id)
    soles = robot.sole_placements(q)
    for s in SIDES:
        assert np.allclose(f0[s][0], soles[s].translation - root.translation, atol=1e-12), s
    assert f0["left"][0, 1] > 0.0 > f0["right"][0, 1], "left foot on the pelvis' left (+y)"
    assert f0["left"][0, 2] < -0.3 and f0["right"][0, 2] < -0.3, "soles below the pelvis"


def test_knees_bent_and_posture_within_limits(robot):
    m, q = robot.model, robot.q_nominal
    k = robot.role_index("knee")
    for s in SIDES:
        knee = q[robot.leg_q_idx[s][k]]
        assert robot.knee_flexion_sign[s] * knee >= 0.2, f"{s} knee {knee:+.3f} rad is not bent by 0.2 rad"
        for i in robot.leg_q_idx[s]:
            assert m.lowerPositionLimit[i] <= q[i] <= m.upperPositionLimit[i]


def test_locked_joints_cover_every_other_joint_within_limits(robot):
    m, q = robot.model, robot.q_nominal
    legs = set(robot.leg_joints["left"]) | set(robot.leg_joints["right"])
    others = {m.names[j] for j in range(2, m.njoints)} - legs
    assert set(robot.locked_joints) == others
    assert np.allclose(q[robot.locked_q_idx], robot.locked_values)
    for n, i in zip(robot.locked_joints, robot.locked_q_idx):
        assert m.lowerPositionLimit[i] - 1e-9 <= q[i] <= m.upperPositionLimit[i] + 1e-9, n
    for n, val in robot.config.get("locked", {}).items():
        assert robot.locked_values[robot.locked_joints.index(n)] == pytest.approx(val)
    v_all = np.concatenate([robot.active_v_idx, robot.locked_v_idx])
    assert sorted(v_all) == list(range(m.nv)), "every velocity is either active or locked"
    q2 = pin.neutral(m)
    assert np.allclose(robot.lock(q2)[robot.locked_q_idx], robot.locked_values)


def _inside(poly: np.ndarray, p: np.ndarray) -> float:
    """Signed distance [m] of p inside a counter-clockwise convex polygon (negative = outside)."""
    d = []
    for a, b in zip(poly, np.roll(poly, -1, axis=0)):
        e = b - a
        d.append((e[0] * (p[1] - a[1]) - e[1] * (p[0] - a[0])) / np.linalg.norm(e))
    return min(d)


def test_com_of_q_nominal_above_the_support_polygon(robot):
    q = robot.q_nominal
    poly = robot.support_polygon(q)
    assert len(poly) >= 4
    c = robot.com(q)
    margin = _inside(poly, c[:2])
    assert margin > 0.02, f"CoM {np.round(c, 3)} only {margin * 100:.1f} cm inside the support polygon"
    assert 0.3 * robot.height_m < c[2] < 0.7 * robot.height_m
    corners = robot.foot_corners(q)
    for s in SIDES:
        assert np.allclose(corners[s][:, 2], 0.0, atol=1e-3)
        span = np.ptp(corners[s][:, :2], axis=0)
        assert span == pytest.approx([robot.foot_length_m, robot.foot_width_m], abs=1e-3)


def test_leg_length_and_hip_width_match_forward_kinematics(robot):
    q = _straight(robot)
    m, d = robot.model, robot.model.createData()
    pin.forwardKinematics(m, d, q)
    pin.updateFramePlacements(m, d)
    hp, ar = robot.role_index("hip_pitch"), robot.role_index("ankle_roll")
    heights, ankles = [], {}
    for s in SIDES:
        sole = d.oMf[robot.sole_frame_ids[s]]
        hip = d.oMi[m.getJointId(robot.leg_joints[s][hp])].translation
        heights.append((sole.rotation.T @ (hip - sole.translation))[2])
        ankles[s] = d.oMi[m.getJointId(robot.leg_joints[s][ar])].translation
        assert sole.rotation[2, 2] > 1 - 1e-6, "straight legs keep the soles flat"
    assert np.mean(heights) == pytest.approx(robot.leg_length_m, abs=0.01)
    assert abs(ankles["left"][1] - ankles["right"][1]) == pytest.approx(robot.hip_width_m, abs=0.01)
    measured = robot.measure()
    assert measured["leg_length_m"] == pytest.approx(robot.leg_length_m, abs=0.01)
    assert measured["hip_width_m"] == pytest.approx(robot.hip_width_m, abs=0.01)
    assert robot.leg_length_m < robot.height_m / 1.6


def _geometry_vertices(go) -> np.ndarray | None:
    geo = go.geometry
    if hasattr(geo, "halfSide"):
        h = np.asarray(geo.halfSide)
        return np.array([[a * h[0], b * h[1], c * h[2]] for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)])
    if hasattr(geo, "halfLength") and hasattr(geo, "radius"):  # cylinder, cone, capsule: bounding box
        r = geo.radius
        h = geo.halfLength + (r if type(geo).__name__ == "Capsule" else 0.0)
        return np.array([[a * r, b * r, c * h] for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)])
    if hasattr(geo, "radius"):  # sphere
        r = geo.radius
        return np.array([[0, 0, r], [0, 0, -r], [r, 0, 0], [-r, 0, 0], [0, r, 0], [0, -r, 0]])
    try:
        v = np.asarray(geo.vertices()) * np.asarray(go.meshScale)
    except Exception:  # noqa: BLE001
        return None
    path = go.meshPath
    if path.lower().endswith(".dae"):  # COLLADA Y_UP meshes: rotate to Z_UP as ROS tools do (coal does not)
        with open(path, errors="ignore") as fh:
            if "<up_axis>Y_UP</up_axis>" in fh.read(4000):
                v = v @ pin.utils.rotate("x", math.pi / 2).T
    return v


def test_height_matches_the_collision_model_extent(robot):
    if "file" in robot.config["robot"]["urdf"]:
        package_dirs = [str(example_robot_data_dir().parents[1])]
    else:
        package_dirs = [str(robot.urdf_path.parent)]
    try:
        geom = pin.buildGeomFromUrdf(robot.model, str(robot.urdf_path), pin.COLLISION, package_dirs=package_dirs)
    except Exception as exc:  # noqa: BLE001
        pytest.skip(f"collision meshes of {robot.urdf_path.name} cannot be loaded: {exc}")
    q = _straight(robot)
    m, d = robot.model, robot.model.createData()
    pin.forwardKinematics(m, d, q)
    top = -np.inf
    for go in geom.geometryObjects:
        v = _geometry_vertices(go)
        if v is None or v.size == 0:
            continue
        M = d.oMi[go.parentJoint] * go.placement
        top = max(top, float((v @ M.rotation.T + M.translation)[:, 2].max()))
    if not np.isfinite(top):
        pytest.skip("no collision geometry to measure")
    sole_z = min(M.translation[2] for M in robot.sole_placements(q).values())
    extent = top - sole_z
    assert robot.height_m == pytest.approx(extent, rel=0.10), f"model extent {extent:.3f} m"


def test_helpers_refresh_placements_after_dynamics_calls(robot):
    """Pinocchio's rnea leaves data.oMi stale; the helpers must run forward kinematics themselves."""
    m, d = robot.model, robot.data
    robot.sole_placements(robot.q_nominal)
    q_other = robot.q_nominal.copy()
    q_other[2] += 0.5
    pin.rnea(m, d, q_other, np.zeros(m.nv), np.zeros(m.nv))
    for M in robot.sole_placements(robot.q_nominal).values():
        assert M.translation[2] == pytest.approx(0.0, abs=1e-3)
    pin.forwardKinematics(m, d, q_other)
    assert robot.com(robot.q_nominal)[2] == pytest.approx(robot.com(robot.q_nominal)[2])
    assert robot.frame_placement(robot.q_nominal, robot.sole_frame_ids["left"]).translation[2] == pytest.approx(
        0.0, abs=1e-3)


def test_user_path_urdf_loads(tmp_path):
    cfg = _config("g1")
    _skip_unless_shipped(cfg)
    urdf = example_robot_data_dir(cfg["robot"]["urdf"]["file"]) / cfg["robot"]["urdf"]["file"]
    cfg["robot"]["urdf"] = {"path": str(urdf)}
    r = load_robot(_write(tmp_path, "mine", cfg))
    assert r.name == "mine" and r.urdf_path == urdf
    assert r.model.nq == load_robot("g1", robots_dir=ROBOTS_DIR).model.nq


# --------------------------------------------------------------------------------------------- errors
def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{_key(k)} = {_toml_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(v)


def _key(k: str) -> str:
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else _toml_value(k)


def _write(tmp_path: Path, name: str, cfg: dict) -> Path:
    lines = []
    for table, body in cfg.items():
        lines.append(f"[{table}]")
        lines += [f"{_key(k)} = {_toml_value(v)}" for k, v in body.items()]
    path = tmp_path / f"{name}.toml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    assert tomllib.loads(path.read_text()) == cfg
    return path


def _error(path: Path, *expected: str) -> RobotConfigError:
    with pytest.raises(RobotConfigError) as info:
        load_robot(path)
    err = info.value
    assert isinstance(err, PipelineError)
    text = str(err)
    assert "\n" not in text and text.startswith(f"{path}: "), text
    assert err.path == str(path)
    for e in expected:
        assert e in text, text
    return err


@pytest.fixture
def g1_cfg() -> dict:
    cfg = _config("g1")
    _skip_unless_shipped(cfg)
    return copy.deepcopy(cfg)


def test_contact_size_defaults_to_the_support_rectangle_and_must_contain_it(tmp_path, g1_cfg):
    g1_cfg["feet"].pop("contact_size_m", None)
    r = load_robot(_write(tmp_path, "plain", g1_cfg))
    assert r.contact_size_m == (r.foot_length_m, r.foot_width_m)
    g1_cfg["feet"]["contact_size_m"] = [0.20, 0.04]
    _error(_write(tmp_path, "bad", g1_cfg), "feet.contact_size_m", "must contain the support rectangle")


def test_missing_urdf_path(tmp_path):
    cfg = _config("g1")
    cfg["robot"]["urdf"] = {"path": "no_such_robot.urdf"}
    _error(_write(tmp_path, "bad", cfg), "no_such_robot.urdf", "does not exist")


def test_urdf_not_shipped_by_example_robot_data(tmp_path):
    cfg = _config("g1")
    cfg["robot"]["urdf"] = {"package": "example-robot-data", "file": "no_such_description/urdf/x.urdf"}
    _error(_write(tmp_path, "bad", cfg), "no_such_description/urdf/x.urdf")


def test_missing_sole_frame(tmp_path, g1_cfg):
    g1_cfg["feet"]["left"]["frame"] = "no_such_frame"
    _error(_write(tmp_path, "bad", g1_cfg), "feet.left.frame", "'no_such_frame'", "not a frame")


def test_missing_root_frame(tmp_path, g1_cfg):
    g1_cfg["robot"]["root_frame"] = "no_such_pelvis"
    _error(_write(tmp_path, "bad", g1_cfg), "robot.root_frame", "'no_such_pelvis'")


def test_missing_leg_joint(tmp_path, g1_cfg):
    g1_cfg["legs"]["right"][3] = "no_such_knee"
    _error(_write(tmp_path, "bad", g1_cfg), "legs.right", "'no_such_knee'", "not a joint")


def test_missing_locked_joint(tmp_path, g1_cfg):
    g1_cfg["locked"]["no_such_elbow"] = 0.3
    _error(_write(tmp_path, "bad", g1_cfg), "[locked]", "'no_such_elbow'")


def test_unknown_robot_name():
    with pytest.raises(RobotConfigError) as info:
        load_robot("no_such_robot", robots_dir=ROBOTS_DIR)
    text = str(info.value)
    assert "\n" not in text
    assert text.startswith(f"{ROBOTS_DIR / 'no_such_robot.toml'}: ")
    assert all(name in text for name in ROBOTS)


def test_missing_config_file(tmp_path):
    _error(tmp_path / "absent.toml", "does not exist")


def test_invalid_toml(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("[robot\nname = 1\n")
    _error(path, "not valid TOML")


def test_missing_key(tmp_path, g1_cfg):
    del g1_cfg["robot"]["leg_length_m"]
    _error(_write(tmp_path, "bad", g1_cfg), "missing key robot.leg_length_m")


def test_legs_out_of_order(tmp_path, g1_cfg):
    legs = g1_cfg["legs"]["left"]
    legs[3], legs[4] = legs[4], legs[3]
    _error(_write(tmp_path, "bad", g1_cfg), "legs.left", "hip → ankle order")


def test_wrong_number_of_leg_joints(tmp_path, g1_cfg):
    g1_cfg["legs"]["left"] = g1_cfg["legs"]["left"][:5]
    _error(_write(tmp_path, "bad", g1_cfg), "legs.left", "6 leg joints")


def test_locked_value_outside_limits(tmp_path, g1_cfg):
    joint = next(iter(g1_cfg["locked"]))
    g1_cfg["locked"][joint] = 10.0
    _error(_write(tmp_path, "bad", g1_cfg), joint, "outside its limits")


def test_locking_a_leg_joint_is_refused(tmp_path, g1_cfg):
    g1_cfg["locked"][g1_cfg["legs"]["left"][0]] = 0.0
    _error(_write(tmp_path, "bad", g1_cfg), "is a leg joint")


def test_posture_with_tilted_soles_is_refused(tmp_path, g1_cfg):
    g1_cfg["posture"]["ankle_pitch"] = 0.0
    _error(_write(tmp_path, "bad", g1_cfg), "[posture]", "tilted")


def test_posture_with_unknown_key_is_refused(tmp_path, g1_cfg):
    g1_cfg["posture"]["elbow"] = 0.3
    _error(_write(tmp_path, "bad", g1_cfg), "[posture]", "'elbow'")


# --------------------------------------------------------------------------------------------- design rule
def test_no_robot_name_in_pipeline_strings_or_comments():
    """DESIGN §6: every robot's name stays in robots/ — not in the library's strings, docstrings or comments."""
    words = set()
    for p in ROBOTS_DIR.glob("*.toml"):
        words.add(p.stem.lower())
        words |= {w.lower() for w in re.findall(r"[A-Za-z0-9]+", _config(p.stem)["robot"]["name"])}
    pattern = re.compile(r"\b(" + "|".join(sorted(map(re.escape, words))) + r")\b", re.IGNORECASE)
    hits = []
    for src in sorted((ROOT / "pipeline").rglob("*.py")):
        text = src.read_text(encoding="utf-8")
        for tok in tokenize.generate_tokens(io.StringIO(text).readline):
            if tok.type in (tokenize.STRING, tokenize.COMMENT) and (m := pattern.search(tok.string)):
                hits.append(f"{src.relative_to(ROOT)}:{tok.start[0]}: {m.group(0)!r}")
    assert not hits, "robot names in pipeline/: " + "; ".join(hits)
