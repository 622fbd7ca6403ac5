"""The Snakemake workflow (issue 19, workflow/Snakefile): its jobs come per trial from the manifest and per
robot and experiment from the config, calling the stage CLIs; the SLURM profile passes a dry run. On a
scratch tree (its inputs exist, nothing is built)."""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from collections import Counter
from pathlib import Path

import pytest

from tests.conftest import ROOT

SNAKEMAKE = Path(sys.executable).with_name("snakemake")


@pytest.fixture
def tree(tmp_path):
    if not SNAKEMAKE.exists():
        pytest.skip("snakemake is not installed (pip install -e '.[cluster]')")
    for name in ("pipeline", "stages", "robots", "workflow"):
        (tmp_path / name).symlink_to(ROOT / name)
    raw = tmp_path / "raw"
    raw.mkdir()
    text = "[subjects.S01]\nheight_m = 1.8\nmass_kg = 75.0\n"
    for i, cond in (("A_01", "normal"), ("A_02", "robot-like"), ("A_03", "normal")):
        (raw / f"{i}.c3d").write_bytes(b"not read by a dry run")
        text += f'\n[[trials]]\nid = "{i}"\nfile = "{i}.c3d"\nsubject = "S01"\ncondition = "{cond}"\n'
    (raw / "trials.toml").write_text(text)
    return tmp_path


def _dry(tree, *args) -> str:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    r = subprocess.run([str(SNAKEMAKE), "-s", "workflow/Snakefile", "-n", "--quiet", "rules", *args], cwd=tree,
                       capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    return r.stdout + r.stderr


def _jobs(out: str) -> Counter:
    """The job counts of Snakemake's dry-run table."""
    return Counter({m.group(1): int(m.group(2)) for m in re.finditer(r"^(\w+)\s+(\d+)$", out, re.M)})


def test_jobs_per_trial_robot_and_experiment(tree):
    jobs = _jobs(_dry(tree, "-j", "2", "--config", "robots=g1,talos", "experiments=turn,push"))
    assert jobs["ingest"] == jobs["events"] == jobs["strides"] == jobs["filter"] == 3
    assert jobs["compare"] == jobs["demo"] == jobs["report"] == 1
    for rule in ("scale", "ik", "dmp", "walk", "motion", "replay", "dynamics"):
        assert jobs[rule] == 2, rule
    assert jobs["experiment"] == 4


def test_the_slurm_profile_passes_a_dry_run(tree):
    jobs = _jobs(_dry(tree, "--profile", "workflow/profiles/slurm"))
    assert jobs["ingest"] == 3 and jobs["report"] == 1
