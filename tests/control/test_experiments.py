"""Short versions of the ch. 7 experiments on G1 in PyBullet, and the experiments stage."""
from __future__ import annotations

import json
import shutil

import pytest

pytest.importorskip("pybullet")

from pipeline.control import experiments as E  # noqa: E402


def test_calibration_walks_at_the_demonstrated_speed(lab):
    cal = lab.calibration
    demo_speed = lab.gait.nominal["step_length"] * lab.gait.nominal["cadence"] / 60.0
    assert cal["speed_mps"] == pytest.approx(demo_speed, rel=0.1)
    assert 0.0 <= cal["contact_phase_rad"] < 0.15        # the feet land where the demonstration strikes
    assert len(lab.landings("left")) >= 4


def test_push_phase_reset_raises_the_forward_force(lab):
    out = E.push(lab, short=True, jobs=2)
    g = {x["direction"]: x for x in out["figures"]["gains"]}
    print(out["figures"]["gains"], out["figures"]["delay_sweep"])
    assert g["forward"]["with_n"] > g["forward"]["without_n"]        # Fig. 7.20's shape at mid-swing
    assert out["figures"]["fig_7_21"]["phase_difference_max_deg"] > 185.0   # the reset moves the phase offset
    assert len(out["series"]["with_reset"]["t"]) > 100


def test_turn_curves_around_the_obstacle_and_back(lab):
    out = E.turn(lab, short=True)
    f = out["figures"]
    assert out["outcome"] == "ok" and f["touched"] == 0
    assert f["max_heading_deg"] > 15.0 and abs(f["final_heading_deg"]) < 5.0
    assert f["cog_lateral_at_obstacle_m"] > 0.2


def test_step_up_short_reports_each_strategy(lab):
    out = E.step_up(lab, short=True)
    m = out["figures"]["max_height_m"]
    assert set(m) == set(E.STRATEGIES)
    assert m["none"] is None or m["none"] < 0.01          # without modulation a centimetre is too much (7.3.1)
    assert out["outcome"] in ("ok", "failed") and out["series"]["t"]


@pytest.mark.parametrize("name", ["two_blocks", "stairs", "narrow_path", "step_over"])
def test_other_experiments_run_and_report(lab, name):
    out = E.EXPERIMENTS[name](lab, short=True)
    assert out["outcome"] in ("ok", "failed")
    assert out["boxes"] and out["thesis"] and out["series"]["t"]


def test_experiments_stage_writes_json_and_png(lab, g1_walk_folder, tmp_path, capsys):
    from stages import experiments as stage

    out = tmp_path / "robots"
    (out / "g1").mkdir(parents=True)
    for f in ("walk_nominal.npz", "walk_nominal.json"):
        shutil.copy(g1_walk_folder / "g1" / f, out / "g1" / f)
    assert stage.cli(["-q", "turn", "--short", "--out", str(out)]) == 0
    doc = json.loads((out / "g1" / "experiments" / "turn.json").read_text())
    assert doc["schema"] == "experiment/1" and doc["name"] == "turn" and doc["short"] is True
    assert (out / "g1" / "experiments" / "turn.png").stat().st_size > 1000
    assert stage.cli(["-q", "jump", "--out", str(out)]) == 2
    assert "unknown experiment" in capsys.readouterr().err
    (out / "g1" / "walk_nominal.npz").unlink()
    assert stage.cli(["-q", "turn", "--out", str(out)]) == 2
    assert "walk_nominal.npz" in capsys.readouterr().err
