"""pipeline.filters: the zero-lag Butterworth over the finite runs of a signal, against the filter's analytic
response (Winter's correction puts the two-pass response at -3 dB on the requested cut-off)."""
from __future__ import annotations

import numpy as np
import pytest

from pipeline.errors import DataError
from pipeline.filters import butterworth, filtfilt_runs, lowpass_runs

RATE = 1000.0


def _amplitude_phase(y: np.ndarray, t: np.ndarray, f: float) -> tuple[float, float]:
    """Least-squares amplitude and phase [rad] of the ``f`` Hz sinusoid in ``y``."""
    A = np.column_stack([np.sin(2 * np.pi * f * t), np.cos(2 * np.pi * f * t)])
    (s, c), *_ = np.linalg.lstsq(A, y, rcond=None)
    return float(np.hypot(s, c)), float(np.arctan2(c, s))


def _response(f: float, cutoff: float, correct: bool = True) -> tuple[float, float]:
    t = np.arange(int(20 * RATE)) / RATE
    x = np.sin(2 * np.pi * f * t)
    if correct:
        y = lowpass_runs(x[:, None], RATE, cutoff, what="test")
    else:
        y = filtfilt_runs(x[:, None, None], *butterworth(cutoff, RATE, 4, "test", correct=False))[0][:, 0]
    mid = slice(len(t) // 4, 3 * len(t) // 4)          # away from the ends' transients
    return _amplitude_phase(np.asarray(y)[mid, 0], t[mid], f)


def test_minus_3_db_at_the_cutoff_and_zero_lag():
    gain, phase = _response(6.0, 6.0)
    assert gain == pytest.approx(1 / np.sqrt(2), abs=0.005)         # Winter-corrected two passes: -3 dB
    assert abs(phase) < 1e-3                                         # forward and backward: no lag
    gain, phase = _response(0.5, 6.0)
    assert gain == pytest.approx(1.0, abs=1e-3) and abs(phase) < 1e-3   # the pass band passes unchanged
    assert _response(30.0, 6.0)[0] < 0.01                           # the stop band does not


def test_without_the_correction_the_two_passes_halve_the_cutoff_amplitude():
    gain, _ = _response(6.0, 6.0, correct=False)
    assert gain == pytest.approx(0.5, abs=0.005)                     # |H|² of a -3 dB single pass


def test_gaps_stay_gaps_and_short_runs_are_left_out():
    t = np.arange(2000) / RATE
    x = np.column_stack([np.sin(2 * np.pi * t), np.cos(2 * np.pi * t)])
    x[500:520] = np.nan                    # a gap
    x[1000, 1] = np.nan                    # one coordinate missing: the sample counts as missing
    x[1500:1505] = np.nan                  # leaves a run of 5 samples
    x[1510:] = np.nan
    sos, padlen = butterworth(6.0, RATE, 4, "test")
    y = lowpass_runs(x, RATE, 6.0, what="test")
    assert np.isnan(y[500:520]).all() and np.isnan(y[1000]).all() and np.isnan(y[1500:]).all()
    assert np.isfinite(y[:500]).all() and np.isfinite(y[520:1000]).all()
    out, short = filtfilt_runs(x[:, None, :], sos, padlen)
    assert short == 1                                              # the 5-sample run, left as it was
    assert np.array_equal(out[1505:1510, 0], x[1505:1510])
    assert np.isnan(out[1000, 0, 1]) and out[1000, 0, 0] == x[1000, 0]   # a partial sample is not touched
    empty, n = filtfilt_runs(np.zeros((0, 3, 3)), sos, padlen)
    assert empty.shape == (0, 3, 3) and n == 0


@pytest.mark.parametrize("cutoff", [0.0, -1.0, 500.0, 700.0])
def test_a_cutoff_outside_zero_to_nyquist_is_refused(cutoff):
    with pytest.raises(DataError, match="cut-off"):
        butterworth(cutoff, RATE, 4, "markers")
