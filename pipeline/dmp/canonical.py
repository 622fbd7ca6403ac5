"""Canonical systems of the DMP (thesis ch. 4.2.1): the clock shared by all DoFs of one limb (ch. 4.2.3).

- :class:`DiscreteCanonical`, eq. 4.3: ``tau * xdot = -alpha_x * x``, x from 1 to 0 (dimensionless).
- :class:`RhythmicCanonical`, eq. 4.4: ``tau * phidot = Omega``, phase phi [rad].

Both are linear with constant coefficients between parameter changes, so :meth:`step` uses the exact solution
over the step (no integration error, stable at any step). Time is in seconds, tau in seconds.
"""
from __future__ import annotations

import math

import numpy as np

TWO_PI = 2.0 * math.pi


class DiscreteCanonical:
    """Discrete canonical system, eq. 4.3: ``tau * xdot = -alpha_x * x``, x(0) = 1.

    Parameters
    ----------
    alpha_x : float
        Decay constant (> 0); x(tau) = exp(-alpha_x).
    tau : float
        Time constant [s] (the movement duration).
    """

    def __init__(self, alpha_x: float = 25.0 / 3.0, tau: float = 1.0):
        if alpha_x <= 0 or tau <= 0:
            raise ValueError("alpha_x and tau must be positive")
        self.alpha_x = float(alpha_x)
        self.tau = float(tau)
        self.x = 1.0

    def reset(self, x: float = 1.0) -> None:
        """Restart the clock at ``x`` (1 = start of the movement)."""
        self.x = float(x)

    def advance(self, x: float, dt: float) -> float:
        """x after ``dt`` [s] from ``x`` (exact solution of eq. 4.3), without changing the state."""
        return x * math.exp(-self.alpha_x * dt / self.tau)

    def step(self, dt: float) -> float:
        """Advance the state by ``dt`` [s] (exact); returns the new x."""
        self.x = self.advance(self.x, dt)
        return self.x

    def at(self, t) -> np.ndarray:
        """x(t) = exp(-alpha_x t / tau) at times ``t`` [s] from the start (vectorised, eq. 4.3)."""
        return np.exp(-self.alpha_x * np.asarray(t, dtype=float) / self.tau)


class RhythmicCanonical:
    """Rhythmic canonical system (phase oscillator), eq. 4.4: ``tau * phidot = Omega``.

    With the default ``omega = 2 pi``, ``tau`` is the period [s] (thesis ch. 4.2.2: "tau should be set equal to
    the period"). The phase is kept unwrapped (continuous); :attr:`phase_wrapped` is in [0, 2 pi).

    Parameters
    ----------
    tau : float
        Time constant [s] (the period when ``omega = 2 pi``).
    omega : float
        Frequency Omega [rad per unit of tau].
    phase : float
        Initial phase [rad].
    """

    def __init__(self, tau: float = 1.0, omega: float = TWO_PI, phase: float = 0.0):
        if tau <= 0:
            raise ValueError("tau must be positive")
        self.tau = float(tau)
        self.omega = float(omega)
        self.phase = float(phase)

    @property
    def rate(self) -> float:
        """Phase velocity Omega / tau [rad/s]."""
        return self.omega / self.tau

    @property
    def period(self) -> float:
        """Period 2 pi tau / Omega [s]."""
        return TWO_PI * self.tau / self.omega

    @property
    def phase_wrapped(self) -> float:
        return self.phase % TWO_PI

    def reset(self, phase: float = 0.0) -> None:
        self.phase = float(phase)

    def advance(self, phase: float, dt: float) -> float:
        """Phase after ``dt`` [s] (exact solution of eq. 4.4), without changing the state."""
        return phase + self.omega * dt / self.tau

    def step(self, dt: float) -> float:
        """Advance the phase by ``dt`` [s]; returns the new (unwrapped) phase."""
        self.phase = self.advance(self.phase, dt)
        return self.phase

    def at(self, t) -> np.ndarray:
        """Phase at times ``t`` [s] from now, for constant parameters (vectorised)."""
        return self.phase + self.rate * np.asarray(t, dtype=float)
