"""Archive scaling benchmark (issue 19): synthetic archives of 50, 100, 200 and 400 trials (``stages.raw
--subjects S --trials T``, 10 trials per subject: 400 = 40 × 10) built through the Makefile's per-trial stages
(ingest, events, strides, filter) and aggregates (compare, demo) with ``MANIFEST=`` pointing at the archive, at
``-j 1`` and ``-j 2``, each in a scratch tree of its own (never the project's ``processed/``), all with a copy of
the code taken when the benchmark starts.

Per size and stage: the wall time [s] and the peak resident memory of the largest process [MiB] at each ``-j``,
and the -j 2 / -j 1 speed-up (the table's "× baseline"); per size, the per-trial stages' time per trial; over the
sizes, the growth per trial (least-squares slope of the wall time, and of each stage's peak memory, against the
number of trials).

At the largest size, the build identity: both make trees go on to ``make compare filter motion report`` (the
default robot's chain from the archive's demonstration, and the report), a third tree is built by
``snakemake -j 2`` (workflow/Snakefile, its ``all``), and the three builds' artifacts (processed/, reports/) must
be the same bytes. A difference is listed and fails the benchmark (exit 1 from ``python -m bench``).

    python -m bench archive                    # 50, 100, 200, 400 trials (about 1.5 h on 2 cores)
    python -m bench archive --sizes 20,40      # a quick check
"""
from __future__ import annotations

import logging
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from bench import CheckFailed
from bench.make_tree import (SNAKEMAKE, artifact_digests, differing, make_env, run_make, run_snakemake,
                             scratch_tree)

log = logging.getLogger("bench.archive")

SIZES = (50, 100, 200, 400)
TRIALS_PER_SUBJECT = 10
PER_TRIAL = ("ingest", "events", "strides", "filter")
AGGREGATES = ("compare", "demo")
STAGES = (*PER_TRIAL, *AGGREGATES)
JOBS = (1, 2)
MANIFEST = "archive/trials.toml"
# after the stages: what snakemake's `all` builds besides them (the default robot's chain, its motion clip, the
# report), so the make and Snakemake builds hold the same artifacts
IDENTITY_GOALS = ("compare", "filter", "motion", "report")


def shape(n: int) -> tuple[int, int]:
    """(subjects, trials per subject) of an ``n``-trial archive: 10 trials a subject, fewer below 10 trials."""
    if n < 2 or (n > TRIALS_PER_SUBJECT and n % TRIALS_PER_SUBJECT):
        raise ValueError(f"{n} trials: give 2-{TRIALS_PER_SUBJECT} or a multiple of {TRIALS_PER_SUBJECT}")
    return (n // TRIALS_PER_SUBJECT, TRIALS_PER_SUBJECT) if n >= TRIALS_PER_SUBJECT else (1, n)


def build(root: Path, n: int, tree: Path) -> Path:
    """The ``n``-trial archive in ``root/archive``, written by ``tree``'s copy of the code; returns that folder."""
    subjects, trials = shape(n)
    subprocess.run([sys.executable, "-m", "stages.raw", "-q", "--subjects", str(subjects), "--trials", str(trials),
                    "--out", str(root / "archive")], check=True, env=make_env(), cwd=tree)
    return root / "archive"


def tree_with(archive: Path, dest: Path, code: Path) -> Path:
    """A scratch tree at ``dest`` with the code of ``code`` (a snapshot) and ``archive`` as its ``archive/``: every
    build reads the same files by the same relative paths."""
    tree = scratch_tree(dest, code)
    (tree / "archive").symlink_to(archive)
    return tree


def measure(n: int, work: Path, code: Path, *, identity: bool = False) -> dict:
    """{(stage, jobs): run_make's figures} for one archive size, each -j in a tree of its own, stage by stage from
    an empty processed/ (each stage at every -j before the next stage). With ``identity``: also ("robot and report", jobs), ("snakemake", 2), and "identity":
    {"builds": their names, "artifacts": how many the first wrote, "differ": [(build, paths that differ from the
    first's)]}."""
    root = work / f"archive_{n}"
    archive = root / "archive"
    trees = {j: tree_with(archive, root / f"make_j{j}", code) for j in JOBS}
    build(root, n, trees[JOBS[0]])
    out = {}
    # stage by stage, each -j in turn: the two runs of a stage are minutes apart, not an hour, so a machine whose
    # speed drifts (a shared host) moves both alike
    for stage in STAGES:
        for jobs, tree in trees.items():
            out[stage, jobs] = r = run_make(tree, [stage], jobs=jobs, manifest=MANIFEST)
            log.info("%d trials, make -j %d %s: %.1f s, %.0f MiB", n, jobs, stage, r["wall_s"], r["max_rss_mb"])
    if not identity:
        return out
    for jobs, tree in trees.items():
        out["robot and report", jobs] = r = run_make(tree, IDENTITY_GOALS, jobs=jobs, manifest=MANIFEST)
        log.info("%d trials, make -j %d %s: %.1f s", n, jobs, " ".join(IDENTITY_GOALS), r["wall_s"])
    builds = {f"make -j {j}": artifact_digests(tree) for j, tree in trees.items()}
    if SNAKEMAKE.exists():
        out["snakemake", 2] = r = run_snakemake(tree_with(archive, root / "snakemake", code), jobs=2,
                                                manifest=MANIFEST)
        log.info("%d trials, snakemake -j 2: %.1f s, %.0f MiB", n, r["wall_s"], r["max_rss_mb"])
        builds["snakemake -j 2"] = artifact_digests(root / "snakemake")
    else:
        log.warning("snakemake is not installed (pip install -e '.[cluster]'): make builds compared only")
    (ref_name, ref), *others = builds.items()
    diffs = [(name, d) for name, digests in others if (d := differing(ref, digests))]
    out["identity"] = {"builds": tuple(builds), "artifacts": len(ref), "differ": diffs}
    log.info("%d trials: %s: %d artifacts, %s", n, ", ".join(builds), len(ref),
             "the same bytes" if not diffs else f"{len(diffs)} builds differ")
    return out


def slope(x, y) -> float:
    """Least-squares slope of ``y`` on ``x`` (NaN for fewer than two sizes)."""
    return float(np.polyfit(np.asarray(x, float), np.asarray(y, float), 1)[0]) if len(set(x)) > 1 else float("nan")


def rows_of(results: dict[int, dict]) -> list[tuple]:
    """The benchmark table's rows of :func:`measure`'s figures per size (× baseline: the -j 1 time over this
    row's, so the -j 2 rows carry the speed-up)."""
    groups = {**{s: (s,) for s in STAGES}, "per-trial stages": PER_TRIAL, "all stages": STAGES}

    def wall(res, group, j):
        return sum(res[s, j]["wall_s"] for s in groups[group])

    def peak(res, group, j):
        return max(res[s, j]["max_rss_mb"] for s in groups[group])

    rows = []
    for n, res in results.items():
        for group in groups:
            for j in JOBS:
                w = wall(res, group, j)
                rows.append(("archive", f"make -j {j} {group} (peak {peak(res, group, j):.0f} MiB)", f"{n} trials",
                             w, "s", wall(res, group, JOBS[0]) / w if w else float("nan")))
        for j in JOBS:
            rows.append(("archive", f"make -j {j} per-trial stages, per trial", f"{n} trials",
                         wall(res, "per-trial stages", j) / n, "s/trial", 1.0))
        if "identity" in res:
            for key, r in res.items():
                if key[0] in ("robot and report", "snakemake"):
                    what = (f"make -j {key[1]} {' '.join(IDENTITY_GOALS)}" if key[0] != "snakemake"
                            else "snakemake -j 2 (all, from nothing)")
                    rows.append(("archive", f"{what} (peak {r['max_rss_mb']:.0f} MiB)", f"{n} trials", r["wall_s"],
                                 "s", 1.0))
            ident = res["identity"]
            rows.append(("archive", f"artifacts differing from make -j 1's: {', '.join(ident['builds'][1:])}",
                         f"{n} trials, {ident['artifacts']} artifacts",
                         float(sum(len(d) for _, d in ident["differ"])), "files", 1.0))
    sizes = list(results)
    if len(sizes) < 2:
        return rows   # no growth from one size
    span = f"{sizes[0]}-{sizes[-1]} trials"
    for group in ("all stages", "per-trial stages"):
        for j in JOBS:
            rows.append(("archive", f"growth per trial: {group}, -j {j}", span,
                         slope(sizes, [wall(results[n], group, j) for n in sizes]), "s/trial", 1.0))
    for stage in STAGES:
        rows.append(("archive", f"growth per trial: {stage} peak memory, -j 1", span,
                     slope(sizes, [results[n][stage, 1]["max_rss_mb"] for n in sizes]), "MiB/trial", 1.0))
    return rows


def bench_archive(rows: list, sizes=SIZES) -> None:
    """The rows of :func:`rows_of` for ``sizes``, the build identity at the largest; raises CheckFailed (after the
    rows are added) if the builds differ."""
    sizes = sorted(sizes)
    with tempfile.TemporaryDirectory(prefix="bench-archive-") as tmp:
        code = scratch_tree(Path(tmp) / "code")   # the code as it is now, for every build of the run
        results = {n: measure(n, Path(tmp), code, identity=n == sizes[-1]) for n in sizes}
    rows.extend(rows_of(results))
    diffs = results[sizes[-1]]["identity"]["differ"]
    if diffs:
        raise CheckFailed("; ".join(f"{name} differs from make -j 1 in {len(d)} artifacts: {', '.join(d[:10])}"
                                    for name, d in diffs))
