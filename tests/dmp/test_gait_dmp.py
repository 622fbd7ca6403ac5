"""Gait DMPs (thesis ch. 7.2.2-7.2.3): fit RMS, task-parameter modulation, rhythmic <-> discrete switching.

Runs on processed/robots/g1/feet.npz when present, and always on a synthetic periodic walk built here.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from pipeline.dmp.gait_dmp import TASK_PARAMETERS, fit_from_feet, measure
from pipeline.io.artifacts import read_npz

ROOT = Path(__file__).resolve().parents[2]
RMS_MAX = 2e-3          # check 1: per axis [m]
MOD_TOL = 0.05          # check 2: measured change within 5 % of the commanded one
JUMP_MAX = 1e-3         # check 2: position continuity [m]


def synthetic_feet(period=1.0, strides=8, rate=100.0):
    """A smooth periodic walk in the pelvis frame (x forward, y left, z up) with support labels."""
    t = np.arange(0.0, strides * period + 1e-9, 1.0 / rate)

    def foot(u):
        w = 2 * np.pi * u
        x = 0.09 * np.cos(w - 0.4) + 0.015 * np.sin(2 * w) + 0.02
        y = 0.06 + 0.006 * np.sin(w) + 0.002 * np.cos(2 * w)
        z = -0.75 + 0.08 * np.exp(-((((u - 0.8 + 0.5) % 1.0) - 0.5) / 0.09) ** 2)
        return np.stack([x, y, z], axis=1)

    u = (t / period) % 1.0
    left = foot(u)
    right = foot((u + 0.5) % 1.0) * [1, -1, 1]
    w = 2 * np.pi * u
    cop = np.stack([0.02 + 0.03 * np.sin(2 * w), 0.04 * np.cos(w) + 0.005 * np.sin(3 * w), -0.75 + 0 * w], axis=1)
    sup = np.where(u < 0.12, "double", np.where(u < 0.5, "left", np.where(u < 0.62, "double", "right")))
    return {"t": t, "left": left, "right": right, "cop": cop, "support": sup}, period


def _load(source, request=None):
    if source == "processed":
        feet_path, plan_path = request.getfixturevalue("default_feet")
        plan = json.loads(plan_path.read_text())
        strikes = [f["strike_s"] for f in plan["footholds"] if f["side"] == "left"]
        return fit_from_feet(read_npz(feet_path, "feet/1"), plan["cycle_time_s"], left_strikes=strikes)
    feet, period = synthetic_feet()
    return fit_from_feet(feet, period)


@pytest.fixture(scope="module", params=["processed", "synthetic"])
def gait(request):
    model, stride = _load(request.param, request)
    return request.param, model, stride


def test_fit_rms_per_axis(gait):
    src, m, stride = gait
    rms = m.fit_rms()
    assert max(rms.values()) <= RMS_MAX
    # the right foot (mirrored, half a cycle later) against the demonstrated right foot
    p = stride["t"].size
    m.reset()
    res = m.run(3 * m.period, m.period / p)
    ref = np.vstack([stride["right"]] * 3 + [stride["right"][:1]])
    rms_r = np.sqrt(np.mean((res["right"] - ref) ** 2, axis=0))
    assert rms_r.max() <= RMS_MAX


def test_mapping_round_trip(gait):
    _, m, _ = gait
    task = {k: v * 1.17 for k, v in m.nominal.items()}
    pp = m.primitive_parameters(**task)
    back = m.task_parameters(pp["foot_baseline"], pp["foot_amplitude"], pp["period"])
    for k in TASK_PARAMETERS:
        assert back[k] == pytest.approx(task[k], rel=1e-12)
    with pytest.raises(ValueError):
        m.primitive_parameters(speed=1.0)


@pytest.mark.parametrize("param", TASK_PARAMETERS)
@pytest.mark.parametrize("scale", [0.7, 1.3])
def test_modulation(gait, param, scale):
    src, m, _ = gait
    T, dt = m.period, m.period / 400
    m.reset()
    m.run(2 * T, dt)
    base = measure(m.run(2 * T, dt), cycles=1)
    target = m.nominal[param] * scale
    m.modulate(**{param: target})
    t_new = T / scale if param == "cadence" else T
    res = m.run(3 * t_new, dt)
    got = measure(res, start=res["t"][0] + t_new, cycles=None if param == "cadence" else 1)  # after one cycle
    rel = (got[param] - target) / (target - base[param])
    assert abs(rel) <= MOD_TOL
    for other in TASK_PARAMETERS:                       # the others stay
        if other != param:
            assert got[other] == pytest.approx(base[other], rel=MOD_TOL * 0.3 + 1e-3)
    if param != "cadence":                              # the demonstrated shape is kept: affine image of nominal
        m.reset()
        m.run(5 * T, dt)
        nom = m.run(2 * T, dt)
        pp = m.primitive_parameters(**{param: target})
        lf = m.rhythmic["left_foot"]
        k = nom["t"].size
        pred = pp["foot_baseline"] + pp["foot_amplitude"] * (nom["left"] - lf.g_) / lf.r_
        shape_err = np.abs(res["left"][-k:] - pred[-k:]).max()
        assert shape_err < 5e-4


def _jumps(res, leg="left"):
    """Per switch: position defect |dy - mean(v) dt| [m] and velocity change [m/s], and the largest
    velocity change between other consecutive samples."""
    y, v, dt = res[leg], res[f"{leg}_d"], res["dt"]
    dv = np.abs(np.diff(v, axis=0))
    out = []
    for k, lg, ax, mode in res["switches"]:
        if lg != leg:
            continue
        i = "xyz".index(ax)
        out.append((ax, mode, abs(y[k, i] - y[k - 1, i] - 0.5 * (v[k, i] + v[k - 1, i]) * dt), dv[k - 1, i]))
    return out, dv.max(axis=0)


def test_switch_rhythmic_discrete_rhythmic(gait):
    src, m, _ = gait
    T, dt = m.period, m.period / 500
    m.reset()
    m.run(1.3 * T, dt)
    m.request_discrete("left")
    on = m.run(1.5 * T, dt)
    m.request_discrete("left", False)
    off = m.run(1.5 * T, dt)
    modes = {(ax, mode) for r in (on, off) for _, _, ax, mode in r["switches"]}
    assert modes == {(a, md) for a in "xyz" for md in ("discrete", "rhythmic")}
    for r in (on, off):
        jumps, typical = _jumps(r)
        for ax, mode, dp, dv in jumps:
            i = "xyz".index(ax)
            assert dp <= JUMP_MAX
            assert dv <= 1.5 * typical[i] + 1e-9        # velocity continuous: no step beyond a normal one
    # in phase: the discrete output stays with the rhythmic one (same signal); at the hand-back instants
    sync = max(abs(off["left"][k - 1, "xyz".index(ax)] - off["rhythmic_left"][k - 1, "xyz".index(ax)])
               for k, _, ax, mode in off["switches"])
    assert sync <= JUMP_MAX


def test_discrete_foot_placement(gait):
    """A discrete goal places the strike; the return to rhythmic stays continuous."""
    _, m, _ = gait
    T, dt = m.period, m.period / 500
    m.reset()
    m.run(1.2 * T, dt)
    seg = m.discrete["x"][1]
    nominal = m._segment_goal("left", 0, seg)
    goal = nominal + 0.03
    m.request_discrete("left", goals={("x", "to_strike"): goal})
    res = m.run(1.0 * T, dt)
    m.request_discrete("left", False)
    res2 = m.run(1.5 * T, dt)
    ph = res["phases"][:, 0]
    k = int(np.argmin(np.abs(ph - 2 * np.pi * math.ceil(ph[0] / (2 * np.pi)))))   # the next left strike
    assert res["left"][k, 0] == pytest.approx(goal, abs=1.5e-3)
    for ax, mode, dp, dv in _jumps(res2)[0]:
        assert dp <= JUMP_MAX


def test_discrete_goals_follow_each_legs_modulation(gait):
    """A segment without a given goal ends at its own leg's modulated rhythmic value, followed while it runs:
    raising only the right foot's vertical amplitude just after its strike (its lift segment, strike to apex,
    under way) raises the apex of that very swing as much as the rhythmic one's, and leaves the left leg's alone."""
    _, m, _ = gait
    T, dt = m.period, m.period / 500
    m.reset()
    m.run(1.2 * T, dt)
    for leg in ("left", "right"):
        m.request_discrete(leg)
    m.run(1.0 * T, dt)
    while not 0.05 < m.osc.phases[1] % (2 * math.pi) < 0.1:      # just past a right strike
        m.step(dt)
    lift = m.discrete["z"][m._legs["right"]["active"]["z"]["k"]]
    assert lift["name"] == "lift"
    before = m.run(1.0 * T, dt)
    d = m.rhythmic["right_foot"]
    d.amplitude = d.amplitude * np.array([1.0, 1.0, 1.5])
    after = m.run(1.0 * T, dt)
    rise = {k: after[k][:, 2].max() - before[k][:, 2].max() for k in ("left", "right", "rhythmic_right")}
    assert rise["rhythmic_right"] > 5e-3
    assert rise["right"] == pytest.approx(rise["rhythmic_right"], rel=0.1)
    assert abs(rise["left"]) < 5e-4
