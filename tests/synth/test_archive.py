"""A synthetic lab archive (issue 19, stages.raw --subjects --trials) through ingest, events, strides and
compare: subjects vary as a cohort does, and the mixed model recovers the condition effect that the archive's
own truth files give."""
from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from pipeline.io.layout import cohort_in
from stages import compare as compare_stage
from stages import events as events_stage
from stages import ingest as ingest_stage
from stages import raw as raw_stage
from stages import strides as strides_stage


@pytest.fixture(scope="module")
def archive(tmp_path_factory):
    root = tmp_path_factory.mktemp("archive")
    assert raw_stage.cli(["-q", "--subjects", "4", "--trials", "2", "--out", str(root / "raw")]) == 0
    return root


def test_the_archive_is_a_cohort_with_a_manifest(archive):
    import tomllib

    manifest = tomllib.loads((archive / "raw" / "trials.toml").read_text())
    assert len(manifest["subjects"]) == 4 and len(manifest["trials"]) == 8
    assert {t["condition"] for t in manifest["trials"]} == {"normal", "robot-like"}
    cohort = json.loads(cohort_in(archive / "raw").read_text())["subjects"]
    heights = [s["height_m"] for s in cohort]
    assert len(set(heights)) == 4 and all(1.5 <= h <= 1.95 for h in heights)
    for t in manifest["trials"]:
        assert (archive / "raw" / t["file"]).exists() and (archive / "raw" / t["truth"]).exists()


def test_ingest_to_compare_recovers_the_truth_effect(archive, tmp_path):
    trials, ev, st = tmp_path / "trials", tmp_path / "events", tmp_path / "strides"
    assert ingest_stage.cli(["-q", "--manifest", str(archive / "raw" / "trials.toml"), "--out", str(trials)]) == 0
    assert events_stage.cli(["-q", "--trials", str(trials), "--out", str(ev)]) == 0
    assert strides_stage.cli(["-q", "--trials", str(trials), "--events-dir", str(ev), "--out", str(st)]) == 0
    out = tmp_path / "comparison.csv"
    assert compare_stage.cli(["-q", "--strides", str(st), "-o", str(out)]) == 0
    row = next(r for r in csv.DictReader(out.open()) if r["parameter"] == "cadence_steps_min")
    assert int(row["mixed_subjects"]) == 4 and not row["mixed_note"]
    # the truth: per subject, the robot-like minus the normal mean cadence of its truth files; averaged
    by = {}
    for f in sorted((archive / "raw").glob("*.truth.json")):
        doc = json.loads(f.read_text())
        subject, cond = f.name.split("_")[0], "robot" if "_robot_" in f.name else "normal"
        cad = [s["cadence_steps_min"] for s in doc["strides"]]
        by.setdefault(subject, {})[cond] = float(np.mean(cad))
    truth = float(np.mean([v["robot"] - v["normal"] for v in by.values()]))
    lo, hi = float(row["mixed_ci_low"]), float(row["mixed_ci_high"])
    assert lo < truth < hi and lo < float(row["mixed_estimate"]) < hi
    assert 10 < truth < 30       # robot-like walks at ~18 steps/min more (Table 5-3: 120.2 vs 101.8)
