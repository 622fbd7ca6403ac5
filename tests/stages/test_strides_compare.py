"""Stages `strides` and `compare`: artifacts, and the refusals of bad input (one line, exit 2, no artifact)."""
from __future__ import annotations

import csv

import pytest

from conftest import ROOT
from pipeline.io.artifacts import load_trial, read_json, write_json
from stages import compare as compare_stage
from stages import ingest as ingest_stage
from stages import strides as strides_stage

RAW = ROOT / "raw"


def _label_events(trial_npz, out, keep=lambda e: True):
    t = load_trial(trial_npz)
    write_json(out, {"schema": "events/1", "trial": trial_npz.stem, "method": "labels", "labelled": [], "accuracy": {},
                     "events": [{"side": e.side, "kind": e.kind, "time_s": e.time_s, "frame": 0, "source": "label"}
                                for e in t.events if keep(e)]})


@pytest.fixture(scope="module")
def ingested(tmp_path_factory):
    d = tmp_path_factory.mktemp("trials")
    for tid in ("S01_robot_01", "S01_normal_01"):
        assert ingest_stage.cli(["-q", str(RAW / f"{tid}.c3d"), "-o", str(d / f"{tid}.npz"),
                                 "--condition", "robot-like" if "robot" in tid else "normal", "--height", "1.85",
                                 "--mass", "76"]) == 0
    return d


def test_strides_then_compare(ingested, tmp_path):
    ev, st = tmp_path / "events", tmp_path / "strides"
    ev.mkdir()
    for t in ingested.glob("*.npz"):
        _label_events(t, ev / f"{t.stem}.json")
    assert strides_stage.cli(["-q", "--trials", str(ingested), "--events-dir", str(ev), "--out", str(st)]) == 0
    doc = read_json(st / "S01_robot_01.json", "strides/1")
    assert doc["counts"]["kept"] >= 8 and doc["contacts"]
    out = tmp_path / "comparison.csv"
    assert compare_stage.cli(["-q", "--strides", str(st), "-o", str(out)]) == 0
    rows = list(csv.DictReader(out.open()))
    cad = next(r for r in rows if r["parameter"] == "cadence_steps_min")
    assert 110 < float(cad["robot-like_mean"]) < 130 and 90 < float(cad["normal_mean"]) < 112
    assert "stride_length_m" in {r["parameter"] for r in rows}  # units in the names


def test_events_on_one_side_only(ingested, tmp_path, capsys):
    ev = tmp_path / "E.json"
    _label_events(ingested / "S01_robot_01.npz", ev, keep=lambda e: e.side == "left")
    code = strides_stage.cli(["-q", str(ingested / "S01_robot_01.npz"), str(ev), "-o", str(tmp_path / "S.json")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "one side only" in err[0] and str(ev) in err[0]
    assert not (tmp_path / "S.json").exists() and not (tmp_path / "S.npz").exists()


def test_no_usable_stride(ingested, tmp_path, capsys):
    ev = tmp_path / "E.json"
    _label_events(ingested / "S01_robot_01.npz", ev, keep=lambda e: e.kind == "foot_strike" or e.side == "left")
    code = strides_stage.cli(["-q", str(ingested / "S01_robot_01.npz"), str(ev), "-o", str(tmp_path / "S.json")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "no usable stride" in err[0]
    assert not (tmp_path / "S.json").exists()


def test_compare_needs_both_conditions(tmp_path, capsys):
    (tmp_path / "s").mkdir()
    write_json(tmp_path / "s" / "a.json", {"schema": "strides/1", "trial": "a", "condition": "normal", "strides": [],
                                           "contacts": [], "export_of": None})
    code = compare_stage.cli(["-q", "--strides", str(tmp_path / "s"), "-o", str(tmp_path / "c.csv")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and "robot-like" in err[0] and not (tmp_path / "c.csv").exists()


def test_batch_writes_nothing_when_one_trial_fails(ingested, tmp_path, capsys):
    ev, out = tmp_path / "events", tmp_path / "strides"
    ev.mkdir()
    _label_events(ingested / "S01_normal_01.npz", ev / "S01_normal_01.json")
    _label_events(ingested / "S01_robot_01.npz", ev / "S01_robot_01.json", keep=lambda e: e.side == "left")
    code = strides_stage.cli(["-q", "--trials", str(ingested), "--events-dir", str(ev), "--out", str(out)])
    assert code == 2 and not out.exists()


def test_malformed_events_file(ingested, tmp_path, capsys):
    ev = tmp_path / "E.json"
    write_json(ev, {"schema": "events/1", "events": [{"side": "left", "kind": "foot_strike"}]})
    code = strides_stage.cli(["-q", str(ingested / "S01_robot_01.npz"), str(ev), "-o", str(tmp_path / "S.json")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and str(ev) in err[0]
