"""Gait events (pipeline.gait.events, stages.events): the scoring rule, force plates, the kinematic detectors
on the synthetic default data (exact truth) and on the real labelled recordings, and the stage's contract.

Real recordings are ingested once for the module (skipped when ../shared/data is absent); the synthetic passes
are ingested from raw/ the same way, so the tests never depend on a stale processed/ folder.
"""
from __future__ import annotations

import importlib.util
import json
import logging
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pipeline.errors import InputError, MissingLandmarkError
from pipeline.gait import events as E
from pipeline.gait.preprocess import preprocess
from pipeline.io.artifacts import load_trial, save_trial
from pipeline.io.readers import read_trial
from stages.events import cli

ROOT = Path(__file__).resolve().parents[2]
RAW = ROOT / "raw"
SHARED_DATA = Path(__file__).resolve().parents[2].parent / "shared" / "data"
SCORER = Path(__file__).resolve().parents[2].parent / "shared" / "hooks" / "score_events.py"

#: the real files with labelled events; all take part in the pooled kinematic targets
LABELLED = ("omcs/exampleOverground.c3d", "c3dorg/gait-pig.c3d", "gaitalytics/test_small.c3d",
            "btk/PiG_Motion3_FF.c3d", "btk/PiG_Motion-FlatFoot-Full.c3d",
            "gaitkit/figshare_pd_SUB07_off_walk_7.c3d", "gaitkit/fukuchi_WBDS19walkT01.c3d")
#: PiG_Motion-FlatFoot-Full stores EVENT:TIMES flat (24 values: 12 minute/second pairs, not a 2 x 12 array).
#: Read row-major as 2 x 12 the times come out as 0 s and 93.9-245.7 s; read as pairs they are 1.53-4.59 s,
#: inside the 1.47-4.61 s recording and consistent with its plates (plate offs 3.145 s / 3.657 s vs labels
#: 3.14 / 3.66). The project's reader decodes the pairs, so the file is *not* excluded here; the external
#: scorer still reshapes 2 x N and cannot score it.
SCORER_MISREADS = {"btk/PiG_Motion-FlatFoot-Full.c3d"}
#: files whose labels are not contact times, left out of the pooled kinematic targets (reason)
POOL_EXCLUDED = {
    "gaitkit/figshare_pd_SUB07_off_walk_7.c3d":
        "its labels are not contact times: where its own force plates saw the contact, the strikes are labelled "
        "7-58 ms (median 42 ms) after the plate loads and the offs 5-38 ms (median 23 ms) after it unloads, so "
        "they cannot score a detector to 20 ms (checked in test_real_files_plates_within_one_frame_of_labels)",
}
#: labels that do not mark a plate contact, left out of the plates-within-one-frame check (reason)
PLATE_LABEL_EXCEPTIONS = {
    "gaitkit/figshare_pd_SUB07_off_walk_7.c3d":
        "labels are not plate events: strikes 7-58 ms (median 42) after the plates load, offs 5-38 ms after",
    ("btk/PiG_Motion3_FF.c3d", "right", "foot_off"):
        "the 9.02 s label sits where plate 2 still carries 85 N; the plate unloads to 20 N at 9.044 s",
}


# -- fixtures -------------------------------------------------------------------------------------------------

def _ingest(path: Path):
    return preprocess(read_trial(path))


@pytest.fixture(scope="module")
def synthetic():
    """Every synthetic C3D and CSV pass in raw/, ingested, with its exact truth events."""
    out = {}
    for f in sorted(RAW.glob("S01_*.c3d")) + sorted(RAW.glob("S01_*.csv")):
        truth = json.loads((RAW / f"{f.stem}.truth.json").read_text())["events"]
        name = f.stem + ("_csv" if f.suffix == ".csv" else "")
        out[name] = (_ingest(f), [(e["side"], e["kind"], float(e["time_s"])) for e in truth])
    if not out:
        pytest.skip("no synthetic passes in raw/ (run `make raw`)")
    return out


@pytest.fixture(scope="module")
def real():
    if not SHARED_DATA.is_dir():
        pytest.skip(f"real-data folder {SHARED_DATA} is absent (clone the project beside ../shared)")
    trials = {rel: _ingest(SHARED_DATA / rel) for rel in LABELLED if (SHARED_DATA / rel).exists()}
    if not trials:
        pytest.skip(f"none of the labelled files is in {SHARED_DATA}")
    return trials


def _scorer():
    if not SCORER.exists():
        return None
    spec = importlib.util.spec_from_file_location("score_events", SCORER)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _inner(trial, truth, margin_s=0.1):
    """Truth events at least ``margin_s`` inside the recording (an event at the very edge cannot be seen)."""
    t0, t1 = trial.times[0] + margin_s, trial.times[-1] - margin_s
    return [e for e in truth if t0 <= e[2] <= t1]


def _frame_errors(trial, truth, detections):
    """Per truth event: detected frame minus the truth's nearest frame (same side and kind, nearest detection)."""
    out = []
    for side, kind, t in truth:
        cand = [d for d in detections if d.side == side and d.kind == kind]
        assert cand, f"{trial.source}: no {side} {kind} detected"
        d = min(cand, key=lambda d: abs(d.time_s - t))
        out.append(d.frame - E.frame_of(trial, t))
    return np.array(out)


# -- the scoring rule -----------------------------------------------------------------------------------------

def test_accuracy_matching_rule():
    labels = [("left", "foot_strike", 1.00), ("left", "foot_strike", 2.00), ("left", "foot_strike", 2.0004),
              ("right", "foot_off", 1.50), ("right", "foot_strike", 1.60)]
    found = [("left", "foot_strike", 1.010), ("left", "foot_strike", 1.030),   # nearest wins, the other is FP
             ("left", "foot_strike", 2.040),                                    # only within 50 ms
             ("right", "foot_off", 1.480),
             ("left", "foot_off", 9.0),                                         # outside the span: ignored
             ("right", "foot_strike", 1.70)]                                    # 100 ms off: FP and FN
    a = E.accuracy(labels, found)
    assert a["n_labelled"] == 4  # the repeated label (2.0004) counts once
    fs = a["foot_strike"]
    assert fs["n"] == 3 and fs["at50"]["tp"] == 2 and fs["at50"]["fp"] == 2 and fs["at50"]["fn"] == 1
    assert fs["at25"]["tp"] == 1 and fs["mae_ms"] == pytest.approx(25.0) and fs["bias_ms"] == pytest.approx(25.0)
    assert fs["at50"]["f1"] == pytest.approx(2 * 0.5 * (2 / 3) / (0.5 + 2 / 3), abs=1e-4)
    fo = a["foot_off"]
    assert fo["at25"]["f1"] == 1.0 and fo["mae_ms"] == pytest.approx(20.0) and fo["bias_ms"] == pytest.approx(-20.0)
    assert a["span_s"] == [pytest.approx(0.7), pytest.approx(2.3)]  # first to last label, ± 0.3 s
    assert E.accuracy([], found) == {"n_labelled": 0}


def test_accuracy_agrees_with_the_external_scorer():
    scorer = _scorer()
    if scorer is None:
        pytest.skip(f"{SCORER} is absent")
    rng = np.random.default_rng(7)
    truth = [(s, k, float(t)) for s in E.SIDES for k in E.EVENT_KINDS
             for t in np.arange(1, 6, 1.1) + rng.uniform(0, .2)]
    found = [(s, k, t + float(rng.normal(0, 0.03))) for s, k, t in truth if rng.uniform() > 0.1]
    found += [(s, k, float(rng.uniform(0.5, 6.5))) for s in E.SIDES for k in E.EVENT_KINDS]
    ours = E.accuracy(truth, found)
    for tol, key in ((0.05, "at50"), (0.025, "at25")):
        theirs = scorer.score(truth, found, tol)
        for kind in E.EVENT_KINDS:
            assert ours[kind][key]["f1"] == pytest.approx(theirs[kind]["f1"], abs=1e-3)
    at50 = scorer.score(truth, found, 0.05)
    for kind in E.EVENT_KINDS:
        assert ours[kind]["mae_ms"] == pytest.approx(at50[kind]["mae_ms"], abs=0.06)


# -- force plates ---------------------------------------------------------------------------------------------

def test_contact_intervals_threshold_hysteresis_and_edges():
    rate = 1000.0
    x = np.zeros(3000)
    x[:200] = 300.0                       # under way at the start: no strike
    x[500:1200] = 400.0                   # a contact...
    x[800:803] = 17.0                     # ... with a dip above threshold - hysteresis: still one contact
    x[1500:1520] = 100.0                  # 20 ms blip: shorter than the minimum contact
    x[2000:2010] = np.linspace(0, 90, 10)  # ramp up: interpolated crossing
    x[2010:] = 90.0                       # still under way at the end: no off
    got = E.contact_intervals(x, rate, threshold=20.0, hysteresis=5.0, min_contact_s=0.05)
    assert len(got) == 3
    assert got[0][0] is None and got[0][1] == pytest.approx(199.95, abs=0.06)
    assert got[1][0] == pytest.approx(499.05, abs=0.06) and got[1][1] == pytest.approx(1199.95, abs=0.06)
    assert got[2][0] == pytest.approx(2000 + 20 / 10, abs=0.01) and got[2][1] is None
    x[800:803] = 12.0                     # a deeper dip splits the contact
    assert len(E.contact_intervals(x, rate, 20.0, 5.0, 0.05)) == 4


def test_plates_on_synthetic_within_one_frame(synthetic):
    """Plate events against the exact truth, C3D and CSV exports alike.

    The synthetic lab hands the load over with a non-zero starting slope, so its plates cross 20 N within a
    few milliseconds of the contact, as real plates do: within one marker frame at 5 N and at the default 20 N.
    """
    for name, (trial, truth) in synthetic.items():
        for threshold, frames in ((5.0, 1), (20.0, 1)):
            det = E.detect_plates(trial, threshold_n=threshold)
            assert {d.side for d in det} == set(E.SIDES), name
            for d in det:
                t = min((e for e in truth if e[:2] == (d.side, d.kind)), key=lambda e: abs(e[2] - d.time_s))[2]
                assert abs(d.frame - E.frame_of(trial, t)) <= frames, (name, threshold, d, t)
                assert abs(d.time_s - t) <= 0.012 * frames + 0.004, (name, threshold, d, t)


def test_plate_contacts_report_ignored_plates(synthetic, real):
    trial = synthetic["S01_robot_01"][0].copy()
    trial.plates[1].corners = trial.plates[1].corners + np.array([10.0, 0.0, 0.0])  # nobody walks over it now
    contacts = E.plate_contacts(trial)
    assert {c.status for c in contacts if c.plate == 1} == {"no_foot"}
    assert all(d.time_s not in {c.on_s, c.off_s} for c in contacts if c.plate == 1 for d in E.detect_plates(trial))
    rel = "omcs/exampleOverground.c3d"
    if rel in real:  # plate 1: the left foot lands at 1.71 s, the right one joins it at 2.17 s
        both = [c for c in E.plate_contacts(real[rel]) if c.status == "both_feet"]
        assert len(both) == 1 and both[0].on_s == pytest.approx(1.711, abs=0.002)
        doc = E.events_document(real[rel], "auto")
        assert any(p["status"] == "both_feet" for p in doc["plates"])


def test_plates_need_plates(synthetic):
    trial = synthetic["S01_normal_01"][0].copy()
    trial.plates = []
    with pytest.raises(InputError, match="no force plates"):
        E.detect_plates(trial)


# -- kinematic detectors on the synthetic data ---------------------------------------------------------------

def test_kinematic_on_synthetic_within_two_frames(synthetic):
    """Both conditions (heel-toe normal and flat-foot robot-like): every truth event at least 0.1 s inside the
    recording is found, within two marker frames."""
    worst = {}
    for name, (trial, truth) in synthetic.items():
        profile = E.gait_profile(trial)
        assert profile["lift"] == "brisk", (name, profile)
        det = E.detect_kinematic(trial, profile)
        err = _frame_errors(trial, _inner(trial, truth), det)
        assert np.abs(err).max() <= 2, (name, err)
        cond = "robot" if "robot" in name else "normal"
        worst[cond] = max(worst.get(cond, 0), int(np.abs(err).max()))
        a = E.accuracy(truth, det)
        assert a["all"]["at50"]["fp"] == 0, name
    assert set(worst) == {"normal", "robot"}


def test_zeni_and_velocity_find_both_sides(synthetic):
    trial, truth = synthetic["S01_robot_02"]
    for method in ("zeni", "velocity"):
        det = E.detect(trial, method)
        assert {d.side for d in det} == set(E.SIDES) and {d.kind for d in det} == set(E.EVENT_KINDS)
        assert det == sorted(det) and all(d.source == method for d in det)
        a = E.accuracy(truth, det)
        assert a["all"]["at50"]["recall"] > 0.5, method  # both detect the steps; zeni is ~50 ms early here


def test_auto_uses_plates_where_they_saw_the_contact(synthetic):
    for name in ("S01_normal_02", "S01_robot_05", "S01_robot_03_csv"):
        trial, truth = synthetic[name]
        det = E.detect_auto(trial)
        plates = E.detect_plates(trial)
        sources = {d.source for d in det}
        assert sources == {"plates", "velocity"}, name
        assert set(plates) <= set(det)
        err = _frame_errors(trial, _inner(trial, truth), det)
        assert np.abs(err).max() <= 2, (name, err)
        # no event twice: consecutive events of one foot alternate strike / off
        for side in E.SIDES:
            kinds = [d.kind for d in det if d.side == side]
            assert all(a != b for a, b in zip(kinds, kinds[1:])), (name, side, kinds)


def test_frame_is_the_nearest_marker_sample(synthetic):
    trial, _ = synthetic["S01_normal_04"]
    for d in E.detect_auto(trial):
        assert d.frame == int(np.floor((d.time_s - trial.start_time_s) * trial.point_rate + 0.5))
        assert 0 <= d.frame < trial.n_frames
        assert abs(trial.times[d.frame] - d.time_s) <= 0.5 / trial.point_rate + 1e-9


def test_missing_heel_falls_back_and_no_foot_marker_raises(synthetic, caplog):
    trial = synthetic["S01_normal_01"][0].copy()
    names = list(trial.marker_names)
    names[names.index("LHEE")] = "XX1"
    trial.marker_names = names
    with caplog.at_level(logging.INFO, logger="pipeline.gait.events"):
        notes = E.landmark_notes(trial)
    assert notes == ["left foot: landmark LHEE missing, using LANK (LANK) instead"] and "LANK" in caplog.text
    assert E.foot_markers(trial, "left").heel_from == "LANK"
    for n in ("RHEE", "RTOE", "RANK"):
        names[names.index(n)] = n.lower() + "_gone"
    trial.marker_names = names
    trial.source = "raw/S01_normal_01.c3d"
    with pytest.raises(MissingLandmarkError, match=r"RHEE not found.*RANK") as e:
        E.detect_kinematic(trial)
    assert e.value.path == "raw/S01_normal_01.c3d"


# -- real labelled recordings ---------------------------------------------------------------------------------

def _pool(accs, kind):
    tp = fp = fn = 0
    err, n = 0.0, 0
    for a in accs:
        r = a[kind]["at50"]
        tp, fp, fn = tp + r["tp"], fp + r["fp"], fn + r["fn"]
        if a[kind]["mae_ms"] is not None:
            err, n = err + a[kind]["mae_ms"] * r["tp"], n + r["tp"]
    p, rc = tp / (tp + fp), tp / (tp + fn)
    return err / n, 2 * p * rc / (p + rc)


def test_real_files_kinematic_accuracy(real):
    """Targets: pooled over the labelled files (POOL_EXCLUDED aside), kinematic foot strikes MAE <= 20 ms, foot
    offs <= 30 ms, F1 at 50 ms >= 0.95 for each; the external scorer, where it can read the file's labels, agrees
    with :func:`accuracy` on every file."""
    scorer = _scorer()
    accs = []
    for rel, trial in real.items():
        profile = E.gait_profile(trial)
        assert profile["lift"] == "rolling", (rel, profile)
        det = E.detect_kinematic(trial, profile)
        acc = E.accuracy(trial.events, det)
        if rel not in POOL_EXCLUDED:
            accs.append(acc)
        if scorer is not None and rel not in SCORER_MISREADS:
            s = scorer.score(scorer.labels(str(SHARED_DATA / rel)), [(d.side, d.kind, d.time_s) for d in det], 0.05)
            for kind in E.EVENT_KINDS:  # same rule; label counts may differ by a label the scorer cannot parse
                if s[kind]["n"] == acc[kind]["n"]:
                    assert s[kind]["f1"] == pytest.approx(acc[kind]["at50"]["f1"], abs=2e-3), (rel, kind)
                    assert s[kind]["mae_ms"] == pytest.approx(acc[kind]["mae_ms"], abs=0.06), (rel, kind)
    (fs_mae, fs_f1), (fo_mae, fo_f1) = _pool(accs, "foot_strike"), _pool(accs, "foot_off")
    assert fs_mae <= 20.0 and fo_mae <= 30.0
    assert fs_f1 >= 0.95 and fo_f1 >= 0.95


def test_real_files_plates_within_one_frame_of_labels(real):
    """Every plate event inside the labelled span is within one marker frame of a same-side, same-kind label,
    except the labels that do not mark plate contacts (PLATE_LABEL_EXCEPTIONS, with the reason)."""
    checked = 0
    for rel, trial in real.items():
        if rel in PLATE_LABEL_EXCEPTIONS:  # the exclusion's evidence: labels lag the plates by tens of ms
            for kind, lag_ms in (("foot_strike", 30.0), ("foot_off", 15.0)):
                lags = [min((e.time_s - d.time_s for e in trial.events if (e.side, e.kind) == (d.side, d.kind)),
                            key=abs) for d in E.detect_plates(trial) if d.kind == kind]
                assert len(lags) >= 5 and 1000 * np.median(lags) > lag_ms, (rel, kind, lags)
            continue
        t0, t1 = trial.events[0].time_s - 0.3, trial.events[-1].time_s + 0.3
        for d in E.detect_plates(trial):
            if not t0 <= d.time_s <= t1 or (rel, d.side, d.kind) in PLATE_LABEL_EXCEPTIONS:
                continue
            labels = [e.time_s for e in trial.events if (e.side, e.kind) == (d.side, d.kind)]
            nearest = min(labels, key=lambda t: abs(t - d.time_s))
            assert abs(d.frame - E.frame_of(trial, nearest)) <= 1, (rel, d, nearest)
            assert abs(d.time_s - nearest) <= 1.5 / trial.point_rate, (rel, d, nearest)
            checked += 1
    assert checked >= 40 or len(real) < len(LABELLED)


def test_real_files_profiles_and_zeni(real):
    rel = "gaitkit/fukuchi_WBDS19walkT01.c3d"
    if rel in real:
        p = E.gait_profile(real[rel])
        assert p["treadmill"] and 0.2 < p["belt_speed_m_s"] < 1.0 and p["walking_speed_m_s"] == p["belt_speed_m_s"]
    rel = "c3dorg/gait-pig.c3d"
    if rel in real:  # no heel markers: the ankle stands in, and says so
        assert E.landmark_notes(real[rel])[0].startswith("left foot: landmark LHEE missing, using LANK")
    healthy = [r for r in ("gaitalytics/test_small.c3d", "btk/PiG_Motion3_FF.c3d", "omcs/exampleOverground.c3d")
               if r in real]
    for rel in healthy:  # the docstring's claim: Zeni's strikes come 20-45 ms early on these recordings
        bias = E.accuracy(real[rel].events, E.detect_zeni(real[rel]))["foot_strike"]["bias_ms"]
        assert -50 < bias < -15, (rel, bias)


def test_flat_stored_event_times_are_read_as_pairs(real):
    rel = "btk/PiG_Motion-FlatFoot-Full.c3d"
    if rel not in real:
        pytest.skip(f"{rel} is absent")
    trial = real[rel]
    times = [e.time_s for e in trial.events]
    assert trial.times[0] <= min(times) and max(times) <= trial.times[-1] + 1e-6


# -- the stage ------------------------------------------------------------------------------------------------

def _run(capsys, *argv):
    code = cli(["-q", *map(str, argv)])
    return code, capsys.readouterr().err.strip().splitlines()


@pytest.fixture(scope="module")
def trial_files(synthetic, tmp_path_factory):
    d = tmp_path_factory.mktemp("trials")
    for name in ("S01_normal_01", "S01_robot_01"):
        trial = synthetic[name][0].copy()
        trial.meta["trial_id"] = name
        save_trial(trial, d / f"{name}.npz")
    return d


def test_stage_one_trial_and_determinism(trial_files, tmp_path, capsys):
    npz = trial_files / "S01_robot_01.npz"
    outs = [tmp_path / "a" / "E.json", tmp_path / "b" / "E.json"]
    for out in outs:
        code, err = _run(capsys, npz, "--method", "kinematic", "-o", out)
        assert code == 0 and err == []
    assert outs[0].read_bytes() == outs[1].read_bytes()
    doc = json.loads(outs[0].read_text())
    assert doc["schema"] == "events/1" and doc["trial"] == "S01_robot_01" and doc["method"] == "kinematic"
    ev = doc["events"]
    assert ev and [e["time_s"] for e in ev] == sorted(e["time_s"] for e in ev)
    assert set(ev[0]) == {"side", "kind", "time_s", "frame", "source"} and {e["source"] for e in ev} == {"velocity"}
    assert doc["labelled"] and doc["accuracy"]["foot_strike"]["at50"]["f1"] > 0.95
    assert doc["kinematic"]["profile"]["lift"] == "brisk"


def test_stage_batch_default_auto(trial_files, tmp_path, capsys):
    out = tmp_path / "events"
    code, err = _run(capsys, "--trials", trial_files, "--out", out)
    assert code == 0 and err == []
    assert sorted(p.name for p in out.iterdir()) == ["S01_normal_01.json", "S01_robot_01.json"]
    doc = json.loads((out / "S01_normal_01.json").read_text())
    assert doc["method"] == "auto" and {e["source"] for e in doc["events"]} == {"plates", "velocity"}
    assert doc["settings"] == {"threshold_n": 20.0} and len(doc["plates"]) >= 2


def test_stage_module_entry_point(trial_files, tmp_path):
    """The command the before-stop hook runs."""
    out = tmp_path / "E.json"
    r = subprocess.run([sys.executable, "-m", "stages.events", str(trial_files / "S01_normal_01.npz"),
                        "--method", "kinematic", "-o", str(out)], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert json.loads(out.read_text())["events"]


def _bad(kind, synthetic, d):
    """A bad input of ``kind``: (path, extra CLI arguments, expected words in the message)."""
    base = synthetic["S01_normal_01"][0]
    if kind == "missing":
        return d / "nope.npz", [], "not found"
    if kind == "junk":
        (d / "junk.npz").write_bytes(b"PK\x03\x04 not really a zip" * 20)
        return d / "junk.npz", [], "npz"
    trial = base.copy()
    if kind == "no plates":
        trial.plates = []
        args, words = ["--method", "plates"], "no force plates"
    elif kind == "one side":  # the right foot never moves: no right-foot event at all
        for n in ("RHEE", "RTOE", "RANK"):
            k = trial.index(n)
            trial.markers[:, k] = trial.markers[0, k]
        args, words = ["--method", "kinematic"], "left foot only"
    elif kind == "no foot markers":
        trial.marker_names = [n + "_x" if n[0] == "R" and n[1:] in ("HEE", "TOE", "ANK") else n
                              for n in trial.marker_names]
        args, words = ["--method", "kinematic"], "landmark RHEE not found"
    path = d / f"{kind.replace(' ', '_')}.npz"
    save_trial(trial, path)
    return path, args, words


@pytest.mark.parametrize("kind", ["missing", "junk", "no plates", "one side", "no foot markers"])
def test_stage_bad_input(kind, synthetic, tmp_path, capsys):
    path, args, words = _bad(kind, synthetic, tmp_path)
    out = tmp_path / "out" / "E.json"
    code, err = _run(capsys, path, *args, "-o", out)
    assert code == 2
    assert len(err) == 1 and err[0].startswith(f"error: {path}: ") and words in err[0], err
    assert not (tmp_path / "out").exists()


def test_stage_bad_settings_and_batch_leaves_nothing(trial_files, synthetic, tmp_path, capsys):
    code, err = _run(capsys, trial_files / "S01_normal_01.npz", "--threshold", "0", "-o", tmp_path / "E.json")
    assert code == 2 and len(err) == 1 and "threshold" in err[0] and not (tmp_path / "E.json").exists()
    d = tmp_path / "trials"
    d.mkdir()
    for p in trial_files.iterdir():
        (d / p.name).write_bytes(p.read_bytes())
    bad, _, _ = _bad("one side", synthetic, d)
    out = tmp_path / "events"
    code, err = _run(capsys, "--trials", d, "--out", out, "--method", "kinematic")
    assert code == 2 and len(err) == 1 and err[0].startswith(f"error: {bad}: ")
    assert not out.exists()
    code, err = _run(capsys, "--trials", tmp_path / "empty", "--out", out)
    assert code == 2 and "no trial artifacts" in err[0]


def test_auto_keeps_one_foot_off_per_stance():
    """A plate off (2.078 s) and a velocity off (2.202 s, outside the merge window) of one stance were both kept,
    so the stride was 'incomplete'; the plate's stays, and a lone kinematic event is untouched."""
    from pipeline.gait.events import Detection, _alternating

    def d(t, kind, source, side="left"):
        return Detection(t, side, kind, int(t * 100), source)

    events = [d(1.0, "foot_strike", "plates"), d(2.078, "foot_off", "plates"), d(2.202, "foot_off", "velocity"),
              d(2.5, "foot_strike", "velocity"), d(3.4, "foot_off", "velocity"), d(3.45, "foot_off", "velocity"),
              d(1.6, "foot_off", "velocity", "right"), d(1.7, "foot_off", "plates", "right")]
    kept = _alternating(sorted(events))
    left = [(e.time_s, e.kind) for e in kept if e.side == "left"]
    assert left == [(1.0, "foot_strike"), (2.078, "foot_off"), (2.5, "foot_strike"), (3.4, "foot_off"),
                    (3.45, "foot_off")]   # two kinematic offs: not the merge's to judge
    assert [(e.time_s, e.source) for e in kept if e.side == "right"] == [(1.7, "plates")]
