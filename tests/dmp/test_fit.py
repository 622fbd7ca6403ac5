"""Learning (thesis eqs. 4.6-4.10): batch LWR vs recursive least squares, target forcing term."""
from __future__ import annotations

import numpy as np

from pipeline.dmp import DiscreteDMP, RhythmicDMP, derivatives, f_target, lwr_batch, lwr_rls
from _dmp_signals import fig41_demo, min_jerk  # noqa: F401 (fixture)


def _rel(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


def test_rls_lambda_one_equals_batch_rhythmic(fig41_demo):
    t, y, period, _ = fig41_demo
    yy = np.column_stack([y, 0.3 * np.cos(2 * np.pi * t) + 0.1])
    wb = RhythmicDMP(50).fit(t, yy, period).weights_
    wr = RhythmicDMP(50).fit(t, yy, period, method="rls", lam=1.0).weights_
    assert _rel(wr, wb) < 1e-9


def test_rls_lambda_one_equals_batch_discrete():
    t = np.linspace(0, 1.5, 151)
    s = min_jerk(t / 1.5)
    y = np.column_stack([0.2 * s + 0.05 * np.sin(np.pi * s), -0.1 * s])
    wb = DiscreteDMP(30).fit(t, y).weights_
    wr = DiscreteDMP(30).fit(t, y, method="rls").weights_
    assert _rel(wr, wb) < 1e-9


def test_rls_large_finite_p0_is_close_to_batch():
    rng = np.random.default_rng(0)
    psi = rng.random((200, 8))
    zeta = np.full((200, 1), 0.7)
    f = rng.standard_normal((200, 1))
    wb = lwr_batch(psi, zeta, f)
    wr, _ = lwr_rls(psi, zeta, f, p0=1e12)
    assert _rel(wr, wb) < 1e-9


def test_forgetting_weighs_recent_data():
    """lam < 1: the weights follow the recent target (eq. 4.10), lam = 1 averages all of it."""
    p = 400
    psi = np.ones((p, 1))
    zeta = np.ones((p, 1))
    f = np.where(np.arange(p) < p // 2, 1.0, 3.0)[:, None]
    w1, _ = lwr_rls(psi, zeta, f, lam=1.0)
    w9, _ = lwr_rls(psi, zeta, f, lam=0.9)
    assert abs(w1[0, 0] - 2.0) < 1e-12
    assert abs(w9[0, 0] - 3.0) < 1e-6


def test_f_target_inverts_eq_41():
    """With f = f_target (eq. 4.6), eq. 4.1 gives back the demonstrated acceleration."""
    t = np.linspace(0, 1, 101)
    y = np.sin(t)[:, None]
    yd, ydd = np.cos(t)[:, None], -np.sin(t)[:, None]
    az, bz, tau, g = 25.0, 6.25, 0.8, 0.3
    f = f_target(y, yd, ydd, g, tau, az, bz)
    z = tau * yd
    zdot = (az * (bz * (g - y) - z) + f) / tau
    assert np.allclose(zdot / tau, ydd, atol=1e-12)


def test_derivatives_periodic_and_not():
    t = np.arange(0, 1, 0.001)
    y = np.sin(2 * np.pi * t)[:, None]
    yd, ydd = derivatives(t, y, periodic=True)
    assert np.abs(yd[:, 0] - 2 * np.pi * np.cos(2 * np.pi * t)).max() < 1e-3
    assert np.abs(ydd[:, 0] + (2 * np.pi) ** 2 * y[:, 0]).max() < 1e-2
    yd, ydd = derivatives(t, y)
    assert np.abs(yd[:, 0] - 2 * np.pi * np.cos(2 * np.pi * t)).max() < 1e-3
