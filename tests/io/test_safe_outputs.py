"""Outputs never destroy inputs, and a killed run leaves nothing the next run keeps (issue 17)."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import pytest

from pipeline.io.artifacts import read_json, remove_stale_temps, write_json
from stages import events as events_stage
from stages import ingest as ingest_stage
from stages import strides as strides_stage
from tests.conftest import ROOT

RAW = ROOT / "raw" / "S01_normal_01.c3d"


def _err(capsys) -> list[str]:
    return [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]


@pytest.fixture
def trial(tmp_path):
    src = tmp_path / "lab.c3d"
    src.write_bytes(RAW.read_bytes())
    t = tmp_path / "t.npz"
    assert ingest_stage.cli(["-q", str(src), "-o", str(t)]) == 0
    e = tmp_path / "e.json"
    assert events_stage.cli(["-q", str(t), "-o", str(e)]) == 0
    return src, t, e


@pytest.mark.parametrize("name, why", [("lab.c3d", "ends in '.c3d'"), ("x.json", "ends in '.json'"),
                                       ("folder.npz", "this is a folder")])
def test_ingest_refuses_an_output_that_is_not_a_new_npz(trial, tmp_path, capsys, name, why):
    """-o equal to the input C3D once wrote the npz over it (exit 0); -o x.json wrote the JSON over the npz."""
    src, t, _ = trial
    (tmp_path / "folder.npz").mkdir()
    before = {p: p.read_bytes() for p in (src, t)}
    target = tmp_path / name
    code = ingest_stage.cli(["-q", str(src), "-o", str(target)])
    err = _err(capsys)
    assert code == 2 and len(err) == 1 and err[0].startswith(f"error: {target}:") and why in err[0]
    assert all(p.read_bytes() == b for p, b in before.items())


def test_events_and_strides_never_write_over_their_inputs(trial, capsys):
    src, t, e = trial
    before = {p: p.read_bytes() for p in (t, t.with_suffix(".json"), e)}
    assert events_stage.cli(["-q", str(t), "-o", str(t.with_suffix(".json"))]) == 2
    assert "overwrite the input" in _err(capsys)[0]
    assert strides_stage.cli(["-q", str(t), str(e), "-o", str(e)]) == 2
    assert "overwrite the input" in _err(capsys)[0]
    # strides writes an .npz beside its .json: t.json would put it on the trial
    assert strides_stage.cli(["-q", str(t), str(e), "-o", str(t.with_suffix(".json"))]) == 2
    assert f"overwrite the input {t}" in _err(capsys)[0]
    assert all(p.read_bytes() == b for p, b in before.items())


def test_a_kill_during_the_final_rename_is_recovered(tmp_path):
    """A writer killed (SIGKILL) just before its rename leaves its temporary file and the old artifact; the next
    write removes the leftover and puts the new artifact in place, and a live writer's temporary stays."""
    target = tmp_path / "a.json"
    write_json(target, {"schema": "x/1", "v": 1})
    code = textwrap.dedent(f"""
        import os, signal
        from pipeline.io import artifacts
        os.replace = lambda a, b: os.kill(os.getpid(), signal.SIGKILL)
        artifacts.write_json({str(target)!r}, {{"schema": "x/1", "v": 2}})
    """)
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, check=False)
    assert proc.returncode == -9
    left = list(tmp_path.glob(".a.json.*.tmp"))
    assert len(left) == 1 and read_json(target)["v"] == 1          # the old artifact, whole
    live = tmp_path / f".a.json.{os.getppid()}.abc.tmp"            # a running process's (the test's parent)
    live.write_text("{}")
    write_json(target, {"schema": "x/1", "v": 3})
    assert not left[0].exists() and live.exists() and read_json(target)["v"] == 3
    assert json.loads(target.read_text())["schema"] == "x/1"
    assert remove_stale_temps(target) == []
