"""Learning the DMP weights from a demonstration (thesis ch. 4.2.2, eqs. 4.6-4.10).

All functions work on P samples of D DoFs at once: ``psi`` is (P, N) (basis activations), ``zeta`` and
``f_target`` are (P, D); weights come back as (N, D). One basis set serves all DoFs of one canonical system
(ch. 4.2.3), each DoF gets its own weights.
"""
from __future__ import annotations

import numpy as np


def derivatives(t, y, periodic: bool = False):
    """Velocity and acceleration of a uniformly sampled demonstration by central differences.

    Parameters
    ----------
    t : (P,) array
        Sample times [s], uniform.
    y : (P, D) array
        Positions (any unit u).
    periodic : bool
        The P samples are whole periods (the sample after the last is the first): wrap-around differences.

    Returns
    -------
    yd, ydd : (P, D) arrays
        [u/s], [u/s^2].
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    dt = (t[-1] - t[0]) / (t.size - 1)
    if not np.allclose(np.diff(t), dt, rtol=1e-6, atol=1e-12):
        raise ValueError("t must be uniformly sampled")
    if periodic:
        yp, ym = np.roll(y, -1, axis=0), np.roll(y, 1, axis=0)
        return (yp - ym) / (2 * dt), (yp - 2 * y + ym) / (dt * dt)
    yd = np.gradient(y, dt, axis=0, edge_order=2)
    return yd, np.gradient(yd, dt, axis=0, edge_order=2)


def f_target(y, yd, ydd, g, tau: float, alpha_z: float, beta_z: float) -> np.ndarray:
    """Target forcing term, eq. 4.6: ``tau^2 ydd - alpha_z [beta_z (g - y) - tau yd]``.

    (The thesis prints ``tau^2 ydot``; rearranging eq. 4.1 with z = tau yd, zdot = tau ydd gives ``ydd``.)
    """
    return tau * tau * ydd - alpha_z * (beta_z * (g - y) - tau * yd)


def lwr_batch(psi, zeta, f_t) -> np.ndarray:
    """Batch locally weighted regression, eqs. 4.7-4.9: ``w_i = z^T Y_i f / z^T Y_i z`` per basis and DoF.

    Parameters
    ----------
    psi : (P, N) array
        Basis activations psi_i(k) (the diagonal of Upsilon_i, eq. 4.9).
    zeta : (P, D) array
        Regressor zeta(k): x(k) (g - y0) (discrete) or r (rhythmic).
    f_t : (P, D) array
        Target forcing term (eq. 4.6).

    Returns
    -------
    (N, D) array
        Weights; 0 where a basis sees no data (``z^T Y_i z = 0``).
    """
    psi = np.asarray(psi, dtype=float)
    zeta = np.asarray(zeta, dtype=float)
    num = psi.T @ (zeta * f_t)
    den = psi.T @ (zeta * zeta)
    out = np.zeros_like(num)
    np.divide(num, den, out=out, where=den > 0)
    return out


def lwr_rls(psi, zeta, f_t, lam: float = 1.0, p0: float = np.inf, w0=None):
    """Incremental LWR: recursive least squares with forgetting factor ``lam``, eq. 4.10, sample by sample.

    The covariance update of eq. 4.10, ``P <- (P - P^2 zeta^2 / (lam/psi + P zeta^2)) / lam``, is evaluated in the
    algebraically identical form ``P <- P / (lam + psi P zeta^2)`` (no cancellation, no division by psi = 0).
    ``p0 = inf`` (no prior) makes the result equal to :func:`lwr_batch` for ``lam = 1``; a finite ``p0`` is a
    ridge prior of weight 1/p0 on ``w0``.

    Parameters
    ----------
    psi, zeta, f_t : see :func:`lwr_batch`.
    lam : float
        Forgetting factor in (0, 1]; older samples weigh lam^(age).
    p0 : float
        Initial P_i.
    w0 : (N, D) array, optional
        Initial weights (default 0).

    Returns
    -------
    w : (N, D) array
    p : (N, D) array
        Final P_i (per DoF, since zeta differs per DoF).
    """
    psi = np.asarray(psi, dtype=float)
    zeta = np.asarray(zeta, dtype=float)
    f_t = np.asarray(f_t, dtype=float)
    if not 0 < lam <= 1:
        raise ValueError("lam must be in (0, 1]")
    n, d = psi.shape[1], zeta.shape[1]
    w = np.zeros((n, d)) if w0 is None else np.array(w0, dtype=float)
    p = np.full((n, d), float(p0))
    for k in range(psi.shape[0]):
        ps = psi[k][:, None]                   # (N, 1)
        zk = zeta[k]                           # (D,)
        a = ps * (zk * zk)                     # psi zeta^2, (N, D)
        seen = a > 0
        first = np.isinf(p) & seen             # P = inf: the first informative sample sets w = f / zeta
        with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
            p_new = np.where(first, 1.0 / np.where(seen, a, 1.0), p / (lam + p * a))
            gain = np.where(first, 1.0 / np.where(zk != 0, zk, 1.0), ps * zk * p / (lam + p * a))  # psi P^{k+1} zeta
        e = f_t[k] - w * zk                    # e^k = f_target^k - w_i^k zeta
        w = w + np.where(seen, gain * e, 0.0)
        p = np.where(seen, p_new, p / lam)     # no data for this basis: only the forgetting acts
    return w, p
