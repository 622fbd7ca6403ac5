"""The Makefile's per-trial targets (issue 19): a trial added to a built manifest, or one trial's entry
edited, re-runs only that trial's ingest, events, strides and filter, then the aggregates; the other trials'
targets stay up to date. Checked with make itself on a scratch tree (its recipes listed by ``make -n`` after
``make -t`` marked a build done), so it runs in a second and builds nothing."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys

import pytest

from tests.conftest import ROOT

TRIAL = '''
[[trials]]
id = "{id}"
file = "{id}.c3d"
subject = "S01"
condition = "{condition}"
'''


def _manifest(ids: dict) -> str:
    return "[subjects.S01]\nheight_m = 1.8\nmass_kg = 75.0\n" + "".join(
        TRIAL.format(id=i, condition=c) for i, c in ids.items())


@pytest.fixture
def tree(tmp_path):
    if shutil.which("make") is None:
        pytest.skip("GNU make is not installed")
    for name in ("Makefile", "pyproject.toml", "constraints.txt"):
        shutil.copy(ROOT / name, tmp_path / name)
    for name in ("pipeline", "stages", "robots"):
        (tmp_path / name).symlink_to(ROOT / name)
    (tmp_path / "raw").mkdir()
    (tmp_path / ".venv").mkdir()
    (tmp_path / ".venv" / ".installed").touch()
    for d in ("trials", "events", "strides", "joints", ".settings"):   # make -t touches files, makes no folder
        (tmp_path / "processed" / d).mkdir(parents=True)
    return tmp_path


# the settings' files are remade on every run and rewritten only when a setting changes (none does here):
# ``-o`` tells make so, which ``-n`` cannot find out by itself
SETTINGS = ("-o", "processed/.settings/EVENTS_METHOD.var", "-o", "processed/.settings/DEMO_CONDITION.var")


def _make(tree, *args) -> list[str]:
    """The stage commands make runs (or, with -n, would run)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    r = subprocess.run(["make", "--no-print-directory", "-C", str(tree), f"PYTHON={sys.executable}", *SETTINGS,
                        *args], capture_output=True, text=True, env=env, timeout=120)
    assert r.returncode == 0, r.stderr
    return [ln for ln in r.stdout.splitlines() if " -m stages." in ln]


def _write(tree, ids: dict) -> None:
    for i in ids:
        f = tree / "raw" / f"{i}.c3d"
        if not f.exists():
            f.write_bytes(b"not read by make")
    (tree / "raw" / "trials.toml").write_text(_manifest(ids))


def _stale(lines, trial_ids) -> dict:
    return {t: [ln for ln in lines if t in ln] for t in trial_ids}


def test_a_new_or_edited_trial_rebuilds_only_itself_and_the_aggregates(tree):
    goals = ("ingest", "events", "strides", "filter", "compare", "demo")
    trials = {"A_01": "normal", "A_02": "robot-like"}
    _write(tree, trials)
    made = _make(tree, "-t", *goals)               # the build, marked done (the per-trial rules made for real)
    assert made == [ln for ln in made if "stages.trial_rules" in ln] and (tree / "processed" / ".trials.mk").exists()
    assert _make(tree, "-n", *goals) == []         # nothing to do
    # one more trial: its four targets and the aggregates run, nothing of A_01 or A_02
    trials["A_03"] = "normal"
    _write(tree, trials)
    lines = _make(tree, "-n", *goals)
    stale = _stale(lines, trials)
    assert stale["A_01"] == [] and stale["A_02"] == []
    assert [s.split()[2] for s in stale["A_03"]] == ["stages.ingest", "stages.events", "stages.strides",
                                                    "stages.filter"]
    assert any("stages.compare" in ln for ln in lines) and any("stages.demo" in ln for ln in lines)
    _make(tree, "-t", *goals)
    # one trial's entry edited (its condition): that trial alone
    trials["A_02"] = "normal"
    _write(tree, trials)
    stale = _stale(_make(tree, "-n", *goals), trials)
    assert stale["A_01"] == [] and stale["A_03"] == [] and len(stale["A_02"]) == 4
