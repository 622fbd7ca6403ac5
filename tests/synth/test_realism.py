"""Does the synthetic normal gait look like a person's? Published adult ranges, and the real trials."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT, shared_file
from pipeline.gait.preprocess import preprocess
from pipeline.io.landmarks import landmark, pelvis_centre
from pipeline.io.readers import read_trial
from pipeline.synth.anthropometry import Body
from pipeline.synth.conditions import NORMAL, ROBOT_LIKE
from pipeline.synth.kinetics import G
from pipeline.synth.lab import simulate_pass

BODY = Body()


def _strides(p, side="left"):
    t, sched = p.t_analog, p.schedule
    idx = [i for i, s in enumerate(sched.side) if s == side]
    for i0, i1 in zip(idx[1:-2], idx[2:-1]):
        m = (t >= sched.strike[i0]) & (t < sched.strike[i1])
        yield i0, m, (t[m] - sched.strike[i0]) / (sched.strike[i1] - sched.strike[i0])


@pytest.fixture(scope="module")
def normal_passes():
    return [simulate_pass(NORMAL, BODY, seed=s) for s in (21, 22, 23, 24)]


def test_normal_joint_angles_in_adult_ranges(normal_passes):
    """Knee flexion peak in swing 55-70°, hip flexion-extension range 40-50° (Perry; Winter), means over strides."""
    knee, hip = [], []
    for p in normal_passes:
        for _, m, tau in _strides(p):
            knee.append(np.rad2deg(p.track.angles["left_knee"][m][tau > 0.6]).max())
            hip.append(np.ptp(np.rad2deg(p.track.angles["left_hip"][m])))
    assert 55 <= np.mean(knee) <= 70, np.mean(knee)
    assert 40 <= np.mean(hip) <= 50, np.mean(hip)


def test_normal_vertical_grf_is_double_humped(normal_passes):
    """Each foot's vertical reaction: two peaks of about 1.1-1.2 BW with a valley between them."""
    p1, p2, valley = [], [], []
    for p in normal_passes:
        for i, m, _ in _strides(p):
            st = (p.t_analog >= p.schedule.strike[i]) & (p.t_analog <= p.schedule.off[i])
            fz = p.loads.force["left"][st, 2] / (BODY.mass * G)
            n = fz.size
            p1.append(fz[: n // 2].max()), p2.append(fz[n // 2:].max()), valley.append(fz[n // 4: 3 * n // 4].min())
    assert 1.05 <= np.mean(p1) <= 1.3 and 1.05 <= np.mean(p2) <= 1.3, (np.mean(p1), np.mean(p2))
    assert np.mean(valley) < min(np.mean(p1), np.mean(p2)) - 0.15


def test_robot_like_knees_always_bent():
    p = simulate_pass(ROBOT_LIKE, BODY, seed=31)
    for side in ("left", "right"):
        assert np.rad2deg(p.track.angles[f"{side}_knee"]).min() > 30  # "knees always bent" (ch. 5)


def _normalised_curves(trial, events):
    """Right-heel height and pelvis height over RHS→RHS strides, time-normalised to 101 samples."""
    rhs = sorted(t for t, s, k in events if s == "right" and k == "foot_strike")
    heel, pel = landmark(trial, "RHEE")[:, 2], pelvis_centre(trial)[:, 2]
    x = np.linspace(0, 1, 101)
    out = []
    for a, b in zip(rhs[:-1], rhs[1:]):
        i0 = int(round((a - trial.start_time_s) * trial.point_rate))
        i1 = int(round((b - trial.start_time_s) * trial.point_rate))
        if i0 < 0 or i1 >= trial.n_frames or b - a > 2.5:
            continue
        s = np.linspace(0, 1, i1 - i0 + 1)
        h, p = np.interp(x, s, heel[i0:i1 + 1]), np.interp(x, s, pel[i0:i1 + 1])
        if np.isfinite(h).all() and np.isfinite(p).all():
            out.append((h - h.min(), p - p.mean()))
    return out


REAL_NORMAL = ["gaitalytics/test_small.c3d", "btk/PiG_Motion3_FF.c3d", "omcs/exampleOverground.c3d"]


def test_heel_and_pelvis_trajectories_resemble_real_normal_trials():
    real = []
    for rel in REAL_NORMAL:
        t = preprocess(read_trial(shared_file(rel)))
        real += _normalised_curves(t, [(e.time_s, e.side, e.kind) for e in t.events])
    syn = []
    raw = ROOT / "raw"
    for k in range(1, 7):
        truth = json.loads((raw / f"S01_normal_{k:02d}.truth.json").read_text())
        t = preprocess(read_trial(raw / f"S01_normal_{k:02d}.c3d"))
        syn += _normalised_curves(t, [(e["time_s"], e["side"], e["kind"]) for e in truth["events"]])
    assert len(real) >= 4 and len(syn) >= 10
    rh, sh = np.mean([h for h, _ in real], 0), np.mean([h for h, _ in syn], 0)
    rp, sp = np.mean([p for _, p in real], 0), np.mean([p for _, p in syn], 0)
    assert np.corrcoef(rh, sh)[0, 1] > 0.95
    assert np.corrcoef(rp, sp)[0, 1] > 0.9
    assert 0.75 < sh.max() / rh.max() < 1.3            # heel lift in swing
    assert 0.6 < np.ptp(sp) / np.ptp(rp) < 1.6         # vertical pelvis excursion
    assert abs(np.argmax(sh) - np.argmax(rh)) <= 5     # the heel peaks at the same point of the cycle
