"""Real builds, not dry runs (issue 19): on a tiny synthetic archive (2 subjects × 2 trials), Snakemake at -j 2
through the per-trial and compare rules, and make at -j 2 through the per-trial stages and compare, write the
same bytes as a serial make of the same targets. Each build runs in a scratch tree (bench/make_tree.py). The
report is left out: its inputs are these artifacts, and the same inputs giving the same report bytes is
tests/report/test_report.py's (two reports here cost 35 s of the suite's 10 minutes). Slower than most tests,
since every stage runs for real on four trials: about 70 s for the module on 2 shared cores."""
from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from bench.make_tree import SNAKEMAKE, artifact_digests, differing, make_env, run_make, run_snakemake, scratch_tree

MANIFEST = "archive/trials.toml"
PER_TRIAL = ("ingest", "events", "strides", "filter")
ROBOT_INPUTS = [x for f in ("joints.csv", "dmp.json", "replay.json", "dynamics.json")
                for x in ("-o", f"processed/robots/g1/{f}")]   # not remade: the report shows the gait sections


@pytest.fixture(scope="module")
def archive(tmp_path_factory):
    if shutil.which("make") is None:
        pytest.skip("GNU make is not installed")
    root = tmp_path_factory.mktemp("identity")
    subprocess.run([sys.executable, "-m", "stages.raw", "-q", "--subjects", "2", "--trials", "2", "--out",
                    str(root / "archive")], check=True, env=make_env())
    return root


def _tree(archive: Path, name: str) -> Path:
    tree = scratch_tree(archive / name)
    (tree / "archive").symlink_to(archive / "archive")
    return tree


def _make(tree: Path, goals, jobs: int) -> None:
    run_make(tree, goals, jobs=jobs, manifest=MANIFEST, extra=ROBOT_INPUTS, timeout=600)


@pytest.fixture(scope="module")
def serial(archive):
    """A serial make of the per-trial stages and compare (the report: in the test that compares it)."""
    tree = _tree(archive, "serial")
    _make(tree, [*PER_TRIAL, "compare"], jobs=1)
    return tree


def test_make_j2_writes_the_bytes_of_a_serial_make(archive, serial):
    _make(serial, ["filter"], jobs=1)
    tree = _tree(archive, "parallel")
    _make(tree, ["compare", "filter"], jobs=2)
    files = artifact_digests(tree)
    assert "processed/comparison.csv" in files and "processed/subject_summary.npz" in files
    assert len([k for k in files if k.startswith("processed/trials/") and k.endswith(".npz")]) == 4
    assert differing(files, artifact_digests(serial)) == []


def test_snakemake_j2_writes_the_bytes_of_a_serial_make(archive, serial):
    if not SNAKEMAKE.exists():
        pytest.skip("snakemake is not installed (pip install -e '.[cluster]')")
    tree = _tree(archive, "snakemake")
    trials = sorted(p.stem for p in (serial / "processed" / "joints").glob("*.npz"))
    targets = ["processed/comparison.csv", *(f"processed/joints/{t}.npz" for t in trials)]
    run_snakemake(tree, targets, jobs=2, manifest=MANIFEST, timeout=600)
    files = artifact_digests(tree, ("processed",))
    assert len(trials) == 4 and "processed/stride_table.parquet" in files
    assert differing(files, artifact_digests(serial, ("processed",))) == []
