"""The push experiment of ch. 7.5.2 (short version) on G1 in PyBullet: its own file, so that `make test`'s
workers (one test file each at a time) run it beside the other experiments."""
from __future__ import annotations

import logging

import numpy as np

import pytest

pytest.importorskip("pybullet")

from pipeline.control import experiments as E  # noqa: E402
from pipeline.progress import Progress  # noqa: E402


def test_push_phase_reset_raises_the_forward_force(lab):
    total = E.push.runs(lab, True)
    try:
        with Progress(total, "push", logging.getLogger("tests")) as lab.progress:
            out = E.push.run(lab, short=True, jobs=2)
        counted = lab.progress.n
    finally:
        lab.progress = None
    assert 0 < counted <= total          # its progress' total bounds the simulations it ran (forked ones too)
    g = {x["direction"]: x for x in out["figures"]["gains"]}
    assert g["forward"]["with_n"] > g["forward"]["without_n"]        # Fig. 7.20's shape, early swing
    assert g["forward"]["early_contacts_with_reset"] >= 1             # the gain comes from resets
    assert out["figures"]["fig_7_21"]["phase_difference_max_deg"] > 185.0   # the reset moves the phase offset
    assert len(out["series"]["with_reset"]["t"]) > 100


def test_a_push_trial_continued_from_its_instant_is_the_trial_walked_whole(lab):
    """The push trials of one instant share the unperturbed walk up to it (a Checkpoint: PyBullet's saveState
    and a copy of the controller, and of the balance layer's state when it runs); continued from it, a trial is
    the trial walked from the hand-over, to the bit: every series and every contact, with and without phase reset,
    and with the balance layer."""
    from pipeline.control.sim import Push

    from pipeline.validate.pybullet_check.balance import Balance

    t_push, after = 0.35, 0.6
    for reset, layer in ((False, None), (True, None), (True, Balance())):   # the balance layer's state too
        pre = lab.run(duration_s=t_push + 0.05, phase_reset=reset, checkpoints=[t_push], balance=layer)
        cp = pre.checkpoints[t_push]
        assert cp.t < t_push and cp.t + lab.settings.dt >= t_push - 1e-9   # the step whose physics reaches it
        kw = dict(duration_s=t_push + after, pushes=[Push(t_push, (80.0, 0.0))], phase_reset=reset, balance=layer)
        whole, resumed = lab.run(**kw), lab.run(**kw, resume=cp)
        again = lab.run(**kw, resume=cp)                                  # a checkpoint serves many trials
        cp.release()
        assert whole.fell == resumed.fell and whole.contacts == resumed.contacts == again.contacts
        for k, v in whole.series.items():
            assert np.array_equal(v, resumed.series[k]) and np.array_equal(v, again.series[k]), k
        assert np.abs(whole.series["push"]).max() == 80.0                 # the push was applied
    pre = lab.run(duration_s=0.2, phase_reset=False, checkpoints=[0.1])
    with pytest.raises(ValueError, match="its settings"):
        lab.run(duration_s=0.3, phase_reset=True, resume=pre.checkpoints[0.1])
    with pytest.raises(ValueError, match="its own balance layer"):
        lab.run(duration_s=0.3, phase_reset=False, resume=pre.checkpoints[0.1], balance=Balance())


def test_with_the_balance_layer_each_instant_is_bisected_again_beside_the_open_loop(lab, monkeypatch):
    """push.run(balance=...) bisects every instant and direction twice more, with the layer (without and with
    phase reset), in the same run, and compares them with the open loop without reset; the open-loop figures come
    from the open-loop cases alone (without the layer the run is test_push_phase_reset_raises_the_forward_force's).
    The bisection is stubbed (forces by case: 100 N, +20 with reset, +30 with the layer), and one short real run
    stands in for Fig. 7.21's two."""
    from pipeline.validate.pybullet_check.balance import Balance

    calls, fig_runs = [], []
    stand_in = lab.run(duration_s=0.3)
    monkeypatch.setattr(lab, "run", lambda **kw: fig_runs.append(kw) or stand_in)

    def bisect(lab_, cases, hi, iters, jobs, after, layer=None):
        calls.append((list(cases), layer))
        return [{"max_force_n": 100.0 + 20.0 * r + 30.0 * b, "bounded": True, "early_contacts": 1}
                for t, s, r, d, b in cases]

    monkeypatch.setattr(E.push, "_bisect_many", bisect)
    layer = Balance()
    on = E.push.run(lab, short=True, jobs=1, balance=layer)
    assert calls[0][1] is layer and sorted({(c[2], c[4]) for c in calls[0][0]}) == [
        (False, False), (False, True), (True, False), (True, True)]
    assert all(not c[4] for c in calls[1][0])            # the Δt sweep: open loop
    bal = on["figures"]["balance"]
    assert bal["settings"] == layer.as_dict() and bal["instants"] == 1
    (g,) = bal["gains"]
    assert (g["open_loop_n"], g["layer_n"], g["layer_and_reset_n"], g["gain_n"]) == (100.0, 130.0, 150.0, 50.0)
    assert bal["instants_raised"] == 1 and bal["instants_raised_by_layer_alone"] == 1
    # the open-loop figures: from the open-loop cases only, their table rows as a run without the layer writes them
    (open_gain,) = on["figures"]["gains"]
    assert (open_gain["without_n"], open_gain["with_n"]) == (100.0, 120.0)
    assert on["figures"]["fig_7_21"]["force_n"] == 120.0
    table = on["figures"]["table"]
    assert [r["max_force_n"] for r in table if "balance" not in r] == [100.0, 120.0]
    assert [r["max_force_n"] for r in table if r.get("balance")] == [130.0, 150.0]
    assert E.push.runs(lab, True, balance=True) > E.push.runs(lab, True)
    assert [(k["phase_reset"], k.get("balance")) for k in fig_runs] == [(False, None), (True, None)]   # open loop


def test_the_layer_s_step_adjustment_survives_a_backward_push_the_open_loop_does_not(lab):
    """Late in the step (0.3 s after the left foot-off, the seventh of the full run's 16 instants) a backward push
    of 240 N for 0.1 s: the open loop falls with phase reset (its largest in the full run: 219 N), the balance
    layer with its step adjustment walks on (shorter steps towards the capture point; full run: 261 N), and
    without the step adjustment the layer falls too (167 N, 4 bisection steps): what raises the backward pushes
    is the step adjustment. 240 N is midway, about 20 N from either threshold."""
    from pipeline.validate.pybullet_check.balance import Balance

    t_off, instants, *_ = E.push._plan(lab, False)
    t = instants[6]
    assert t - t_off == pytest.approx(0.3, abs=1e-3)   # the instants are rounded to the ms

    def survived(layer):
        return E.push._push_trial(lab, t, -240.0, True, 0.0, 2.5, layer)[0]

    assert not survived(None)
    assert survived(Balance())
    assert not survived(Balance(step_gain=0.0))


def test_the_layer_with_every_gain_zero_is_the_open_loop_to_the_bit(lab):
    """Issue 21, layer off: under the controller the layer changes a run only through its gains; with the foot
    force control, the ankles, the DCM feedback and the step adjustment all at zero, a pushed run with phase
    reset is the open loop's, every recorded series and contact the same."""
    from pipeline.control.sim import Push
    from pipeline.validate.pybullet_check.balance import Balance

    kw = dict(duration_s=2.0, pushes=[Push(1.0, (60.0, 0.0))], phase_reset=True)
    off = lab.run(**kw)
    zero = lab.run(**kw, balance=Balance(foot_force_gain=0.0, step_gain=0.0, dcm_gain=0.0, ankle_roll_gain=0.0,
                                         ankle_pitch_gain=0.0))
    assert off.contacts == zero.contacts and off.fell == zero.fell
    arrays = {k for k, v in off.series.items() if isinstance(v, np.ndarray)}
    assert arrays and arrays == {k for k, v in zero.series.items() if isinstance(v, np.ndarray)}
    for k in sorted(arrays):
        assert off.series[k].tobytes() == zero.series[k].tobytes(), k
    # and a layer that acts does change it (the comparison can fail)
    on = lab.run(**kw, balance=Balance())
    assert any(off.series[k].tobytes() != on.series[k].tobytes() for k in arrays)
