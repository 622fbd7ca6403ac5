"""Real-file gaps (issue 17): either posterior pelvis marker is enough, and a dropped stride names the marker."""
from __future__ import annotations

import numpy as np
import pytest

from pipeline.gait.preprocess import preprocess
from pipeline.gait.strides import POSTERIOR, find_strides, landmark_gaps
from pipeline.io.c3d import read_c3d
from pipeline.io.landmarks import resolve
from pipeline.kinematics.joint_centres import hip_joint_centres
from tests.conftest import ROOT


@pytest.fixture(scope="module")
def lab_trial():
    t = read_c3d(ROOT / "raw" / "S01_normal_01.c3d")
    t.subject_height_m = 1.85
    return t


def _with_sacrum(trial, sacrum: np.ndarray):
    out = trial.copy()
    out.markers = np.concatenate([out.markers, sacrum[:, None, :]], axis=1)
    out.marker_names = out.marker_names + ["SACR"]
    return out


def _strides(trial):
    events = [{"side": e.side, "kind": e.kind, "time_s": e.time_s} for e in trial.events]
    return find_strides(events, t_first=float(trial.times[0]), t_last=float(trial.times[-1]),
                        gaps=landmark_gaps(trial))


def test_an_empty_sacrum_beside_complete_psis_costs_no_stride(lab_trial):
    """SACR present but all-NaN, LPSI/RPSI complete: every stride was dropped ('crosses a marker gap ×4')."""
    plain = preprocess(lab_trial)
    empty = preprocess(_with_sacrum(lab_trial, np.full((lab_trial.n_frames, 3), np.nan)))
    assert len(_strides(empty).kept) == len(_strides(plain).kept) > 0
    for side in ("left", "right"):
        np.testing.assert_allclose(hip_joint_centres(empty)[side], hip_joint_centres(plain)[side], atol=1e-12)


def test_the_sacrum_stands_in_where_a_psis_is_lost(lab_trial):
    t = lab_trial.copy()
    i = resolve(t.marker_names)
    sacrum = 0.5 * (t.markers[:, i["LPSI"]] + t.markers[:, i["RPSI"]])
    t = _with_sacrum(t, sacrum)
    t.markers[100:200, i["LPSI"]] = np.nan          # a 1 s PSIS gap, too long to fill
    p = preprocess(t)
    assert not [g for g in landmark_gaps(p) if g[2] == POSTERIOR]
    hjc = hip_joint_centres(p)["left"]
    assert np.isfinite(hjc[np.isfinite(p.markers[:, resolve(p.marker_names)["LASI"]]).all(axis=1)]).all()


def test_a_dropped_stride_names_the_marker(lab_trial):
    t = lab_trial.copy()
    i = resolve(t.marker_names)["LHEE"]
    mid = t.n_frames // 2
    t.markers[mid:mid + 40, i] = np.nan             # 0.4 s: longer than the 0.1 s the spline fills
    sset = _strides(preprocess(t))
    assert "crosses a gap in LHEE" in sset.reasons()
    assert all("marker gap" not in r for r in sset.reasons())
