"""Stage `experiments`: the adaptive-locomotion experiments of thesis ch. 7 with the online controller in
PyBullet (pipeline/control/) → processed/robots/<robot>/experiments/<name>.json (schema experiment/1) and
<name>.png.

    python -m stages.experiments [NAME ...] [--robot g1] [--short] [--jobs 2] [--sigma 0.002] [--seed 0]

NAME: step_up, two_blocks, step_over, narrow_path, turn, stairs, push (default: all, in that order). Reads
walk_nominal.npz/.json (the walk stage): the controller's demonstration and lead-in. ``--short`` runs the
reduced versions of the tests (fewer bisection steps and push instants). Takes minutes (`make experiments`,
not part of `make all`).
"""
from __future__ import annotations

import inspect
import logging
import sys
import time
from pathlib import Path

import numpy as np

from pipeline.control.experiments import EXPERIMENTS
from pipeline.control.lab import ControllerFell, make_lab
from pipeline.errors import InputError
from pipeline.io.artifacts import atomic_path, write_json
from pipeline.transfer.robot import load_robot
from pipeline.io.robot_files import load_demonstration_walk
from stages._cli import about, parser, robot_options, run

log = logging.getLogger("stages.experiments")
SCHEMA = "experiment/1"


def _mark(ax, series):
    for t, text in series.get("directives", []):
        ax.axvline(t, color="k", ls="--", lw=0.6)


def plot(name: str, res: dict, path: Path) -> None:
    """One PNG per experiment: the ch. 7 figures' quantities (feet in the root frame with the directives,
    the CoM path with the boxes, the phase difference and the CoM speed; Figs. 7.20-7.21 for ``push``)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if name == "push":
        fig, ax = plt.subplots(3, 1, figsize=(8, 9))
        g = res["figures"]["gains"]
        for k, d in enumerate(("forward", "backward")):
            rows = [x for x in g if x["direction"] == d]
            x = np.array([1e3 * r["after_foot_off_s"] for r in rows])
            ax[0].plot(x, [r["without_n"] for r in rows], "o-" if k == 0 else "s--", label=f"{d}, no reset")
            ax[0].plot(x, [r["with_n"] for r in rows], "o-" if k == 0 else "s--", label=f"{d}, phase reset")
        ax[0].set_xlabel("push instant after left foot-off [ms]")
        ax[0].set_ylabel("largest force survived [N]")
        ax[0].legend(fontsize=7)
        for key, st in (("without_reset", "C0"), ("with_reset", "C1")):
            s = res["series"][key]
            t = np.array(s["t"])
            ax[1].plot(t, np.array(s["com_vel"])[:, 0], st, label=key.replace("_", " "))
            ax[2].plot(t, s["phase_difference_deg"], st)
        ax[1].set_ylabel("CoM forward speed [m/s]")
        ax[1].legend(fontsize=7)
        ax[2].axhspan(175, 185, color="0.9")
        ax[2].set_ylabel("phase difference [deg]")
        ax[2].set_xlabel("time [s]")
    else:
        s = res["series"]
        t = np.array(s["t"])
        fig, ax = plt.subplots(3, 1, figsize=(8, 9))
        feet = np.array(s["feet_cmd"])
        for i, side in enumerate(("left", "right")):
            ax[0].plot(t, feet[:, i, 2], label=f"{side} z")
            ax[1].plot(t, feet[:, i, 0], label=f"{side} x")
        ax[0].set_ylabel("foot z in root frame [m]")
        ax[1].set_ylabel("foot x in root frame [m]")
        for a in ax[:2]:
            _mark(a, s)
            a.legend(fontsize=7)
        com = np.array(s["com"])
        if name in ("turn", "narrow_path"):
            ax[2].plot(com[:, 0], com[:, 1], "k")
            ax[2].set_xlabel("x [m]")
            ax[2].set_ylabel("CoM y [m]")
            ax[2].set_aspect("equal", adjustable="datalim")
            for b in res["boxes"]:
                (cx, cy, _), (lx, ly, _) = b["centre_m"], b["size_m"]
                ax[2].add_patch(plt.Rectangle((cx - lx / 2, cy - ly / 2), lx, ly, color="0.4"))
        else:
            ax[2].plot(com[:, 0], com[:, 2], "k", label="CoM")
            ax[2].plot(np.array(s["root"])[:, 0], np.array(s["root"])[:, 2], "0.5", label="pelvis")
            for b in res["boxes"]:
                (cx, _, cz), (lx, _, lz) = b["centre_m"], b["size_m"]
                ax[2].add_patch(plt.Rectangle((cx - lx / 2, 0), lx, 2 * cz if lz == 0 else lz, color="0.4"))
            soles = np.array(s["soles"])
            for i in range(2):
                ax[2].plot(soles[:, i, 0], soles[:, i, 2], lw=0.8)
            ax[2].set_xlabel("x [m]")
            ax[2].set_ylabel("z [m]")
            ax[2].legend(fontsize=7)
    fig.suptitle(f"{name}: {res['outcome']}")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=80)
    plt.close(fig)


def main(args) -> int:
    names = args.names or list(EXPERIMENTS)
    bad = [n for n in names if n not in EXPERIMENTS]
    if bad:
        raise InputError(Path("experiments"), f"unknown experiment(s) {bad}; known: {', '.join(EXPERIMENTS)}")
    robot = load_robot(args.robot, robots_dir=args.robots)
    folder = Path(args.out) / robot.name
    out_dir = folder / "experiments"
    try:
        with about(folder / "walk_nominal.npz"):
            lab = make_lab(robot, load_demonstration_walk(folder), sigma_m=args.sigma, seed=args.seed)
    except ControllerFell as fell:   # a failed check, not bad input: reported, then a non-zero exit
        out_dir.mkdir(parents=True, exist_ok=True)
        write_json(out_dir / "calibration.json", {
            "schema": "experiment-calibration/1", "robot": robot.name, "fell": True,
            "fall_time_s": fell.result.fall_time_s, "fall_reason": fell.result.fall_reason, "outcome": str(fell),
            "inputs": {"walk": str(folder / "walk_nominal.npz"), "perception_sigma_m": args.sigma,
                       "seed": args.seed}})
        log.error("FAIL: %s: %s; no experiment run (%s)", robot.name, fell, out_dir / "calibration.json")
        return 1
    out_dir.mkdir(parents=True, exist_ok=True)
    for name in names:
        t0 = time.perf_counter()
        log.info("%s: experiment %s%s", robot.name, name, " (short)" if args.short else "")
        kw = {"jobs": args.jobs} if "jobs" in inspect.signature(EXPERIMENTS[name]).parameters else {}
        res = EXPERIMENTS[name](lab, short=args.short, **kw)
        doc = {"schema": SCHEMA, "robot": robot.name, "name": name, "short": bool(args.short),
               "inputs": {"walk": str(folder / "walk_nominal.npz"), "perception_sigma_m": args.sigma,
                          "seed": args.seed, "settings": vars(lab.settings), "calibration": {
                              k: v for k, v in lab.calibration.items() if k != "landings"}},
               "png": f"{name}.png", **res}
        plot(name, doc, out_dir / f"{name}.png")
        write_json(out_dir / f"{name}.json", doc)
        log.info("  %s: %s in %.0f s", name, res["outcome"], time.perf_counter() - t0)
    return 0


def cli(argv=None) -> int:
    p = parser("experiments", __doc__)
    p.add_argument("names", nargs="*", help="experiments to run (default all)")
    robot_options(p)
    p.add_argument("--short", action="store_true", help="the reduced versions the tests run")
    p.add_argument("--jobs", type=int, default=2,
                   help="parallel simulations (step-up searches, push bisections, stairs seeds; default 2)")
    p.add_argument("--sigma", type=float, default=0.002, help="perception noise, standard deviation [m]")
    p.add_argument("--seed", type=int, default=0, help="perception noise seed")
    return run(main, p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(cli())
