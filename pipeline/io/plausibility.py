"""Checks of a freshly read trial against the human body and the lab: units that lie, samples that cannot be.

A file's declared length unit (C3D ``POINT:UNITS``, a Nexus CSV units row) is trusted only as far as the data
agree with it. :func:`check_length_unit` compares the *marker spread* — the median, over frames, of the median
distance of the markers from their frame's median point [m] — with the subject's stature. Over 15 real
captures from 8 labs (lower-body and full-body marker sets, 1.5-1.9 m subjects) the spread is 0.13-0.35 of the
stature, so a unit off by a factor of 10, 100, 1000 or 25.4 lands far outside :data:`SPREAD_RANGE`. When
exactly one known length unit (mm, cm, m, inch) brings the spread into the range, the data are in that unit:
they are rescaled, and a warning says so. Otherwise the file is refused, saying why.

:func:`remove_impossible_samples` turns into gaps the marker samples no body and no lab can produce: farther
than :data:`LAB_RADIUS_M` from the trial's median point, or reached and left faster than
:data:`MAX_MARKER_SPEED_M_S` (a single-sample spike, e.g. a flipped bit in a float).
"""
from __future__ import annotations

import logging
import math
import warnings
from contextlib import contextmanager

import numpy as np

from pipeline.errors import UnitError
from pipeline.io.units import LENGTH
from pipeline.trial import Trial

log = logging.getLogger(__name__)

SPREAD_RANGE = (0.07, 0.6)     # marker spread / stature of a human marker set (measured 0.13-0.35); the
                               # closest two units (cm, inch: ×2.54) cannot both fall inside
MIN_MARKERS = 3                # markers a frame needs for its spread to mean anything
LAB_RADIUS_M = 50.0            # no gait lab's walkway reaches farther from its middle [m]
MAX_MARKER_SPEED_M_S = 30.0    # faster than any body segment moves, walking or sprinting [m/s]


def marker_spread_m(markers: np.ndarray, max_frames: int = 400) -> float | None:
    """The marker spread [m] of ``markers`` ``[T, M, 3]`` (any frame, metres): the median over frames (at most
    ``max_frames`` evenly spaced) of the median distance of the frame's markers from their median point.
    ``None`` when no frame has :data:`MIN_MARKERS` markers."""
    if markers.size == 0:
        return None
    m = markers[:: max(1, markers.shape[0] // max_frames)]
    seen = np.isfinite(m).all(axis=2)
    ok = seen.sum(axis=1) >= MIN_MARKERS
    if not ok.any():
        return None
    m = np.where(seen[..., None], m, np.nan)[ok]
    with np.errstate(invalid="ignore"), _quiet():
        centre = np.nanmedian(m, axis=1, keepdims=True)
        d = np.linalg.norm(m - centre, axis=2)
        spread = float(np.nanmedian(np.nanmedian(d, axis=1)))
    return spread if math.isfinite(spread) else None


def check_length_unit(markers: np.ndarray, height_m: float, declared: str, path) -> float:
    """The factor by which markers read in the ``declared`` unit must still be multiplied: 1.0 when they agree
    with a body of stature ``height_m`` [m]; else the one change to another known length unit (mm, cm, m, inch:
    factors 10, 100, 1000, 25.4, …) that makes them a body.

    Raises
    ------
    UnitError
        No known unit, or more than one, makes the spread a body's.
    """
    spread = marker_spread_m(markers)
    if spread is None or not height_m > 0:
        return 1.0
    ratio = spread / height_m
    lo, hi = SPREAD_RANGE
    if lo <= ratio <= hi:
        return 1.0
    f = _declared_si(declared)
    fits = sorted({u: k for u, k in ((u, g / f) for u, g in _UNITS.items()) if lo <= ratio * k <= hi}.items(),
                  key=lambda uk: uk[1])
    said = (f"read in its declared unit {declared!r}, the markers spread {spread:.3g} m around their middle, "
            f"{ratio:.3g} × the subject's stature {height_m:g} m (a human marker set gives {lo:g}-{hi:g})")
    if not fits:
        raise UnitError(path, f"{said}: no length unit makes this a body")
    if len(fits) > 1:
        raise UnitError(path, f"{said}: it would be a body in {' or '.join(u for u, _ in fits)}; give the unit "
                              f"in the file")
    return fits[0][1]


_UNITS = {"mm": 1e-3, "cm": 1e-2, "m": 1.0, "inches": 0.0254}


def unit_warning(declared: str, k: float, height_m: float) -> str:
    """The line that reports a rescale by ``k`` of data declared in ``declared``."""
    si = _declared_si(declared) * k
    named = next((u for u, g in _UNITS.items() if math.isclose(si, g, rel_tol=1e-9)), f"units of {si:g} m")
    return (f"the length unit says {declared!r}, but the markers would then be a body {1 / k:.3g}× the size of "
            f"a {height_m:g} m subject; they are in {named}: rescaled ×{k:.6g}")


def _declared_si(declared: str) -> float:
    return LENGTH.get(declared.strip().lower(), 1.0)


def remove_impossible_samples(trial: Trial) -> Trial:
    """A copy of ``trial`` whose impossible marker samples are gaps (NaN), before any filling or filtering.

    Impossible: farther than :data:`LAB_RADIUS_M` [m] from the median of every marker sample, or a single
    sample reached from and left to its neighbours faster than :data:`MAX_MARKER_SPEED_M_S` [m/s]. Removed
    samples are counted in ``trial.log``, ``meta["impossible_samples"]`` and a warning on the console.
    """
    x = trial.markers
    finite = np.isfinite(x).all(axis=2)
    if not finite.any():
        return trial
    with _quiet():
        centre = np.nanmedian(np.where(finite[..., None], x, np.nan).reshape(-1, 3), axis=0)
    with np.errstate(invalid="ignore", over="ignore"):
        far = finite & ~(np.linalg.norm(x - centre, axis=2) <= LAB_RADIUS_M)
        y = np.where((finite & ~far)[..., None], x, np.nan)
        step = np.linalg.norm(np.diff(y, axis=0), axis=2) * trial.point_rate   # [T-1, M]
    fast_in = np.zeros_like(finite)
    fast_out = np.zeros_like(finite)
    fast_in[1:] = step > MAX_MARKER_SPEED_M_S
    fast_out[:-1] = step > MAX_MARKER_SPEED_M_S
    spike = fast_in & fast_out
    bad = far | spike
    n = int(bad.sum())
    if not n:
        return trial
    out = trial.copy()
    out.markers[bad] = np.nan
    names = [trial.marker_names[j] for j in np.flatnonzero(bad.any(axis=0))]
    shown = ", ".join(names[:6]) + (f" and {len(names) - 6} more" if len(names) > 6 else "")
    line = (f"{n} impossible marker samples made gaps ({int(far.sum())} farther than {LAB_RADIUS_M:g} m from the "
            f"lab's middle, {int(spike.sum())} single-sample jumps faster than {MAX_MARKER_SPEED_M_S:g} m/s): "
            f"{shown}")
    out.note(line)
    out.meta["impossible_samples"] = {"far": int(far.sum()), "spikes": int(spike.sum()), "markers": names}
    log.warning("warning: %s: %s", trial.source or "trial", line)
    return out


@contextmanager
def _quiet():
    """Silence numpy's all-NaN slice warnings (an all-gap marker is a gap, not news)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        yield
