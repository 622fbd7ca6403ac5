"""Stage `experiments`: the adaptive-locomotion experiments of thesis ch. 7 with the online controller in
PyBullet (pipeline/control/) → processed/robots/<robot>/experiments/<name>.json (schema experiment/1),
<name>.png, and the run its figure shows: <name>_robot.npz (the robot's configurations, schema
experiment-track/1) drawn with the robot's meshes, its boxes and pushes in <name>_robot.png (snapshots) and
<name>_robot.gif (pipeline/validate/render.py).

    python -m stages.experiments [NAME ...] [--robot g1] [--short] [--jobs 2] [--sigma 0.002] [--seed 0]
                                 [--balance] [--no-render]

NAME: step_up, two_blocks, step_over, narrow_path, turn, stairs, push (default: all, in that order). Reads
walk_nominal.npz/.json (the walk stage): the controller's demonstration and lead-in. ``--short`` runs the
reduced versions of the tests (fewer bisection steps and push instants). Takes minutes (`make experiments`,
not part of `make all`). Each experiment, with its figure, is a module of pipeline/control/experiments/.
``--balance`` (`make experiments BALANCE=1`): step_up, stairs and push also run with the balance layer under the
controller, beside the open loop in the same run (issue 21).
"""
from __future__ import annotations

import logging
import sys
import time
from pathlib import Path

from pipeline.control.experiments import EXPERIMENTS
from pipeline.control.lab import ControllerFell, make_lab
from pipeline.errors import InputError
from pipeline.io.layout import RobotFolder
from pipeline.io.robot_files import load_demonstration_walk
from pipeline.progress import Progress
from pipeline.transfer.robot import load_robot
from pipeline.validate.pybullet_check.balance import Balance
from pipeline.validate.render import write_walk_renders
from stages._cli import about, parser, robot_options, run

log = logging.getLogger("stages.experiments")


def main(args) -> int:
    names = args.names or list(EXPERIMENTS)
    bad = [n for n in names if n not in EXPERIMENTS]
    if bad:
        raise InputError(Path("experiments"), f"unknown experiment(s) {bad}; known: {', '.join(EXPERIMENTS)}")
    robot = load_robot(args.robot, robots_dir=args.robots)
    rf = RobotFolder.of(args.out, robot.name)
    walk = rf.walk("nominal").path
    try:
        with about(walk):
            lab = make_lab(robot, load_demonstration_walk(rf.path), sigma_m=args.sigma, seed=args.seed)
    except ControllerFell as fell:   # a failed check, not bad input: reported, then a non-zero exit
        rf.experiments.mkdir(parents=True, exist_ok=True)
        rf.calibration.write_json({
            "schema": rf.calibration.schema, "robot": robot.name, "fell": True,
            "fall_time_s": fell.result.fall_time_s, "fall_reason": fell.result.fall_reason, "outcome": str(fell),
            "inputs": {"walk": str(walk), "perception_sigma_m": args.sigma, "seed": args.seed}})
        log.error("FAIL: %s: %s; no experiment run (%s)", robot.name, fell, rf.calibration.path)
        return 1
    rf.experiments.mkdir(parents=True, exist_ok=True)
    for k, name in enumerate(names, 1):
        t0 = time.perf_counter()
        log.info("%s: experiment %d of %d, %s%s", robot.name, k, len(names), name, " (short)" if args.short else "")
        experiment = EXPERIMENTS[name]
        layered = {"balance": Balance()} if args.balance and experiment.balance else {}
        if args.balance and not layered:
            log.info("  %s: open loop only (the balance layer is measured in: %s)", name,
                     ", ".join(n for n, e in EXPERIMENTS.items() if e.balance))
        total = experiment.runs(lab, args.short, **({"balance": True} if layered else {}))
        with Progress(total, f"  {name}", log, unit="simulation") as lab.progress:
            res = experiment.run(lab, short=args.short, jobs=args.jobs, **layered)
        lab.progress = None
        track = res.pop("render", None)
        art, png = rf.experiment(name), rf.experiment_png(name)
        doc = {"schema": art.schema, "robot": robot.name, "name": name, "short": bool(args.short),
               "inputs": {"walk": str(walk), "perception_sigma_m": args.sigma,
                          "seed": args.seed, "settings": vars(lab.settings), "calibration": {
                              k: v for k, v in lab.calibration.items() if k != "landings"}},
               "png": png.name, **res}
        experiment.plot(doc, png.path)
        if track is not None:
            doc.update(_write_robot(robot, rf, name, track, doc.get("boxes") or [], render=not args.no_render))
        art.write_json(doc)
        log.info("  %s: %s in %.0f s", name, res["outcome"], time.perf_counter() - t0)
    return 0


def _write_robot(robot, rf: RobotFolder, name: str, track: dict, boxes: list, render: bool) -> dict:
    """The run the experiment's figure shows (``track``: ``t``, ``q``, ``com``, ``push``, ``caption``) written to
    ``<name>_robot.npz`` and, when ``render``, drawn with the robot's meshes among its ``boxes``; returns the
    document's keys naming them (``robot_track``, ``robot_caption``, ``robot_png``, ``robot_gif``)."""
    arrays = {k: track[k] for k in ("t", "q", "com", "push")}
    rf.experiment_track(name).write_npz(arrays)
    out = {"robot_track": rf.experiment_track(name).name, "robot_caption": str(track["caption"])}
    if render:
        png, gif = rf.experiment_mesh_png(name), rf.experiment_mesh_gif(name)
        write_walk_renders(robot, arrays["t"], arrays["q"], png.path, gif.path, boxes=boxes, push=arrays["push"],
                           com=arrays["com"])
        out.update(robot_png=png.name, robot_gif=gif.name)
    return out


def cli(argv=None) -> int:
    p = parser("experiments", __doc__)
    p.add_argument("names", nargs="*", help="experiments to run (default all)")
    robot_options(p)
    p.add_argument("--short", action="store_true", help="the reduced versions the tests run")
    p.add_argument("--jobs", type=int, default=2,
                   help="parallel simulations (step-up searches, push bisections, stairs seeds; default 2)")
    p.add_argument("--sigma", type=float, default=0.002, help="perception noise, standard deviation [m]")
    p.add_argument("--seed", type=int, default=0, help="perception noise seed")
    p.add_argument("--balance", action="store_true",
                   help="also measure the balance layer (its defaults) under the controller, beside the open loop, "
                        "where the experiment supports it (step_up, stairs, push)")
    p.add_argument("--no-render", action="store_true",
                   help="skip the mesh renders <name>_robot.png/.gif (the track .npz is still written)")
    return run(main, p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(cli())
