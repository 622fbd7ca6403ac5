"""Stage `check`: one line per check of the robots' walks, and exit status 1 if any failed (the end of
`make all`).

    python -m stages.check [--robot g1 ...]

Reads processed/robots/<robot>/replay.json (the multibody ZMP inside the support polygon, per gait) and
dynamics.json (the PyBullet walk: no fall, distance ratio ≥ 0.95); the checks are defined in
pipeline/validate/checks.py. A missing artifact is a failed check (the stage that writes it did not run).
Prints ``PASS|FAIL  <robot> <check>: <figure>`` on standard output, also under ``-q``.
"""
from __future__ import annotations

import sys

from pipeline.io.layout import ROBOTS, RobotFolder
from pipeline.validate.checks import folder_checks
from stages._cli import parser, run


def main(args) -> int:
    failed = 0
    for robot in args.robot:
        for c in folder_checks(RobotFolder.of(args.out, robot).path):
            print(c.line(robot))
            failed += not c.ok
    if failed:
        print(f"{failed} check(s) failed", file=sys.stderr)
    return 1 if failed else 0


def cli(argv=None) -> int:
    p = parser("check", __doc__)
    p.add_argument("--robot", nargs="+", default=["g1"], help="robots to check (default g1)")
    p.add_argument("--out", default=str(ROBOTS), help="folder of the robots' artifacts")
    return run(main, p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(cli())
