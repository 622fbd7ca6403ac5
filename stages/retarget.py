"""Stage `retarget`: one capture in, robot motion out — the whole chain on one C3D or Nexus CSV file.

    python -m stages.retarget TRIAL.c3d --robot g1 --height 1.75 --mass 70 -o OUT/

Runs ingest → events → demo → scale (with the fit to the robot) → ik → dmp → walk → replay → dynamics into
OUT/, each as its own stage (``python -m stages.<name>``, the commands `make` runs: no second copy of the
pipeline), with the same artifacts as `make all` under OUT/ (``trials/``, ``events/``, ``demo.npz``,
``robots/<robot>/``), then writes ``OUT/summary.json`` and prints one line per adaptation and per check.

Exit status: 0 when every check passes, 1 when a walk failed a check (its reports are written), 2 for bad
input (one line ``error: <file>: <problem>``, from the stage that met it).
"""
from __future__ import annotations

import logging
import subprocess
import sys
from pathlib import Path

from pipeline.errors import InputError
from pipeline.io.artifacts import read_json, write_json
from pipeline.validate.checks import folder_checks
from stages._cli import parser, run

log = logging.getLogger("stages.retarget")
SCHEMA = "retarget/1"
SUFFIXES = (".c3d", ".csv")


def _stage(name: str, argv: list[str], quiet: bool) -> int:
    """Run ``python -m stages.<name> argv`` (its messages pass through); returns its exit status."""
    cmd = [sys.executable, "-m", f"stages.{name}", *(["-q"] if quiet else []), *argv]
    log.info("» %s", " ".join(["python -m stages." + name, *argv]))
    return subprocess.run(cmd, check=False).returncode


def walk_figures(folder: Path) -> dict:
    """The figures a robot walk is judged on, from its folder: the fit's kept fractions of the scaled stride,
    clearance, cadence and step width, the replay's least multibody ZMP margin per gait [m], PyBullet's fall and
    distance ratio, the walking speed [m/s], and the scaled demonstration's speed [m/s] (its stride × cadence
    by the scaling rule, before the fit)."""
    plan = read_json(folder / "plan.json")
    fit = plan.get("fit") or {}
    scaled = {a["parameter"]: a["scaled"] for a in fit.get("adaptations", [])}
    out = {"fractions": fit.get("fractions"), "stride_m": plan.get("stride_length_m"),
           "cycle_time_s": plan.get("cycle_time_s"), "step_width_m": plan.get("step_width_m"),
           "scaled_speed_mps": scaled["stride"] * scaled["cadence"] / 120.0 if "stride" in scaled else None}
    if (folder / "replay.json").exists():
        gaits = read_json(folder / "replay.json").get("gaits") or {}
        out["zmp_margin_min_m"] = {g: v.get("zmp_margin_min_m") for g, v in sorted(gaits.items())}
    if (folder / "dynamics.json").exists():
        d = read_json(folder / "dynamics.json")
        out.update(fell=d.get("fell"), fall_time_s=d.get("fall_time_s"), distance_ratio=d.get("distance_ratio"),
                   walking_speed_mps=d.get("walking_speed_mps"))
    return out


def main(args) -> int:
    src = Path(args.file)
    if not src.exists():
        raise InputError(src, "no such file")
    if src.suffix.lower() not in SUFFIXES:
        raise InputError(src, f"not a capture this tool reads (a .c3d or Nexus .csv file), its suffix is {src.suffix!r}")
    out = Path(args.output)
    if out.resolve() == src.resolve() or src.resolve() in out.resolve().parents:
        raise InputError(out, f"the output folder must not be the input file {src} or lie inside it")
    if out.exists() and not out.is_dir():
        raise InputError(out, "exists and is not a folder (-o names the output folder)")
    stem = src.stem
    trial, events = out / "trials" / f"{stem}.npz", out / "events" / f"{stem}.json"
    robots = out / "robots"
    anthropometry = [*(["--height", str(args.height)] if args.height is not None else []),
                     *(["--mass", str(args.mass)] if args.mass is not None else [])]
    robot_args = ["--robot", args.robot, "--robots", args.robots, "--out", str(robots)]
    steps = [
        ("ingest", [str(src), "-o", str(trial), "--condition", args.condition, "--subject", args.subject,
                    *anthropometry]),
        ("events", [str(trial), "--method", args.method, "-o", str(events)]),
        ("demo", [str(trial), "--events-dir", str(events.parent), "-o", str(out / "demo.npz")]),
        # the DMPs learn from the plan's steady strides: it has make's 10 whatever the length of the walk
        ("scale", [*robot_args, "--demo", str(out / "demo.npz"), "--rule", args.rule, "--strides", "10",
                   "--sim-strides", str(args.strides)]),
        ("ik", robot_args),
        ("dmp", ["--robot", args.robot, "--out", str(robots)]),
        ("walk", [*robot_args, "--strides", str(args.strides)]),
        ("replay", robot_args),
        ("dynamics", robot_args),
    ]
    status = {}
    for name, argv in steps:
        rc = _stage(name, argv, args.quiet)
        status[name] = rc
        if rc == 2 or rc not in (0, 1):
            return 2 if rc == 2 else rc  # the stage printed its one-line error (or its traceback: a bug)
        if rc == 1 and name not in ("replay", "dynamics"):
            return 1
    folder = robots / args.robot
    plan = read_json(folder / "plan.json")
    checks = folder_checks(folder)
    fit = plan.get("fit") or {}
    summary = {"schema": SCHEMA, "input": str(src), "robot": args.robot, "rule": args.rule,
               "adaptations": fit.get("adaptations", []), "fit_lines": fit.get("lines", []),
               "checks": [{"name": c.name, "ok": c.ok, "figure": c.figure} for c in checks],
               "passed": all(c.ok for c in checks), "figures": walk_figures(folder), "artifacts": str(folder)}
    write_json(out / "summary.json", summary)
    for line in fit.get("lines", []):
        print(f"  {line}")
    for c in checks:
        print(c.line(args.robot))
    return 0 if summary["passed"] else 1


def cli(argv=None) -> int:
    p = parser("retarget", __doc__)
    p.add_argument("file", help="the capture: a C3D or Vicon Nexus CSV file")
    p.add_argument("-o", "--output", required=True, help="output folder (created)")
    p.add_argument("--robot", default="g1", help="robot configuration in --robots (default g1)")
    p.add_argument("--robots", default="robots", help="folder of robot configurations (default robots)")
    p.add_argument("--height", type=float, help="subject height [m] (default 1.75, noted as a default)")
    p.add_argument("--mass", type=float, help="subject mass [kg] (default 75, noted as a default)")
    p.add_argument("--subject", default="", help="subject id")
    p.add_argument("--condition", default="normal", help="condition label of the capture (default normal)")
    p.add_argument("--method", default="auto", help="event detection method (default auto)")
    p.add_argument("--rule", default="height", choices=["height", "leg", "froude"], help="scaling rule")
    p.add_argument("--strides", type=int, default=10, help="strides of the robot walk (default 10)")
    return run(main, p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(cli())
