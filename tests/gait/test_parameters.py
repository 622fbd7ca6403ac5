"""Gait parameters, strides and CoP regions measured on the synthetic default data against its ground truth."""
from __future__ import annotations

import json

import numpy as np
import pytest

from conftest import ROOT
from pipeline.gait.compare import compare, hedges_g
from pipeline.gait.cop import contacts, region_times
from pipeline.gait.parameters import stride_parameters
from pipeline.gait.preprocess import preprocess
from pipeline.gait.strides import find_strides, normalise
from pipeline.io.manifest import load_manifest
from pipeline.io.readers import read_trial
from pipeline.kinematics.joint_centres import hip_joint_centres

RAW = ROOT / "raw"


@pytest.fixture(scope="module")
def measured():
    """Per condition: (measured, truth) per right stride and per plate contact, from the labelled events."""
    m = load_manifest(RAW / "trials.toml")
    out = {}
    for entry in m.trials:
        if entry.export_of:
            continue
        t = read_trial(entry.path)
        t.subject_height_m, t.subject_mass_kg = entry.subject.height_m, entry.subject.mass_kg
        t.meta["subject_extra"] = entry.subject.extra
        t = preprocess(t)
        truth = json.loads(entry.truth.read_text())
        ev = [{"side": e.side, "kind": e.kind, "time_s": e.time_s} for e in t.events]
        ss = find_strides(ev, t_first=t.times[0], t_last=t.times[-1])
        hjc = hip_joint_centres(t)
        rec = out.setdefault(entry.condition, {"strides": [], "regions": []})
        for s in ss.kept:
            tr = next((x for x in truth["strides"] if s.side == "right" and abs(x["start_s"] - s.start_s) < 1e-4), None)
            if tr:
                rec["strides"].append((stride_parameters(t, s, hjc=hjc), tr))
        for c in contacts(t, ss.kept):
            tr = next(x for x in truth["stances"] if abs(x["foot_strike_s"] - c.foot_strike_s) < 1e-4)
            r = region_times(t, c)
            if r:
                rec["regions"].append((r, tr))
    return out


TOLERANCE = {  # Done-when 1 of the gait-analysis issue, on condition means
    "cadence_steps_min": ("rel", 0.01), "stride_length_m": ("abs", 0.01), "foot_clearance_m": ("abs", 0.005),
    "hip_height_pct_standing": ("abs", 1.0), "speed_m_s": ("rel", 0.02), "stance_pct": ("abs", 2.0),
    "double_support_pct": ("abs", 2.0), "step_width_m": ("abs", 0.01), "step_length_m": ("abs", 0.01),
}


@pytest.mark.parametrize("condition", ["normal", "robot-like"])
@pytest.mark.parametrize("name", sorted(TOLERANCE))
def test_parameters_match_truth(measured, condition, name):
    pairs = measured[condition]["strides"]
    assert len(pairs) >= 10
    got = np.mean([p[name] for p, _ in pairs])
    want = np.mean([t[name] for _, t in pairs])
    kind, tol = TOLERANCE[name]
    err = abs(got - want) / abs(want) if kind == "rel" else abs(got - want)
    assert err <= tol, (got, want)


@pytest.mark.parametrize("condition", ["normal", "robot-like"])
def test_cop_regions_match_truth(measured, condition):
    pairs = measured[condition]["regions"]
    assert len(pairs) >= 4
    for k in ("rear_pct", "mid_pct", "fore_pct"):
        assert abs(np.mean([r[k] for r, _ in pairs]) - np.mean([t[k] for _, t in pairs])) <= 3.0


def test_strides_drop_incomplete_cycles_with_reasons():
    ev = [{"side": s, "kind": k, "time_s": t} for s, k, t in [
        ("right", "foot_strike", 0.0), ("left", "foot_off", 0.1), ("left", "foot_strike", 0.5),
        ("right", "foot_off", 0.6), ("right", "foot_strike", 1.0),        # complete right stride 0-1
        ("left", "foot_off", 1.1),                                        # left strike at 1.5 missing
        ("right", "foot_off", 1.6), ("right", "foot_strike", 2.0),        # incomplete right stride 1-2
        ("left", "foot_strike", 2.5), ("right", "foot_off", 2.6), ("left", "foot_off", 2.1),
        ("right", "foot_strike", 5.0)]]                                   # too long
    s = find_strides(ev, t_first=0.0, t_last=10.0)
    kept = [(x.side, x.start_s) for x in s.kept]
    assert ("right", 0.0) in kept and ("right", 1.0) not in kept
    reasons = {(d["side"], d["start_s"]): d["reason"] for d in s.dropped}
    assert "incomplete" in reasons[("right", 1.0)]
    s = find_strides(ev, t_first=0.2, t_last=10.0)
    assert any(d["reason"] == "outside the recorded frames" for d in s.dropped)
    s = find_strides(ev, t_first=0.0, t_last=10.0, gaps=[(0.4, 0.45)])
    assert ("right", 0.0) not in [(x.side, x.start_s) for x in s.kept]


def test_normalise_is_exact_on_a_linear_signal():
    from pipeline.gait.strides import Stride

    t = np.arange(0, 3, 0.01)
    s = Stride("left", 0.5, 1.7, 0.6, 1.1, 1.2)
    y = normalise(t, 2 * t + 1, s)
    assert y.shape == (101,) and np.allclose(y, 2 * np.linspace(0.5, 1.7, 101) + 1)


def test_comparison_statistics():
    rng = np.random.default_rng(0)
    values = {"normal": {"cadence_steps_min": list(rng.normal(100, 5, 30))},
              "robot-like": {"cadence_steps_min": list(rng.normal(120, 5, 30))}}
    rows = {r["parameter"]: r for r in compare(values)}
    r = rows["cadence_steps_min"]
    assert r["welch_p"] < 1e-10 and 3 < r["hedges_g"] < 5.5 and 15 < r["difference_pct"] < 25
    assert r["thesis_normal_mean"] == 101.8 and r["thesis_robot-like_mean"] == 120.2
    assert hedges_g(np.array([1.0, 2, 3]), np.array([1.0, 2, 3])) == 0
    slow = {"normal": {"speed_m_s": [0.5] * 5}, "robot-like": {"speed_m_s": [0.4] * 5}}
    assert "outside the adult range" in {r["parameter"]: r for r in compare(slow)}["speed_m_s"]["flag"]
