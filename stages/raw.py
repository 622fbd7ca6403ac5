"""Stage `raw`: regenerate the synthetic default data set in raw/ (byte for byte from the seed)."""
from __future__ import annotations

import logging
import sys

from pipeline.synth.dataset import SEED, build_raw
from stages._cli import parser, run

log = logging.getLogger("stages.raw")


def main(args) -> int:
    files = build_raw(args.out, seed=args.seed)
    log.info("wrote %d files to %s", len(files), args.out)
    return 0


def cli(argv=None) -> int:
    p = parser("raw", __doc__)
    p.add_argument("--out", default="raw", help="folder to write (default: raw)")
    p.add_argument("--seed", type=int, default=SEED, help=f"random seed (default: {SEED})")
    return run(main, p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(cli())
