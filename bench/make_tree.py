"""A scratch copy of the project for running its Makefile away from the real ``processed/`` (the archive
benchmark, the make byte-identity tests): the Makefile, the install files and the code folders copied, a
stand-in ``.venv/.installed`` (the interpreter is passed as ``PYTHON=``, so no venv is made); one measured make or
Snakemake run (:func:`run_make`, :func:`run_snakemake`: wall time and the peak resident memory of its largest
process); and the digests of a build's artifacts, to compare builds (:func:`artifact_digests`)."""
from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
COPIED = ("Makefile", "pyproject.toml", "constraints.txt")
# copied, not linked: a build runs the code as it was when its tree was made (`python -m` puts the tree first on
# sys.path), and make sees no source change when the project's files are edited during a long benchmark
CODE = ("pipeline", "stages", "robots", "workflow")

# run in a child interpreter: its RUSAGE_CHILDREN covers make and every stage make ran (all waited for), and
# nothing else of this process
_MEASURE = """
import json, resource, subprocess, sys, time
t0 = time.perf_counter()
r = subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
print(json.dumps({"wall_s": time.perf_counter() - t0, "rc": r.returncode, "stderr": r.stderr[-2000:],
                  "max_rss_kb": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss}))
"""


def scratch_tree(dest: Path, source: Path = ROOT) -> Path:
    """``dest`` made a tree make can build in (module docstring), its files copied from ``source`` (the project,
    or an earlier scratch tree: the same code for every build of a long benchmark); returns it."""
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    for name in COPIED:
        shutil.copy(source / name, dest / name)
    for name in CODE:
        if not (dest / name).exists():
            shutil.copytree(source / name, dest / name, ignore=shutil.ignore_patterns("__pycache__"))
    (dest / ".venv").mkdir(exist_ok=True)
    (dest / ".venv" / ".installed").touch()   # after the copies: newer than pyproject.toml, so make keeps it
    return dest


def make_command(tree: Path, goals, *, jobs: int = 1, manifest: str | Path | None = None, extra=()) -> list[str]:
    """The make command line for ``goals`` in ``tree`` with this interpreter, quiet stages."""
    cmd = ["make", "--no-print-directory", "-C", str(tree), f"-j{jobs}", f"PYTHON={sys.executable}", "Q=-q"]
    if manifest is not None:
        cmd.append(f"MANIFEST={manifest}")
    return [*cmd, *extra, *goals]


def make_env() -> dict:
    """The environment of a scratch build: this project importable, one BLAS thread per process."""
    return {**os.environ, "PYTHONPATH": str(ROOT), "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
            "MKL_NUM_THREADS": "1"}


def run_measured(cmd, *, cwd: Path | None = None, timeout: float | None = None) -> dict:
    """Run ``cmd`` once, measured: ``wall_s`` [s], ``max_rss_mb`` (peak resident set of the largest single process
    it ran [MiB]), ``rc`` and the end of its ``stderr``."""
    r = subprocess.run([sys.executable, "-c", _MEASURE, *map(str, cmd)], capture_output=True, text=True,
                       env=make_env(), cwd=cwd, timeout=timeout, check=True)
    out = json.loads(r.stdout.strip().splitlines()[-1])
    out["max_rss_mb"] = out.pop("max_rss_kb") / 1024.0
    return out


def run_make(tree: Path, goals, *, jobs: int = 1, manifest=None, extra=(), timeout: float | None = None) -> dict:
    """Run make once, measured (:func:`run_measured`); raises RuntimeError with make's last error lines if it
    failed. ``extra``: more make arguments (``-o FILE``, variables)."""
    out = run_measured(make_command(tree, goals, jobs=jobs, manifest=manifest, extra=extra), timeout=timeout)
    if out["rc"] != 0:
        raise RuntimeError(f"make {' '.join(map(str, goals))} -j{jobs} failed ({out['rc']}): {out['stderr']}")
    return out


SNAKEMAKE = Path(sys.executable).with_name("snakemake")


def run_snakemake(tree: Path, targets=(), *, jobs: int = 2, manifest=None, timeout: float | None = None) -> dict:
    """Run the workflow (workflow/Snakefile) once in ``tree`` with this interpreter, measured
    (:func:`run_measured`): ``targets`` (default its ``all``); raises RuntimeError with its last error lines if it
    failed."""
    config = [f"python={sys.executable}", *([f"manifest={manifest}"] if manifest is not None else [])]
    cmd = [SNAKEMAKE, *targets, "-s", "workflow/Snakefile", "-j", str(jobs), "--quiet", "rules", "--config", *config]
    out = run_measured(cmd, cwd=tree, timeout=timeout)
    if out["rc"] != 0:
        raise RuntimeError(f"snakemake -j {jobs} failed ({out['rc']}): {out['stderr']}")
    return out


# make's bookkeeping in processed/, not artifacts
MAKE_ONLY = (".trials.mk", ".entries", ".settings")


def artifact_digests(tree: Path, folders=("processed", "reports")) -> dict[str, str]:
    """{path relative to ``tree``: SHA-256 of its bytes} of every artifact in ``folders`` (make's bookkeeping
    left out), so builds of large archives compare without holding their bytes."""
    out = {}
    for folder in folders:
        for f in sorted((tree / folder).rglob("*")):
            rel = f.relative_to(tree).as_posix()
            if f.is_file() and not any(part in MAKE_ONLY for part in Path(rel).parts):
                out[rel] = hashlib.sha256(f.read_bytes()).hexdigest()
    return out


def differing(a: dict, b: dict) -> list[str]:
    """The paths in only one of two :func:`artifact_digests`, or in both with other bytes."""
    return sorted(set(a) ^ set(b) | {k for k in set(a) & set(b) if a[k] != b[k]})
