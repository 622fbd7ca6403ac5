"""Zero-lag Butterworth low-pass filtering of signals with gaps (NaN runs), shared by the gait preprocessing
(markers 6 Hz, plates 25 Hz, Winter-corrected, DESIGN §4) and the PyBullet check (the measured CoP).

A Butterworth of order ``order // 2`` is designed (``scipy.signal.butter(..., output="sos")``) and run forward
and backward (``scipy.signal.sosfiltfilt``) over each contiguous finite run; with ``correct`` the design cut-off
is raised (Winter's correction) so that the two-pass response is -3 dB at the requested cut-off.
"""
from __future__ import annotations

import numpy as np
from scipy.signal import butter, sosfiltfilt

from pipeline.errors import DataError
from pipeline.runs import runs


def butterworth(cutoff_hz: float, rate_hz: float, order: int, what: str, correct: bool = True):
    """SOS of the single-pass Butterworth (order // 2) and the padding ``sosfiltfilt`` needs."""
    if not cutoff_hz > 0:
        raise DataError(None, f"{what} low-pass cut-off must be > 0 Hz, got {cutoff_hz}")
    nyquist = rate_hz / 2.0
    if cutoff_hz >= nyquist:
        raise DataError(None, f"{what} low-pass cut-off {cutoff_hz:g} Hz is at or above the Nyquist frequency "
                         f"{nyquist:g} Hz of its {rate_hz:g} Hz sampling rate; choose a cut-off below {nyquist:g} Hz")
    # Winter's correction for the two passes: the design cut-off is raised so that the zero-lag response is
    # -3 dB at the requested cut-off (Winter, Biomechanics and Motor Control of Human Movement, 4th ed., §3.4.4)
    n = order // 2
    design = cutoff_hz / (np.sqrt(2.0) - 1.0) ** (1.0 / (2 * n)) if correct else cutoff_hz
    if design >= nyquist:
        design = 0.999 * nyquist
    sos = butter(n, design, btype="low", fs=rate_hz, output="sos")
    ntaps = 2 * len(sos) + 1 - min(int((sos[:, 2] == 0).sum()), int((sos[:, 5] == 0).sum()))
    return sos, 3 * ntaps  # scipy's default padlen; a segment must be longer than this


def filtfilt_runs(x: np.ndarray, sos, padlen: int) -> tuple[np.ndarray, int]:
    """Zero-lag filter each contiguous finite segment of ``x`` [N, K, D] along axis 0, per column K.

    Returns the filtered copy and how many (column, segment) pieces were too short (<= ``padlen`` samples)
    and left unfiltered. Samples with any non-finite coordinate are left as they are.
    """
    out = x.copy()
    if x.shape[0] == 0 or x.shape[1] == 0:
        return out, 0
    valid = np.isfinite(x).all(axis=2)  # [N, K]: a sample counts where all D coordinates are finite
    groups: dict[bytes, list[int]] = {}
    for k in range(x.shape[1]):
        groups.setdefault(valid[:, k].tobytes(), []).append(k)
    short = 0
    for cols in groups.values():
        starts, ends = runs(valid[:, cols[0]])
        for s, e in zip(starts, ends):
            if e - s > padlen:
                out[s:e, cols] = sosfiltfilt(sos, x[s:e, cols], axis=0, padlen=padlen)
            else:
                short += len(cols)
    return out, short


def lowpass_runs(x: np.ndarray, rate_hz: float, cutoff_hz: float, order: int = 4, what: str = "signal") -> np.ndarray:
    """``x`` [N, D] low-passed (zero lag, -3 dB at ``cutoff_hz``) over its finite runs; samples with a NaN
    coordinate, and runs too short to filter, are NaN in the result."""
    sos, padlen = butterworth(cutoff_hz, rate_hz, order, what)
    out, _ = filtfilt_runs(np.asarray(x, dtype=float)[:, None, :], sos, padlen)
    out = out[:, 0, :]
    ok = np.isfinite(x).all(axis=1)
    keep = np.zeros(len(out), bool)
    for s, e in zip(*runs(ok)):
        keep[s:e] = e - s > padlen
    out[~keep] = np.nan
    return out
