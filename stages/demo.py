"""Stage `demo`: the single demonstration, one averaged stride of a condition (thesis ch. 6.4) →
processed/demo.npz + .json.

    python -m stages.demo [--condition robot-like]

Reads processed/trials/*.npz and processed/events/*.json; uses the trials of the chosen condition (trials
that are another export of a pass are skipped).
"""
from __future__ import annotations

import logging
import sys
from dataclasses import asdict
from pathlib import Path

import numpy as np

from pipeline.errors import InputError
from pipeline.gait.strides import find_strides
from pipeline.io.artifacts import load_trial, read_json, write_json, write_npz
from pipeline.transfer.demo import Demonstration, extract_demonstration
from stages._cli import parser, run

log = logging.getLogger("stages.demo")
SCHEMA = "demo/1"
ARRAYS = ("phase", "ankle", "sole", "cop", "pelvis_height")


def save_demo(demo: Demonstration, out: Path, inputs: dict) -> None:
    d = asdict(demo)
    write_npz(out, SCHEMA, {k: np.asarray(d[k]) for k in ARRAYS})
    meta = {k: v for k, v in d.items() if k not in ARRAYS}
    write_json(out.with_suffix(".json"), {"schema": SCHEMA, **meta, "inputs": inputs})


def load_demo(path: Path) -> Demonstration:
    from pipeline.io.artifacts import read_npz

    arrays = read_npz(path, SCHEMA)
    meta = read_json(path.with_suffix(".json"), SCHEMA)
    meta = {k: v for k, v in meta.items() if k not in ("schema", "inputs")}
    return Demonstration(**meta, **{k: arrays[k] for k in ARRAYS})


def main(args) -> int:
    items, inputs = [], {}
    for f in sorted(Path(args.trials).glob("*.npz")):
        t = load_trial(f)
        if t.condition != args.condition or t.meta.get("export_of"):
            continue
        ev_path = Path(args.events_dir) / f"{f.stem}.json"
        ev = read_json(ev_path, "events/1")
        strides = find_strides(ev["events"], t_first=float(t.times[0]), t_last=float(t.times[-1])).kept
        items.append((t, strides))
        inputs[f.stem] = t.sha256
    if not items:
        raise InputError(args.trials, f"no trial of condition {args.condition!r} to make a demonstration from")
    demo = extract_demonstration(items, args.condition)
    save_demo(demo, Path(args.output), inputs)
    log.info("demonstration from %d strides of %d trials (%s): cycle %.3f s, stride %.3f m; CoP: %s", demo.n_strides,
             len(items), args.condition, demo.cycle_time_s, demo.stride_length_m, demo.cop_source)
    return 0


def cli(argv=None) -> int:
    p = parser("demo", __doc__)
    p.add_argument("--condition", default="robot-like", help="condition of the demonstration (default robot-like)")
    p.add_argument("--trials", default="processed/trials")
    p.add_argument("--events-dir", default="processed/events")
    p.add_argument("-o", "--output", default="processed/demo.npz")
    return run(main, p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(cli())
