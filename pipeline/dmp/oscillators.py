"""Two leg phase oscillators coupled as in thesis eq. 7.1 (ch. 7.2.3), with phase resetting on foot contact.

Eq. 7.1 (legs L, R; tau [s], Omega [rad per unit of tau], coupling K_phi > 0, target offset pi)::

    tau phidot_L = Omega - K_phi sin(phi_L - phi_R - pi) - (phi_L - phi_contact) delta(t - t_L^contact - Dt)
    tau phidot_R = Omega - K_phi sin(phi_R - phi_L - pi) - (phi_R - phi_contact) delta(t - t_R^contact - Dt)

Between resets, with psi = phi_L - phi_R - pi and sigma = phi_L + phi_R, the system separates into
``tau sigmadot = 2 Omega`` and ``tau psidot = -2 K_phi sin(psi)``, solved exactly:
``tan(psi / 2) = tan(psi0 / 2) exp(-2 K_phi t / tau)`` -- the legs converge to anti-phase (psi = 0) for any
K_phi > 0 and any step, and keep the mean rate Omega / tau. :meth:`PhaseOscillators.step` is therefore exact,
stable at any fixed step and deterministic.

The delta term is the phase reset: at ``t_contact + Dt`` the leg's phase is set to ``phi_contact`` (eq. 7.1 read
as intended in the text, "phase resetting"; integrating the delta literally would move the phase by
1/tau of the error). :meth:`PhaseOscillators.reset` schedules it; a reset that falls inside a step splits the
step at the reset instant. Phases are kept unwrapped (the turn count is preserved by a reset).
"""
from __future__ import annotations

import math

import numpy as np

from pipeline.dmp.canonical import TWO_PI

LEGS = {"left": 0, "right": 1, 0: 0, 1: 1}


def _wrap(a: float) -> float:
    """Angle in [-pi, pi)."""
    return (a + math.pi) % TWO_PI - math.pi


class PhaseOscillators:
    """Left and right leg canonical systems coupled by eq. 7.1.

    Parameters
    ----------
    K_phi : float
        Coupling strength (> 0 pulls the legs toward ``offset``).
    offset : float
        Target phase difference phi_L - phi_R [rad] (pi: out of phase, as in eq. 7.1).
    tau : float
        Time constant [s] (the period for ``omega = 2 pi``), shared by both legs (eq. 7.1).
    omega : float
        Omega [rad per unit of tau].
    phases : (2,) sequence
        Initial (phi_L, phi_R) [rad]; default (0, -offset), i.e. locked.

    Attributes
    ----------
    phases : (2,) array
        Current unwrapped phases [rad]; ``t`` : time [s] since construction.
    """

    def __init__(self, K_phi: float = 1.0, offset: float = math.pi, tau: float = 1.0, omega: float = TWO_PI,
                 phases=None):
        if K_phi < 0 or tau <= 0:
            raise ValueError("K_phi must be >= 0 and tau > 0")
        self.K_phi = float(K_phi)
        self.offset = float(offset)
        self.tau = float(tau)
        self.omega = float(omega)
        self.phases = np.array([0.0, -self.offset] if phases is None else phases, dtype=float)
        self.t = 0.0
        self._pending: list[tuple[float, int, float]] = []     # (time, leg, phase), sorted by time

    @property
    def period(self) -> float:
        """Uncoupled period 2 pi tau / Omega [s]."""
        return TWO_PI * self.tau / self.omega

    @period.setter
    def period(self, period: float) -> None:
        self.tau = period * self.omega / TWO_PI

    @property
    def phase_difference(self) -> float:
        """phi_L - phi_R, wrapped to [0, 2 pi)."""
        return (self.phases[0] - self.phases[1]) % TWO_PI

    def reset(self, leg, phase: float, delay: float = 0.0) -> None:
        """Schedule a phase reset of ``leg`` ("left"/0 or "right"/1) to ``phase`` [rad] ``delay`` [s] from now.

        This is the delta term of eq. 7.1 with t_contact = now and Dt = ``delay``; a dynamics stage calls it at
        each foot contact. ``delay = 0`` applies at once.
        """
        if delay < 0:
            raise ValueError("delay must be >= 0")
        i = LEGS[leg]
        if delay == 0:
            self._apply(i, phase)
            return
        self._pending.append((self.t + float(delay), i, float(phase)))
        self._pending.sort(key=lambda e: e[0])

    def _apply(self, i: int, phase: float) -> None:
        p = self.phases[i]
        self.phases[i] = p - _wrap(p - phase)      # same turn count, wrapped value = phase

    def _flow(self, dt: float) -> None:
        """Exact solution of eq. 7.1 without the delta terms over ``dt`` [s]."""
        if dt <= 0:
            return
        pl, pr = self.phases
        sigma = pl + pr + 2.0 * self.omega * dt / self.tau
        d = pl - pr
        psi = _wrap(d - self.offset)
        if self.K_phi > 0 and abs(psi) < math.pi:
            psi_new = 2.0 * math.atan(math.tan(0.5 * psi) * math.exp(-2.0 * self.K_phi * dt / self.tau))
        else:
            psi_new = psi                          # uncoupled, or exactly at the unstable equilibrium
        d = d + (psi_new - psi)
        self.phases[0], self.phases[1] = 0.5 * (sigma + d), 0.5 * (sigma - d)

    def step(self, dt: float) -> np.ndarray:
        """Advance by ``dt`` [s], applying any reset due in (t, t + dt]; returns the phases (2,) [rad]."""
        t_end = self.t + dt
        while self._pending and self._pending[0][0] <= t_end + 1e-12:
            t_r, i, ph = self._pending.pop(0)
            self._flow(t_r - self.t)
            self.t = max(self.t, t_r)
            self._apply(i, ph)
        self._flow(t_end - self.t)
        self.t = t_end
        return self.phases

    def run(self, dt: float, n_steps: int) -> np.ndarray:
        """Phases after each of ``n_steps`` steps, (n_steps + 1, 2), the current ones first."""
        out = np.empty((n_steps + 1, 2))
        out[0] = self.phases
        for k in range(n_steps):
            out[k + 1] = self.step(dt)
        return out
