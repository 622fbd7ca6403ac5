"""Joint centres from markers and the constrained pose filter (eqs. 4.11-4.12) on synthetic truth."""
from __future__ import annotations

import numpy as np
import pytest

from pipeline.kinematics.joint_centres import leg_joint_centres
from pipeline.kinematics.pose_filter import POINTS, filter_poses, reference_lengths
from pipeline.synth.anthropometry import Body
from pipeline.synth.conditions import NORMAL, ROBOT_LIKE
from pipeline.synth.lab import simulate_pass

BODY = Body()


@pytest.fixture(scope="module", params=[ROBOT_LIKE, NORMAL], ids=lambda c: c.name)
def truth(request):
    p = simulate_pass(request.param, BODY, seed=5, gaps=False)
    names = p.trial.marker_names
    pts = np.stack([p.joint_centres[k] if k in p.joint_centres else p.clean_markers[:, names.index(k)]
                    for k in POINTS], axis=1)
    return p, pts[:300]


def test_joint_centres_from_clean_markers_are_exact(truth):
    p, _ = truth
    t = p.trial.copy()
    t.markers = p.clean_markers.copy()
    t.subject_height_m = BODY.height
    jc = leg_joint_centres(t)
    for k in ("LHJC", "RHJC", "LKJC", "RKJC", "LAJC", "RAJC"):
        err = np.linalg.norm(jc[k] - p.joint_centres[k], axis=1)
        # exact but where the knee is almost straight, when the leg plane is ill-defined
        assert np.median(err) < 1e-6 and err.max() < 5e-4, k


def test_filter_keeps_lengths_and_gets_closer_to_truth(truth):
    _, pts = truth
    rng = np.random.default_rng(1)
    noisy = pts + rng.normal(0.0, 0.004, pts.shape)
    noisy[50:60, POINTS.index("LKJC")] = np.nan  # a gap: its term drops out of the objective
    lengths = reference_lengths(pts)  # the static calibration: true lengths
    r = filter_poses(noisy, lengths)
    assert r.status == "Solve_Succeeded"
    assert r.length_error().max() <= 1e-6
    seen = np.isfinite(noisy).all(axis=2)
    raw_err = np.linalg.norm(noisy - pts, axis=2)[seen].mean()
    filt_err = np.linalg.norm(r.filtered - pts, axis=2)[seen].mean()
    assert filt_err < raw_err
    # the gap is bridged by the constraints, close to where the knee really was
    assert np.linalg.norm(r.filtered[50:60, POINTS.index("LKJC")] - pts[50:60, POINTS.index("LKJC")], axis=1).max() < 0.03


def test_reference_lengths_are_robust_medians(truth):
    _, pts = truth
    bad = pts.copy()
    bad[::10, POINTS.index("RKJC")] += 0.2  # 10 % outliers
    d = reference_lengths(bad)[("RHJC", "RKJC")]
    assert abs(d - BODY.thigh) < 2e-3
