"""A malformed corpus through ingest → events → strides (issue 17: "Done when").

Each case of :mod:`tests.io.malformed_corpus` (made from the committed default data only) runs through the
stages in-process, by their ``cli`` functions, as ``python -m stages.<stage> -q …`` would run them. Per stage:

- the exit status is 0 or 2, and no exception escapes;
- on 2, stderr is exactly one ``error: `` line, after ``warning:`` lines only; the stage left its folder as it
  found it (no output, no temporary file, nothing changed); the later stages are not run;
- on 0, the figures are plausible: every finite marker coordinate inside a lab volume and the pelvis at a
  standing height above the floor (ingest), walking speeds of the kept strides (strides);
- no stage ever changes a file it reads, nor any file beside it other than its own outputs;
- ``expect`` of the case holds: ``refused`` means 2 at ``refuse_at`` (0 before it), ``processed`` 0 everywhere.

Stderr is what a terminal would show: the stage's log records (root handler on stderr at WARNING, as ``-q``
sets) and Python warnings (printed by the interpreter in a real run), then the stage's own prints.
"""
from __future__ import annotations

import hashlib
import json
import logging
import sys
import tempfile
import traceback
import warnings
from pathlib import Path

import numpy as np
import pytest

from pipeline.io.artifacts import load_trial
from pipeline.io.landmarks import PELVIS, resolve
from stages import events as events_stage
from stages import ingest as ingest_stage
from stages import strides as strides_stage
from tests.io.malformed_corpus import HEIGHT_M, MASS_KG, STAGES, Case, build_corpus

MODULES = {"ingest": ingest_stage, "events": events_stage, "strides": strides_stage}
LAB_XY_M, LAB_Z_M = 30.0, (-0.5, 5.0)
PELVIS_Z_M = (0.5, 1.5)
SPEED_M_S = (0.1, 3.0)


def _case_names() -> list[str]:
    with tempfile.TemporaryDirectory() as d:
        return [c.name for c in build_corpus(Path(d))]


NAMES = _case_names()


@pytest.fixture(scope="module")
def corpus(tmp_path_factory) -> dict[str, Case]:
    cases = build_corpus(tmp_path_factory.mktemp("malformed"))
    assert [c.name for c in cases] == NAMES
    return {c.name: c for c in cases}


def test_corpus_is_large_enough():
    assert len(NAMES) >= 60


# -- helpers ---------------------------------------------------------------------------------------------------

def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _snapshot(folder: Path) -> dict[str, str]:
    """Every entry under ``folder``: relative path → sha256 of a file, ``"dir"`` of a folder."""
    out = {}
    for p in sorted(folder.rglob("*")):
        out[str(p.relative_to(folder))] = "dir" if p.is_dir() else _sha(p) if p.exists() else "dangling"
    return out


def _run(stage: str, argv: list[str], capsys) -> tuple[int | None, list[str], str | None]:
    """``(exit status, non-empty stderr lines, escaped exception or None)`` of one in-process stage call."""
    capsys.readouterr()
    root = logging.getLogger()
    saved = root.handlers[:], root.level
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("%(message)s"))
    root.handlers, escaped, code = [handler], None, None
    root.setLevel(logging.WARNING)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("default")
        try:
            code = MODULES[stage].cli(argv)
        except BaseException as e:  # noqa: BLE001 - an escaped exception is the finding
            tb = traceback.extract_tb(e.__traceback__)[-1]
            escaped = f"{type(e).__name__}: {e} (at {Path(tb.filename).name}:{tb.lineno})"
        finally:
            root.handlers, _ = saved
            root.setLevel(saved[1])
    err = capsys.readouterr().err
    lines = [f"{w.category.__name__} ({Path(w.filename).name}:{w.lineno}): {w.message}" for w in caught]
    lines += [ln for ln in err.splitlines() if ln.strip()]
    return code, lines, escaped


def _trial_figures(npz: Path) -> list[str]:
    """Implausible figures of an ingested trial (empty: plausible)."""
    t = load_trial(npz)
    m = np.asarray(t.markers, float)
    bad = []
    with np.errstate(invalid="ignore"):
        for axis, lo, hi in ((0, -LAB_XY_M, LAB_XY_M), (1, -LAB_XY_M, LAB_XY_M), (2, *LAB_Z_M)):
            v = m[..., axis]
            out = np.isfinite(v) & ~((v > lo) & (v < hi))
            if out.any():
                bad.append(f"{int(out.sum())} {'xyz'[axis]} coordinates outside ({lo:g}, {hi:g}) m, e.g. "
                           f"{v[out].flat[0]:.4g} m")
        if not np.isfinite(m).any():
            bad.append("no finite marker coordinate")
        idx = resolve(t.marker_names, t.meta.get("landmarks", {}))
        pel = [idx[k] for k in PELVIS if k in idx]
        if not pel:
            bad.append(f"no pelvis marker among {t.marker_names}")
        else:
            z = np.where(np.isfinite(m[:, pel, 2]), m[:, pel, 2], np.nan)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # frames without any pelvis marker
                med = float(np.nanmedian(np.nanmean(z, axis=1)))
            if not PELVIS_Z_M[0] <= med <= PELVIS_Z_M[1]:
                bad.append(f"pelvis median height {med:.4g} m above the floor (plausible {PELVIS_Z_M})")
    return bad


def _stride_figures(doc_path: Path) -> list[str]:
    doc = json.loads(doc_path.read_text())
    strides = doc.get("strides") or []
    if not strides:
        return ["exit 0 but no kept stride"]
    speeds = [s["parameters"].get("speed_m_s") for s in strides]
    bad = [v for v in speeds if v is None or not SPEED_M_S[0] <= v <= SPEED_M_S[1]]
    return [f"kept-stride speeds {[None if v is None else round(v, 3) for v in speeds]} m/s "
            f"(plausible {SPEED_M_S})"] if bad else []


# -- the test ------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("name", NAMES)
def test_malformed_case(corpus, name, capsys):
    case = corpus[name]
    d = case.folder
    raw_sha = _sha(case.path)
    npz, ev, st = case.out("ingest"), case.out("events"), case.out("strides")
    argv = {"ingest": ["-q", str(case.path), "-o", str(npz), "--height", str(HEIGHT_M), "--mass", str(MASS_KG)],
            "events": ["-q", str(npz), "-o", str(ev)],
            "strides": ["-q", str(npz), str(ev), "-o", str(st)]}
    reads = {"ingest": [case.path], "events": [npz, npz.with_suffix(".json")],
             "strides": [npz, npz.with_suffix(".json"), ev]}
    problems, codes = [], {}
    for stage in STAGES:
        out = case.out(stage)
        before = _snapshot(d)
        read_sha = {p: _sha(p) for p in reads[stage] if p.is_file()}
        code, lines, escaped = _run(stage, argv[stage], capsys)
        after = _snapshot(d)
        codes[stage] = code
        where = f"{stage} (exit {code})"
        if escaped:
            problems.append(f"{where}: exception escaped: {escaped}; stderr {lines}")
            break
        if code not in (0, 2):
            problems.append(f"{where}: exit status not 0 or 2; stderr {lines}")
        for p, h in read_sha.items():
            if not p.is_file() or _sha(p) != h:
                problems.append(f"{where}: its input {p.name} was changed")
        # each case's outputs are new files: whatever existed before a stage ran is an input or a bystander
        changed = sorted(k for k, v in before.items() if after.get(k) != v)
        if changed:
            problems.append(f"{where}: changed or removed files that existed before it ran: {changed}")
        temps = sorted(p.name for p in out.parent.glob(".*.tmp*"))
        if temps:
            problems.append(f"{where}: temporary files left: {temps}")
        if code == 2:
            errors = [ln for ln in lines if ln.startswith("error: ")]
            others = [ln for ln in lines if not ln.startswith(("error: ", "warning:"))]
            if len(errors) != 1 or lines[-1:] != errors or others:
                problems.append(f"{where}: stderr is not warnings then one 'error: ' line: {lines}")
            missing = [w for w in case.words if not any(w in e for e in errors)]
            if missing:
                problems.append(f"{where}: the error does not say {missing}: {errors}")
            if after != before:
                new = sorted(set(after) - set(before))
                problems.append(f"{where}: refused but its folder changed (new: {new})")
            break
        if code != 0:
            break
        bad_lines = [ln for ln in lines if ln.startswith("error")]
        if bad_lines:
            problems.append(f"{where}: exit 0 with error lines {bad_lines}")
        if stage == "ingest":
            if not npz.is_file():
                problems.append(f"{where}: exit 0 but no {npz.name}")
                break
            problems += [f"{where}: implausible: {b}" for b in _trial_figures(npz)]
        elif stage == "strides":
            problems += [f"{where}: implausible: {b}" for b in _stride_figures(st.with_suffix(".json"))]
    if _sha(case.path) != raw_sha:
        problems.append("the lab file was changed")
    if case.expect == "processed" and any(codes.get(s) != 0 for s in STAGES):
        problems.append(f"expected processed by every stage, got {codes}")
    if case.expect == "refused":
        at = case.refuse_at or "ingest"
        before_at = STAGES[:STAGES.index(at)]
        if codes.get(at) != 2 or any(codes.get(s) != 0 for s in before_at):
            problems.append(f"expected refused by {at}, got {codes}")
    assert not problems, f"[{case.kind}] {case.name} ({case.note}):\n  " + "\n  ".join(problems)
