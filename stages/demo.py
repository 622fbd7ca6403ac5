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
    named = [Path(f) for f in args.trial]
    files = named or layout.trial_artifacts(Path(args.trials))
    for f in files:
        if not f.exists():
            raise InputError(f, "trial missing (run the ingest stage on it first)")
    # (condition, another export of a pass) of each trial, from its metadata: nothing more of it is kept
    meta = {f: _condition(read_json(layout.companion(f, ".json"), "trial/1")) for f in files}
    # the trials used: named ones whatever their condition, else the condition's (not another export of a pass)
    chosen = [f for f in files if named or (meta[f][0] == args.condition and not meta[f][1])]
    if not chosen:
        raise InputError(args.trials, f"no trial of condition {args.condition!r} to make a demonstration from")
    condition = args.condition if not named else (sorted({meta[f][0] for f in chosen if meta[f][0]})
                                                  or [args.condition])[0]
    used, inputs = [], {}

    def items():
        """(trial, kept strides) of each chosen trial, loaded one at a time: an archive's demonstration holds
        at most two trials' arrays at a time (extract_demonstration keeps only the strides' normalised curves)."""
        for f in chosen:
            ev_path = layout.events_json(Path(args.events_dir), f.stem)
            if not ev_path.exists():
                raise InputError(ev_path, f"events of {f.name} missing (run the events stage on it first)")
            t = load_trial(f)
            ev = read_json(ev_path, "events/1")
            used.extend([f, layout.companion(f, ".json"), ev_path])
            inputs[f.stem] = t.sha256
            yield t, find_strides(ev["events"], t_first=float(t.times[0]), t_last=float(t.times[-1])).kept

    demo = extract_demonstration(items(), condition)
    save_demo(demo, output_file(args.output, ".npz", used), inputs)
    log.info("demonstration from %d strides of %d trials (%s): cycle %.3f s, stride %.3f m; CoP: %s", demo.n_strides,
             len(chosen), condition, demo.cycle_time_s, demo.stride_length_m, demo.cop_source)
    return 0


def _condition(meta: dict) -> tuple:
    """A trial's (condition, whether it is another export of a pass) from its metadata document."""
    return meta.get("condition"), bool((meta.get("meta") or {}).get("export_of"))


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
