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

import functools
import logging
from dataclasses import dataclass

import numpy as np

from pipeline.errors import DataError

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
            raise DataError(None, f"pose filter: segment {a}-{b} is never seen, so it has no reference length")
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


BATCH = 128  # frames per NLP: one solver per (batch, segments) is built once and reused for every batch


@functools.lru_cache(maxsize=8)
def _solver(n_frames: int, points: tuple[str, ...], segments: tuple[tuple[str, str], ...], tol: float):
    """An IPOPT solver of eqs. 4.11-4.12 for ``n_frames`` frames; lengths² and measurements are parameters."""
    import casadi as ca

    P, S = len(points), len(segments)
    idx = {p: k for k, p in enumerate(points)}
    x = ca.SX.sym("x", 3 * P)
    xh = ca.SX.sym("xh", 3 * P)
    w = ca.SX.sym("w", P)
    d2 = ca.SX.sym("d2", S)
    obj = 0
    for k in range(P):
        e = x[3 * k:3 * k + 3] - xh[3 * k:3 * k + 3]
        obj += w[k] * ca.dot(e, e)
    g = []
    for s, (a, b) in enumerate(segments):
        d = x[3 * idx[a]:3 * idx[a] + 3] - x[3 * idx[b]:3 * idx[b] + 3]
        g.append(ca.dot(d, d) - d2[s])
    frame = ca.Function("frame", [x, xh, w, d2], [obj, ca.vertcat(*g)])
    X, XH, W = ca.MX.sym("X", 3 * P, n_frames), ca.MX.sym("XH", 3 * P, n_frames), ca.MX.sym("W", P, n_frames)
    D2 = ca.MX.sym("D2", S)
    objs, gs = frame.map(n_frames)(X, XH, W, ca.repmat(D2, 1, n_frames))
    nlp = {"x": ca.vec(X), "f": ca.sum2(objs), "g": ca.vec(gs), "p": ca.vertcat(ca.vec(XH), ca.vec(W), D2)}
    return ca.nlpsol("pose_filter", "ipopt", nlp, {
        "ipopt": {"print_level": 0, "sb": "yes", "tol": tol, "constr_viol_tol": tol, "max_iter": 200,
                  "mu_strategy": "adaptive"}, "print_time": False})


def filter_poses(measured: np.ndarray, lengths: dict[tuple[str, str], float] | None = None, *,
                 points=POINTS, segments=SEGMENTS, tol: float = 1e-10, batch: int = BATCH) -> FilterResult:
    """Solve eqs. 4.11-4.12 for all frames of ``measured`` [T, P, 3] [m] (NaN = missing).

    Frames are independent given the reference lengths, so they are solved in batches of ``batch`` frames,
    each one sparse NLP; the last batch is padded with repeats of its last frame.
    """
    measured = np.asarray(measured, float)
    T, P, _ = measured.shape
    if P != len(points):
        raise ValueError(f"measured has {P} points, expected {len(points)} ({', '.join(points)})")
    lengths = lengths or reference_lengths(measured, points, segments)
    guess = _interpolate(measured)
    if not np.isfinite(guess).all():
        raise DataError(None, "pose filter: a joint centre is missing on every frame")
    weight = np.where(np.isfinite(measured).all(axis=2), 1.0, MISSING_WEIGHT)
    d2 = np.array([lengths[s] ** 2 for s in segments])
    n = min(batch, T)
    solver = _solver(n, tuple(points), tuple(tuple(s) for s in segments), tol)
    filtered = np.empty_like(guess)
    statuses, iters = [], 0
    for a in range(0, T, n):
        b = min(a + n, T)
        idx = np.r_[np.arange(a, b), np.full(n - (b - a), b - 1)]
        xh = guess[idx].reshape(n, 3 * P).T  # [3P, n], column = frame
        sol = solver(x0=xh.T.ravel(), p=np.concatenate([xh.T.ravel(), weight[idx].ravel(), d2]), lbg=0, ubg=0)
        filtered[a:b] = np.asarray(sol["x"]).reshape(n, P, 3)[: b - a]
        st = solver.stats()
        statuses.append(str(st["return_status"]))
        iters += int(st["iter_count"])
    status = "Solve_Succeeded" if all(s == "Solve_Succeeded" for s in statuses) else \
        next(s for s in statuses if s != "Solve_Succeeded")
    correction = np.linalg.norm(filtered - measured, axis=2)
    log.info("pose filter: %d frames, %d points, %d batches, IPOPT %s, %d iterations", T, P, len(statuses), status,
             iters)
    return FilterResult(tuple(points), filtered, correction, dict(lengths), status, iters)
