"""Rhythmic DMP (thesis eqs. 4.1, 4.4, 4.5): Fig. 4.1 reproduction, Fig. 4.3 invariance, Fig. 4.4 robustness."""
from __future__ import annotations

import numpy as np
import pytest

from _dmp_signals import fig41, fig41_demo  # noqa: F401 (fixture)
from pipeline.dmp import RhythmicDMP

MSE_MAX = 1e-4                       # issue: Fig. 4.1 signal reproduced with MSE <= 1e-4 (amplitude 1)


def _reproduction_mse(n_basis, t, y, period, dt, cycles_warm=3):
    d = RhythmicDMP(n_basis).fit(t, y, period)
    d.rollout(dt, cycles_warm * period)                  # start from the demo's first sample, then steady
    tt, yy, *_ = d.rollout(dt, period)
    return float(np.mean((yy - fig41(tt, period)) ** 2))


@pytest.mark.parametrize("rate", [100.0, 1000.0])
def test_fig41_reproduced(rate):
    period, dt = 1.0, 1.0 / rate
    t = np.arange(0.0, period, dt)
    d = RhythmicDMP().fit(t, fig41(t, period), period)
    tt, yy, *_ = d.rollout(dt, 4 * period)               # from the first sample on: no transient to hide
    mse = np.mean((yy - fig41(tt, period)) ** 2)
    assert mse <= MSE_MAX


def test_default_n_basis_is_smallest_with_margin(fig41_demo):
    """The default N is the smallest of the sweep with MSE <= MSE_MAX / 3 at 100 Hz; error falls with N."""
    t, y, period, dt = fig41_demo
    ns = [10, 20, 30, 40, 50, 60, 80]
    mse = [_reproduction_mse(n, t, y, period, dt) for n in ns]
    assert all(b < a for a, b in zip(mse, mse[1:]))
    chosen = next(n for n, m in zip(ns, mse) if m <= MSE_MAX / 3)
    assert chosen == RhythmicDMP().n_basis


def test_batch_rollout_equals_step_loop(fig41_demo):
    t, y, period, dt = fig41_demo
    d = RhythmicDMP().fit(t, np.column_stack([y, 2 * y + 1]), period)
    a = d.rollout(dt, 3 * period, method="step")
    d.reset()
    b = d.rollout(dt, 3 * period, method="batch")
    for u, v in zip(a, b):
        assert np.allclose(u, v, rtol=0, atol=1e-9)


def _run_fig43(dt=0.002, smoothing=0.0):
    """Fig. 4.3 schedule: 2.2 s tau/2 and r x2; 4.2 s baseline +1.5; 6.3 s tau/2 again; until 8.5 s."""
    period = 1.0
    t = np.arange(0.0, period, 0.01)
    d = RhythmicDMP(smoothing=smoothing).fit(t, fig41(t, period), period)
    n = int(round(8.5 / dt))
    ys, vs, ph, tt = [], [], [], []
    for k in range(n + 1):
        tk = k * dt
        if abs(tk - 2.2) < dt / 2:
            d.period, d.amplitude = 0.5, 2 * d.amplitude
        if abs(tk - 4.2) < dt / 2:
            d.baseline = d.baseline + 1.5
        if abs(tk - 6.3) < dt / 2:
            d.period = 0.25
        ys.append(d.y[0]), vs.append(d.yd[0]), ph.append(d.phase), tt.append(tk)
        d.step(dt)
    return np.array(tt), np.array(ys), np.array(vs), np.array(ph), d


def _upward_crossings(t, y, level):
    s = y - level
    i = np.nonzero((s[:-1] < 0) & (s[1:] >= 0))[0]
    return t[i] - s[i] * (t[i + 1] - t[i]) / (s[i + 1] - s[i])


def test_fig43_invariance():
    tt, y, yd, ph, d = _run_fig43()
    amp0 = 0.5 * (fig41(np.linspace(0, 1, 10001)).max() - fig41(np.linspace(0, 1, 10001)).min())
    # (window, expected period, amplitude, baseline): from 1 s after each change to the next
    segments = [((1.0, 2.2), 1.0, amp0, 0.0), ((3.2, 4.2), 0.5, 2 * amp0, 0.0),
                ((5.2, 6.3), 0.5, 2 * amp0, 1.5), ((7.3, 8.5), 0.25, 2 * amp0, 1.5)]
    for (a, b), per, amp, base in segments:
        m = (tt >= a) & (tt < b)
        cross = _upward_crossings(tt[m], y[m], base)
        period = np.diff(cross).mean()
        amp_m = 0.5 * (y[m].max() - y[m].min())
        base_m = 0.5 * (y[m].max() + y[m].min())
        ref = base + amp / amp0 * fig41(ph[m] / (2 * np.pi), 1.0)     # the original shape at the same phase
        corr = np.corrcoef(y[m], ref)[0, 1]
        assert abs(period - per) < 2e-3 * per
        assert abs(amp_m - amp) < 0.02 * amp
        assert abs(base_m - base) < 0.02
        assert corr >= 0.999


@pytest.mark.parametrize("smoothing", [0.0, 0.05])
def test_online_changes_are_smooth(smoothing):
    """No jump in position or velocity at the changes: per-step increments stay bounded by the dynamics."""
    dt = 0.002
    tt, y, yd, ph, d = _run_fig43(dt, smoothing)
    ydd = np.gradient(yd, dt)
    dy, dv = np.abs(np.diff(y)), np.abs(np.diff(yd))
    for tc in (2.2, 4.2, 6.3):
        k = int(round(tc / dt))
        w = slice(k - 2, k + 3)
        assert dy[w].max() <= 1.5 * dt * np.abs(yd).max()
        assert dv[w].max() <= 1.5 * dt * np.abs(ydd).max()
        # and the step across the change is no bigger than the steps around it (no discontinuity)
        assert dy[k] <= 1.5 * max(dy[k - 3:k].max(), dy[k + 1:k + 4].max())


def test_fig44_perturbation_returns_within_two_periods(fig41_demo):
    """Hold the output at its value from 2.1 s to 5.0 s (Fig. 4.4), release: back on the cycle within 2 periods."""
    t, y, period, dt = fig41_demo
    d = RhythmicDMP().fit(t, y, period)
    ref = d.rollout(dt, 9.0)[1]
    d.reset()
    out = [d.y[0]]
    held = None
    for k in range(1, ref.size):
        tk = k * dt
        d.step(dt)
        if 2.1 <= tk < 5.0:
            held = out[int(round(2.1 / dt)) - 1] if held is None else held
            d.y[:], d.yd[:] = held, 0.0              # external perturbation: the output is clamped
        out.append(d.y[0])
    err = np.abs(np.array(out) - ref)
    t_all = np.arange(ref.size) * dt
    during = err[(t_all > 2.1) & (t_all < 5.0)].max()
    after = err[t_all >= 5.0 + 2 * period].max()
    one = err[(t_all >= 5.0 + period) & (t_all < 5.0 + 2 * period)].max()
    assert during > 0.5
    assert after < 1e-6 and one < 1e-4


@pytest.mark.parametrize("dt", [0.01, 0.02, 0.05])
def test_stable_at_coarse_steps(dt):
    """Exact linear part: bounded and periodic even at 20-100 Hz with a short period (stiff eq. 4.1)."""
    period = 0.3
    t = np.arange(0.0, period, 0.001)
    d = RhythmicDMP().fit(t, fig41(t, period), period)
    _, yy, *_ = d.rollout(dt, 30 * period)
    assert np.isfinite(yy).all() and np.abs(yy).max() < 2.0


def test_shared_canonical_multi_dof(fig41_demo):
    """One canonical system for a limb's DoFs (ch. 4.2.3): a period change retimes all of them together."""
    t, y, period, dt = fig41_demo
    yy = np.column_stack([y, 0.1 * np.cos(2 * np.pi * t) - 0.7, 0.05 * np.sin(4 * np.pi * t)])
    d = RhythmicDMP().fit(t, yy, period)
    d.period = 0.5
    tt, out, *_, ph = d.rollout(0.005, 4.0)
    m = tt > 1.0
    for j in range(3):
        ref = np.interp(ph[m] / (2 * np.pi) % 1.0, np.append(t, 1.0), np.append(yy[:, j], yy[0, j]))
        assert np.corrcoef(out[m, j], ref)[0, 1] > 0.999
