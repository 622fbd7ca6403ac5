"""Stage `ingest`: artifacts from a manifest and from one file; bad input is one line, exit 2, no artifact."""
from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from conftest import ROOT, shared_file
from pipeline.io.artifacts import load_trial
from stages.ingest import cli

RAW = ROOT / "raw"


def _run(capsys, *argv):
    code = cli(["-q", *argv])
    err = capsys.readouterr().err.strip().splitlines()
    return code, err


def test_one_file_outside_the_manifest(tmp_path, capsys):
    out = tmp_path / "T.npz"
    code, err = _run(capsys, str(shared_file("omcs/exampleOverground.c3d")), "-o", str(out), "--height", "1.6")
    assert code == 0 and err == []
    t = load_trial(out)
    assert t.frame == "progression" and t.subject_height_m == 1.6
    meta = json.loads(out.with_suffix(".json").read_text())
    assert meta["schema"] == "trial/1" and len(meta["sha256"]) == 64


def test_manifest_run_and_determinism(tmp_path, capsys, caplog):
    raw = tmp_path / "raw"
    raw.mkdir()
    for name in ("S01_robot_01.c3d", "S01_robot_01.truth.json", "S01_normal_03.csv", "S01_normal_03.truth.json"):
        shutil.copy(RAW / name, raw / name)
    (raw / "trials.toml").write_text(
        '[subjects.S01]\nheight_m = 1.85\nmass_kg = 76.0\n\n'
        '[[trials]]\nfile = "S01_robot_01.c3d"\nsubject = "S01"\ncondition = "robot-like"\ntruth = "S01_robot_01.truth.json"\n\n'
        '[[trials]]\nfile = "S01_normal_03.csv"\nsubject = "S01"\ncondition = "normal"\ntruth = "S01_normal_03.truth.json"\n')
    (raw / "stray.c3d").write_bytes(b"")
    out1, out2 = tmp_path / "p1", tmp_path / "p2"
    assert cli(["--manifest", str(raw / "trials.toml"), "--out", str(out1)]) == 0
    assert "stray.c3d" in caplog.text  # a file the manifest does not name is reported, not used
    assert cli(["-q", "--manifest", str(raw / "trials.toml"), "--out", str(out2)]) == 0
    names = sorted(p.name for p in out1.iterdir())
    assert names == ["S01_normal_03.json", "S01_normal_03.npz", "S01_robot_01.json", "S01_robot_01.npz"]
    for n in names:
        assert (out1 / n).read_bytes() == (out2 / n).read_bytes(), n
    t = load_trial(out1 / "S01_robot_01.npz")
    assert t.condition == "robot-like" and t.subject_mass_kg == 76.0
    # in the progression frame the subject walks toward +x with z up
    pel = np.nanmean(t.markers[:, :4], axis=1)
    assert pel[-1, 0] - pel[0, 0] > 2.0 and 0.7 < np.nanmean(pel[:, 2]) < 1.1


def _bytes(d, name, data):
    (d / name).write_bytes(data)
    return d / name


def _csv(tmp_path, text):
    f = tmp_path / "bad.csv"
    f.write_text(text)
    return f


GOOD_CSV = ("Trajectories\n100\n,,S:LASI,,\nFrame,Sub Frame,X,Y,Z\n,,mm,mm,mm\n"
            + "".join(f"{i},0,{i}.0,2.0,900.0\n" for i in range(1, 30)))


@pytest.mark.parametrize("make, problem", [
    (lambda d: d / "missing.c3d", "not found"),
    (lambda d: _bytes(d, "empty.c3d", b""), "empty"),
    (lambda d: _bytes(d, "junk.c3d", b"\x00\x01junk" * 300), "C3D"),
    (lambda d: _bytes(d, "cut.c3d", (RAW / "S01_robot_01.c3d").read_bytes()[:200_000]), "truncated"),
    (lambda d: _csv(d, "Devices\n1000\n,,EMG\nFrame,Sub Frame,V1\n,,V\n1,0,0.1\n"), "Trajectories"),
    (lambda d: _csv(d, GOOD_CSV.replace("5.0,2.0", "5.0,abc")), "not a number"),
    (lambda d: _csv(d, GOOD_CSV.replace(",,mm,mm,mm", ",,furlong,mm,mm")), "unit"),
    (lambda d: _csv(d, GOOD_CSV[:-8]), "truncated"),                      # cut inside the last row
    (lambda d: _bytes(d, "x.c3d", (RAW / "S01_robot_01.c3d").read_bytes()), "Nyquist"),  # --marker-cutoff 60
])
def test_bad_input(tmp_path, capsys, make, problem):
    f = make(tmp_path)
    out = tmp_path / "out" / "T.npz"
    extra = ["--marker-cutoff", "60"] if problem == "Nyquist" else []
    code, err = _run(capsys, str(f), "-o", str(out), *extra)
    assert code == 2
    assert len(err) == 1 and err[0].startswith(f"error: {f}") and problem.lower() in err[0].lower(), err
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_manifest_naming_a_missing_file(tmp_path, capsys):
    (tmp_path / "trials.toml").write_text('[subjects.A]\nheight_m = 1.7\nmass_kg = 70\n\n'
                                          '[[trials]]\nfile = "nope.c3d"\nsubject = "A"\ncondition = "normal"\n')
    code, err = _run(capsys, "--manifest", str(tmp_path / "trials.toml"), "--out", str(tmp_path / "out"))
    assert code == 2 and len(err) == 1 and "nope.c3d" in err[0] and "missing" in err[0]
    assert not (tmp_path / "out").exists()


def test_help_exits_zero(capsys):
    with pytest.raises(SystemExit) as e:
        cli(["--help"])
    assert e.value.code == 0


@pytest.mark.parametrize("subject, trial, problem", [
    ("height_m = 185\nmass_kg = 76", "", "centimetres"),
    ("height_m = 1.85\nmass_kg = 76", 'landmarks = { LHEEL = "X" }', "unknown landmark"),
])
def test_manifest_typos(tmp_path, capsys, subject, trial, problem):
    shutil.copy(RAW / "S01_robot_01.c3d", tmp_path / "a.c3d")
    (tmp_path / "trials.toml").write_text(f'[subjects.A]\n{subject}\n\n[[trials]]\nfile = "a.c3d"\n'
                                          f'subject = "A"\ncondition = "normal"\n{trial}\n')
    code, err = _run(capsys, "--manifest", str(tmp_path / "trials.toml"), "--out", str(tmp_path / "out"))
    assert code == 2 and len(err) == 1 and problem in err[0] and "trials.toml" in err[0]


def test_manifest_without_trials(tmp_path, capsys):
    (tmp_path / "trials.toml").write_text("[subjects.A]\nheight_m = 1.7\nmass_kg = 70\n")
    code, err = _run(capsys, "--manifest", str(tmp_path / "trials.toml"))
    assert code == 2 and "no [[trials]]" in err[0]


def test_unwritable_output(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    code, err = _run(capsys, str(RAW / "S01_robot_01.c3d"), "-o", str(blocker / "sub" / "T.npz"))
    assert code == 2 and len(err) == 1 and err[0].startswith("error: ")
