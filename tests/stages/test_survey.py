"""The survey of real captures on robots (stages.survey) and its table in the report (pipeline/report/survey.py):
the speed criterion, a file that gives no demonstration, and the table's rows."""
from __future__ import annotations

import json

from pipeline.report.sections import ReportContext
from pipeline.report.survey import survey_sections
from stages import survey as survey_stage
from tests.conftest import shared_file


def test_speed_criterion_keeps_a_slow_walk_slow():
    """At least the robot's minimum, or 80 % of the scaled demonstration's speed where that is lower."""
    fast = {"figures": {"walking_speed_mps": 0.26, "scaled_speed_mps": 0.9}}
    survey_stage.judge_speed(fast, 0.25)
    assert fast["speed_ok"] and fast["speed_needed_mps"] == 0.25
    slow_demo = {"figures": {"walking_speed_mps": 0.10, "scaled_speed_mps": 0.12}}
    survey_stage.judge_speed(slow_demo, 0.25)
    assert slow_demo["speed_ok"] and abs(slow_demo["speed_needed_mps"] - 0.096) < 1e-12
    too_slow = {"figures": {"walking_speed_mps": 0.09, "scaled_speed_mps": 0.12}}
    survey_stage.judge_speed(too_slow, 0.25)
    assert not too_slow["speed_ok"]
    none = {"figures": {}}
    survey_stage.judge_speed(none, 0.1)
    assert none["speed_ok"] is False


def test_a_capture_that_is_not_a_walk_is_a_row_with_its_reason(tmp_path):
    """A Nexus CSV of a shoulder task: no demonstration, one row per robot with the stage's one-line reason,
    and the survey's files (no usable run: nothing failed)."""
    src = shared_file("csv/pyomeca_markers.csv")
    out = tmp_path / "survey"
    assert survey_stage.cli(["-q", str(src), "--robot", "g1", "-o", str(out)]) == 0
    doc = json.loads((out / "survey.json").read_text())
    assert doc["schema"] == "survey/1" and doc["usable"] == 0 and len(doc["rows"]) == 1
    row = doc["rows"][0]
    assert row["usable"] is False and row["passed"] is False and row["problem"]
    lines = (out / "survey.csv").read_text().splitlines()
    assert lines[0].startswith("file,robot,usable,passed") and len(lines) == 2


def test_bad_arguments_are_one_line(tmp_path, capsys):
    assert survey_stage.cli(["-q", str(tmp_path / "nothing_here"), "-o", str(tmp_path / "o")]) == 2
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(err) == 1 and err[0].startswith("error: ") and "no such file or folder" in err[0]
    assert not (tmp_path / "o").exists()


def test_report_table_has_a_row_per_trial_and_robot(tmp_path):
    rows = [{"file": "/data/a.c3d", "robot": "g1", "usable": True, "passed": True, "speed_ok": True,
             "speed_needed_mps": 0.25, "checks": [],
             "figures": {"fractions": {"stride": 0.31, "clearance": 0.38, "cadence": 1.0}, "step_width_m": 0.148,
                         "zmp_margin_min_m": {"nominal": 0.0219, "modulated": 0.0093}, "fell": False,
                         "distance_ratio": 0.973, "walking_speed_mps": 0.277, "scaled_speed_mps": 0.9}},
            {"file": "/data/a.c3d", "robot": "romeo", "usable": True, "passed": False, "speed_ok": True,
             "speed_needed_mps": 0.1, "checks": [{"name": "dynamics nominal", "ok": False}],
             "figures": {"fractions": {"stride": 0.13}, "fell": True, "fall_time_s": 7.33,
                         "walking_speed_mps": 0.07}},
            {"file": "/data/b.csv", "robot": "g1", "usable": False, "passed": False, "problem": "no stride"}]
    path = tmp_path / "survey.json"
    path.write_text(json.dumps({"schema": "survey/1", "rows": rows, "passed": 1, "usable": 2, "rule": "height",
                                "height_m": 1.75, "mass_kg": 70, "speed_share": 0.8}))
    (sec,) = survey_sections(ReportContext(paths={"survey": path}))
    table = sec.blocks[1]
    assert [r[:3] for r in table.rows] == [["a.c3d", "g1", "31 %"], ["a.c3d", "romeo", "13 %"]]
    assert table.rows[0][6:] == ["21.9", "9.3", "0.973", "0.277 (≥ 0.250)", "PASS"]
    assert table.rows[1][8] == "fell at 7.3 s" and table.rows[1][-1] == "FAIL: dynamics nominal"
    assert sec.blocks[2].rows == [["b.csv", "no stride"]]
    assert "1 of 2 runs pass" in sec.blocks[0].text
    assert survey_sections(ReportContext(paths={"survey": tmp_path / "absent.json"})) == []


def test_reuse_keeps_earlier_runs_and_names_part_colliding_stems(tmp_path):
    from pathlib import Path

    src = shared_file("csv/pyomeca_markers.csv")
    out = tmp_path / "survey"
    assert survey_stage.cli(["-q", str(src), "--robot", "g1", "-o", str(out)]) == 0
    row = out / "g1" / src.stem / "row.json"
    before = row.stat().st_mtime_ns
    assert survey_stage.cli(["-q", str(src), "--robot", "g1", "-o", str(out), "--reuse"]) == 0
    assert row.stat().st_mtime_ns == before           # not run again
    again = json.loads((out / "survey.json").read_text())["rows"][0]
    assert again["usable"] is False and again["problem"]
    names = survey_stage.run_names([Path("/d/lab1/walk.c3d"), Path("/d/lab2/walk.c3d"), Path("/d/x/run.csv")])
    assert names == {Path("/d/lab1/walk.c3d"): "lab1_walk", Path("/d/lab2/walk.c3d"): "lab2_walk",
                     Path("/d/x/run.csv"): "run"}
