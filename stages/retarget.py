"""Stage `retarget`: one capture in, robot motion out — the whole chain on one C3D, Nexus CSV or OpenSim TRC file.

    python -m stages.retarget TRIAL.c3d --robot g1 --height 1.75 --mass 70 -o OUT/
    python -m stages.retarget WALK.trc --static STATIC.trc [--forces WALK_grf.mot] --robot g1 -o OUT/

Runs ingest → events → demo → scale (with the fit to the robot) → ik → dmp → walk → motion → replay → dynamics into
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
from pipeline.io.artifacts import read_json
from pipeline.io.layout import RobotFolder, RunFolder, events_json, trial_npz
from pipeline.validate.checks import folder_checks, walk_figures
from stages._cli import landmark_argv, landmark_options, parser, rule_option, run

log = logging.getLogger("stages.retarget")
SUFFIXES = (".c3d", ".csv", ".trc")


def _stage(name: str, argv: list[str], quiet: bool) -> int:
    """Run ``python -m stages.<name> argv`` (its messages pass through); returns its exit status."""
    cmd = [sys.executable, "-m", f"stages.{name}", *(["-q"] if quiet else []), *argv]
    log.info("» %s", " ".join(["python -m stages." + name, *argv]))
    return subprocess.run(cmd, check=False).returncode


def main(args) -> int:
    src = Path(args.file)
    if not src.exists():
        raise InputError(src, "no such file")
    if src.suffix.lower() not in SUFFIXES:
        raise InputError(src, f"not a capture this tool reads (a .c3d, Nexus .csv or OpenSim .trc file), its suffix "
                              f"is {src.suffix!r}")
    out = Path(args.output)
    if out.resolve() == src.resolve() or src.resolve() in out.resolve().parents:
        raise InputError(out, f"the output folder must not be the input file {src} or lie inside it")
    if out.exists() and not out.is_dir():
        raise InputError(out, "exists and is not a folder (-o names the output folder)")
    run_folder = RunFolder(out)
    trial, events = trial_npz(run_folder.trials, src.stem), events_json(run_folder.events, src.stem)
    robots, demo = run_folder.robots, run_folder.demo
    anthropometry = [*(["--height", str(args.height)] if args.height is not None else []),
                     *(["--mass", str(args.mass)] if args.mass is not None else [])]
    robot_args = ["--robot", args.robot, "--robots", args.robots, "--out", str(robots)]
    render = ["--no-render"] if args.no_render else []
    companions = [*(["--forces", args.forces] if args.forces else []), *(["--static", args.static] if args.static else []),
                  *landmark_argv(args)]
    for option, name in ((args.forces, "--forces"), (args.static, "--static")):
        if option and not Path(option).is_file():
            raise InputError(Path(option), f"no such file (given as {name})")
    steps = [
        ("ingest", [str(src), "-o", str(trial), "--condition", args.condition, "--subject", args.subject,
                    *anthropometry, *companions]),
        ("events", [str(trial), "--method", args.method, "-o", str(events)]),
        ("demo", [str(trial), "--events-dir", str(events.parent), "-o", str(demo)]),
        # the DMPs learn from the plan's steady strides: it has make's 10 whatever the length of the walk
        ("scale", [*robot_args, "--demo", str(demo), "--rule", args.rule, "--strides", "10",
                   "--sim-strides", str(args.strides)]),
        ("ik", robot_args),
        ("dmp", ["--robot", args.robot, "--out", str(robots)]),
        ("walk", [*robot_args, "--strides", str(args.strides)]),
        ("motion", robot_args),
        ("replay", [*robot_args, *render]),
        ("dynamics", [*robot_args, *render]),
    ]
    status = {}
    for name, argv in steps:
        rc = _stage(name, argv, args.quiet)
        status[name] = rc
        if rc == 2 or rc not in (0, 1):
            return 2 if rc == 2 else rc  # the stage printed its one-line error (or its traceback: a bug)
        if rc == 1 and name not in ("replay", "dynamics"):
            return 1
    rf = RobotFolder.of(robots, args.robot)
    folder = rf.path
    plan = rf.plan_meta.read_json()
    checks = folder_checks(folder)
    fit = plan.get("fit") or {}
    figures = walk_figures(plan, rf.replay.read_optional(), rf.dynamics.read_optional())
    meta = (read_json(trial.with_suffix(".json")).get("meta") or {}) if trial.with_suffix(".json").exists() else {}
    summary = {"schema": run_folder.summary.schema, "input": str(src), "robot": args.robot, "rule": args.rule,
               "subject": meta.get("anthropometry"),
               "adaptations": fit.get("adaptations", []), "fit_lines": fit.get("lines", []),
               "checks": [{"name": c.name, "ok": c.ok, "figure": c.figure} for c in checks],
               "passed": all(c.ok for c in checks), "figures": figures, "artifacts": str(folder)}
    run_folder.summary.write_json(summary)
    for line in fit.get("lines", []):
        print(f"  {line}")
    for c in checks:
        print(c.line(args.robot))
    return 0 if summary["passed"] else 1


def cli(argv=None) -> int:
    p = parser("retarget", __doc__)
    p.add_argument("file", help="the capture: a C3D, Vicon Nexus CSV or OpenSim TRC file")
    p.add_argument("--forces", help="a TRC capture's OpenSim external-loads .mot (default: the one beside it whose "
                                    "name starts with the TRC's)")
    p.add_argument("--static", help="the subject's static calibration trial, for a walk whose clusters stand in "
                                    "for the anatomical knee and ankle markers")
    landmark_options(p)
    p.add_argument("-o", "--output", required=True, help="output folder (created)")
    p.add_argument("--robot", default="g1", help="robot configuration in --robots (default g1)")
    p.add_argument("--robots", default="robots", help="folder of robot configurations (default robots)")
    p.add_argument("--height", type=float, help="subject height [m] (default: the file's, C3D PROCESSING:Height or "
                                                "SUBJECT:HEIGHT or a Vicon .mp beside it, else estimated from the "
                                                "legs' markers; summary.json says which)")
    p.add_argument("--mass", type=float, help="subject mass [kg] (default: the file's, else 75, noted)")
    p.add_argument("--subject", default="", help="subject id")
    p.add_argument("--condition", default="normal", help="condition label of the capture (default normal)")
    p.add_argument("--method", default="auto", help="event detection method (default auto)")
    rule_option(p)
    p.add_argument("--strides", type=int, default=10, help="strides of the robot walk (default 10)")
    p.add_argument("--no-render", action="store_true",
                   help="skip the mesh renders and the 3D viewer of the replay and dynamics stages")
    return run(main, p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(cli())
