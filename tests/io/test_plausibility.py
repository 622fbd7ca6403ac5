"""Lying length units and impossible samples, in both readers (issue 17): the data are checked against the
subject's stature; a power-of-ten error is corrected with a printed warning, anything else refused."""
from __future__ import annotations

import logging

import ezc3d
import numpy as np
import pytest

from pipeline.errors import UnitError
from pipeline.io.c3d import read_c3d
from pipeline.io.plausibility import (LAB_RADIUS_M, SPREAD_RANGE, check_length_unit, marker_spread_m,
                                      remove_impossible_samples)
from pipeline.io.readers import read_trial
from pipeline.io.vicon_csv import read_vicon_csv
from tests.conftest import ROOT

C3D = ROOT / "raw" / "S01_normal_01.c3d"
CSV = ROOT / "raw" / "S01_normal_03.csv"
HEIGHT = 1.85  # raw/trials.toml's S01


def _relabel_c3d(dst, unit: str, data_factor: float = 1.0):
    """The default C3D with ``POINT:UNITS`` set to ``unit`` and its point values multiplied by ``data_factor``
    (the plates' parameters and channels untouched)."""
    c = ezc3d.c3d(str(C3D))
    c["parameters"]["POINT"]["UNITS"]["value"] = [unit]
    pts = np.array(c["data"]["points"])
    pts[:3] *= data_factor
    c["data"]["points"] = pts
    c.write(str(dst))
    return dst


def _relabel_csv(dst, unit: str, data_factor: float = 1.0):
    """The default Nexus CSV with its Trajectories units row saying ``unit`` and its marker values multiplied
    by ``data_factor``."""
    lines = CSV.read_text().splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.split(",")[0] == "Trajectories")
    out = lines[:start + 4]
    out.append(",".join(u.replace("mm", unit) for u in lines[start + 4].split(",")))
    for ln in lines[start + 5:]:
        if not ln.strip(",").strip():
            out += lines[len(out):]
            break
        cells = ln.split(",")
        cells[2:] = [f"{float(v) * data_factor:.6g}" if v else "" for v in cells[2:]]
        out.append(",".join(cells))
    dst.write_text("\n".join(out) + "\n")
    return dst


def _read_warned(path, caplog):
    """The trial read with the subject's stature, and the warnings the reader logged."""
    with caplog.at_level(logging.WARNING):
        t = read_trial(path, height_m=HEIGHT)
    return t, [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]


def test_spread_of_the_default_data_is_a_body():
    t = read_c3d(C3D)
    ratio = marker_spread_m(t.markers) / HEIGHT
    assert SPREAD_RANGE[0] < ratio < SPREAD_RANGE[1]
    assert check_length_unit(t.markers, HEIGHT, "mm", C3D) == 1.0


@pytest.mark.parametrize("unit, data_factor, expect", [
    ("cm", 1.0, 0.1),       # cm on mm data: a 10 m pelvis
    ("mm", 1e-3, 1e3),      # mm on data in metres: a pelvis at 1 mm
    ("m", 1.0, 1e-3),       # m on mm data (a truncated 'mm')
])
def test_lying_c3d_unit_is_rescaled_with_a_warning(tmp_path, caplog, unit, data_factor, expect):
    truth = read_c3d(C3D, height_m=HEIGHT)
    path = _relabel_c3d(tmp_path / "lying.c3d", unit, data_factor)
    t, warned = _read_warned(path, caplog)
    np.testing.assert_allclose(t.markers, truth.markers, rtol=1e-5, atol=1e-6, equal_nan=True)
    for a, b in zip(t.plates, truth.plates if data_factor == 1.0 else []):
        # a label that lies about the whole file: the plates share the point unit, corrected with the markers
        np.testing.assert_allclose(a.corners, b.corners, rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(a.cop, b.cop, rtol=1e-4, atol=1e-5, equal_nan=True)
    assert len(warned) == 1 and f"rescaled ×{expect:g}" in warned[0] and str(path) in warned[0]
    assert any(f"rescaled ×{expect:g}" in line for line in t.log)


@pytest.mark.parametrize("unit, data_factor, expect", [("m", 1.0, 1e-3), ("mm", 1e-3, 1e3), ("cm", 1.0, 0.1)])
def test_lying_csv_unit_is_rescaled_with_a_warning(tmp_path, caplog, unit, data_factor, expect):
    truth = read_vicon_csv(CSV, height_m=HEIGHT)
    path = _relabel_csv(tmp_path / "lying.csv", unit, data_factor)
    t, warned = _read_warned(path, caplog)
    np.testing.assert_allclose(t.markers, truth.markers, rtol=1e-4, atol=1e-5, equal_nan=True)
    for a, b in zip(t.plates, truth.plates):   # the Devices section has its own units: untouched
        np.testing.assert_allclose(a.cop, b.cop, rtol=0, atol=1e-9, equal_nan=True)
    assert len(warned) == 1 and f"rescaled ×{expect:g}" in warned[0]


def test_a_spread_no_unit_explains_is_refused(tmp_path):
    path = _relabel_c3d(tmp_path / "huge.c3d", "mm", 3e5)   # 3 × 10^5: no power of ten of a known unit
    with pytest.raises(UnitError, match="no length unit makes this a body"):
        read_trial(path, height_m=HEIGHT)


def test_without_a_stature_nothing_is_checked(tmp_path):
    path = _relabel_c3d(tmp_path / "cm.c3d", "cm")
    t = read_trial(path)
    assert np.nanmedian(t.markers[..., 2]) > 3.0   # read as declared


def test_impossible_samples_become_gaps(caplog):
    t = read_c3d(C3D)
    rng = np.random.default_rng(3)
    frames = rng.choice(np.arange(10, t.n_frames - 10), 5, replace=False)
    t.markers[frames[0], 0] = [1252.0, 3.0, 1.0]            # far outside any lab
    t.markers[frames[1], 1] = [4.8e18, 0.0, 0.0]
    t.markers[frames[2], 2] += [0.0, 0.0, 2.0]              # a 2 m single-sample jump: 200 m/s at 100 Hz
    t.markers[frames[3]:frames[3] + 2, 3] = 1252.0          # two neighbouring impossible samples
    before = np.isnan(t.markers[..., 0]).sum()
    with caplog.at_level(logging.WARNING):
        out = remove_impossible_samples(t)
    assert np.isnan(out.markers[..., 0]).sum() - before == 5
    for f, m in [(frames[0], 0), (frames[1], 1), (frames[2], 2), (frames[3], 3), (frames[3] + 1, 3)]:
        assert np.isnan(out.markers[f, m]).all()
    assert out.meta["impossible_samples"]["far"] == 4 and out.meta["impossible_samples"]["spikes"] == 1
    assert np.isfinite(t.markers[frames[0], 0]).all()        # the input is not modified
    assert sum("5 impossible marker samples" in r.getMessage() for r in caplog.records) == 1
    assert np.nanmax(np.abs(out.markers - np.nanmedian(out.markers, axis=(0, 1)))) < LAB_RADIUS_M


def test_a_clean_trial_keeps_every_sample():
    t = read_c3d(C3D)
    assert remove_impossible_samples(t) is t
