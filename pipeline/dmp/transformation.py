"""Transformation system (eq. 4.1) with discrete (eq. 4.2) and rhythmic (eq. 4.4) forcing terms: the DMPs.

Model (thesis ch. 4.2.1), per DoF, position y in any unit u (m for task-space foot/hand coordinates)::

    tau zdot = alpha_z [beta_z (g - y) - z] + f,     tau ydot = z                      (4.1)

Integration. The state kept is (y, ydot) with ydot = z / tau, so that an online change of tau never makes the
velocity jump. Written in ydot, eq. 4.1 is the linear system ``yddot = K (y_eq - y) - C ydot`` with
``K = alpha_z beta_z / tau^2``, ``C = alpha_z / tau`` and ``y_eq = g + f / (alpha_z beta_z)``. Over a step dt
the forcing term is held at its value at mid-step (phase/x known exactly from the canonical system), and the
linear part is solved exactly with its 2x2 transition matrix (closed-form matrix exponential). This
"exponential midpoint" integrator is second-order accurate in dt, unconditionally stable (the discrete poles
are exp(eigenvalues * dt), inside the unit circle for any dt) and costs a handful of flops per DoF per step.

Online changes of g, r, tau, Omega (setters) act on the next step: y and ydot are continuous across any change
(only the acceleration changes). With ``smoothing > 0`` [s] the parameters follow their new values through a
first-order filter of that time constant, which makes the acceleration continuous as well.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.signal import lfilter, lfiltic

from pipeline.dmp import fit as _fit
from pipeline.dmp.canonical import TWO_PI, DiscreteCanonical, RhythmicCanonical

DEFAULT_ALPHA_Z = 25.0


def transition(alpha_z: float, beta_z: float, tau: float, dt: float) -> np.ndarray:
    """Exact 2x2 transition matrix Phi = expm(A dt) of (y - y_eq, ydot) for eq. 4.1 (A = [[0, 1], [-K, -C]]).

    Uses ``expm(A h) = e^{s h} [(cosh(q h) - s sinh(q h)/q) I + sinh(q h)/q A]``, s = tr(A)/2,
    q^2 = s^2 - det(A); q = 0 (critical damping, beta_z = alpha_z / 4) and imaginary q are handled.
    """
    k = alpha_z * beta_z / (tau * tau)
    c = alpha_z / tau
    s = -0.5 * c
    q2 = s * s - k
    x2 = q2 * dt * dt
    if abs(x2) < 1e-6:                      # series of cosh(qh), sinh(qh)/q around q = 0
        ch = 1.0 + x2 / 2.0 + x2 * x2 / 24.0
        sh = dt * (1.0 + x2 / 6.0 + x2 * x2 / 120.0)
    elif q2 > 0:
        q = math.sqrt(q2)
        ch, sh = math.cosh(q * dt), math.sinh(q * dt) / q
    else:
        q = math.sqrt(-q2)
        ch, sh = math.cos(q * dt), math.sin(q * dt) / q
    e = math.exp(s * dt)
    return e * np.array([[ch - s * sh, sh], [-k * sh, ch - s * sh - c * sh]])


class _Param:
    """A parameter (scalar or per-DoF array) that follows its target through a first-order filter."""

    __slots__ = ("value", "target")

    def __init__(self, value):
        self.value = value
        self.target = value

    def set(self, v, immediate: bool) -> None:
        self.target = v
        if immediate:
            self.value = v

    def step(self, a: float) -> None:
        """Move by the fraction ``a`` = 1 - exp(-dt / smoothing) toward the target."""
        if self.value is not self.target:
            self.value = self.value + a * (np.asarray(self.target) - self.value) if a < 1.0 else self.target
            if np.allclose(self.value, self.target, rtol=1e-12, atol=1e-15):
                self.value = self.target


class _DMPBase:
    """Transformation systems of D DoFs sharing one canonical system; integration (see module docstring)."""

    def __init__(self, n_basis: int, alpha_z: float, beta_z: float | None, smoothing: float):
        if n_basis < 1:
            raise ValueError("n_basis must be >= 1")
        self.n_basis = int(n_basis)
        self.alpha_z = float(alpha_z)
        self.beta_z = float(alpha_z / 4.0 if beta_z is None else beta_z)   # critical damping by default
        self.smoothing = float(smoothing)
        self._phi_cache: dict = {}
        self.y = None
        self.yd = None
        self.t = 0.0

    # -- integration ------------------------------------------------------------------------------------------
    def _phi(self, tau: float, dt: float) -> np.ndarray:
        key = (tau, dt)
        m = self._phi_cache.get(key)
        if m is None:
            if len(self._phi_cache) > 64:
                self._phi_cache.clear()
            m = self._phi_cache[key] = transition(self.alpha_z, self.beta_z, tau, dt)
        return m

    def _advance_state(self, dt: float, y_eq: np.ndarray, tau: float) -> None:
        m = self._phi(tau, dt)
        e = self.y - y_eq
        v = self.yd
        self.y = y_eq + m[0, 0] * e + m[0, 1] * v
        self.yd = m[1, 0] * e + m[1, 1] * v
        self.t += dt

    def _acc(self, y, yd, f, g, tau):
        """yddot from eq. 4.1 [u/s^2]."""
        return (self.alpha_z * (self.beta_z * (g - y) - tau * yd) + f) / (tau * tau)

    def _filter_params(self, dt: float) -> None:
        a = 1.0 if self.smoothing <= 0 else -math.expm1(-dt / self.smoothing)
        for p in self._params:
            p.step(a)

    @property
    def tau(self) -> float:
        """tau of eq. 4.1 [s] (the target value is reached through ``smoothing``)."""
        return self._tau.value

    @tau.setter
    def tau(self, tau: float) -> None:
        if tau <= 0:
            raise ValueError("tau must be positive")
        self._tau.set(float(tau), self.smoothing <= 0)

    def _set(self, param: _Param, value, shape) -> None:
        """Set an online parameter: at once without ``smoothing``, else through its filter."""
        param.set(np.array(np.broadcast_to(value, shape), dtype=float), self.smoothing <= 0)

    @property
    def z(self) -> np.ndarray:
        """Scaled velocity z = tau ydot of eq. 4.1."""
        return self.yd * self.tau

    def perturb(self, dy=0.0, dyd=0.0) -> None:
        """Add an external perturbation to the state (position [u], velocity [u/s])."""
        self.y = self.y + dy
        self.yd = self.yd + dyd

    @staticmethod
    def _lfilter_rollout(m: np.ndarray, u: np.ndarray, y0: np.ndarray, v0: np.ndarray):
        """Positions and velocities of s_{k+1} = Phi s_k + (I - Phi) [u_k, 0] (all k) as 2nd-order IIR filters.

        ``u`` is (S, D) (the equilibrium y_eq held over step k); returns y, yd of shape (S + 1, D).
        """
        s_steps, d = u.shape
        g1, g2 = 1.0 - m[0, 0], -m[1, 0]
        a = np.array([1.0, -(m[0, 0] + m[1, 1]), m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0]])
        by = np.array([0.0, g1, m[0, 1] * g2 - m[1, 1] * g1])
        bv = np.array([0.0, g2, m[1, 0] * g1 - m[0, 0] * g2])
        y = np.empty((s_steps + 1, d))
        v = np.empty((s_steps + 1, d))
        y[0], v[0] = y0, v0
        y[1] = u[0] + m[0, 0] * (y0 - u[0]) + m[0, 1] * v0
        v[1] = m[1, 0] * (y0 - u[0]) + m[1, 1] * v0
        if s_steps >= 2:
            # y_k = tr y_{k-1} - det y_{k-2} + b1 u_{k-1} + b2 u_{k-2}: feeding u_2 .. u_{S-1} (+ a dummy, b0 = 0)
            # with the past (y_1, y_0; u_1, u_0) as initial conditions yields y_2 .. y_S
            x = np.vstack([u[2:], np.zeros((1, d))])
            for j in range(d):
                zy = lfiltic(by, a, [y[1, j], y[0, j]], [u[1, j], u[0, j]])
                zv = lfiltic(bv, a, [v[1, j], v[0, j]], [u[1, j], u[0, j]])
                y[2:, j] = lfilter(by, a, x[:, j], zi=zy)[0]
                v[2:, j] = lfilter(bv, a, x[:, j], zi=zv)[0]
        return y, v


def _as_2d(y) -> tuple[np.ndarray, bool]:
    y = np.asarray(y, dtype=float)
    return (y[:, None], True) if y.ndim == 1 else (y, False)


class DiscreteDMP(_DMPBase):
    """Discrete DMP: eq. 4.1 with the canonical system eq. 4.3 and the forcing term eq. 4.2 (D DoFs).

    ``f = sum_i psi_i(x) w_i / sum_i psi_i(x) * x (g - y0)``, ``psi_i = exp(-(x - c_i)^2 / (2 sigma_i^2))``,
    centres c_i = exp(-alpha_x * linspace(0, 1, N)) (evenly spread in time), sigma_i the spacing to the next
    centre times ``width``.

    Parameters
    ----------
    n_basis : int
        Number N of basis functions.
    alpha_z, beta_z : float
        Gains of eq. 4.1; beta_z = alpha_z / 4 (critical damping) by default.
    alpha_x : float
        Gain of eq. 4.3.
    width : float
        sigma_i / (c_i - c_{i+1}).
    smoothing : float
        Time constant [s] of the filter through which g and tau follow online changes (0 = immediate).

    Attributes
    ----------
    weights_ : (N, D) array
        Fitted weights w_i per DoF.
    y0_, g_, tau_ : fitted start, goal (D,) and duration [s] of the demonstration.
    """

    def __init__(self, n_basis: int = 30, alpha_z: float = DEFAULT_ALPHA_Z, beta_z: float | None = None,
                 alpha_x: float = DEFAULT_ALPHA_Z / 3.0, width: float = 0.5, smoothing: float = 0.0):
        super().__init__(n_basis, alpha_z, beta_z, smoothing)
        self.canonical = DiscreteCanonical(alpha_x)
        self.centers = np.exp(-alpha_x * np.linspace(0.0, 1.0, self.n_basis))
        dc = np.abs(np.diff(self.centers))
        sigma = width * (np.append(dc, dc[-1]) if self.n_basis > 1 else np.array([0.5]))
        self.h = 0.5 / sigma ** 2                  # psi_i = exp(-h_i (x - c_i)^2), h_i = 1 / (2 sigma_i^2)
        self.weights_ = None

    # -- basis ------------------------------------------------------------------------------------------------
    def basis(self, x) -> np.ndarray:
        """psi_i(x) of eq. 4.2, shape x.shape + (N,) (vectorised)."""
        x = np.asarray(x, dtype=float)[..., None]
        return np.exp(-self.h * (x - self.centers) ** 2)

    def forcing(self, x, g=None, y0=None) -> np.ndarray:
        """Forcing term f(x) of eq. 4.2 for the current (or given) g and y0; x scalar or (P,) -> (D,) / (P, D)."""
        psi = self.basis(x)
        g = self._g.value if g is None else g
        y0 = self._y0 if y0 is None else y0
        return (psi @ self.weights_) / psi.sum(axis=-1, keepdims=True) * (np.asarray(x)[..., None] * (g - y0))

    # -- learning ---------------------------------------------------------------------------------------------
    def fit(self, t, y, yd=None, ydd=None, method: str = "batch", lam: float = 1.0, p0: float = np.inf):
        """Learn from one demonstration (ch. 4.2.2): y0 = y(t0), g = y(t_end), tau = duration, then weights.

        Parameters
        ----------
        t : (P,) array
            Uniform sample times [s].
        y : (P,) or (P, D) array
            Demonstrated positions [u].
        yd, ydd : arrays like y, optional
            Velocity [u/s], acceleration [u/s^2]; central differences when absent.
        method : {"batch", "rls"}
            Eq. 4.8 or eq. 4.10 (with forgetting factor ``lam`` and initial P ``p0``).
        """
        t = np.asarray(t, dtype=float)
        y2, self._squeeze = _as_2d(y)
        if yd is None or ydd is None:
            yd2, ydd2 = _fit.derivatives(t, y2)
        else:
            yd2, ydd2 = _as_2d(yd)[0], _as_2d(ydd)[0]
        tau = t[-1] - t[0]
        y0, g = y2[0].copy(), y2[-1].copy()
        self.canonical.tau = tau
        x = self.canonical.at(t - t[0])
        ft = _fit.f_target(y2, yd2, ydd2, g, tau, self.alpha_z, self.beta_z)
        zeta = x[:, None] * (g - y0)
        psi = self.basis(x)
        if method == "batch":
            self.weights_ = _fit.lwr_batch(psi, zeta, ft)
        elif method == "rls":
            self.weights_ = _fit.lwr_rls(psi, zeta, ft, lam=lam, p0=p0)[0]
        else:
            raise ValueError(f"unknown method {method!r}")
        self.y0_, self.g_, self.tau_ = y0, g, tau
        self.yd0_ = yd2[0].copy()
        self.reset()
        return self

    # -- parameters -------------------------------------------------------------------------------------------
    def reset(self, y0=None, g=None, tau=None, yd0=None) -> None:
        """Restart at x = 1 from ``y0`` (default: the demonstration's) toward ``g`` in ``tau`` [s]."""
        self._y0 = np.array(self.y0_ if y0 is None else np.broadcast_to(y0, self.y0_.shape), dtype=float)
        self._g = _Param(np.array(self.g_ if g is None else np.broadcast_to(g, self.g_.shape), dtype=float))
        self._tau = _Param(float(self.tau_ if tau is None else tau))
        self._params = (self._g, self._tau)
        self.canonical.reset()
        self.canonical.tau = self._tau.value
        self.y = self._y0.copy()
        self.yd = np.zeros_like(self._y0) if yd0 is None else np.array(np.broadcast_to(yd0, self._y0.shape), float)
        self.t = 0.0

    @property
    def goal(self) -> np.ndarray:
        return self._g.value

    @goal.setter
    def goal(self, g) -> None:
        self._set(self._g, g, self._y0.shape)

    @property
    def start(self) -> np.ndarray:
        return self._y0


    # -- integration ------------------------------------------------------------------------------------------
    def step(self, dt: float) -> np.ndarray:
        """Advance by ``dt`` [s] (exponential midpoint, see module docstring); returns the new positions y."""
        self._filter_params(dt)
        tau = self._tau.value
        cs = self.canonical
        cs.tau = tau
        x_mid = cs.advance(cs.x, 0.5 * dt)
        g = self._g.value
        f = self.forcing(x_mid, g)
        self._advance_state(dt, g + f / (self.alpha_z * self.beta_z), tau)
        cs.step(dt)
        return self.y

    def rollout(self, dt: float, duration: float | None = None, method: str = "batch"):
        """Integrate from the current reset state for ``duration`` [s] (default tau) at fixed step ``dt``.

        ``method="batch"`` evaluates all forcing terms at once and runs the linear recurrence as IIR filters
        (constant parameters only); ``"step"`` loops :meth:`step`. Both give the same samples.

        Returns
        -------
        t : (S+1,) array [s]; y, yd, ydd : (S+1, D) arrays (squeezed to (S+1,) for a 1-D demonstration).
        """
        duration = self.tau if duration is None else duration
        n = int(round(duration / dt))
        tt = self.t + dt * np.arange(n + 1)
        tau, g = self.tau, self._g.value
        self.canonical.tau = tau
        if any(p.value is not p.target for p in self._params):
            method = "step"                                  # a filtered change is under way
        if method == "step":
            ys, vs = [self.y.copy()], [self.yd.copy()]
            for _ in range(n):
                self.step(dt)
                ys.append(self.y.copy())
                vs.append(self.yd.copy())
            y, v = np.array(ys), np.array(vs)
        elif method == "batch":
            x0 = self.canonical.x
            x_mid = x0 * np.exp(-self.canonical.alpha_x * dt * (np.arange(n) + 0.5) / tau)
            u = g + self.forcing(x_mid, g) / (self.alpha_z * self.beta_z)
            y, v = self._lfilter_rollout(self._phi(tau, dt), u, self.y, self.yd)
            self.y, self.yd, self.t = y[-1].copy(), v[-1].copy(), self.t + n * dt
            self.canonical.x = x0 * math.exp(-self.canonical.alpha_x * n * dt / tau)
        else:
            raise ValueError(f"unknown method {method!r}")
        xs = self.canonical.x * np.exp(self.canonical.alpha_x * (tt[-1] - tt) / tau)
        acc = self._acc(y, v, self.forcing(xs, g), g, tau)
        if self._squeeze:
            return tt, y[:, 0], v[:, 0], acc[:, 0]
        return tt, y, v, acc


class RhythmicDMP(_DMPBase):
    """Rhythmic DMP: eq. 4.1 with the phase oscillator and forcing term of eq. 4.4 (D DoFs, one oscillator).

    ``f = sum_i psi_i w_i / sum_i psi_i * r``, ``psi_i = exp(h (cos(phi - c_i) - 1))`` (von Mises; the thesis
    prints ``exp(-h (...))``, whose maximum would sit opposite to c_i), c_i evenly spaced on [0, 2 pi),
    h = width_factor / (2 (1 - cos(2 pi / N))) so that neighbouring kernels cross at a fixed level.
    g is the baseline (eq. 4.5), r the amplitude (half the peak-to-peak of the demonstration), tau the period.

    Parameters
    ----------
    n_basis : int
        N.
    alpha_z, beta_z : float
        Gains of eq. 4.1 (beta_z = alpha_z / 4 by default).
    omega : float
        Omega of eq. 4.4; with 2 pi (default) tau is the period [s].
    width : float
        Kernel sharpness relative to the spacing (larger = narrower).
    smoothing : float
        Time constant [s] of the parameter filter (0 = immediate).

    Attributes
    ----------
    weights_ : (N, D) array
    g_, r_ : (D,) arrays, baseline and amplitude of the demonstration [u]; tau_ : period [s].
    """

    def __init__(self, n_basis: int = 50, alpha_z: float = DEFAULT_ALPHA_Z, beta_z: float | None = None,
                 omega: float = TWO_PI, width: float = 2.0, smoothing: float = 0.0):
        super().__init__(n_basis, alpha_z, beta_z, smoothing)
        self.canonical = RhythmicCanonical(omega=omega)
        self.centers = TWO_PI * np.arange(self.n_basis) / self.n_basis
        self.h = width * math.log(2.0) / (1.0 - math.cos(math.pi / self.n_basis)) if self.n_basis > 1 else 1.0
        self.weights_ = None

    def basis(self, phi) -> np.ndarray:
        """psi_i(phi) of eq. 4.4, shape phi.shape + (N,)."""
        phi = np.asarray(phi, dtype=float)[..., None]
        return np.exp(self.h * (np.cos(phi - self.centers) - 1.0))

    def shape(self, phi) -> np.ndarray:
        """Normalised forcing shape sum psi w / sum psi (without r), (..., D)."""
        psi = self.basis(phi)
        return (psi @ self.weights_) / psi.sum(axis=-1, keepdims=True)

    def forcing(self, phi, r=None) -> np.ndarray:
        """f(phi, r) of eq. 4.4."""
        return self.shape(phi) * (self._r.value if r is None else r)

    def fit(self, t, y, period: float, yd=None, ydd=None, method: str = "batch", lam: float = 1.0,
            p0: float = np.inf, periodic: bool | None = None):
        """Learn one limb's DoFs from a demonstration of whole or partial periods (ch. 4.2.2).

        g = 0.5 (min + max) (eq. 4.5), r = 0.5 (max - min), tau = ``period`` [s], phase = Omega (t - t0) / tau;
        then weights by eq. 4.8 (``method="batch"``) or eq. 4.10 (``"rls"``) with zeta = r.
        ``periodic`` (default: the samples span a whole number of periods) selects wrap-around differences.
        """
        t = np.asarray(t, dtype=float)
        y2, self._squeeze = _as_2d(y)
        dt = (t[-1] - t[0]) / (t.size - 1)
        if periodic is None:
            cycles = t.size * dt / period
            periodic = abs(cycles - round(cycles)) < 1e-6 and round(cycles) >= 1
        if yd is None or ydd is None:
            yd2, ydd2 = _fit.derivatives(t, y2, periodic=periodic)
        else:
            yd2, ydd2 = _as_2d(yd)[0], _as_2d(ydd)[0]
        lo, hi = y2.min(axis=0), y2.max(axis=0)
        g = 0.5 * (lo + hi)
        r = 0.5 * (hi - lo)
        r = np.where(r > 0, r, 1.0)
        tau = period * self.canonical.omega / TWO_PI
        phi = self.canonical.omega * (t - t[0]) / tau
        ft = _fit.f_target(y2, yd2, ydd2, g, tau, self.alpha_z, self.beta_z)
        zeta = np.broadcast_to(r, ft.shape)
        psi = self.basis(phi)
        if method == "batch":
            self.weights_ = _fit.lwr_batch(psi, zeta, ft)
        elif method == "rls":
            self.weights_ = _fit.lwr_rls(psi, zeta, ft, lam=lam, p0=p0)[0]
        else:
            raise ValueError(f"unknown method {method!r}")
        self.g_, self.r_, self.tau_ = g, r, tau
        self.y0_, self.yd0_ = y2[0].copy(), yd2[0].copy()
        self.reset()
        return self

    def reset(self, phase: float = 0.0, y0=None, yd0=None) -> None:
        """Restart at ``phase`` [rad] with the fitted parameters, at y0/yd0 (default: the demonstration's)."""
        self._g = _Param(self.g_.copy())
        self._r = _Param(self.r_.copy())
        self._tau = _Param(float(self.tau_))
        self._params = (self._g, self._r, self._tau)
        self.canonical.reset(phase)
        self.canonical.tau = self.tau_
        self.y = np.array(self.y0_ if y0 is None else np.broadcast_to(y0, self.g_.shape), dtype=float)
        self.yd = np.array(self.yd0_ if yd0 is None else np.broadcast_to(yd0, self.g_.shape), dtype=float)
        self.t = 0.0

    # -- parameters (online, smooth) ----------------------------------------------------------------------------
    @property
    def baseline(self) -> np.ndarray:
        """g of eq. 4.1, the baseline of the oscillation [u]."""
        return self._g.value

    @baseline.setter
    def baseline(self, g) -> None:
        self._set(self._g, g, self.g_.shape)

    @property
    def amplitude(self) -> np.ndarray:
        """r of eq. 4.4 [u]."""
        return self._r.value

    @amplitude.setter
    def amplitude(self, r) -> None:
        self._set(self._r, r, self.g_.shape)


    @property
    def period(self) -> float:
        """Period 2 pi tau / Omega [s] (the target value while a change is being filtered)."""
        return TWO_PI * self._tau.target / self.canonical.omega

    @period.setter
    def period(self, period: float) -> None:
        self.tau = period * self.canonical.omega / TWO_PI

    @property
    def omega(self) -> float:
        return self.canonical.omega

    @omega.setter
    def omega(self, omega: float) -> None:
        """Change Omega alone (frequency of the phase only; tau of eq. 4.1 unchanged); takes effect at once."""
        self.canonical.omega = float(omega)

    @property
    def phase(self) -> float:
        return self.canonical.phase

    # -- integration ------------------------------------------------------------------------------------------
    def step(self, dt: float, phase: float | None = None) -> np.ndarray:
        """Advance by ``dt`` [s]; returns y.

        With ``phase`` (the phase at the end of the step from an external oscillator, e.g.
        :class:`~pipeline.dmp.oscillators.PhaseOscillators`, which then replaces eq. 4.4 as this limb's clock),
        the mid-step phase is the mean of the previous and the given one (unwrapped to the nearest turn).
        """
        self._filter_params(dt)
        tau = self._tau.value
        cs = self.canonical
        cs.tau = tau
        if phase is None:
            phi_mid = cs.advance(cs.phase, 0.5 * dt)
            new_phase = cs.advance(cs.phase, dt)
        else:
            d = (phase - cs.phase + math.pi) % TWO_PI - math.pi
            phi_mid = cs.phase + 0.5 * d
            new_phase = cs.phase + d
        f = self.forcing(phi_mid)
        self._advance_state(dt, self._g.value + f / (self.alpha_z * self.beta_z), tau)
        cs.phase = new_phase
        return self.y

    def rollout(self, dt: float, duration: float | None = None, method: str = "batch"):
        """Integrate for ``duration`` [s] (default one period) at fixed ``dt`` from the current state.

        ``"batch"`` (constant parameters, vectorised) or ``"step"`` (loop over :meth:`step`); same samples.
        While a filtered parameter change is under way the loop is used; ydd is then evaluated with the
        parameters of the end of the rollout.

        Returns
        -------
        t : (S+1,) array [s]; y, yd, ydd : (S+1, D) arrays (squeezed for a 1-D demonstration); phase (S+1,).
        """
        duration = self.canonical.period if duration is None else duration
        n = int(round(duration / dt))
        tt = self.t + dt * np.arange(n + 1)
        tau, g, r = self.tau, self._g.value, self._r.value
        phi0 = self.canonical.phase
        self.canonical.tau = tau
        if any(p.value is not p.target for p in self._params):
            method = "step"                                  # a filtered change is under way
        if method == "step":
            ys, vs, ps = [self.y.copy()], [self.yd.copy()], [phi0]
            for _ in range(n):
                self.step(dt)
                ys.append(self.y.copy())
                vs.append(self.yd.copy())
                ps.append(self.canonical.phase)
            y, v, phases = np.array(ys), np.array(vs), np.array(ps)
        elif method == "batch":
            rate = self.canonical.rate
            u = g + self.forcing(phi0 + rate * dt * (np.arange(n) + 0.5), r) / (self.alpha_z * self.beta_z)
            y, v = self._lfilter_rollout(self._phi(tau, dt), u, self.y, self.yd)
            self.y, self.yd, self.t = y[-1].copy(), v[-1].copy(), self.t + n * dt
            self.canonical.phase = phi0 + rate * dt * n
            phases = phi0 + rate * dt * np.arange(n + 1)
        else:
            raise ValueError(f"unknown method {method!r}")
        tau, g, r = self.tau, self._g.value, self._r.value
        acc = self._acc(y, v, self.forcing(phases, r), g, tau)
        if self._squeeze:
            return tt, y[:, 0], v[:, 0], acc[:, 0], phases
        return tt, y, v, acc, phases
