"""The common ground of the gait-event detectors: the :class:`Detection` they return, the
:class:`Detected` result a registered detector gives (its detections and what it used), capture time ↔ frame,
and the signal helpers (derivative with gaps, crossings, sub-sample extrema).

Time and frame: ``Detection.time_s`` is capture time [s], the base of C3D ``EVENT:TIMES`` (marker sample ``i``
is at ``trial.start_time_s + i / trial.point_rate``); ``Detection.frame`` the 0-based index of the nearest
marker sample (see :mod:`pipeline.gait.events`).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.signal import find_peaks

from pipeline.errors import InputError
from pipeline.runs import runs as _runs
from pipeline.trial import Trial

DEFAULT_THRESHOLD_N = 20.0


@dataclass(frozen=True, order=True)
class Detection:
    """One detected gait event.

    Attributes
    ----------
    time_s
        Capture time [s] (same base as C3D ``EVENT:TIMES``), interpolated between samples.
    side, kind
        ``"left"``/``"right"``; ``"foot_strike"``/``"foot_off"``.
    frame
        0-based index of the nearest marker sample in the trial arrays.
    source
        The detector that found it (``"plates"``, ``"zeni"``, ``"velocity"``).
    """

    time_s: float
    side: str
    kind: str
    frame: int
    source: str

    def as_dict(self) -> dict:
        return {"side": self.side, "kind": self.kind, "time_s": round(float(self.time_s), 6),
                "frame": int(self.frame), "source": self.source}


def frame_of(trial: Trial, time_s: float) -> int:
    """0-based index of the marker sample nearest to capture time ``time_s`` [s], clipped to the trial."""
    i = int(np.floor((time_s - trial.start_time_s) * trial.point_rate + 0.5))
    return int(min(max(i, 0), max(trial.n_frames - 1, 0)))


def _detection(trial: Trial, time_s: float, side: str, kind: str, source: str) -> Detection:
    return Detection(float(time_s), side, kind, frame_of(trial, time_s), source)


def _require_progression(trial: Trial) -> None:
    if trial.frame != "progression":
        raise InputError(trial.source or None, "the trial is not in the progression frame (x forward, z up); "
                                               "run it through stages.ingest first")



@dataclass
class Detected:
    """What a registered detector (:data:`pipeline.gait.events.registry.DETECTORS`) found and what it used.

    Attributes
    ----------
    detections
        The events, sorted by time.
    settings
        The settings the ``events/1`` document records (``{"threshold_n": ...}`` for the detectors that read the
        plates, else empty).
    kinematic
        ``{"profile", "detector", "settings"}`` of the marker-only choice (:func:`~.kinematic.gait_profile`,
        :func:`~.kinematic.kinematic_settings`), None for a detector that does not make it.
    contacts
        Every plate contact (:func:`~.plates.plate_contacts`, all statuses) the detector judged, None when it
        read no plate (or the trial has none).
    """

    detections: list[Detection]
    settings: dict = field(default_factory=dict)
    kinematic: dict | None = None
    contacts: list | None = None


# -- signal helpers -------------------------------------------------------------------------------------------

def _nan_gradient(x: np.ndarray, rate: float) -> np.ndarray:
    """Time derivative along axis 0 [unit/s]; NaN next to any gap."""
    if len(x) < 2:
        return np.full_like(x, np.nan, dtype=float)
    return np.gradient(x, 1.0 / rate, axis=0)


def _crossing(y: np.ndarray, i: int, level: float) -> float:
    """Fractional index in [i-1, i] where ``y`` passes ``level`` between samples i-1 and i (linear)."""
    a, b = y[i - 1], y[i]
    if not (np.isfinite(a) and np.isfinite(b)) or a == b:
        return float(i)
    return float(i - 1 + np.clip((level - a) / (b - a), 0.0, 1.0))


def _parabolic(y: np.ndarray, i: int) -> float:
    """Sub-sample position of the extremum of ``y`` at sample ``i`` (parabola through i-1, i, i+1)."""
    if 0 < i < len(y) - 1:
        a, b, c = y[i - 1], y[i], y[i + 1]
        den = a - 2 * b + c
        if np.isfinite(den) and den != 0:
            return float(i + np.clip(0.5 * (a - c) / den, -0.5, 0.5))
    return float(i)


def _extrema(y: np.ndarray, rate: float, maxima: bool, rel_prominence: float = 0.3,
             min_distance_s: float = 0.25) -> list[float]:
    """Fractional sample indices of the prominent interior maxima (or minima) of ``y``.

    Each finite stretch of ``y`` is searched on its own; an extremum needs a prominence of ``rel_prominence``
    times the signal's 5-95 % range and ``min_distance_s`` [s] from the next; extrema at the ends of a stretch
    (where the true one may lie outside) are not reported.
    """
    s = y if maxima else -y
    finite = np.isfinite(s)
    if finite.sum() < 5:
        return []
    lo, hi = np.percentile(s[finite], [5, 95])
    out = []
    starts, ends = _runs(finite)
    for a, b in zip(starts, ends):
        seg = s[a:b]
        if len(seg) < 5:
            continue
        peaks, _ = find_peaks(seg, prominence=rel_prominence * (hi - lo), distance=max(1, int(min_distance_s * rate)))
        out += [a + _parabolic(seg, int(p)) for p in peaks if 0 < p < len(seg) - 1]
    return out


def _round(x: float | None, nd: int = 6) -> float | None:
    return None if x is None else round(float(x), nd)

