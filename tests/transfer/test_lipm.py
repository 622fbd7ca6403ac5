"""LIPM CoG from the desired CoP (thesis ch. 6.2, eq. 6.2): the implied ZMP, a closed form, the height fit,
the boundary conditions and the input checks."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import solve_circulant
from scipy.ndimage import gaussian_filter1d

from pipeline.transfer.lipm import CoGTrajectory, SineHeight, cog_from_cop, zmp_of

G = 9.81
HEIGHT = SineHeight(mean_m=0.75, amplitude_m=0.012, omega_rad_s=2 * np.pi * 2.0, phase_rad=0.4)  # 2 Hz bob
TOL_M = 1e-4  # 0.1 mm


def walking_cop(fs=1000, n_steps=8, step_s=0.5, step_m=0.15, half_width_m=0.05, stand_s=1.0, roll_m=0.04,
                sigma_s=0.04):
    """A robot-like walking CoP [m] (x forward, y left): standing, ``n_steps`` steps alternating ±half_width at
    1 Hz (0.5 s per step) with a heel-to-toe roll, standing again; smoothed by a Gaussian (σ = sigma_s)."""
    n_stand, n_step = round(stand_s * fs), round(step_s * fs)
    i = np.arange(2 * n_stand + n_steps * n_step)
    k, j = np.divmod(i - n_stand, n_step)
    walking = (i >= n_stand) & (k < n_steps)
    x = np.where(walking, k * step_m + roll_m * (j / n_step - 0.5), np.where(i < n_stand, 0.0, (n_steps - 1) * step_m))
    y = np.where(walking, half_width_m * (-1.0) ** k, 0.0)
    p = gaussian_filter1d(np.column_stack([x, y]), sigma_s * fs, axis=0, mode="nearest")
    return i / fs, p


def steady_stride(fs=1000, step_s=0.5, step_m=0.15):
    """One stride (two steps) from the middle of a long walk: exactly periodic up to an advance of 2 step_m."""
    t, p = walking_cop(fs, n_steps=12, step_s=step_s, step_m=step_m)
    a = round((1.0 + 5 * step_s) * fs)  # start of step 5, far (> 20 σ) from the standing phases
    sl = slice(a, a + round(2 * step_s * fs))
    return t[sl], p[sl], np.array([2 * step_m, 0.0])


# ------------------------------------------------------------------------------------------- implied ZMP
def test_finite_plan_implied_zmp_matches_cop():
    t, p = walking_cop()
    r = cog_from_cop(t, p, HEIGHT)
    assert isinstance(r, CoGTrajectory)
    assert r.pos.shape == r.vel.shape == r.acc.shape == r.zmp.shape == (t.size, 2) and r.height.shape == t.shape
    err = np.abs(zmp_of(t, r.pos, HEIGHT) - p)
    assert err[1:-1].max() < TOL_M
    assert err[1:-1].max() < 1e-9  # in fact to round-off
    np.testing.assert_array_equal(r.zmp, zmp_of(t, r.pos, HEIGHT))
    # the CoG swings less than the CoP and stays inside the support width
    assert np.abs(r.pos[:, 1]).max() < 0.05
    # the ends (CoP at rest there): close too
    assert err.max() < TOL_M


def test_periodic_stride_implied_zmp_matches_cop():
    t, p, d = steady_stride()
    r = cog_from_cop(t, p, HEIGHT, periodic=True, advance_xy=d)
    err = np.abs(zmp_of(t, r.pos, HEIGHT, periodic=True, advance_xy=d) - p)
    assert err.max() < TOL_M  # every sample: a period has no ends
    assert err.max() < 1e-9
    # the CoG advances by one stride per period: its mean velocity is stride / period
    assert r.vel[:, 0].mean() == pytest.approx(d[0] / (t.size * (t[1] - t[0])), rel=1e-9)


def test_finite_plan_settles_on_the_periodic_solution():
    """Away from its ends a long finite plan is the steady stride: the boundary decays as exp(-t / sqrt(z/g))."""
    t, p = walking_cop(n_steps=12)
    finite = cog_from_cop(t, p, HEIGHT)
    ts, ps, d = steady_stride()
    periodic = cog_from_cop(ts, ps, HEIGHT, periodic=True, advance_xy=d)
    a = int(np.searchsorted(t, ts[0] - 1e-9))
    np.testing.assert_allclose(finite.pos[a:a + ts.size], periodic.pos, atol=TOL_M)


# ----------------------------------------------------------------------------------------- analytic case
def _analytic_error(fs, P=0.05, z0=0.8, f=1.0, periods=2):
    dt = 1.0 / fs
    t = np.arange(round(periods * fs / f)) * dt
    w = 2 * np.pi * f
    p = np.column_stack([P * np.sin(w * t), 0.5 * P * np.cos(w * t)])
    r = cog_from_cop(t, p, z0, periodic=True)
    exact = p / (1 + w**2 * z0 / G)  # x = P / (1 + ω² z0 / g) sin(ωt)
    return np.abs(r.pos - exact).max()


def test_sinusoidal_cop_constant_height_matches_closed_form():
    assert _analytic_error(1000) < TOL_M
    assert _analytic_error(100) < TOL_M  # even at the Vicon rate


def test_analytic_error_is_second_order():
    e100, e200, e400 = (_analytic_error(fs) for fs in (100, 200, 400))
    assert e200 / e100 == pytest.approx(0.25, rel=0.03)
    assert e400 / e200 == pytest.approx(0.25, rel=0.03)


def test_cyclic_solve_equals_circulant_and_dense_solves():
    rng = np.random.default_rng(3)
    n, dt = 64, 0.01
    t = np.arange(n) * dt
    p = rng.normal(scale=0.05, size=(n, 2))
    z0 = 0.8
    c = z0 / (G * dt * dt)
    col = np.zeros(n)
    col[0], col[1], col[-1] = 1 + 2 * c, -c, -c
    np.testing.assert_allclose(cog_from_cop(t, p, z0, periodic=True).pos, solve_circulant(col, p), atol=1e-12)
    # varying height, with an advance: the dense cyclic system
    d = np.array([0.3, -0.02])
    ci = HEIGHT.z(t) / ((G + HEIGHT.zdd(t)) * dt * dt)
    A = np.diag(1 + 2 * ci) + np.diag(-ci[:-1], 1) + np.diag(-ci[1:], -1)
    A[0, -1], A[-1, 0] = -ci[0], -ci[-1]
    rhs = p.copy()
    rhs[0] -= ci[0] * d
    rhs[-1] += ci[-1] * d
    got = cog_from_cop(t, p, HEIGHT, periodic=True, advance_xy=d).pos
    np.testing.assert_allclose(got, np.linalg.solve(A, rhs), atol=1e-12)


# ------------------------------------------------------------------------------------------ vertical fit
def test_sine_fit_recovers_known_parameters():
    rng = np.random.default_rng(0)
    truth = SineHeight(0.92, 0.018, 2 * np.pi * 1.9, -2.2)
    t = np.arange(0, 6, 0.01)
    z = truth.z(t) + rng.normal(scale=5e-4, size=t.size)
    for period in (2 * np.pi / truth.omega_rad_s, None):
        h = SineHeight.fit(t, z, period_s=period)
        assert h.mean_m == pytest.approx(truth.mean_m, abs=1e-4)
        assert h.amplitude_m == pytest.approx(truth.amplitude_m, abs=2e-4)
        assert h.omega_rad_s == pytest.approx(truth.omega_rad_s, rel=1e-3)
        assert np.angle(np.exp(1j * (h.phase_rad - truth.phase_rad))) == pytest.approx(0, abs=0.03)
    # exact data, estimated ω, uneven sample times: exact parameters
    t = np.sort(rng.uniform(0, 5, 400))
    h = SineHeight.fit(t, truth.z(t))
    assert h.omega_rad_s == pytest.approx(truth.omega_rad_s, rel=1e-8)
    np.testing.assert_allclose(h.z(t), truth.z(t), atol=1e-9)


def test_constant_height_is_zero_amplitude_sine():
    t, p = walking_cop()
    a = cog_from_cop(t, p, 0.75)
    b = cog_from_cop(t, p, SineHeight(0.75, 0.0, 0.0, 0.0))
    c = cog_from_cop(t, p, np.full(t.size, 0.75))
    for u in (b, c):
        np.testing.assert_array_equal(a.pos, u.pos)
        np.testing.assert_array_equal(a.zmp, u.zmp)
    h = SineHeight.fit(t, np.full(t.size, 0.75))
    assert h.amplitude_m == 0 and h.mean_m == pytest.approx(0.75)
    assert SineHeight.constant(0.75) == SineHeight(0.75)


def test_per_sample_heights():
    t, p = walking_cop()
    ref = cog_from_cop(t, p, HEIGHT)
    exact = cog_from_cop(t, p, HEIGHT.z(t), zdd=HEIGHT.zdd(t))
    np.testing.assert_array_equal(ref.pos, exact.pos)
    differenced = cog_from_cop(t, p, HEIGHT.z(t))  # z̈ by finite differences
    np.testing.assert_allclose(differenced.pos, ref.pos, atol=1e-6)


# ----------------------------------------------------------------------------------------- boundaries
def test_finite_plan_ends_at_rest():
    t, p = walking_cop()
    r = cog_from_cop(t, p, HEIGHT)
    assert np.abs(r.vel[[0, -1]]).max() < 1e-4  # [m/s]
    # a CoP still moving at 0.3 m/s at both ends: the plan brings the CoG to rest there anyway
    end_err = {}
    for fs in (100, 1000):
        t = np.arange(6 * fs) / fs
        p = np.column_stack([0.3 * t, 0.02 * np.ones_like(t)])
        r = cog_from_cop(t, p, 0.75)
        assert np.abs(r.vel[[0, -1], 0]).max() < 1e-3 * 0.3
        assert np.abs(r.vel[t.size // 2, 0] - 0.3) < 1e-4  # 3 s from the ends: their pull has decayed
        assert np.abs(r.zmp - p)[1:-1].max() < 1e-9
        end_err[fs] = np.abs(r.zmp - p)[[0, -1]].max()  # one-sided vs mirrored end acceleration
    assert end_err[100] < 2e-4 and end_err[1000] < 2e-6  # O(Δt²): 0.1 mm at 100 Hz, 1 µm at 1 kHz


# ------------------------------------------------------------------------------------------ bad input
def test_bad_inputs_raise_value_error():
    t, p = walking_cop(fs=100, n_steps=2)
    n = t.size
    jitter = t.copy()
    jitter[5] += 0.002
    cases = [
        lambda: cog_from_cop(jitter, p, HEIGHT),                      # non-uniform step
        lambda: cog_from_cop(t[::-1], p, HEIGHT),                     # decreasing
        lambda: cog_from_cop(t[:3], p[:3], HEIGHT),                   # too short
        lambda: cog_from_cop(t, p[:-1], HEIGHT),                      # mismatched length
        lambda: cog_from_cop(t, np.column_stack([p, p[:, 0]]), HEIGHT),  # 3 columns
        lambda: cog_from_cop(t, np.where(t[:, None] > 1, np.nan, p), HEIGHT),
        lambda: cog_from_cop(t, p, 0.0),                              # height ≤ 0
        lambda: cog_from_cop(t, p, -0.7),
        lambda: cog_from_cop(t, p, "tall"),
        lambda: cog_from_cop(t, p, np.r_[np.full(n - 1, 0.7), -0.1]),
        lambda: cog_from_cop(t, p, np.full(n - 1, 0.7)),              # height length
        lambda: SineHeight(0.1, 0.2, 1.0, 0.0),                       # reaches the floor
        lambda: cog_from_cop(t, p, SineHeight(0.8, 0.05, 2 * np.pi * 3, 0.0)),  # z̈ ≤ -g
        lambda: cog_from_cop(t, p, np.full(n, 0.7), zdd=np.full(n, -G)),
        lambda: cog_from_cop(t, p, HEIGHT, zdd=HEIGHT.zdd(t)),        # zdd with a SineHeight
        lambda: cog_from_cop(t, p, HEIGHT, advance_xy=(0.3, 0.0)),    # advance on a finite plan
        lambda: cog_from_cop(t, p, HEIGHT, periodic=True, advance_xy=(0.3,)),
        lambda: cog_from_cop(t, p, HEIGHT, g=0.0),
        lambda: zmp_of(t, p[:, :1], HEIGHT),
        lambda: SineHeight.fit(t, HEIGHT.z(t)[:-1]),
        lambda: SineHeight.fit(t, HEIGHT.z(t), period_s=-1.0),
    ]
    for k, case in enumerate(cases):
        with pytest.raises(ValueError):
            case()
            pytest.fail(f"case {k} did not raise")
