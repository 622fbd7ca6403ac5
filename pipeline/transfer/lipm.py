"""CoG trajectory from a desired CoP with the LIPM extended by vertical motion (thesis ch. 6.2, eq. 6.2).

Model. With the rate of change of angular momentum about the CoM neglected, eq. 6.2 gives the CoP (= ZMP) of a
point mass at (x_COM, y_COM, z_COM) per horizontal axis::

    p_x = x_COM - z_COM / (g + z̈_COM) * ẍ_COM          p_y = y_COM - z_COM / (g + z̈_COM) * ÿ_COM

z_COM is the CoG height above the floor (the plane of the CoP) and, as in the thesis, a sinusoid fitted to the
(scaled) pelvis height: :class:`SineHeight`, which gives z_COM and z̈_COM analytically. A constant height is the
sinusoid of zero amplitude (the plain LIPM / cart-table model).

Inverse problem (ch. 6.2). Central differences at the sample interval Δt, ẍ_i ≈ (x_{i-1} - 2 x_i + x_{i+1}) / Δt²,
turn eq. 6.2 into one tridiagonal system per axis, the same matrix for x and y::

    -c_i x_{i-1} + (1 + 2 c_i) x_i - c_i x_{i+1} = p_i,      c_i = z_i / ((g + z̈_i) Δt²)

strictly diagonally dominant, so elimination needs no pivoting: the Thomas algorithm (Thomas, 1949), here
LAPACK ``gtsv`` (which never has to swap rows on such a matrix) through :func:`scipy.linalg.solve_banded`, both
axes in one call.

Boundary conditions (ghost samples x_{-1}, x_N outside the plan):

- finite plan (``periodic=False``): the CoG is at rest at both ends, by mirroring, x_{-1} = x_1 and
  x_N = x_{N-2}. The central-difference velocity at the end samples is then exactly zero and eq. 6.2 is imposed
  at every sample, the ends included; at the ends it uses ẍ_0 ≈ 2 (x_1 - x_0) / Δt² (a Taylor step from rest,
  first-order accurate). The plan is a two-point boundary-value problem: the end positions are outputs, not
  inputs (the CoG starts and stops where rest is compatible with the CoP ahead), and the CoG leaves the CoP's
  own end values over a boundary layer of about sqrt(z/g) ≈ 0.3 s when the CoP still moves at an end.
- steady stride (``periodic=True``): the N samples are one period T = N Δt, the sample after the last being
  the first one again, x_{-1} = x_{N-1} - d and x_N = x_0 + d, where d (``advance_xy``) is the progression
  per period (a stride length forward; zero for a CoP that returns to the same place). The system is cyclic
  tridiagonal; it is solved by the Sherman-Morrison correction on top of two ``solve_banded`` right-hand sides.

Outputs (:class:`CoGTrajectory`): the CoG position, and its velocity, acceleration and implied ZMP by finite
differences of that position (:func:`zmp_of`): central inside the plan, cyclic for a periodic one, and
second-order one-sided at the two ends of a finite plan. Inside the plan the implied ZMP equals the desired CoP
to round-off; at the first and last samples of a finite plan it differs from it by the gap between the
one-sided and the mirrored end acceleration (O(Δt²) for a smooth CoP: 0.1 mm at 100 Hz and 1 µm at 1 kHz for a
CoP still moving at 0.3 m/s at the end; 3 µm at 100 Hz for a walk that starts and stops standing), and the end velocities are ≈ 0
(0.2 mm/s at 100 Hz in that case) rather than exactly 0.

Units: SI throughout, time [s], lengths [m], columns of ``[N, 2]`` arrays are (x forward, y left) of the
progression frame.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import solve_banded
from scipy.optimize import minimize_scalar

from pipeline.errors import DataError

G = 9.81
_DT_RTOL = 1e-6  # relative jitter of the sample interval still accepted as uniform


# --------------------------------------------------------------------------------------------- vertical motion
@dataclass(frozen=True)
class SineHeight:
    """Vertical CoG motion z_COM(t) = mean + amplitude · sin(omega · t + phase) (thesis ch. 6.2, eq. 6.2).

    Attributes
    ----------
    mean_m
        Mean CoG height above the floor [m].
    amplitude_m
        Amplitude of the vertical oscillation [m] (≥ 0 from :meth:`fit`; 0 is the constant-height LIPM).
    omega_rad_s
        Angular frequency [rad/s] (twice the stride frequency for pelvis height in walking).
    phase_rad
        Phase at t = 0 [rad], on the clock of the time array the heights are evaluated on.
    """

    mean_m: float
    amplitude_m: float = 0.0
    omega_rad_s: float = 0.0
    phase_rad: float = 0.0

    def __post_init__(self):
        vals = (self.mean_m, self.amplitude_m, self.omega_rad_s, self.phase_rad)
        if not all(np.isfinite(v) for v in vals):
            raise ValueError(f"SineHeight parameters must be finite, got {vals}")
        if self.mean_m - abs(self.amplitude_m) <= 0:
            raise ValueError(
                f"SineHeight reaches the floor: mean {self.mean_m:g} m - |amplitude| {abs(self.amplitude_m):g} m <= 0"
            )

    @classmethod
    def constant(cls, height_m: float) -> "SineHeight":
        """Constant CoG height [m] (the plain LIPM): the sinusoid of zero amplitude."""
        return cls(float(height_m), 0.0, 0.0, 0.0)

    def z(self, t) -> np.ndarray:
        """CoG height z_COM [m] at times ``t`` [s]."""
        t = np.asarray(t, dtype=float)
        return self.mean_m + self.amplitude_m * np.sin(self.omega_rad_s * t + self.phase_rad)

    def zdd(self, t) -> np.ndarray:
        """Vertical CoG acceleration z̈_COM [m/s²] at times ``t`` [s]."""
        t = np.asarray(t, dtype=float)
        return -self.amplitude_m * self.omega_rad_s**2 * np.sin(self.omega_rad_s * t + self.phase_rad)

    @classmethod
    def fit(cls, t, z, period_s: float | None = None) -> "SineHeight":
        """Least-squares sinusoid through heights ``z`` [m] sampled at times ``t`` [s].

        With ``period_s`` [s] the fit is linear (mean, sine and cosine terms at omega = 2π / period_s). Without
        it omega is estimated: the peak of the zero-padded spectrum of the (uniformly resampled) heights, refined
        by minimising the residual of the linear fit over omega within half a spectral bin; this needs the data
        to span at least about two periods. Heights without variation give the zero-amplitude sinusoid.
        """
        t = np.asarray(t, dtype=float)
        z = np.asarray(z, dtype=float)
        if t.ndim != 1 or z.shape != t.shape:
            raise ValueError(f"t and z must be 1-D arrays of the same length, got shapes {t.shape} and {z.shape}")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(z))):
            raise ValueError("t and z must be finite")
        if period_s is not None and not (np.isfinite(period_s) and period_s > 0):
            raise ValueError(f"period_s must be a positive number of seconds, got {period_s!r}")
        need = 3 if period_s is not None else 4
        if t.size < need:
            raise ValueError(f"a sine fit needs at least {need} samples, got {t.size}")
        if np.any(np.diff(t) <= 0):
            raise ValueError("t must be strictly increasing")
        mean = float(np.mean(z))
        if np.ptp(z) <= 1e-12 * max(1.0, abs(mean)):
            omega = 0.0 if period_s is None else 2 * np.pi / period_s
            return cls(mean, 0.0, omega, 0.0)

        if period_s is not None:
            omega = 2 * np.pi / float(period_s)
        else:
            span = t[-1] - t[0]
            tu = np.linspace(t[0], t[-1], t.size)
            zu = np.interp(tu, t, z) - mean
            pad = 8
            spec = np.abs(np.fft.rfft(zu * np.hanning(zu.size), n=pad * zu.size))
            freqs = np.fft.rfftfreq(pad * zu.size, d=span / (t.size - 1))
            k = int(np.argmax(spec[1:])) + 1
            w0 = 2 * np.pi * freqs[k]
            half_bin = np.pi / span
            res = minimize_scalar(lambda w: _sine_lstsq(t, z, w)[1], bounds=(max(w0 - half_bin, 1e-9), w0 + half_bin),
                                  method="bounded", options={"xatol": 1e-12 * max(w0, 1.0)})
            omega = float(res.x)
        (c0, s, c), _ = _sine_lstsq(t, z, omega)
        return cls(float(c0), float(np.hypot(s, c)), float(omega), float(np.arctan2(c, s)))


def _sine_lstsq(t: np.ndarray, z: np.ndarray, omega: float):
    """Coefficients (mean, sin, cos) of the linear least-squares fit at ``omega``, and its residual sum of squares."""
    basis = np.column_stack([np.ones_like(t), np.sin(omega * t), np.cos(omega * t)])
    coef, *_ = np.linalg.lstsq(basis, z, rcond=None)
    r = z - basis @ coef
    return coef, float(r @ r)


# ------------------------------------------------------------------------------------------------ trajectory
@dataclass(frozen=True)
class CoGTrajectory:
    """A CoG plan and the ZMP it implies (thesis ch. 6.2).

    Attributes
    ----------
    t
        Sample times [s], ``[N]``, uniform.
    pos
        CoG (x_COM, y_COM) [m], ``[N, 2]``.
    vel
        CoG velocity [m/s], ``[N, 2]``, finite differences of ``pos`` (see the module docstring).
    acc
        CoG acceleration [m/s²], ``[N, 2]``, finite differences of ``pos``.
    height
        CoG height z_COM above the floor [m], ``[N]``.
    zmp
        ZMP implied by ``pos`` through eq. 6.2 with ``acc`` [m], ``[N, 2]`` (:func:`zmp_of`).
    periodic
        Whether the plan is one period of a steady stride (cyclic differences).
    """

    t: np.ndarray
    pos: np.ndarray
    vel: np.ndarray
    acc: np.ndarray
    height: np.ndarray
    zmp: np.ndarray
    periodic: bool = False


def cog_from_cop(
    t,
    cop_xy,
    height: "SineHeight | float | np.ndarray",
    *,
    zdd=None,
    periodic: bool = False,
    advance_xy=None,
    g: float = G,
) -> CoGTrajectory:
    """CoG trajectory whose ZMP (eq. 6.2) is the desired CoP, by the tridiagonal inverse problem of ch. 6.2.

    Parameters
    ----------
    t
        Sample times [s], ``[N]``, uniform step Δt, N ≥ 4.
    cop_xy
        Desired CoP (p_x, p_y) [m], ``[N, 2]``.
    height
        CoG height z_COM above the floor: a :class:`SineHeight` (the thesis' fitted sinusoid), a constant [m],
        or per-sample heights [m] ``[N]``.
    zdd
        Per-sample z̈_COM [m/s²] ``[N]``, only with per-sample heights; default: finite differences of them
        (cyclic when ``periodic``, second-order one-sided at the ends otherwise).
    periodic
        False: finite plan, CoG at rest at both ends. True: the samples are one period of a steady stride.
    advance_xy
        Only with ``periodic``: progression of the CoP (and CoG) per period [m], ``[2]``; default (0, 0).
    g
        Gravity [m/s²].

    Raises
    ------
    ValueError
        Non-uniform or too short time, mismatched shapes, non-finite values, height ≤ 0, z̈_COM ≤ -g.
    """
    t, dt = _check_time(t)
    n = t.size
    p = _check_xy(cop_xy, n, "cop_xy")
    d = _check_advance(advance_xy, periodic)
    g = _check_g(g)
    z, zdd_ = _heights(t, height, zdd, periodic, g)

    c = z / ((g + zdd_) * dt * dt)  # c_i = z_i / ((g + z̈_i) Δt²)
    ab = np.empty((3, n))
    ab[1] = 1.0 + 2.0 * c
    ab[0, 1:] = -c[:-1]   # A[i, i+1] = -c_i
    ab[2, :-1] = -c[1:]   # A[i+1, i] = -c_{i+1}
    if not periodic:
        ab[0, 1] = -2.0 * c[0]         # x_{-1} = x_1
        ab[2, n - 2] = -2.0 * c[-1]    # x_N = x_{N-2}
        x = solve_banded((1, 1), ab, p, check_finite=False)
    else:
        rhs = p.copy()
        rhs[0] -= c[0] * d             # x_{-1} = x_{N-1} - d
        rhs[-1] += c[-1] * d           # x_N = x_0 + d
        x = _solve_cyclic(ab, -c[-1], -c[0], rhs)
    return _trajectory(t, dt, x, z, zdd_, periodic, d, g)


def zmp_of(
    t,
    cog_xy,
    height: "SineHeight | float | np.ndarray",
    zdd=None,
    *,
    periodic: bool = False,
    advance_xy=None,
    g: float = G,
) -> np.ndarray:
    """ZMP [m] ``[N, 2]`` of a CoG trajectory by eq. 6.2 with the discrete model's finite differences.

    ẍ_COM is the central second difference inside the trajectory; with ``periodic`` it wraps around (the sample
    after the last is the first plus ``advance_xy`` [m]); otherwise the two end samples use the second-order
    one-sided difference (2 x_0 - 5 x_1 + 4 x_2 - x_3) / Δt². ``t`` [s] ``[N]`` uniform, ``cog_xy`` [m]
    ``[N, 2]``, ``height`` and ``zdd`` as in :func:`cog_from_cop`, ``g`` [m/s²].
    """
    t, dt = _check_time(t)
    x = _check_xy(cog_xy, t.size, "cog_xy")
    d = _check_advance(advance_xy, periodic)
    g = _check_g(g)
    z, zdd_ = _heights(t, height, zdd, periodic, g)
    _, acc = _differences(x, dt, periodic, d)
    return x - (z / (g + zdd_))[:, None] * acc


# ------------------------------------------------------------------------------------------------- internals
def _solve_cyclic(ab: np.ndarray, alpha: float, beta: float, rhs: np.ndarray) -> np.ndarray:
    """Solve the cyclic tridiagonal system (``ab`` banded as for solve_banded, plus corners A[N-1, 0] = alpha,
    A[0, N-1] = beta) by Sherman-Morrison: A = T + u vᵀ, u = (γ, 0, …, 0, alpha), v = (1, 0, …, 0, beta / γ)."""
    n = ab.shape[1]
    gamma = -ab[1, 0]
    tb = ab.copy()
    tb[1, 0] -= gamma
    tb[1, -1] -= alpha * beta / gamma
    u = np.zeros(n)
    u[0], u[-1] = gamma, alpha
    sol = solve_banded((1, 1), tb, np.column_stack([rhs, u]), overwrite_ab=True, check_finite=False)
    y, q = sol[:, :-1], sol[:, -1]
    vy = y[0] + (beta / gamma) * y[-1]
    vq = q[0] + (beta / gamma) * q[-1]
    return y - np.outer(q, vy / (1.0 + vq))


def _differences(x: np.ndarray, dt: float, periodic: bool, d) -> tuple[np.ndarray, np.ndarray]:
    """First and second finite differences [per s, per s²] of samples ``x`` ``[N]`` or ``[N, k]`` (see zmp_of)."""
    vel = np.empty_like(x)
    acc = np.empty_like(x)
    vel[1:-1] = (x[2:] - x[:-2]) / (2 * dt)
    acc[1:-1] = (x[:-2] - 2 * x[1:-1] + x[2:]) / (dt * dt)
    if periodic:
        before, after = x[-1] - d, x[0] + d
        vel[0] = (x[1] - before) / (2 * dt)
        vel[-1] = (after - x[-2]) / (2 * dt)
        acc[0] = (before - 2 * x[0] + x[1]) / (dt * dt)
        acc[-1] = (x[-2] - 2 * x[-1] + after) / (dt * dt)
    else:
        vel[0] = (-3 * x[0] + 4 * x[1] - x[2]) / (2 * dt)
        vel[-1] = (3 * x[-1] - 4 * x[-2] + x[-3]) / (2 * dt)
        acc[0] = (2 * x[0] - 5 * x[1] + 4 * x[2] - x[3]) / (dt * dt)
        acc[-1] = (2 * x[-1] - 5 * x[-2] + 4 * x[-3] - x[-4]) / (dt * dt)
    return vel, acc


def _trajectory(t, dt, x, z, zdd, periodic, d, g) -> CoGTrajectory:
    vel, acc = _differences(x, dt, periodic, d)
    zmp = x - (z / (g + zdd))[:, None] * acc
    return CoGTrajectory(t=t, pos=x, vel=vel, acc=acc, height=z, zmp=zmp, periodic=periodic)


def _check_time(t) -> tuple[np.ndarray, float]:
    t = np.asarray(t, dtype=float)
    if t.ndim != 1:
        raise ValueError(f"t must be a 1-D array of times [s], got shape {t.shape}")
    if t.size < 4:
        raise ValueError(f"need at least 4 samples, got {t.size}")
    if not np.all(np.isfinite(t)):
        raise ValueError("t must be finite")
    dt = (t[-1] - t[0]) / (t.size - 1)
    if not dt > 0:
        raise ValueError("t must be increasing")
    jitter = float(np.max(np.abs(np.diff(t) - dt)))
    if jitter > _DT_RTOL * dt:
        raise ValueError(f"time step must be uniform: steps deviate from Δt = {dt:.6g} s by up to {jitter:.3g} s")
    return t, float(dt)


def _check_xy(a, n: int, name: str) -> np.ndarray:
    a = np.asarray(a, dtype=float)
    if a.shape != (n, 2):
        raise ValueError(f"{name} must have shape ({n}, 2) to match t, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite")
    return a


def _check_advance(advance_xy, periodic: bool) -> np.ndarray:
    if advance_xy is None:
        return np.zeros(2)
    if not periodic:
        raise ValueError("advance_xy applies only to a periodic plan (periodic=True)")
    d = np.asarray(advance_xy, dtype=float)
    if d.shape != (2,) or not np.all(np.isfinite(d)):
        raise ValueError(f"advance_xy must be two finite numbers [m], got {advance_xy!r}")
    return d


def _check_g(g) -> float:
    g = float(g)
    if not (np.isfinite(g) and g > 0):
        raise ValueError(f"g must be a positive acceleration [m/s²], got {g!r}")
    return g


def _heights(t, height, zdd, periodic: bool, g: float) -> tuple[np.ndarray, np.ndarray]:
    """Per-sample z_COM [m] and z̈_COM [m/s²], validated (z > 0, z̈ > -g)."""
    n = t.size
    if isinstance(height, SineHeight) or np.ndim(height) == 0:
        if zdd is not None:
            raise ValueError("zdd is taken only with per-sample heights; a SineHeight or a constant gives its own")
        h = height if isinstance(height, SineHeight) else SineHeight.constant(_scalar_height(height))
        z, zdd_ = h.z(t), h.zdd(t)
    else:
        z = np.asarray(height, dtype=float)
        if z.shape != (n,):
            raise ValueError(f"height must be a SineHeight, a number or shape ({n},) to match t, got {z.shape}")
        if zdd is None:
            zdd_ = _differences(z, (t[-1] - t[0]) / (n - 1), periodic, 0.0)[1]
        else:
            zdd_ = np.asarray(zdd, dtype=float)
            if zdd_.shape != (n,):
                raise ValueError(f"zdd must have shape ({n},) to match t, got {zdd_.shape}")
    if not (np.all(np.isfinite(z)) and np.all(np.isfinite(zdd_))):
        raise ValueError("height and its acceleration must be finite")
    if np.any(z <= 0):
        i = int(np.argmin(z))
        raise DataError(None, f"CoG height must be above the floor: z = {z[i]:.4g} m at t = {t[i]:.4g} s")
    if np.any(zdd_ <= -g):
        i = int(np.argmin(zdd_))
        raise DataError(None, 
            f"vertical CoG acceleration z̈ = {zdd_[i]:.4g} m/s² <= -g at t = {t[i]:.4g} s: the feet would leave "
            "the floor and eq. 6.2 has no CoP"
        )
    return z, zdd_


def _scalar_height(h) -> float:
    try:
        h = float(h)
    except (TypeError, ValueError):
        raise ValueError(f"height must be a SineHeight, a number or a per-sample array, got {h!r}") from None
    if not np.isfinite(h) or h <= 0:
        raise ValueError(f"CoG height must be a positive finite number of metres, got {h!r}")
    return h
