"""Coupled leg oscillators, thesis eq. 7.1 (ch. 7.2.3), and one canonical system per leg (ch. 4.2.3)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from _dmp_signals import fig41, fig41_demo  # noqa: F401 (fixture)
from pipeline.dmp import PhaseOscillators, RhythmicDMP


def _rk4_reference(phases, K, tau, omega, offset, t_end, h=1e-4):
    def f(p):
        return np.array([omega - K * math.sin(p[0] - p[1] - offset),
                         omega - K * math.sin(p[1] - p[0] - offset)]) / tau
    p = np.array(phases, dtype=float)
    for _ in range(int(round(t_end / h))):
        k1 = f(p); k2 = f(p + h / 2 * k1); k3 = f(p + h / 2 * k2); k4 = f(p + h * k3)
        p = p + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return p


@pytest.mark.parametrize("dt", [0.001, 0.01, 0.1])
def test_exact_flow_matches_fine_rk4(dt):
    osc = PhaseOscillators(K_phi=2.0, tau=0.8, phases=(0.3, 0.1))
    osc.run(dt, int(round(1.0 / dt)))
    ref = _rk4_reference((0.3, 0.1), 2.0, 0.8, 2 * np.pi, np.pi, 1.0)
    assert np.allclose(osc.phases, ref, atol=1e-9)


def test_converges_to_antiphase_keeps_rate():
    osc = PhaseOscillators(K_phi=1.0, tau=1.0, phases=(0.0, 0.5))
    hist = osc.run(0.01, 1000)
    assert abs(osc.phase_difference - np.pi) < 1e-6
    mean_rate = np.diff(hist.mean(axis=1)) / 0.01
    assert np.allclose(mean_rate, 2 * np.pi)           # sigma' = 2 Omega / tau: the common clock is untouched


def test_reset_with_delay_applies_at_the_instant():
    osc = PhaseOscillators(K_phi=0.0, tau=1.0)         # uncoupled: phases are then exactly linear in time
    osc.step(0.1)
    osc.reset("left", phase=0.0, delay=0.035)          # contact now, applied 35 ms later (eq. 7.1's Delta t)
    osc.step(0.02)
    assert abs(osc.phases[0] - 2 * np.pi * 0.12) < 1e-12          # not yet
    osc.step(0.02)                                     # reset at 0.135 s inside this step, then 5 ms of flow
    assert abs(osc.phases[0] % (2 * np.pi) - 2 * np.pi * 0.005) < 1e-12
    assert abs(osc.phases[1] - (-np.pi + 2 * np.pi * 0.14)) < 1e-12
    osc.reset(1, phase=1.0)
    assert abs(osc.phases[1] % (2 * np.pi) - 1.0) < 1e-12


def test_coupling_restores_antiphase_after_a_reset():
    osc = PhaseOscillators(K_phi=3.0, tau=1.0)
    osc.run(0.01, 50)
    osc.reset("right", phase=osc.phases[0] % (2 * np.pi) - 0.5)   # a contact disturbs the right leg
    assert abs(osc.phase_difference - 0.5) < 1e-12
    osc.run(0.01, 300)
    assert abs(osc.phase_difference - np.pi) < 1e-3


def test_two_legs_drive_their_dmps():
    """Each leg's DMP follows its own oscillator; the right leg is the left one shifted by half a period."""
    period, dt = 1.0, 0.01
    t = np.arange(0.0, period, dt)
    legs = [RhythmicDMP().fit(t, np.column_stack([fig41(t), 0.5 * np.cos(2 * np.pi * t)]), period)
            for _ in range(2)]
    osc = PhaseOscillators(K_phi=2.0, tau=period, phases=(0.0, -np.pi))
    legs[1].reset(phase=-np.pi, y0=fig41(np.array([0.5]))[0], yd0=None)
    out = np.empty((600, 2, 2))
    for k in range(600):
        ph = osc.step(dt)
        for i in range(2):
            legs[i].step(dt, phase=ph[i])
            out[k, i] = legs[i].y
    half = int(round(0.5 * period / dt))
    assert np.abs(out[300 + half:, 1] - out[300:-half, 0]).max() < 1e-3
