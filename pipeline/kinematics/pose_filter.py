"""Constraint-based pose filter (thesis ch. 4.4.1, eqs. 4.11-4.12), solved with CasADi and IPOPT.

Given measured points ``X̂`` (joint centres and foot points) per frame, find the closest configuration ``X``
such that every segment keeps its reference length:

    min_X  Σ_t Σ_i w_ti ‖x_ti − x̂_ti‖²          (eq. 4.11, Euclidean norm)
    s.t.   ‖x_ti − x_tj‖² = d_ij²  for every segment (i, j) and frame t   (eq. 4.12)

All frames form one sparse problem: one frame's objective and constraints are a CasADi function mapped over
the frames, so IPOPT sees the block-diagonal structure. A missing point (NaN) drops its term from the
objective; a tiny pull toward the interpolated position keeps it determined. Reference lengths come from a
static calibration when given, else the median over the trial (robust to gaps and outliers).
"""
from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

log = logging.getLogger(__name__)

POINTS = ("LHJC", "RHJC", "LKJC", "RKJC", "LAJC", "RAJC", "LHEE", "RHEE", "LTOE", "RTOE")
SEGMENTS = (("LHJC", "RHJC"),                                   # pelvis (between the hip joint centres)
            ("LHJC", "LKJC"), ("RHJC", "RKJC"),                 # thighs
            ("LKJC", "LAJC"), ("RKJC", "RAJC"),                 # shanks
            ("LAJC", "LHEE"), ("LAJC", "LTOE"), ("LHEE", "LTOE"),  # left foot (rigid triangle)
            ("RAJC", "RHEE"), ("RAJC", "RTOE"), ("RHEE", "RTOE"))
MISSING_WEIGHT = 1e-6  # pull of a missing point toward its interpolated position


@dataclass
class FilterResult:
    """Filtered points ``[T, P, 3]`` [m] in ``points`` order, the per-point correction norm ``[T, P]`` [m],
    the reference lengths [m] per segment and IPOPT's return status."""

    points: tuple[str, ...]
    filtered: np.ndarray
    correction: np.ndarray
    lengths: dict[tuple[str, str], float]
    status: str
    iterations: int

    def length_error(self) -> np.ndarray:
        """``[T, S]`` |segment length − reference| [m]."""
        idx = {p: k for k, p in enumerate(self.points)}
        return np.stack([np.abs(np.linalg.norm(self.filtered[:, idx[a]] - self.filtered[:, idx[b]], axis=1) - d)
                         for (a, b), d in self.lengths.items()], axis=1)


def reference_lengths(measured: np.ndarray, points=POINTS, segments=SEGMENTS) -> dict[tuple[str, str], float]:
    """Median length [m] of each segment over the frames where both its points are seen."""
    idx = {p: k for k, p in enumerate(points)}
    out = {}
    for a, b in segments:
        d = np.linalg.norm(measured[:, idx[a]] - measured[:, idx[b]], axis=1)
        d = d[np.isfinite(d)]
        if d.size == 0:
            raise ValueError(f"segment {a}-{b} is never seen: no reference length")
        out[(a, b)] = float(np.median(d))
    return out


def _interpolate(x: np.ndarray) -> np.ndarray:
    """Fill NaN samples of each [T] column by linear interpolation (ends held)."""
    out = x.copy()
    T = len(x)
    for k in range(x.shape[1]):
        for c in range(3):
            v = x[:, k, c]
            ok = np.isfinite(v)
            if ok.any() and not ok.all():
                out[:, k, c] = np.interp(np.arange(T), np.flatnonzero(ok), v[ok])
    return out


def filter_poses(measured: np.ndarray, lengths: dict[tuple[str, str], float] | None = None, *,
                 points=POINTS, segments=SEGMENTS, tol: float = 1e-12) -> FilterResult:
    """Solve eqs. 4.11-4.12 for all frames of ``measured`` [T, P, 3] [m] (NaN = missing)."""
    import casadi as ca

    measured = np.asarray(measured, float)
    T, P, _ = measured.shape
    if P != len(points):
        raise ValueError(f"measured has {P} points, expected {len(points)} ({', '.join(points)})")
    lengths = lengths or reference_lengths(measured, points, segments)
    idx = {p: k for k, p in enumerate(points)}
    guess = _interpolate(measured)
    if not np.isfinite(guess).all():
        raise ValueError("a point is missing on every frame")
    weight = np.where(np.isfinite(measured).all(axis=2), 1.0, MISSING_WEIGHT)

    x = ca.SX.sym("x", 3 * P)
    xh = ca.SX.sym("xh", 3 * P)
    w = ca.SX.sym("w", P)
    obj = 0
    for k in range(P):
        e = x[3 * k:3 * k + 3] - xh[3 * k:3 * k + 3]
        obj += w[k] * ca.dot(e, e)
    g = []
    for a, b in segments:
        d = x[3 * idx[a]:3 * idx[a] + 3] - x[3 * idx[b]:3 * idx[b] + 3]
        g.append(ca.dot(d, d) - lengths[(a, b)] ** 2)
    frame = ca.Function("frame", [x, xh, w], [obj, ca.vertcat(*g)])
    X, XH, W = ca.MX.sym("X", 3 * P, T), ca.MX.sym("XH", 3 * P, T), ca.MX.sym("W", P, T)
    objs, gs = frame.map(T)(X, XH, W)
    nlp = {"x": ca.vec(X), "f": ca.sum2(objs), "g": ca.vec(gs), "p": ca.vertcat(ca.vec(XH), ca.vec(W))}
    solver = ca.nlpsol("pose_filter", "ipopt", nlp, {
        "ipopt": {"print_level": 0, "sb": "yes", "tol": tol, "constr_viol_tol": tol, "max_iter": 200,
                  "hessian_constant": "no", "mu_strategy": "adaptive"},
        "print_time": False})
    xh_val = guess.reshape(T, 3 * P).T  # [3P, T], column = frame
    sol = solver(x0=ca.DM(xh_val).reshape((-1, 1)), p=np.concatenate([xh_val.T.ravel(), weight.ravel()]),
                 lbg=0, ubg=0)
    stats = solver.stats()
    filtered = np.asarray(sol["x"]).reshape(T, P, 3)
    correction = np.linalg.norm(filtered - measured, axis=2)
    log.info("pose filter: %d frames, %d points, IPOPT %s in %d iterations", T, P, stats["return_status"],
             stats["iter_count"])
    return FilterResult(tuple(points), filtered, correction, dict(lengths), str(stats["return_status"]),
                        int(stats["iter_count"]))
