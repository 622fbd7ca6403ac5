"""Stage `raw`: regenerate the synthetic default data set in raw/ (byte for byte from the seed), or write a
synthetic lab archive.

    python -m stages.raw                                       # the default data, into raw/
    python -m stages.raw --subjects 40 --trials 10 --out DIR   # an archive: 40 subjects × 10 trials + manifest

An archive's subjects vary in stature, mass and walking speed, both conditions per subject, each trial with its
labelled truth (pipeline/synth/archive.py); DIR/.cohort.json holds each subject's figures.
"""
from __future__ import annotations

import logging
import sys

from pathlib import Path

from pipeline.errors import InputError
from pipeline.synth.archive import build_archive
from pipeline.synth.dataset import SEED, build_raw
from stages._cli import parser, run

log = logging.getLogger("stages.raw")


def main(args) -> int:
    if args.subjects is not None or args.trials is not None:
        subjects, trials = args.subjects or 1, args.trials or 2
        if subjects < 1 or trials < 2:
            raise InputError("--subjects/--trials", "an archive needs ≥ 1 subject and ≥ 2 trials per subject")
        if Path(args.out).resolve() == Path("raw").resolve():
            raise InputError(args.out, "an archive goes into a folder of its own (--out), not over the default data")
        files = build_archive(args.out, subjects, trials, seed=args.seed)
        log.info("wrote %d files (%d subjects × %d trials) to %s", len(files), subjects, trials, args.out)
        return 0
    files = build_raw(args.out, seed=args.seed)
    log.info("wrote %d files to %s", len(files), args.out)
    return 0


def cli(argv=None) -> int:
    p = parser("raw", __doc__)
    p.add_argument("--out", default="raw", help="folder to write (default: raw)")
    p.add_argument("--seed", type=int, default=SEED, help=f"random seed (default: {SEED})")
    p.add_argument("--subjects", type=int, help="write an archive of this many subjects (with --trials)")
    p.add_argument("--trials", type=int, help="trials per subject of the archive (half robot-like, half normal)")
    return run(main, p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(cli())
