"""The single demonstration (ch. 6.4), the scaling rules (ch. 6.1.1) and the walking plan."""
from __future__ import annotations

import numpy as np
import pytest

from conftest import ROOT, shared_file
from pipeline.gait.preprocess import preprocess
from pipeline.gait.strides import find_strides
from pipeline.io.manifest import load_manifest
from pipeline.io.readers import read_trial
from pipeline.transfer.demo import N, extract_demonstration, make_periodic, other_leg
from pipeline.transfer.scaling import make_plan, scale_demonstration, scale_factors

RAW = ROOT / "raw"


def _items(condition: str):
    m = load_manifest(RAW / "trials.toml")
    out = []
    for e in m.trials:
        if e.condition != condition or e.export_of:
            continue
        t = read_trial(e.path)
        t.subject_height_m, t.subject_mass_kg, t.condition = e.subject.height_m, e.subject.mass_kg, e.condition
        t.meta["subject_extra"] = e.subject.extra
        t = preprocess(t)
        ev = [{"side": x.side, "kind": x.kind, "time_s": x.time_s} for x in t.events]
        out.append((t, find_strides(ev, t_first=t.times[0], t_last=t.times[-1]).kept))
    return out


@pytest.fixture(scope="module")
def items():
    return _items("robot-like")


@pytest.fixture(scope="module")
def demo(items):
    return extract_demonstration(items, "robot-like")


def test_the_demonstration_holds_one_trial_at_a_time(items, demo):
    """Trials one at a time (issue 19: an archive's demonstration in bounded memory): fed by a generator,
    extract_demonstration holds at most the trial it has just used while the next one loads (its loop variable),
    never the ones before, and gives the demonstration it gives from the list."""
    import copy
    import gc
    import weakref

    refs = []

    def one_at_a_time():
        for t, strides in items:
            gc.collect()
            assert all(r() is None for r in refs[:-1]), "an earlier trial is still held"
            t = copy.deepcopy(t)   # a trial of its own, as a stage loads it, that only the consumer refers to
            refs.append(weakref.ref(t))
            yield t, strides
            del t

    streamed = extract_demonstration(one_at_a_time(), "robot-like")
    assert len(refs) == len(items) >= 2
    for k in ("sole", "ankle", "cop", "pelvis_height", "lift"):
        assert np.array_equal(getattr(streamed, k), getattr(demo, k)), k
    assert streamed.cop_source == demo.cop_source and streamed.n_strides == demo.n_strides


def test_demonstration_is_periodic_and_flat_footed(demo):
    assert demo.n_strides >= 20 and demo.cop_source.startswith("plates")
    for x in (demo.sole, demo.ankle, demo.cop, demo.pelvis_height):
        assert np.allclose(x[0], x[-1])
    stance = (demo.phase > 0.05) & (demo.phase < demo.off - 0.08)
    assert np.all(demo.sole[stance, 2] < 0.004)                 # the stance foot is on the floor
    assert 0.10 < demo.sole[:, 2].max() < 0.17                  # robot-like clearance (Table 5-3: 13.4 cm)
    assert 0.95 < demo.cycle_time_s < 1.05 and 0.45 < demo.stride_length_m < 0.55
    assert 0.58 < demo.off < 0.66                                # stance ≈ 62 %


def test_demonstration_cop_moves_between_the_feet(demo):
    right = other_leg(demo.sole)
    ss_left = (demo.phase > demo.opposite_off + 0.03) & (demo.phase < demo.opposite_strike - 0.03)
    # in left single support the CoP is under the left foot: laterally at its sole, within a foot length
    assert np.all(np.abs(demo.cop[ss_left, 1] - demo.sole[ss_left, 1]) < 0.03)
    assert np.all(np.abs(demo.cop[ss_left, 0] - demo.sole[ss_left, 0]) < 0.15)
    ss_right = (demo.phase > demo.off + 0.03) & (demo.phase < 0.97)
    assert np.all(np.abs(demo.cop[ss_right, 1] - right[ss_right, 1]) < 0.03)


def test_make_periodic_removes_the_seam():
    x = np.linspace(0, 1, N) + np.sin(np.linspace(0, 2 * np.pi, N))
    y = make_periodic(x)
    assert y[0] == y[-1] and np.max(np.abs(np.diff(y))) < 0.1


def test_scaling_rules():
    s = scale_factors(1.85, 0.98, 0.19, 1.32, 0.69, 0.24, "height")
    assert s.vertical == pytest.approx(1.32 / 1.85) and s.lateral == pytest.approx(0.24 / 0.19) and s.time == 1
    f = scale_factors(1.85, 0.98, 0.19, 1.32, 0.69, 0.24, "froude")
    assert f.vertical == pytest.approx(0.69 / 0.98) and f.time == pytest.approx(np.sqrt(0.69 / 0.98))
    with pytest.raises(ValueError):
        scale_factors(1.85, 0.98, 0.19, 1.32, 0.69, 0.24, "bogus")


def test_plan_keeps_stance_feet_still_and_on_the_floor(demo):
    s = scale_factors(1.85, 0.98, demo.hip_width_m, 1.32, 0.69, 0.24)
    plan = make_plan(scale_demonstration(demo, s), n_strides=4)
    assert len(plan.footholds) == 2 * 4 + 1
    for side, feet in (("left", plan.left), ("right", plan.right)):
        on = (plan.support == side) | (plan.support == "double")
        assert np.all(feet[on, 2] == 0.0)
        # a foot on the floor does not move
        for a, b in _runs(on):
            assert np.ptp(feet[a:b + 1, 0]) == 0.0
    assert plan.t[0] == 0 and np.allclose(plan.cop[0], 0.5 * (plan.left[0, :2] + plan.right[0, :2]))
    assert plan.stride_length_m == pytest.approx(demo.stride_length_m * s.vertical)
    assert np.isclose(plan.cycle_time_s, demo.cycle_time_s)  # cadence kept (rule 3)


def _runs(mask):
    d = np.diff(np.concatenate([[0], mask.astype(int), [0]]))
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1) - 1))


def test_demonstration_from_a_real_normal_trial():
    """Users retarget their own recordings: the chain also runs from a real normal-gait trial."""
    t = read_trial(shared_file("gaitalytics/test_small.c3d"))
    t.subject_height_m, t.subject_mass_kg = 1.75, 70.0
    t = preprocess(t)
    ev = [{"side": e.side, "kind": e.kind, "time_s": e.time_s} for e in t.events]
    strides = find_strides(ev, t_first=t.times[0], t_last=t.times[-1]).kept
    d = extract_demonstration([(t, strides)], "normal")
    assert d.subject_height_m == 1.75
    assert d.n_strides >= 1 and 0.9 < d.cycle_time_s < 1.4 and 0.9 < d.stride_length_m < 1.6
    from pipeline.transfer.ik import IKTargets, solve_ik
    from pipeline.transfer.lipm import SineHeight, cog_from_cop
    from pipeline.transfer.robot import load_robot

    robot = load_robot("g1", robots_dir=ROOT / "robots")
    s = scale_factors(d.subject_height_m, d.subject_leg_m, d.hip_width_m, robot.height_m, robot.leg_length_m,
                      robot.hip_width_m)
    scaled = scale_demonstration(d, s)
    # a person's normal stride is too long for the robot: the fit finds what it can walk, with no cap set
    from pipeline.transfer.fit import cop_box, fit_gait, plan_cog, plan_targets
    from pipeline.transfer.ik import solve_ik

    fit = fit_gait(robot, scaled, d)
    stride = fit.adaptations[0]
    assert stride.parameter == "stride" and 0.1 < stride.fraction < 1.0 and stride.binding
    assert "→ scaled" in stride.line() and "%" in stride.line()
    plan = make_plan(scaled, n_strides=3, size=fit.size, cop_box_m=cop_box(robot))
    assert np.isfinite(plan.cop).all() and np.isfinite(plan.left).all()
    # … and on to the robot's joints, as the stages do
    cog, _, _ = plan_cog(robot, plan)
    res = solve_ik(robot, plan_targets(plan, cog))
    summary = res.summary()
    assert summary["foot_pos_err_m"] <= 1e-3 and summary["cog_err_m"] <= 1e-3
