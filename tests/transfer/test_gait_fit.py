"""The transfer of any demonstration to a robot (issue 16): swing trajectories from heel-toe and flat-footed
demonstrations, and the automatic fit of the scaled gait to the robot (pipeline/transfer/fit.py).

Demonstrations: the synthetic lab's normal (heel-toe) and robot-like (flat-footed) walks of raw/, each from two
passes with their labelled events, built in a temporary folder by the stages.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from pipeline.io.artifacts import load_trial, write_json
from pipeline.io.demo_file import load_demo
from pipeline.transfer.fit import FitError, cop_box, evaluate, fit_gait, verify_walks
from pipeline.transfer.robot import load_robot
from pipeline.transfer.scaling import GaitSize, demo_clearance, fit_in_box, flat_foot_off, make_plan, \
    scale_demonstration, scale_factors, swing_profile
from stages import demo as demo_stage
from stages import ingest as ingest_stage
from tests.conftest import ROOT

RAW = ROOT / "raw"


def _demo(root, condition: str, tids: tuple[str, ...]):
    trials, events = root / "trials", root / "events"
    events.mkdir(parents=True, exist_ok=True)
    for tid in tids:
        assert ingest_stage.cli(["-q", str(RAW / f"{tid}.c3d"), "-o", str(trials / f"{tid}.npz"),
                                 "--condition", condition, "--height", "1.85", "--mass", "76"]) == 0
        t = load_trial(trials / f"{tid}.npz")
        write_json(events / f"{tid}.json", {"schema": "events/1", "trial": tid, "method": "labels", "labelled": [],
                                            "accuracy": None, "events": [
                                                {"side": e.side, "kind": e.kind, "time_s": e.time_s, "frame": 0,
                                                 "source": "label"} for e in t.events]})
    assert demo_stage.cli(["-q", *[str(trials / f"{t}.npz") for t in tids], "--events-dir", str(events),
                           "-o", str(root / "demo.npz")]) == 0
    return load_demo(root / "demo.npz")


@pytest.fixture(scope="module")
def demos(tmp_path_factory):
    root = tmp_path_factory.mktemp("fit")
    return {"normal": _demo(root / "normal", "normal", ("S01_normal_01", "S01_normal_02")),
            "robot-like": _demo(root / "robot", "robot-like", ("S01_robot_01", "S01_robot_02"))}


@pytest.fixture(scope="module")
def g1():
    return load_robot("g1", robots_dir=ROOT / "robots")


def _scaled(demo, robot):
    s = scale_factors(demo.subject_height_m, demo.subject_leg_m, demo.hip_width_m, robot.height_m,
                      robot.leg_length_m, robot.hip_width_m)
    return scale_demonstration(demo, s)


def test_heel_toe_swing_leaves_and_reaches_the_floor_at_rest(demos):
    """A heel-toe demonstration (its sole point well above the floor at foot off) gives a swing that starts
    and ends at z = 0 with zero velocity, continuous in position and velocity (the old plan jumped 7.3 cm in
    one 10 ms sample), lifted to the thesis' F_c (the heel's peak height)."""
    d = demos["normal"]
    assert not flat_foot_off(d) and d.sole[int(np.ceil(d.off * 100)), 2] > 0.03
    assert 0.1 < d.foot_clearance_m < 0.3          # the heel rises 10-30 cm in a normal swing (thesis: 21 cm)
    assert demo_clearance(d) == pytest.approx(d.foot_clearance_m)
    tau, progress, lift = swing_profile(d)
    assert lift[0] == pytest.approx(0.0, abs=1e-6) and lift[-1] == pytest.approx(0.0, abs=1e-6)  # [m]
    assert progress[0] == pytest.approx(0.0, abs=1e-4) and progress[-1] == pytest.approx(1.0, abs=1e-4)
    assert lift.max() > 0.01 and np.all(np.diff(progress) >= -1e-12)
    assert np.all(np.diff(lift[:int(np.argmax(lift)) + 1]) >= 0) and np.all(np.diff(lift[int(np.argmax(lift)):]) <= 0)
    # one rise and one fall, peaking at feet adjacent (the swing sole beside the stance sole: progress ½), not in
    # early swing where the heel-toe foot's own lift peaks (a flat sole lifted there, behind the hip, needs the
    # ankle's dorsiflexion instead of the foot's toe-down pitch)
    assert progress[int(np.argmax(lift))] == pytest.approx(0.5, abs=0.05)
    dv = {}
    for dt in (0.005, 0.0025):
        plan = make_plan(d, n_strides=3, dt=dt)
        assert plan.foot_clearance_m == pytest.approx(d.foot_clearance_m)
        for side in ("left", "right"):
            p = getattr(plan, side)
            v = np.diff(p, axis=0) / dt
            assert np.abs(v).max() < 8.0          # no jump: m/s, not a step of centimetres in one sample
            dv[dt, side] = np.abs(np.diff(v, axis=0)).max()
            on = plan.support != ("right" if side == "left" else "left")
            assert np.all(p[on, 2] == 0.0)        # on the floor while it stands
            for k in np.flatnonzero(np.diff(on.astype(int))):  # lift-offs and touch-downs: at rest
                assert np.abs(v[max(k - 1, 0):k + 2, 2]).max() < 0.05
    for side in ("left", "right"):  # velocity continuous: its change per sample halves with the sample step
        assert dv[0.0025, side] < 0.65 * dv[0.005, side]


def test_flat_footed_swing_is_kept_as_demonstrated(demos):
    """The robot-like demonstration leaves the floor flat: its swing and clearance are its own."""
    d = demos["robot-like"]
    assert flat_foot_off(d)
    tau, progress, lift = swing_profile(d)
    m = d.phase >= d.off
    assert np.array_equal(lift, d.sole[m, 2]) and demo_clearance(d) == d.sole[:, 2].max()
    assert lift[0] < 0.015 and lift[-1] < 0.015      # within a centimetre and a half of the floor at both ends


def test_cop_fits_in_the_robot_sole():
    """A CoP path longer than the sole keeps its shape, shrunk into the box; one that fits is unchanged."""
    rel = np.column_stack([np.linspace(-0.05, 0.15, 50), 0.02 * np.sin(np.linspace(0, 3, 50))])
    out = fit_in_box(rel, (0.04, 0.01))
    assert np.all(np.abs(out[:, 0]) <= 0.04 + 1e-12) and np.all(np.abs(out[:, 1]) <= 0.01 + 1e-12)
    assert np.corrcoef(out[:, 0], rel[:, 0])[0, 1] == pytest.approx(1.0)
    small = 0.3 * rel * [0.1, 0.1]
    assert np.array_equal(fit_in_box(small, (0.04, 0.01)), small)


def test_fit_of_a_heel_toe_demonstration_to_g1(demos, g1):
    """The scaled normal walk is too long for G1: the fit keeps a part of it that passes the test, records
    the binding constraint (joint or balance, with the cycle phase), and is deterministic."""
    d = demos["normal"]
    scaled = _scaled(d, g1)
    assert not evaluate(g1, scaled, GaitSize.of(scaled)).ok
    fit = fit_gait(g1, scaled, d)
    stride = {a.parameter: a for a in fit.adaptations}["stride"]
    assert 0.15 < stride.fraction < 1.0 and stride.kept < stride.scaled < stride.demonstrated
    assert stride.binding and ("limit" in stride.binding or "ZMP" in stride.binding or "reach" in stride.binding)
    assert "% of the cycle" in stride.binding or "standing" in stride.binding
    line = stride.line()
    assert line.startswith("stride ") and "→ scaled" in line and "%" in line
    assert fit.evaluation.ok and fit.evaluation.zmp_margin_m > 0
    assert evaluate(g1, scaled, fit.size, pelvis_offset_m=fit.pelvis_offset_m).ok   # at the hip height it chose
    # and its DMP walks, nominal and modulated, keep the multibody ZMP inside the support polygon
    assert verify_walks(g1, scaled, fit.size, pelvis_offset_m=fit.pelvis_offset_m).ok
    # the plan the stage makes from it walks (the IK reaches it) and the search is repeatable
    plan = make_plan(scaled, n_strides=2, size=fit.size, cop_box_m=cop_box(g1))
    assert plan.stride_length_m == pytest.approx(fit.size.stride_m)
    again = fit_gait(g1, scaled, d)
    assert again.fractions == fit.fractions and again.tests == fit.tests


@pytest.fixture(scope="module")
def default_demo(tmp_path_factory):
    """The robot-like demonstration exactly as `make all` builds it (every pass of raw/, auto events)."""
    from stages import events as events_stage

    root = tmp_path_factory.mktemp("default_demo")
    assert ingest_stage.cli(["-q", "--manifest", str(RAW / "trials.toml"), "--out", str(root / "trials")]) == 0
    assert events_stage.cli(["-q", "--method", "auto", "--trials", str(root / "trials"), "--out",
                             str(root / "events")]) == 0
    assert demo_stage.cli(["-q", "--condition", "robot-like", "--trials", str(root / "trials"), "--events-dir",
                           str(root / "events"), "-o", str(root / "demo.npz")]) == 0
    return load_demo(root / "demo.npz")


def test_default_demonstration_is_kept_whole_on_g1(default_demo, g1):
    """The default (flat-footed) demonstration walks on G1 as scaled: the fit changes nothing (one test of the
    plan, one of the DMP walks), so `make all`'s robot artifacts are those of the scaled demonstration."""
    d = default_demo
    fit = fit_gait(g1, _scaled(d, g1), d)
    assert fit.tests == 2 and all(v == pytest.approx(1.0) for v in fit.fractions.values())
    assert all(a.binding is None for a in fit.adaptations)
    assert all(a.line().endswith("(kept)") for a in fit.adaptations)


def test_user_caps_bound_the_fit(demos, g1):
    d = demos["robot-like"]
    fit = fit_gait(g1, _scaled(d, g1), d, caps={"stride_m": 0.2, "clearance_m": 0.03})
    assert fit.size.stride_m == pytest.approx(0.2) and fit.size.clearance_m == pytest.approx(0.03)
    stride = {a.parameter: a for a in fit.adaptations}["stride"]
    assert "cap" in stride.binding


def test_nothing_walkable_is_one_error(demos, g1):
    d = demos["robot-like"]
    with pytest.raises(FitError) as e:
        fit_gait(g1, _scaled(d, g1), d, pelvis_offset_m=0.3)  # the pelvis above the legs' reach
    assert "cannot walk" in e.value.problem and "g1" in e.value.problem


def _real_demo(rel: str, tmp_path):
    """The demonstration of one real capture of ../shared/data (skipped without it), as stages.retarget makes it:
    ingest → events (auto) → demo, subject 1.75 m."""
    from stages import events as events_stage
    from tests.conftest import shared_file

    t, e = tmp_path / "t" / "T.npz", tmp_path / "e" / "T.json"
    assert ingest_stage.cli(["-q", str(shared_file(rel)), "-o", str(t), "--condition", "normal",
                             "--height", "1.75"]) == 0
    assert events_stage.cli(["-q", str(t), "--method", "auto", "-o", str(e)]) == 0
    assert demo_stage.cli(["-q", str(t), "--events-dir", str(e.parent), "-o", str(tmp_path / "demo.npz")]) == 0
    return load_demo(tmp_path / "demo.npz")


def test_treadmill_stride_is_the_belt_travel(tmp_path):
    """On a treadmill the feet do not travel over the room: the stride is the stance foot's travel relative to
    the pelvis (the belt's), not the ~0 m between two strikes of a foot in the room."""
    d = _real_demo("gaitkit/fukuchi_WBDS19walkT01.c3d", tmp_path)
    speed = d.stride_length_m / d.cycle_time_s
    assert 0.2 < speed < 0.8 and d.cycle_time_s > 1.5   # a very slow walk on the belt (~2 s strides)


def _fake_fit_tests(monkeypatch, slack, verify):
    """fit_gait with its two tests replaced (analytic cases of the search itself, in milliseconds): the plan's
    test passes where ``slack(size, pelvis_offset_m)`` [m] is at least 0, its score graded by it as the real
    test's is."""
    from pipeline.transfer import fit as fit_mod

    def fake_evaluate(robot, scaled, size, *, pelvis_offset_m=0.0, **kw):
        x = slack(size, pelvis_offset_m) / 0.02
        return fit_mod.Evaluation(True, zmp_margin_m=0.01, score=x) if x >= 0 else \
            fit_mod.Evaluation(False, f"knee at its limit (offset {pelvis_offset_m:+.3f})", "position", score=x)

    monkeypatch.setattr(fit_mod, "evaluate", fake_evaluate)
    monkeypatch.setattr(fit_mod, "verify_walks", verify)


def _space(g1, scaled, **kw):
    from pipeline.transfer import fit as F

    opts = dict(caps={}, pelvis_offset_m=0.0, floor=0.1, min_cadence=0.5, search_height=True, keep_speed=True)
    return F.fit_space(g1, GaitSize.of(scaled), **{**opts, **kw})


def test_hip_height_search_lowers_the_pelvis_where_that_keeps_more(demos, g1, monkeypatch):
    """Where a lower pelvis lets the robot keep more of the stride (here, by construction, the tested stride
    within 0.3 - 2 × the offset over the leg of the scaled one), the search walks at the lowest hip height it
    may (the objective's hip term is small against the stride's), records the hip height and why; where the
    height buys nothing, the user's stays."""
    from pipeline.transfer.fit import HEIGHT_RANGE, Evaluation

    d = demos["robot-like"]
    scaled = _scaled(d, g1)
    full = GaitSize.of(scaled).stride_m
    leg = g1.leg_length_m
    _fake_fit_tests(monkeypatch, lambda size, off: full * (0.3 - 2 * off / leg) - size.stride_m * 1.2,
                    lambda *a, **k: Evaluation(True, zmp_margin_m=0.01))
    fit = fit_gait(g1, scaled, d)
    assert fit.pelvis_offset_m == pytest.approx(-HEIGHT_RANGE * leg, abs=0.05 * HEIGHT_RANGE * leg)
    hip = {a.parameter: a for a in fit.adaptations}["hip height"]
    assert hip.kept == pytest.approx(hip.scaled + fit.pelvis_offset_m) and hip.binding
    assert fit.fractions["stride"] > 0.3 / 1.2
    assert fit.size.stride_m * 1.2 <= full * (0.3 - 2 * fit.pelvis_offset_m / leg) + 1e-9   # feasible
    _fake_fit_tests(monkeypatch, lambda size, off: full * 0.3 - size.stride_m * 1.2,
                    lambda *a, **k: Evaluation(True, zmp_margin_m=0.01))
    fit = fit_gait(g1, scaled, d)
    assert abs(fit.pelvis_offset_m) <= 0.02 * HEIGHT_RANGE * leg


def test_a_fall_in_pybullet_cuts_the_search_to_a_narrower_gait(demos, g1, monkeypatch):
    """Where the nominal walk falls in PyBullet (here, by construction, while the step is wider than 0.15 m),
    the fall bounds the search by the failed gait and asks a narrower step times a slower rhythm by CUTS'
    factor, and the search walks again: the stride stays (the cut asks nothing of it); the objective takes
    the most of the step from the width (it weighs less than the cadence), the cadence gives the least a
    dimension must (EACH_SHARE of the step, fall after fall). A walk that always falls stops after
    TIGHTEN_ROUNDS rounds, not verified."""
    from pipeline.transfer.fit import CUTS, EACH_SHARE, TIGHTEN_ROUNDS, Evaluation

    d = demos["robot-like"]
    wide = replace_width(_scaled(d, g1), 0.2)
    calls = []

    def verify(robot, sc, size, **kw):
        calls.append((size.step_width_m, kw.get("simulate_strides")))
        if size.step_width_m > 0.15:
            return Evaluation(False, "the nominal walk fell in PyBullet at 4.20 s (trunk tilt) of 15.0 s",
                              "dynamics", 0.01)
        return Evaluation(True, zmp_margin_m=0.01, simulation={"fell": False, "distance_ratio": 0.99})

    _fake_fit_tests(monkeypatch, lambda size, off: 1.0, verify)
    fit = fit_gait(g1, wide, d, simulate=True, walk_strides=10)
    assert all(c[1] == 10 for c in calls) and 2 <= len(calls) <= TIGHTEN_ROUNDS + 1
    assert fit.passed and fit.simulation["fell"] is False
    a = {x.parameter: x for x in fit.adaptations}
    assert a["step width"].kept <= 0.15 < a["step width"].scaled and "PyBullet" in a["step width"].binding
    falls = len(calls) - 1
    assert a["stride"].fraction == pytest.approx(1.0)
    factor = CUTS["dynamics"][2]
    assert a["cadence"].fraction == pytest.approx(factor ** (EACH_SHARE * falls), rel=0.02)
    assert a["step width"].kept == pytest.approx(0.2 * factor ** ((1 - EACH_SHARE) * falls), rel=0.02)
    assert any("fell in PyBullet" in n for n in fit.notes)
    calls.clear()
    _fake_fit_tests(monkeypatch, lambda size, off: 1.0,
                    lambda *a, **k: Evaluation(False, "the nominal walk fell in PyBullet", "dynamics", 0.01))
    fit = fit_gait(g1, wide, d, simulate=True, walk_strides=10)
    assert not fit.passed and any("still fail" in n for n in fit.notes)


def replace_width(demo, width_m: float):
    """``demo`` with its step width set to ``width_m`` [m]."""
    from dataclasses import replace

    return replace(demo, step_width_m=width_m)


def test_a_real_capture_fits_talos(tmp_path):
    """A real lab's heel-toe walk (PiG_Motion3_FF, 1.34 m strides) on Talos with no config change: the fit
    keeps a part whose plan passes and whose DMP walks (nominal and modulated) keep the multibody ZMP inside
    the support polygon, and names what bound the stride. (The PyBullet walk of the same trial on G1 is in
    tests/stages/test_retarget_check.py; the whole table is `make survey`'s.)"""
    d = _real_demo("btk/PiG_Motion3_FF.c3d", tmp_path)
    talos = load_robot("talos", robots_dir=ROOT / "robots")
    fit = fit_gait(talos, _scaled(d, talos), d)
    assert fit.passed and fit.evaluation.ok
    stride = {a.parameter: a for a in fit.adaptations}["stride"]
    assert 0.1 < stride.fraction < 1.0 and stride.binding
    assert fit.size.stride_m > 0.3      # [m]: a real stride on a 1.75 m robot, not a shuffle


def _speed_model(full, ratio_at_scaled_cadence, reach=None):
    """A model of :func:`pipeline.transfer.fit.evaluate` whose limits are a joint speed (the worst ratio to its
    limit is ``ratio_at_scaled_cadence(size)`` × the cadence fraction; above 1 the test fails) and, with
    ``reach``, the tested stride (× 1.2 headroom) within ``reach`` × the scaled one. Scores graded as the
    real test's."""
    from pipeline.transfer import fit as F

    def model(robot, demo, size, **kw):
        ratio = ratio_at_scaled_cadence(size) * full.cycle_time_s / size.cycle_time_s
        if reach is not None and size.stride_m * 1.2 > reach * full.stride_m:
            return F.Evaluation(False, "the right leg out of reach at 40 % of the cycle", "reach",
                                score=-1.0 - (size.stride_m * 1.2 - reach * full.stride_m) / 0.02)
        if ratio > 1.0:
            return F.Evaluation(False, "a joint at its velocity limit", "velocity", velocity_ratio=ratio,
                                score=1.0 - ratio)
        return F.Evaluation(True, None, None, 0.05, ratio, score=1.0 - ratio)
    return model


def _true_optimum(space, feasible_on_boundary, grid):
    """The least objective over the points ``feasible_on_boundary(x)`` gives for each ``x`` of ``grid`` (a
    one-parameter family along the binding constraint: the known optimum, up to the grid's spacing)."""
    from pipeline.transfer.search import objective

    return min(objective(space, {**space.start, **feasible_on_boundary(x)}) for x in grid)


def test_joint_speeds_trade_clearance_for_cadence(demos, g1, monkeypatch):
    """Known truth from a model of the test: the worst joint speed ratio is (0.6 + 4 × clearance [m]) × the
    cadence fraction, nothing else binds. The search's answer is feasible, on the constraint, and within 1 %
    of the objective's true optimum along it (found by a dense scan), where the old rule (clearance down to
    0.1 m, the cadence kept) and the cadence cut alone (clearance kept) both lie above it."""
    from pipeline.transfer import fit as F
    from pipeline.transfer.search import objective

    scaled = _scaled(demos["normal"], g1)
    full = GaitSize.of(scaled)
    assert full.clearance_m > 0.12
    monkeypatch.setattr(F, "evaluate", _speed_model(full, lambda size: 0.6 + 4.0 * size.clearance_m))
    monkeypatch.setattr(F, "verify_walks", lambda *a, **k: F.Evaluation(True))
    fit = fit_gait(g1, scaled, demos["normal"], steps=8)
    ratio = (0.6 + 4.0 * fit.size.clearance_m) * fit.fractions["cadence"]
    assert 0.97 <= ratio <= 1.0 + 1e-9
    space, _ = _space(g1, scaled)
    on = lambda fc: {"clearance": fc, "cadence": 1.0 / (0.6 + 4.0 * fc * full.clearance_m)}  # noqa: E731
    lo = space.bounds["clearance"][0]
    best = _true_optimum(space, on, np.linspace(lo, 1.0, 2001))
    got = objective(space, {**space.start, **{k: fit.fractions[k] for k in ("stride", "clearance", "cadence")},
                            "hip_height": fit.pelvis_offset_m})
    assert got <= best + 0.01 * max(best, 1e-3)
    assert best < min(objective(space, {**space.start, **on(0.1 / full.clearance_m)}),
                      objective(space, {**space.start, **on(1.0)}))
    assert {a.parameter: a for a in fit.adaptations}["clearance"].binding == "a joint at its velocity limit"


def test_the_pelvis_bob_gives_way_to_the_cadence(demos, g1, monkeypatch):
    """Model: the worst joint speed ratio is (0.5 + the bob factor) × the cadence fraction. The pelvis'
    oscillation weighs little in the objective: the search lowers it and keeps nearly the whole cadence, within
    1 % of the true optimum along the constraint."""
    from pipeline.transfer import fit as F
    from pipeline.transfer.search import objective

    scaled = _scaled(demos["normal"], g1)
    full = GaitSize.of(scaled)
    monkeypatch.setattr(F, "evaluate", _speed_model(full, lambda size: 0.5 + size.bob))
    monkeypatch.setattr(F, "verify_walks", lambda *a, **k: F.Evaluation(True))
    fit = fit_gait(g1, scaled, demos["normal"], steps=8)
    assert fit.fractions["stride"] == pytest.approx(1.0) and fit.fractions["cadence"] > 0.9
    assert fit.fractions["hip_height_oscillation"] < 0.6
    space, _ = _space(g1, scaled)
    best = _true_optimum(space, lambda b: {"hip_height_oscillation": b, "cadence": 1.0 / (0.5 + b)},
                         np.linspace(0.0, 1.0, 2001))
    got = objective(space, {**space.start, "cadence": fit.fractions["cadence"], "clearance": fit.fractions["clearance"],
                            "hip_height_oscillation": fit.fractions["hip_height_oscillation"],
                            "hip_height": fit.pelvis_offset_m})
    assert got <= best + 0.01 * max(best, 1e-3)


def test_a_stride_cut_by_reach_walks_faster_to_keep_the_speed(demos, g1, monkeypatch):
    """Known truth from a model of the test: the tested stride (× 1.2 headroom) must stay within 0.6 × the
    scaled one (so 0.5 is kept); the worst joint speed ratio is 0.5 × the cadence fraction. The objective's
    optimum along the reach limit is the cadence e^(-0.8 ln 0.5) = 0.5^-0.8 (speed weighing 4, stride and
    cadence 1 each), within the rhythm's ceiling. A user's stride cap is a choice: no quicker rhythm for it;
    and --keep-cadence keeps the scaled rhythm."""
    from pipeline.transfer import fit as F

    d = demos["robot-like"]
    scaled = _scaled(d, g1)
    full = GaitSize.of(scaled)
    monkeypatch.setattr(F, "evaluate", _speed_model(full, lambda size: 0.5, reach=0.6))
    monkeypatch.setattr(F, "verify_walks", lambda *a, **k: F.Evaluation(True))
    fit = fit_gait(g1, scaled, d, steps=8)
    ceiling = F.CADENCE_CEILING * np.sqrt(F.CADENCE_CEILING_LEG_M / g1.leg_length_m) / (120.0 / full.cycle_time_s)
    assert fit.fractions["stride"] == pytest.approx(0.5, abs=0.01)
    want = min(fit.fractions["stride"] ** -0.8, ceiling, 2.0)
    assert fit.fractions["cadence"] == pytest.approx(want, rel=0.03)
    cadence = {a.parameter: a for a in fit.adaptations}["cadence"]
    assert cadence.fraction > 1.0 and "raised to keep the scaled speed" in cadence.binding
    capped = fit_gait(g1, scaled, d, steps=8, caps={"stride_m": 0.4 * full.stride_m})
    assert capped.fractions["cadence"] == pytest.approx(1.0, abs=0.01)
    assert "cap" in {a.parameter: a for a in capped.adaptations}["stride"].binding
    assert fit_gait(g1, scaled, d, steps=8, keep_speed=False).fractions["cadence"] <= 1.0 + 1e-9
    again = fit_gait(g1, scaled, d, steps=8)
    assert again.fractions == fit.fractions and again.tests == fit.tests     # deterministic
