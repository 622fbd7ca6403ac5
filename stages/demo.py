"""Stage `demo`: the single demonstration, one averaged stride of a condition (thesis ch. 6.4) →
processed/demo.npz + .json.

    python -m stages.demo [--condition robot-like]
    python -m stages.demo T.npz [T2.npz ...] --events-dir E/ -o DEMO.npz   (trials outside the manifest)

Reads processed/trials/*.npz and processed/events/*.json; uses the trials of the chosen condition (trials
that are another export of a pass are skipped). Trials named on the command line are used whatever their
condition (each with ``<events-dir>/<stem>.json``).
"""
from __future__ import annotations

import logging
import sys
from pathlib import Path


from pipeline.errors import InputError
from pipeline.gait.strides import find_strides
from pipeline.io import layout
from pipeline.io.artifacts import load_trial, read_json
from pipeline.io.demo_file import save_demo
from pipeline.transfer.demo import extract_demonstration
from stages._cli import output_file, parser, run

log = logging.getLogger("stages.demo")


def main(args) -> int:
    items, inputs, used = [], {}, []
    named = [Path(f) for f in args.trial]
    for f in named or layout.trial_artifacts(Path(args.trials)):
        if not f.exists():
            raise InputError(f, "trial missing (run the ingest stage on it first)")
        t = load_trial(f)
        if not named and (t.condition != args.condition or t.meta.get("export_of")):
            continue
        ev_path = layout.events_json(Path(args.events_dir), f.stem)
        if not ev_path.exists():
            raise InputError(ev_path, f"events of {f.name} missing (run the events stage on it first)")
        ev = read_json(ev_path, "events/1")
        strides = find_strides(ev["events"], t_first=float(t.times[0]), t_last=float(t.times[-1])).kept
        items.append((t, strides))
        used += [f, layout.companion(f, ".json"), ev_path]
        inputs[f.stem] = t.sha256
    if not items:
        raise InputError(args.trials, f"no trial of condition {args.condition!r} to make a demonstration from")
    condition = args.condition if not named else (sorted({t.condition for t, _ in items if t.condition}) or
                                                  [args.condition])[0]
    demo = extract_demonstration(items, condition)
    save_demo(demo, output_file(args.output, ".npz", used), inputs)
    log.info("demonstration from %d strides of %d trials (%s): cycle %.3f s, stride %.3f m; CoP: %s", demo.n_strides,
             len(items), condition, demo.cycle_time_s, demo.stride_length_m, demo.cop_source)
    return 0


def cli(argv=None) -> int:
    p = parser("demo", __doc__)
    p.add_argument("trial", nargs="*", help="trial .npz files to use (default: the --trials folder's, by condition)")
    p.add_argument("--condition", default="robot-like", help="condition of the demonstration (default robot-like)")
    p.add_argument("--trials", default=str(layout.TRIALS))
    p.add_argument("--events-dir", default=str(layout.EVENTS))
    p.add_argument("-o", "--output", default=str(layout.DEMO))
    return run(main, p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(cli())
