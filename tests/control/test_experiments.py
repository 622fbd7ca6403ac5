"""Short versions of the ch. 7 experiments on G1 in PyBullet, and the experiments stage."""
from __future__ import annotations

import json
import logging
import shutil
from types import SimpleNamespace

import pytest

pytest.importorskip("pybullet")

from pipeline.control import experiments as E  # noqa: E402
from pipeline.validate.pybullet_check.balance import Balance  # noqa: E402


def test_calibration_walks_at_the_demonstrated_speed(lab):
    cal = lab.calibration
    demo_speed = lab.gait.nominal["step_length"] * lab.gait.nominal["cadence"] / 60.0
    assert cal["speed_mps"] == pytest.approx(demo_speed, rel=0.1)
    assert 0.0 <= cal["contact_phase_rad"] < 0.15        # the feet land where the demonstration strikes
    assert len(lab.landings("left")) >= 4


def test_two_blocks_walked_over(lab):
    out = E.two_blocks.run(lab, short=True)
    assert out["outcome"] == "ok", out["figures"]
    assert len(out["boxes"]) == 2 and out["thesis"] and out["series"]["t"]


def test_narrow_path_side_steps_until_centred_and_through(lab):
    out = E.narrow_path.run(lab, short=True)
    f = out["figures"]
    assert out["outcome"] == "ok" and f["through_opening"], f
    assert f["touched"] == 0 and f["side_steps"] >= 2
    assert abs(f["lateral_shift_m"] - f["planned_shift_m"]) < 0.06


def test_stairs_completed_with_phase_reset(lab):
    """7.5.1: with the reset on early contacts the robot walks up and down the stairs and on past them."""
    out = E.stairs.run(lab, short=True)
    w, wo = out["figures"]["with_reset"], out["figures"]["without_reset"]
    assert w["resets"] > 0 and wo["resets"] == 0 and w["early_contacts"] > 0
    assert out["outcome"] == "ok" and w["completed"] and not w["fell"], w
    assert "perception_seeds" not in out["figures"]                  # the seed sweep is the full run's


def test_step_over_clears_five_centimetres(lab):
    out = E.step_over.run(lab, short=True)
    f = out["figures"]
    assert out["outcome"] == "ok" and f["max_height_m"] >= 0.05, f["trials"]      # the thesis' 5 cm
    assert out["boxes"] and out["series"]["t"] and not out["series"]["fell"]


def test_experiments_stage_writes_json_and_png_and_the_robot_turns(lab, g1_walk_folder, tmp_path, capsys, caplog):
    from stages import experiments as stage

    out = tmp_path / "robots"
    (out / "g1").mkdir(parents=True)
    for f in ("walk_nominal.npz", "walk_nominal.json"):
        shutil.copy(g1_walk_folder / "g1" / f, out / "g1" / f)
    with caplog.at_level(logging.INFO, logger="stages.experiments"):
        # the mesh renders are test_experiment_renders' (this test's time stays as it was)
        # --balance: turn has no run with the balance layer, and says so (test_push_experiment and
        # test_balance_experiments for those that have)
        assert stage.cli(["turn", "--short", "--no-render", "--balance", "--out", str(out)]) == 0
    # its progress, not on a terminal: plain lines (which simulation of how many), no bar's control characters
    assert "experiment 1 of 1, turn" in caplog.text and "turn: 1/1 simulations" in caplog.text
    assert "turn: open loop only (the balance layer is measured in: step_up, stairs, push)" in caplog.text
    assert not any(c in capsys.readouterr().err for c in "\r\x1b")
    doc = json.loads((out / "g1" / "experiments" / "turn.json").read_text())
    assert doc["schema"] == "experiment/1" and doc["name"] == "turn" and doc["short"] is True
    # 7.4.3: the robot curves around the obstacle and back, untouched
    f = doc["figures"]
    assert doc["outcome"] == "ok" and f["touched"] == 0
    assert f["max_heading_deg"] > 15.0 and abs(f["final_heading_deg"]) < 5.0
    assert f["cog_lateral_at_obstacle_m"] > 0.2
    assert "wall_s" not in json.dumps(doc)               # same inputs, same bytes
    assert (out / "g1" / "experiments" / "turn.png").stat().st_size > 1000
    assert stage.cli(["-q", "jump", "--out", str(out)]) == 2
    assert "unknown experiment" in capsys.readouterr().err
    (out / "g1" / "walk_nominal.npz").unlink()
    assert stage.cli(["-q", "turn", "--out", str(out)]) == 2
    assert "walk_nominal.npz" in capsys.readouterr().err


# -- with the balance layer (issue 21): step-up and stairs pass it to every run of their second set, beside the open
# loop in the same run, into figures.balance. The searches and walks are stubbed (what each receives is the point);
# one short real run stands in for the figures' walk.


@pytest.fixture(scope="module")
def short_result(lab):
    return lab.run(duration_s=0.3)


def _walk(calls, short_result, good=True):
    def run_terrain(lab, boxes, strategy, **kw):
        calls.append({"strategy": strategy, **kw})
        return short_result, SimpleNamespace(log=[]), good
    return run_terrain


class _Checkpoint:
    def __init__(self, balance):
        self.balance, self.released = balance, False

    def release(self):
        self.released = True


def test_step_up_bisects_the_strategies_again_with_the_layer(lab, short_result, monkeypatch):
    """Its own approach checkpoint with the layer, the three strategies' searches from it with the layer, the open
    loop's from its own; the heights of each in figures.balance; none of that without the layer."""
    searches, walks, cps = [], [], []

    def approach(lab_, landing, reset, balance=None):
        cps.append(_Checkpoint(balance))
        return cps[-1]

    def search(lab_, kind, strategy, iters, resume=None, balance=None):
        searches.append((kind, strategy, resume, balance))
        h = {"none": 0.004, "rhythmic": 0.02, "discrete": 0.05, "rhythmic_flat": 0.01}.get(strategy)
        if kind == "footprint":
            return {"height_m": 0.02, "scale": 0.5, "trials": [], "size_m": [0.1, 0.038]}
        return {"max_height_m": h + (0.01 if balance else 0.0), "bounded": True, "trials": []}

    monkeypatch.setattr(E.step_up, "approach_checkpoint", approach)
    monkeypatch.setattr(E.step_up, "_search", search)
    monkeypatch.setattr(E.step_up, "run_terrain", _walk(walks, short_result))
    layer = Balance()
    out = E.step_up.run(lab, short=True, jobs=1, balance=layer)
    open_cp, layer_cp = cps
    assert open_cp.balance is None and layer_cp.balance is layer and open_cp.released and layer_cp.released
    assert sorted(s for k, s, r, b in searches if b is None and k == "height") == sorted(E.step_up.STRATEGIES)
    assert all(r is layer_cp for k, s, r, b in searches if b is layer)
    assert all(r is open_cp for k, s, r, b in searches if b is None)
    assert sorted(s for k, s, r, b in searches if b is layer) == sorted(E.step_up.STRATEGIES)
    f = out["figures"]
    assert f["max_height_m"] == {"none": 0.004, "rhythmic": 0.02, "discrete": 0.05}
    assert f["balance"]["max_height_m"] == pytest.approx({"none": 0.014, "rhythmic": 0.03, "discrete": 0.06})
    assert f["balance"]["settings"] == layer.as_dict() and walks[-1].get("balance") is None   # the figure's walk
    assert E.step_up.runs(lab, True, balance=True) > E.step_up.runs(lab, True)
    cps.clear()
    assert "balance" not in E.step_up.run(lab, short=True, jobs=1)["figures"] and len(cps) == 1


def test_stairs_are_walked_again_with_the_layer(lab, short_result, monkeypatch):
    """Each walk of the short run again with the layer, after the open loop's; their outcomes in
    figures.balance."""
    walks = []
    monkeypatch.setattr(E.stairs, "_stairs_scene", lambda lab_: (0.26, [], []))
    monkeypatch.setattr(E.stairs, "run_terrain", _walk(walks, short_result))
    layer = Balance()
    out = E.stairs.run(lab, short=True, jobs=1, balance=layer)
    assert [(w["reset"], w["balance"]) for w in walks] == [(True, None), (False, None), (True, layer),
                                                          (False, layer)]
    f = out["figures"]
    assert f["balance"]["settings"] == layer.as_dict()
    assert f["balance"]["with_reset"]["completed"] is True and f["balance"]["without_reset"]["completed"] is True
    assert set(f) - {"balance"} == set(E.stairs.run(lab, short=True, jobs=1)["figures"])
    assert E.stairs.runs(lab, True, balance=True) == 1 + 2 * 2 and E.stairs.runs(lab, False) == 1 + 2 + 14
