"""Range sweep (thesis Table 6-1): the bisection finds the threshold, the fixed values are scaled to the robot,
and the stage writes the table from a short real run."""
from __future__ import annotations

import csv
import json
import math

import pytest

from pipeline.validate import sweep as S


def test_bisection_finds_the_threshold(monkeypatch):
    limit = 0.137
    monkeypatch.setattr(S, "try_value", lambda robot, gait, fixed, varied, v, strides, **kw:
                        S.TriedValue(v, v <= limit, "walked" if v <= limit else "fell"))
    res = S.bisect_max(None, None, {}, "step_length", 0.05, 0.5, iterations=6)
    assert res["bounded"] and limit - (0.5 - 0.05) / 2 ** 6 <= res["max"] <= limit
    assert len(res["trials"]) == 2 + 6
    assert all(t.walked == (t.value <= limit) for t in res["trials"])
    assert S.bisect_max(None, None, {}, "step_length", 0.2, 0.5)["max"] is None          # even lo fails
    top = S.bisect_max(None, None, {}, "step_length", 0.01, 0.1)                          # hi walks too
    assert top["max"] == 0.1 and not top["bounded"]


def test_fixed_values_scale_with_the_leg():
    leg = 2 * S.ASTI_LEG_M
    f = S.scaled_fixed({"cadence": 58.0, "foot_clearance": 0.035, "lateral_sway": 0.7}, leg)
    assert f["foot_clearance"] == pytest.approx(0.07)
    assert f["cadence"] == pytest.approx(58.0 / math.sqrt(2.0))       # same Froude number
    assert f["lateral_sway"] == 0.7


def test_sweep_stage_short_run(g1_gait, tmp_path, caplog):
    pytest.importorskip("pybullet")
    import logging

    from pipeline.dmp import export
    from stages import sweep as sweep_stage

    export.save(g1_gait, tmp_path / "g1")
    with caplog.at_level(logging.INFO, logger="stages.sweep"):
        assert sweep_stage.cli(["--out", str(tmp_path), "--rows", "3", "--strides", "1", "--iterations", "0",
                                "--jobs", "1", "--balance"]) == 0
    # its progress: the bisection's two ends (no step: test_bisection_finds_the_threshold bisects), open loop and
    # with the balance layer
    assert "sweep: 4/4 trials" in caplog.text and "row 3 with the balance layer: max cadence" in caplog.text
    doc = json.loads((tmp_path / "g1" / "sweep.json").read_text())
    on = doc["rows"][0]["balance"]
    assert len(on["trials"]) == 2 and on["settings"]["foot_force_gain"] > 0
    assert (on["max"] is None) == ("speed_mps" not in on)
    rows = list(csv.DictReader((tmp_path / "g1" / "sweep.csv").open()))
    assert [r["row"] for r in rows] == ["3"] and list(rows[0]) == sweep_stage.COLUMNS
    r = rows[0]
    assert r["varied"].startswith("cadence") and float(r["thesis_cadence_steps_min"]) == 78.5
    assert int(r["evaluations"]) == 2
    if r["max_cadence_steps_min"]:                       # the speed is step length × cadence
        assert float(r["max_speed_mps"]) == pytest.approx(
            float(r["max_cadence_steps_min"]) / 60 * 0.0508, rel=0.02)
    # the open loop beside the layer is the sweep without it, to the byte (issue 21: off, nothing changes)
    export.save(g1_gait, tmp_path / "off" / "g1")
    assert sweep_stage.cli(["-q", "--out", str(tmp_path / "off"), "--rows", "3", "--strides", "1", "--iterations",
                            "0", "--jobs", "1"]) == 0
    assert (tmp_path / "off" / "g1" / "sweep.csv").read_bytes() == (tmp_path / "g1" / "sweep.csv").read_bytes()
    off = json.loads((tmp_path / "off" / "g1" / "sweep.json").read_text())
    assert [{k: v for k, v in row.items() if k != "balance"} for row in doc["rows"]] == off["rows"]
