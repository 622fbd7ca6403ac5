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
from pathlib import Path

from pipeline.io.artifacts import read_json
from pipeline.validate.checks import Check, dynamics_check, replay_checks
from stages._cli import parser, run


def robot_checks(folder: Path) -> list[Check]:
    """The checks of one robot's folder (processed/robots/<robot>/)."""
    out = []
    for name, fn in (("replay.json", lambda d: replay_checks(d)), ("dynamics.json", lambda d: [dynamics_check(d)])):
        path = folder / name
        if not path.exists():
            out.append(Check(name.split(".")[0], False, f"{path} missing (its stage did not run)"))
            continue
        out.extend(fn(read_json(path)))
    return out


def main(args) -> int:
    failed = 0
    for robot in args.robot:
        for c in robot_checks(Path(args.out) / robot):
            print(c.line(robot))
            failed += not c.ok
    if failed:
        print(f"{failed} check(s) failed", file=sys.stderr)
    return 1 if failed else 0


def cli(argv=None) -> int:
    p = parser("check", __doc__)
    p.add_argument("--robot", nargs="+", default=["g1"], help="robots to check (default g1)")
    p.add_argument("--out", default="processed/robots", help="folder of the robots' artifacts")
    return run(main, p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(cli())
