"""Stage `events`: processed/trials/<trial>.npz → processed/events/<trial>.json (foot strikes and foot offs).

    python -m stages.events                                   # every processed/trials/*.npz, method auto
    python -m stages.events T.npz --method kinematic -o E.json  # one trial

Methods: ``plates`` (force-plate threshold), ``zeni`` (Zeni et al. 2008), ``velocity`` (foot velocity),
``kinematic`` (the marker-only choice for the trial's gait), ``auto`` (plates where a plate saw the contact,
kinematic elsewhere). Event times are capture times [s] (the base of C3D EVENT:TIMES); ``frame`` is the 0-based
index of the nearest marker sample. The artifact format is in the docstring of pipeline/gait/events/document.py.
"""
from __future__ import annotations

import logging
import sys
import zipfile
from pathlib import Path

from pipeline.errors import InputError, PipelineError
from pipeline.gait.events import DEFAULT_THRESHOLD_N, METHODS, events_document
from pipeline.io import layout
from pipeline.io.artifacts import load_trial, write_json
from stages._cli import output_file, parser, run

log = logging.getLogger("stages.events")


def _load(path: Path):
    if not path.exists():
        raise InputError(path, "file not found")
    try:
        return load_trial(path)
    except PipelineError:
        raise
    except (KeyError, ValueError, TypeError, OSError, EOFError, zipfile.BadZipFile) as e:
        raise InputError(path, f"not a readable trial artifact ({type(e).__name__}: {e})") from None


def document(path: Path, method: str, threshold_n: float) -> dict:
    """The events document of the trial artifact ``path``; any user error names ``path``."""
    trial = _load(path)
    try:
        doc = events_document(trial, method, threshold_n=threshold_n, trial_id=trial.meta.get("trial_id") or path.stem)
    except PipelineError as e:
        origin = f" (trial read from {trial.source})" if trial.source and e.path == trial.source else ""
        raise type(e)(path, e.problem + origin) from None
    n = {k: sum(1 for ev in doc["events"] if ev["kind"] == k) for k in ("foot_strike", "foot_off")}
    acc = doc["accuracy"]
    score = ""
    if acc:
        score = "; vs labels: " + ", ".join(
            f"{k.replace('_', ' ')} MAE {acc[k]['mae_ms']} ms F1@50 {acc[k]['at50']['f1']:.2f}"
            for k in ("foot_strike", "foot_off"))
    log.info("%s: %s: %d foot strikes, %d foot offs%s", path.name, method, n["foot_strike"], n["foot_off"], score)
    return doc


def main(args) -> int:
    if not args.threshold > 0:
        raise InputError("--threshold", f"the plate threshold must be > 0 N, got {args.threshold:g}")
    if args.file:
        path = Path(args.file)
        out = output_file(args.output, ".json", [path, layout.companion(path, ".json")], companions=()) \
            if args.output else layout.events_json(Path(args.out), path.stem)
        write_json(out, document(path, args.method, args.threshold))
        return 0
    if args.output:
        raise InputError("-o", "-o names the output of one trial; give the trial's .npz too")
    files = layout.trial_artifacts(Path(args.trials))
    if not files:
        raise InputError(args.trials, "no trial artifacts (*.npz) here; run `python -m stages.ingest` first")
    # every trial first, then the files: a bad trial leaves no artifact of this run behind
    docs = [(p, document(p, args.method, args.threshold)) for p in files]
    for p, doc in docs:
        write_json(layout.events_json(Path(args.out), p.stem), doc)
    log.info("%d event files written to %s", len(docs), args.out)
    return 0


def cli(argv=None) -> int:
    p = parser("events", __doc__)
    p.add_argument("file", nargs="?", help="one trial artifact (.npz written by stages.ingest)")
    p.add_argument("-o", "--output", help="with FILE: the output .json")
    p.add_argument("--method", choices=METHODS, default="auto", help="event detector (default: auto)")
    p.add_argument("--threshold", type=float, default=DEFAULT_THRESHOLD_N,
                   help=f"force-plate threshold on the vertical force [N] (default {DEFAULT_THRESHOLD_N:g})")
    p.add_argument("--trials", default=str(layout.TRIALS), help=f"folder of trial artifacts (default: {layout.TRIALS})")
    p.add_argument("--out", default=str(layout.EVENTS), help=f"output folder (default: {layout.EVENTS})")
    return run(main, p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(cli())
