"""pipeline.transfer.multibody: central differences on the configuration manifold and the multibody ZMP,
against what they must be for motions whose ZMP is known in closed form."""
from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from pipeline.transfer.multibody import joint_velocities, multibody_zmp

G = 9.81


def _model() -> pin.Model:
    """A free-flying 10 kg box with a 2 kg pendulum on a hinge about y, 0.3 m below its centre."""
    model = pin.Model()
    root = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root")
    model.appendBodyToJoint(root, pin.Inertia(10.0, np.zeros(3), np.diag([0.2, 0.3, 0.4])), pin.SE3.Identity())
    hinge = model.addJoint(root, pin.JointModelRY(), pin.SE3(np.eye(3), np.array([0.0, 0.0, -0.3])), "hinge")
    model.appendBodyToJoint(hinge, pin.Inertia(2.0, np.array([0.0, 0.0, -0.2]), np.diag([0.01, 0.01, 0.01])),
                            pin.SE3.Identity())
    return model


def _trajectory(model, t, xyz, hinge):
    q = np.tile(pin.neutral(model), (len(t), 1))
    q[:, :3] = xyz
    q[:, 7] = hinge
    return q


def test_central_differences_are_exact_on_quadratics():
    model, dt = _model(), 0.01
    t = np.arange(50) * dt
    q = _trajectory(model, t, np.column_stack([0.5 * 1.2 * t**2, 0.3 * t, 0.9 + 0 * t]), 0.4 * t - 0.5 * 2.0 * t**2)
    v, a = joint_velocities(model, q, dt)
    assert v.shape == a.shape == (len(t), model.nv)
    inner = slice(1, -1)
    assert v[inner, 0] == pytest.approx(1.2 * t[inner], abs=1e-9) and v[inner, 1] == pytest.approx(0.3, abs=1e-9)
    assert v[inner, 6] == pytest.approx(0.4 - 2.0 * t[inner], abs=1e-9)
    assert a[inner, 0] == pytest.approx(1.2, abs=1e-6) and a[inner, 6] == pytest.approx(-2.0, abs=1e-6)
    assert a[inner, 1] == pytest.approx(0.0, abs=1e-6) and np.array_equal(a[0], a[1]) and np.array_equal(a[-1], a[-2])
    assert v[0, 1] == pytest.approx(0.3, abs=1e-9)                     # one-sided at the ends
    v1, a1 = joint_velocities(model, q[:1], dt)
    assert not v1.any() and not a1.any()                               # one sample: at rest


def test_static_pose_zmp_is_the_com_on_the_floor():
    model = _model()
    t = np.arange(5) * 0.01
    q = _trajectory(model, t, np.tile([0.2, -0.1, 0.9], (5, 1)), 0.7)        # the pendulum swung out, held
    out = multibody_zmp(model, q, 0.01)
    data = model.createData()
    c = pin.centerOfMass(model, data, q[0])
    assert out["com"] == pytest.approx(np.tile(c, (5, 1)), abs=1e-12)
    assert out["zmp"] == pytest.approx(np.tile(c[:2], (5, 1)), abs=1e-9)
    assert abs(c[0] - 0.2) > 0.01                                      # the pendulum did move the CoM


def test_translating_body_zmp_is_the_lipm_relation_and_nan_when_pulled_down():
    model, dt = _model(), 0.01
    t = np.arange(40) * dt
    ax, ay = 1.5, -0.8
    q = _trajectory(model, t, np.column_stack([0.5 * ax * t**2, 0.5 * ay * t**2, 0.9 + 0 * t]), 0.0)
    seen = []
    out = multibody_zmp(model, q, dt, on_sample=lambda k, data: seen.append(k))
    c = out["com"]
    # no rotation, so L̇_G = 0 and the ZMP is exactly p = c_xy − (c_z / g) c̈_xy
    expected = c[:, :2] - (c[:, 2:3] / G) * np.array([ax, ay])
    assert out["zmp"][1:-1] == pytest.approx(expected[1:-1], abs=1e-6)
    assert seen == list(range(len(t)))
    down = _trajectory(model, t, np.column_stack([0 * t, 0 * t, 0.9 - 0.5 * 2 * G * t**2]), 0.0)
    assert np.isnan(multibody_zmp(model, down, dt)["zmp"][1:-1]).all()     # pulled down faster than g: f_z < 0
