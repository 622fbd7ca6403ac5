"""Discrete DMP (thesis eqs. 4.1-4.3): reproduction, goal/time invariance, and the cube case study (Table 4-1)."""
from __future__ import annotations

import numpy as np
import pytest

from _dmp_signals import min_jerk
from pipeline.dmp import DiscreteDMP

# --------------------------------------------------------------------------------------------------------------
# a 4-DoF arm for the case study of ch. 4.3: shoulder at the origin, elbow on a sphere of radius L1 around it,
# wrist on a sphere of radius L2 around the elbow (each direction = azimuth a from +y toward +x, elevation b)
L1, L2 = 0.30, 0.28                 # [m]
DT = 0.01                           # [s], 100 Hz
DURATION = 1.0                      # [s]


def _dir(a, b):
    return np.array([np.sin(a) * np.cos(b), np.cos(a) * np.cos(b), np.sin(b)])


def _fk(q):
    e = L1 * _dir(q[0], q[1])
    return e, e + L2 * _dir(q[2], q[3])


def _jac(q, eps=1e-7):
    w0 = _fk(q)[1]
    return np.column_stack([(_fk(q + eps * np.eye(4)[i])[1] - w0) / eps for i in range(4)])


def _ik_point(x, q):
    for _ in range(200):
        q = q + np.linalg.pinv(_jac(q)) @ (x - _fk(q)[1])
    return q


Q_REST = np.array([0.1, -0.9, 0.2, 0.1])


def _intended(p0, p1):
    """Wrist on the straight line p0 -> p1 (min-jerk timing), elbow by pseudoinverse resolved-rate IK (ch. 4.3).

    Returns t (P,), and the 6-D task trajectory (P, 6): elbow xyz, wrist xyz [m].
    """
    t = np.arange(0.0, DURATION + DT / 2, DT)
    s = min_jerk(t / DURATION)
    q = _ik_point(p0, Q_REST.copy())
    out = []
    for k in range(t.size):
        x = p0 + (p1 - p0) * s[k]
        for _ in range(5):                       # closed-loop resolved rate, a few pseudoinverse iterations
            q = q + np.linalg.pinv(_jac(q)) @ (x - _fk(q)[1])
        e, w = _fk(q)
        out.append(np.concatenate([e, w]))
    return t, np.array(out)


CUBE0 = np.array([-0.10, 0.25, -0.25])         # cube corner [m]
EDGE = 0.20                                     # [m]
TRAIN = (np.array([-0.06, 0.28, -0.20]), np.array([0.07, 0.40, -0.08]))   # the "random" line


def cube_errors(n_basis=30):
    """Table 4-1: learn on TRAIN, reproduce the X, Y, Z edges and the diagonal of the cube by new y0 and g.

    Returns {direction: (elbow mean, elbow std, wrist mean, wrist std)} of the per-sample squared position
    error [m^2], times 10^3 (the table's "MSE x 10^3 and standard deviation").
    """
    t, demo = _intended(*TRAIN)
    dmp = DiscreteDMP(n_basis).fit(t, demo)
    moves = {"X-axis": np.array([EDGE, 0, 0]), "Y-axis": np.array([0, EDGE, 0]),
             "Z-axis": np.array([0, 0, EDGE]), "Diagonal": np.array([EDGE, EDGE, EDGE])}
    res = {}
    for name, d in moves.items():
        ti, want = _intended(CUBE0, CUBE0 + d)
        dmp.reset(y0=want[0], g=want[-1], tau=DURATION)
        _, got, *_ = dmp.rollout(DT, DURATION)
        se_e = ((got[:, :3] - want[:, :3]) ** 2).sum(axis=1) * 1e3
        se_w = ((got[:, 3:] - want[:, 3:]) ** 2).sum(axis=1) * 1e3
        res[name] = (se_e.mean(), se_e.std(), se_w.mean(), se_w.std())
    return res


def test_cube_generalisation_table_41():
    res = cube_errors()
    for k, (em, es, wm, ws) in res.items():
        assert wm < 1e-2                        # the wrist (the task) is reproduced: < 0.01e-3 m^2 (3 mm rms)
        assert em > 10 * wm                     # the elbow is not (its path is not a scaled copy): as in the thesis
    # and, as in the thesis, the elbow error is lowest on the diagonal (the training line is diagonal-like)
    assert res["Diagonal"][0] < min(res[k][0] for k in ("X-axis", "Y-axis", "Z-axis"))


# --------------------------------------------------------------------------------------------------------------
def _demo(p=101, duration=1.0):
    t = np.linspace(0, duration, p)
    s = min_jerk(t / duration)
    return t, np.column_stack([0.1 + 0.3 * s, -0.2 * s + 0.05 * np.sin(np.pi * s)])


def test_reproduction_and_goal():
    t, y = _demo()
    d = DiscreteDMP().fit(t, y)
    tt, yy, yd, ydd = d.rollout(0.01)
    mse = np.mean((yy - y) ** 2)
    assert mse < 1e-5
    _, y_end, *_ = d.rollout(0.01, 2.0)
    assert np.allclose(y_end[-1], y[-1], atol=1e-4)


def test_default_n_basis_by_fit_error():
    """Default N: smallest of the sweep whose reproduction MSE is <= 1e-5 / 3 m^2 (~0.3 m movements, 100 Hz)."""
    t, y = _demo()
    ns = [5, 10, 15, 20, 25, 30, 40, 50]
    mse = []
    for n in ns:
        d = DiscreteDMP(n).fit(t, y)
        mse.append(np.mean((d.rollout(0.01)[1] - y) ** 2))
    assert next(n for n, m in zip(ns, mse) if m <= 1e-5 / 3) == DiscreteDMP().n_basis


def test_batch_equals_step():
    t, y = _demo()
    d = DiscreteDMP().fit(t, y)
    a = d.rollout(0.01, 1.5, method="step")
    d.reset()
    b = d.rollout(0.01, 1.5)
    for u, v in zip(a, b):
        assert np.allclose(u, v, rtol=0, atol=1e-9)


def test_temporal_and_spatial_invariance():
    """tau x2 replays the same path twice as slowly; new (y0, g) scales/translates it (eq. 4.2's x (g - y0))."""
    t, y = _demo()
    d = DiscreteDMP().fit(t, y)
    _, y1, *_ = d.rollout(0.01)
    d.reset(tau=2.0)
    _, y2, *_ = d.rollout(0.01, 2.0)
    assert np.abs(y2[::2] - y1).max() < 2e-3
    y0n, gn = np.array([1.0, 2.0]), np.array([1.6, 1.0])      # x2 and x5 the displacement
    d.reset(y0=y0n, g=gn)
    _, y3, *_ = d.rollout(0.01)
    scale = (gn - y0n) / (y[-1] - y[0])
    assert np.abs(y3 - (y0n + (y1 - y[0]) * scale)).max() < 1e-9


@pytest.mark.parametrize("smoothing", [0.0, 0.05])
def test_online_goal_change_is_smooth(smoothing):
    t, y = _demo()
    d = DiscreteDMP(smoothing=smoothing).fit(t, y)
    dt = 0.002
    ys, vs = [], []
    for k in range(1000):
        if k == 250:
            d.goal = d.goal + np.array([0.1, -0.1])
            d.tau = 1.3
        d.step(dt)
        ys.append(d.y.copy()), vs.append(d.yd.copy())
    ys, vs = np.array(ys), np.array(vs)
    acc = np.gradient(vs, dt, axis=0)
    assert np.abs(np.diff(ys, axis=0)).max() <= 1.5 * dt * np.abs(vs).max()
    assert np.abs(np.diff(vs, axis=0)).max() <= 1.5 * dt * np.abs(acc).max()
    assert np.allclose(ys[-1], y[-1] + np.array([0.1, -0.1]), atol=1e-3)


def test_stiff_short_movement_stable_at_100hz():
    t, y = _demo(1001, duration=0.1)        # 0.1 s movement, eq. 4.1 poles at ~125 rad/s
    d = DiscreteDMP().fit(t, y)
    _, yy, *_ = d.rollout(0.01, 1.0)
    assert np.isfinite(yy).all() and np.allclose(yy[-1], y[-1], atol=1e-3)
