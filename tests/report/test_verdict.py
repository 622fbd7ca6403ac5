"""The report's verdict panel (pipeline.report.verdict): one PASS/FAIL row per check, from the artifacts."""
from __future__ import annotations

from pipeline.io.artifacts import write_json
from pipeline.report.sections import ReportContext
from pipeline.report.verdict import verdict


def _acc(tp, fp, fn, mae):
    return {"at50": {"tp": tp, "fp": fp, "fn": fn, "f1": 2 * tp / (2 * tp + fp + fn)}, "mae_ms": mae, "n": tp}


def _build(tmp_path, *, outside: int, fell: bool, extra_fp: int = 0):
    ev = tmp_path / "events"
    ev.mkdir()
    for i in range(3):
        write_json(ev / f"T{i}.json", {"schema": "events/1", "accuracy": {
            "foot_strike": _acc(20, extra_fp if i == 0 else 0, 0, 4.0), "foot_off": _acc(20, 0, 0, 6.0)}})
    write_json(tmp_path / "comparison.json", {"schema": "comparison/1", "a": "normal", "b": "robot-like", "rows": [
        {"parameter": "cadence_steps_min", "normal_mean": 101.0, "robot-like_mean": 120.0,
         "thesis_normal_mean": 101.8, "thesis_robot-like_mean": 120.2},
        {"parameter": "double_support_pct", "normal_mean": 17.0, "robot-like_mean": 23.0,   # thesis: < 5 %
         "thesis_normal_mean": 20.9, "thesis_robot-like_mean": 20.4}]})
    g1 = tmp_path / "robots" / "g1"
    (g1 / "experiments").mkdir(parents=True)
    write_json(g1 / "ik.json", {"schema": "ik/1", "foot_pos_err_m": 1e-5, "cog_err_m": 2e-5})
    write_json(g1 / "replay.json", {"schema": "replay/2", "gaits": {
        g: {"zmp_outside_frames": outside if g == "modulated" else 0, "zmp_margin_min_m": 0.02, "n_frames": 900,
            "forward_progress_m": 1.5, "feet_crossed_frames": 0}
        for g in ("nominal", "modulated")}})
    write_json(g1 / "dynamics.json", {"schema": "dynamics/2", "gait": "nominal", "fell": fell, "fall_time_s": None,
                                      "fall_reason": None, "distance_ratio": 0.99, "mean_speed_mps": 0.3})
    write_json(g1 / "sweep.json", {"schema": "sweep/1", "rows": [{"row": "1", "max": None}, {"row": "3", "max": 0.2}]})
    write_json(g1 / "experiments" / "turn.json", {"schema": "experiment/1", "name": "turn", "outcome": "ok"})
    return ReportContext(paths={"events": ev, "comparison": tmp_path / "comparison.json", "robots": tmp_path / "robots"})


def _rows(ctx):
    (sec,) = verdict(ctx)
    head, table = sec.blocks
    return head.text, {r[0]: r[1:] for r in table.rows}


def test_every_check_with_its_verdict_and_the_thesis_value(tmp_path):
    head, rows = _rows(_build(tmp_path, outside=0, fell=False))
    assert rows["Event detection (vs the files' labels)"][0] == "PASS"
    assert rows["Tables 5-3 / 5-4: normal vs robot-like"][:2] == [
        "PASS", "1 of 1 parameters differ in the thesis' direction (robot-like vs normal; those whose difference "
                "in the thesis is ≥ 5 %)"]
    assert rows["g1: CoG-Jacobian IK"][0] == "PASS"
    assert rows["g1: replay nominal"][0] == rows["g1: replay modulated"][0] == rows["g1: dynamics nominal"][0] == "PASS"
    assert rows["g1: Table 6-1 sweep"][:2] == ["FAIL", "1 of 2 rows give a maximum (3)"]
    assert rows["g1: ch. 7 experiments"][0] == "PASS"
    assert head == "1 of 8 checks fail; the sections below show each in full."


def test_a_failed_walk_and_poor_events_fail(tmp_path):
    head, rows = _rows(_build(tmp_path, outside=3, fell=True, extra_fp=10))
    assert rows["g1: replay modulated"][0] == "FAIL" and rows["g1: dynamics nominal"][0] == "FAIL"
    assert rows["Event detection (vs the files' labels)"][0] == "FAIL"     # pooled strike F1 60/65 < 0.95
    assert head.startswith("4 of 8 checks fail")      # events, replay modulated, dynamics, sweep


def test_nothing_built_no_section(tmp_path):
    assert verdict(ReportContext(paths={})) == []


def test_the_balance_layer_s_goals_where_it_ran(tmp_path):
    """Where the layer ran (dynamics.json's, sweep.json's and push.json's ``balance``), its three goals of issue 21
    get a row each: CoP tracking ≤ 25 mm raw (the low-passed figure beside it), every sweep row a maximum with
    it, the push raised with phase reset at ≥ 3/4 of the instants; without it, no such rows."""
    ctx = _build(tmp_path, outside=0, fell=False)
    assert not any(k.startswith("g1: balance layer") for k in _rows(ctx)[1])
    g1 = tmp_path / "robots" / "g1"
    write_json(g1 / "dynamics.json", {"schema": "dynamics/2", "gait": "nominal", "fell": False, "fall_time_s": None,
                                      "fall_reason": None, "distance_ratio": 0.99, "mean_speed_mps": 0.3,
                                      "cop_rms_m": 0.0747, "balance": {"fell": False, "cop_rms_m": 0.0348,
                                                                       "cop_rms_filtered_m": 0.0188}})
    write_json(g1 / "sweep.json", {"schema": "sweep/1", "rows": [{"row": "1", "max": None, "balance": {"max": 0.2}},
                                                                 {"row": "3", "max": 0.2, "balance": {"max": 0.3}}]})
    write_json(g1 / "experiments" / "push.json", {"schema": "experiment/1", "name": "push", "outcome": "ok",
                                                  "figures": {"balance": {"instants": 16, "instants_raised": 12}}})
    head, rows = _rows(ctx)
    assert rows["g1: balance layer, CoP tracking"] == [
        "FAIL", "34.8 mm RMS (18.8 mm low-passed at 10 Hz)", "≤ 25 mm RMS (issue 21); open loop 74.7 mm"]
    assert rows["g1: balance layer, Table 6-1 sweep"][:2] == ["PASS", "2 of 2 rows give a maximum (1, 3)"]
    assert rows["g1: balance layer, pushes"][:2] == [
        "PASS", "raised with phase reset at 12 of 16 instants (against the open loop without reset)"]
    write_json(g1 / "experiments" / "push.json", {"schema": "experiment/1", "name": "push", "outcome": "ok",
                                                  "figures": {"balance": {"instants": 16, "instants_raised": 11}}})
    assert _rows(ctx)[1]["g1: balance layer, pushes"][0] == "FAIL"
    write_json(g1 / "dynamics.json", {"schema": "dynamics/2", "gait": "nominal", "fell": False, "fall_time_s": None,
                                      "fall_reason": None, "distance_ratio": 0.99, "mean_speed_mps": 0.3,
                                      "balance": {"fell": False, "cop_rms_m": 0.0214}})
    write_json(g1 / "sweep.json", {"schema": "sweep/1", "rows": [{"row": "1", "max": None, "balance": {"max": None}},
                                                                 {"row": "3", "max": 0.2, "balance": {"max": 0.3}}]})
    rows = _rows(ctx)[1]
    assert rows["g1: balance layer, CoP tracking"] == ["PASS", "21.4 mm RMS", "≤ 25 mm RMS (issue 21)"]
    assert rows["g1: balance layer, Table 6-1 sweep"][:2] == ["FAIL", "1 of 2 rows give a maximum (3)"]
