"""The per-trial Make targets of a trials manifest (issue 19): one ingest rule per trial, so that `make -j N`
ingests trials in parallel and a new or changed trial rebuilds only itself (and the aggregates).

The Makefile includes the text of :func:`trial_rules` (``processed/.trials.mk``, remade when the manifest
changes) and turns ``TRIAL_IDS`` into the per-trial artifacts of :mod:`pipeline.io.layout` with pattern rules
(events, strides, filter). A trial's ingest depends on its own manifest entry, not on the whole manifest:
:func:`entry_record` (its file, subject with anthropometry, condition, hints) is written to
``processed/.entries/<id>.json`` only when it changes, so adding a trial, or editing one, leaves the other
trials' targets up to date. Paths are relative to the folder make runs in, where they can be.
"""
from __future__ import annotations

import json
import os
import re
from dataclasses import asdict
from pathlib import Path

from pipeline.errors import ManifestError
from pipeline.io import artifacts, layout
from pipeline.io.manifest import Manifest, TrialEntry

_SAFE = re.compile(r"[A-Za-z0-9._+\-]+")          # what a Make target may hold without quoting
_UNSAFE_PATH = re.compile(r"[\s$#:%;|*?\[\]\\'\"]")


def _rel(p: Path) -> str:
    try:
        return os.path.relpath(p)
    except ValueError:       # another drive
        return str(p)


def entry_record(entry: TrialEntry) -> str:
    """The JSON text of one manifest entry, everything ingest takes from it (deterministic)."""
    d = asdict(entry)
    d["path"], d["truth"] = _rel(entry.path), None if entry.truth is None else _rel(entry.truth)
    return json.dumps(d, sort_keys=True, indent=1, default=str) + "\n"


def write_entries(manifest: Manifest, folder: Path = layout.TRIAL_ENTRIES) -> list[Path]:
    """Write each entry's record to ``folder/<id>.json`` where it differs from the file there (so that an
    unchanged entry keeps its time stamp); returns the files written."""
    written = []
    for t in manifest.trials:
        f = layout.trial_entry(folder, t.id)
        text = entry_record(t)
        if not f.is_file() or f.read_text(encoding="utf-8") != text:
            artifacts.write_text(f, text)
            written.append(f)
    return written


def trial_rules(manifest: Manifest, ingest_prereqs: str = "$(INGEST_SRC)",
                command: str = "$(STAGE).ingest --manifest {manifest} --trial {id} $(Q)") -> str:
    """Make text: ``TRIAL_IDS`` and, per trial, ``<trials>/<id>.npz: <its file> <its entry> <ingest_prereqs>``
    with ``command``. A trial id or file name Make cannot hold is a :class:`ManifestError` naming it."""
    lines = [f"# made by stages.trial_rules from {_rel(manifest.path)}: one ingest target per trial; do not edit",
             ""]
    ids = []
    for t in manifest.trials:
        if not _SAFE.fullmatch(t.id):
            raise ManifestError(manifest.path, f"trial id {t.id!r} cannot name a Make target: use letters, digits "
                                               "and . _ + - only")
        for f in (t.path, t.truth):
            if f is not None and _UNSAFE_PATH.search(_rel(f)):
                raise ManifestError(manifest.path, f"trial {t.id!r}: {_rel(f)!r} cannot be a Make prerequisite "
                                                   "(spaces or one of $#:%;|*?[]\\'\" in the path): rename it")
        ids.append(t.id)
    lines.append("TRIAL_IDS := " + " ".join(ids))
    lines.append("")
    for t in manifest.trials:
        out = _rel(layout.trial_npz(layout.TRIALS, t.id))
        entry = layout.trial_entry(layout.TRIAL_ENTRIES, t.id)
        deps = " ".join(_rel(f) for f in (t.path, t.truth, entry) if f is not None)
        lines.append(f"{out}: {deps} {ingest_prereqs}".rstrip())
        lines.append("\t" + command.format(manifest=_rel(manifest.path), id=t.id))
        lines.append("")
    return "\n".join(lines)
