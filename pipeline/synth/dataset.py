"""The embedded default data set: several passes per condition written as a lab would export them.

:func:`build_raw` writes into a folder (``raw/`` by default, via ``make raw``):

- ``S01_<condition>_<nn>.c3d``: POINT (mm, ``S01:`` label prefixes), ANALOG (1000 Hz), FORCE_PLATFORM (two
  type-2 plates), EVENT (Foot Strike / Foot Off, Left / Right, capture times);
- ``S01_<condition>_<nn>.truth.json``: the pass' ground truth (events, per-stride parameters, CoP regions);
- ``S01_<condition>_03.csv``: the third pass of each condition also as a Vicon Nexus CSV export;
- ``trials.toml``: the manifest naming them all.

The protocol follows the thesis' Appendix B: the subject walks back and forth through the volume, so passes
alternate direction; at least ten passes in all. Same seed, same bytes.
"""
from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from pipeline.io import layout
from pipeline.io.artifacts import write_json, write_text
from pipeline.io.c3d import write_c3d
from pipeline.io.vicon_csv import write_vicon_csv
from pipeline.synth.anthropometry import Body
from pipeline.synth.conditions import NORMAL, ROBOT_LIKE
from pipeline.synth.lab import simulate_pass

log = logging.getLogger(__name__)

SEED = 20150601
SUBJECT = "S01"
PASSES = {"robot-like": (ROBOT_LIKE, "robot", 6), "normal": (NORMAL, "normal", 6)}
CSV_PASS = 3


def trial_id(short: str, k: int, subject: str = SUBJECT) -> str:
    return f"{subject}_{short}_{k:02d}"


def write_subject(folder: Path, subject: str, body: Body, passes: dict, seed: int, csv_pass: int | None = CSV_PASS,
                  conditions: dict | None = None) -> tuple[list[Path], list[tuple]]:
    """Simulate one subject's passes and write them into ``folder``: per condition name ``passes[name] =
    (Condition, short name, passes)`` (``conditions`` may replace a Condition, e.g. scaled to the subject);
    pass ``csv_pass`` of each condition also as a Nexus CSV export. Returns the files written and the
    manifest entries (id, file, condition, truth, export_of)."""
    written, entries = [], []
    for c, (name, (cond, short, n)) in enumerate(sorted(passes.items())):
        cond = (conditions or {}).get(name, cond)
        # pass offsets drawn for the whole condition and centred, so that the condition's means are the
        # thesis' values while passes still differ from one another
        zrng = np.random.default_rng(seed + 100 * c)
        offsets = {k: zrng.normal(size=n) for k in ("cadence", "stride", "width", "clearance")}
        offsets = {k: v - v.mean() for k, v in offsets.items()} if n > 1 else {k: v * 0 for k, v in offsets.items()}
        for k in range(1, n + 1):
            tid = trial_id(short, k, subject)
            direction = 1 if k % 2 else -1
            p = simulate_pass(cond, body, seed=seed + 100 * c + k, direction=direction,
                              pass_z={key: float(v[k - 1]) for key, v in offsets.items()})
            log.info("%s: %d frames, %d events, %d strides", tid, p.trial.n_frames, len(p.trial.events),
                     len(p.truth["strides"]))
            p.truth["trial"] = tid
            files = layout.raw_trial(folder, tid)
            c3d, truth = files["c3d"], files["truth"]
            write_c3d(p.trial, c3d, subject_prefix=f"{subject}:")
            write_json(truth, p.truth)
            written += [c3d, truth]
            entries.append((tid, c3d.name, name, truth.name, None))
            if k == csv_pass:
                csv = files["csv"]
                write_vicon_csv(p.trial, csv, subject=subject)
                written.append(csv)
                entries.append((f"{tid}_csv", csv.name, name, truth.name, tid))
    return written, entries


def build_raw(folder: str | Path, seed: int = SEED, body: Body | None = None) -> list[Path]:
    """Simulate every pass and write the data set into ``folder``; returns the files written (sorted)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    body = body or Body()
    written, entries = write_subject(folder, SUBJECT, body, PASSES, seed)
    manifest = layout.manifest_in(folder)
    write_text(manifest, manifest_text([(SUBJECT, body, entries)]))
    written.append(manifest)
    return sorted(written)


def manifest_text(subjects, header: str = "the embedded default data (made by `make raw`; see pipeline/synth)") -> str:
    """The manifest of ``subjects``: (subject id, Body, entries of :func:`write_subject`) each."""
    lines = [
        f"# Trials manifest of {header}.",
        "# One [subjects.<id>] table per subject and one [[trials]] entry per file; paths are relative to",
        "# this file. Add your own trials here (README: \"Adding a trial\").",
    ]
    for subject, body, _ in subjects:
        lines += [
            "",
            f"[subjects.{subject}]",
            f"height_m = {body.height}",
            f"mass_kg = {body.mass}",
            f"leg_length_m = {round(body.leg + body.ankle_height, 4)}",
            f"asis_breadth_m = {round(body.asis_width, 4)}",
            f"knee_width_m = {round(body.knee_width, 4)}",
            f"ankle_width_m = {round(body.ankle_width, 4)}",
            f"foot_length_m = {round(body.foot_length, 4)}",
        ]
    for subject, _, entries in subjects:
        for tid, file, cond, truth, export_of in entries:
            lines += ["", "[[trials]]", f'id = "{tid}"', f'file = "{file}"', f'subject = "{subject}"',
                      f'condition = "{cond}"', f'truth = "{truth}"']
            if export_of:
                lines.append(f'export_of = "{export_of}"')
    return "\n".join(lines) + "\n"
