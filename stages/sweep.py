"""Stage `sweep`: the thesis' Table 6-1 on the robot — the largest step length and cadence the DMP modulation
reaches while the robot still completes the strides in PyBullet, by bisection (pipeline/validate/sweep.py) →
processed/robots/<robot>/sweep.csv and sweep.json.

    python -m stages.sweep [--robot g1] [--strides 10] [--iterations 6] [--rows 1,2,3,4,1*,2*] [--jobs 2] [--balance]

Takes minutes (each trial value is a full walk in PyBullet), so it is `make sweep`, not part of `make all`.
sweep.csv: row, fixed, varied, max_step_length_m, max_speed_mps, max_cadence_steps_min, step_length_per_leg,
speed_per_leg_1_s, the thesis' values for Asti (same quantities, thesis_*), evaluations. sweep.json: every trial
value with its outcome. ``--balance``: each row is bisected a second time with the balance layer on
(:class:`pipeline.validate.pybullet_check.balance.Balance`, its defaults), beside the open loop in the same run:
sweep.json's rows then hold ``balance`` (max, bounded, trials, the layer's settings); sweep.csv stays the open
loop's, the thesis' method.
"""
from __future__ import annotations

import csv
import io
import logging
import multiprocessing
import sys
from concurrent.futures import ProcessPoolExecutor, wait
from pathlib import Path

from pipeline import progress
from pipeline.errors import InputError
from pipeline.io.layout import RobotFolder
from pipeline.transfer.robot import load_robot
from pipeline.validate.pybullet_check.balance import Balance
from pipeline.validate.sweep import ASTI_LEG_M, TABLE_6_1, bisect_max, format_fixed, scaled_fixed
from pipeline.io.robot_files import load_gait
from pipeline.progress import Progress
from stages._cli import parser, robot_options, run

log = logging.getLogger("stages.sweep")
_PROGRESS = None   # the sweep's progress while it runs (forked row workers inherit it)
COLUMNS = ["row", "fixed", "varied", "max_step_length_m", "max_speed_mps", "max_cadence_steps_min",
           "step_length_per_leg", "speed_per_leg_1_s", "thesis_step_length_m", "thesis_speed_mps",
           "thesis_cadence_steps_min", "thesis_step_length_per_leg", "thesis_speed_per_leg_1_s", "evaluations"]


def _bounds(varied: str, nominal: dict) -> tuple[float, float]:
    if varied == "step_length":
        return 0.3 * nominal["step_length"], 3.0 * nominal["step_length"]
    return 0.75 * nominal["cadence"], 5.0 * nominal["cadence"]


def _gait_figures(task: dict, varied: str, best: float | None) -> dict:
    """The step length [m], cadence [steps/min] and speed [m/s] of a row's largest gait (none without one)."""
    if best is None:
        return {}
    task = {**task, varied: best}
    return {"step_length_m": task["step_length"], "cadence_steps_min": task["cadence"],
            "speed_mps": task["step_length"] * task["cadence"] / 60.0}


def _row(job) -> dict:
    robot_name, robots_dir, folder, row, strides, iterations, balance = job
    robot = load_robot(robot_name, robots_dir=robots_dir)
    _, gait = load_gait(Path(folder))
    fixed = scaled_fixed(row["fixed"], robot.leg_length_m)
    lo, hi = _bounds(row["varied"], gait.nominal)
    log.info("%s row %s: %s fixed, raising %s from %.4g to %.4g", robot.name, row["row"], fixed, row["varied"], lo, hi)
    res = bisect_max(robot, gait, fixed, row["varied"], lo, hi, strides=strides, iterations=iterations,
                     progress=_PROGRESS)
    task = {**gait.nominal, **{k: v for k, v in fixed.items() if k != "lateral_sway"}}
    out = {"row": row["row"], "fixed": fixed, "varied": row["varied"], "max": res["max"], "bounded": res["bounded"],
           "trials": [vars(t) for t in res["trials"]], "thesis": row["thesis"], "fixed_thesis": row["fixed"],
           **_gait_figures(task, row["varied"], res["max"])}
    if balance:
        layer = Balance()
        log.info("%s row %s with the balance layer", robot.name, row["row"])
        on = bisect_max(robot, gait, fixed, row["varied"], lo, hi, strides=strides, iterations=iterations,
                        progress=_PROGRESS, balance=layer)
        out["balance"] = {"max": on["max"], "bounded": on["bounded"], "trials": [vars(t) for t in on["trials"]],
                          "settings": layer.as_dict(), **_gait_figures(task, row["varied"], on["max"])}
    return out


def _fmt(x, nd=4):
    return "" if x is None else f"{x:.{nd}g}"


def table_csv(results: list[dict], leg_m: float) -> str:
    buf = io.StringIO()
    wr = csv.writer(buf, lineterminator="\n")
    wr.writerow(COLUMNS)
    for r in results:
        th = r["thesis"]
        step = r.get("step_length_m") if r["varied"] == "step_length" else None
        cad = r.get("cadence_steps_min") if r["varied"] == "cadence" else None
        speed = r.get("speed_mps")
        fixed = format_fixed(r["fixed"])
        wr.writerow([r["row"], fixed, r["varied"] + ("" if r["bounded"] else " (≥, upper bound walked)"),
                     _fmt(step), _fmt(speed), _fmt(cad), _fmt(step / leg_m if step else None),
                     _fmt(speed / leg_m if speed else None), _fmt(th.get("step_length")), _fmt(th.get("speed")),
                     _fmt(th.get("cadence")),
                     _fmt(th["step_length"] / ASTI_LEG_M if "step_length" in th else None),
                     _fmt(th["speed"] / ASTI_LEG_M if "speed" in th else None), len(r["trials"])])
    return buf.getvalue()


def main(args) -> int:
    robot = load_robot(args.robot, robots_dir=args.robots)
    folder = Path(args.out) / robot.name
    load_gait(folder)                                   # a missing DMP file is a one-line error now, not in a worker
    wanted = {x.strip() for x in args.rows.split(",") if x.strip()}
    rows = [r for r in TABLE_6_1 if r["row"] in wanted]
    unknown = wanted - {r["row"] for r in TABLE_6_1}
    if unknown or not rows:
        raise InputError("--rows", f"unknown row(s) {sorted(unknown)}; rows are "
                                   f"{', '.join(r['row'] for r in TABLE_6_1)}")
    jobs = [(args.robot, args.robots, str(folder), r, args.strides, args.iterations, args.balance) for r in rows]
    global _PROGRESS
    # the workers are forked from here: they inherit the progress and count their trials on it
    per_row = (args.iterations + 2) * (2 if args.balance else 1)
    with Progress(len(jobs) * per_row, "sweep", log, unit="trial") as _PROGRESS:
        if args.jobs > 1 and len(jobs) > 1:
            with ProcessPoolExecutor(max_workers=args.jobs, mp_context=multiprocessing.get_context("fork")) as ex:
                futures = [ex.submit(_row, j) for j in jobs]
                while wait(futures, timeout=1.0).not_done:
                    progress.poll()
                results = [f.result() for f in futures]
        else:
            results = [_row(j) for j in jobs]
    _PROGRESS = None
    order = [r["row"] for r in TABLE_6_1]
    results.sort(key=lambda r: order.index(r["row"]))
    rf = RobotFolder(folder)
    rf.sweep_csv.write_text(table_csv(results, robot.leg_length_m))
    rf.sweep.write_json({"schema": rf.sweep.schema, "robot": robot.name, "strides": args.strides,
                                       "iterations": args.iterations, "leg_length_m": robot.leg_length_m,
                                       "asti_leg_length_m_estimate": ASTI_LEG_M, "rows": results})
    for r in results:
        log.info("row %s: max %s = %s (speed %s m/s) after %d trials", r["row"], r["varied"], _fmt(r["max"]),
                 _fmt(r.get("speed_mps")), len(r["trials"]))
        if "balance" in r:
            b = r["balance"]
            log.info("row %s with the balance layer: max %s = %s (speed %s m/s) after %d trials", r["row"],
                     r["varied"], _fmt(b["max"]), _fmt(b.get("speed_mps")), len(b["trials"]))
    return 0


def cli(argv=None) -> int:
    p = parser("sweep", __doc__)
    robot_options(p)
    p.add_argument("--strides", type=int, default=10, help="strides each trial must complete (default 10)")
    p.add_argument("--iterations", type=int, default=6, help="bisection steps per row (default 6)")
    p.add_argument("--rows", default=",".join(r["row"] for r in TABLE_6_1),
                   help="rows of Table 6-1 to run (default all: 1, 2, 3, 4 and 1*, 2* at the robot's cadence)")
    p.add_argument("--jobs", type=int, default=2, help="rows run in parallel (default 2, the machine's cores)")
    p.add_argument("--balance", action="store_true",
                   help="bisect each row again with the balance layer on, beside the open loop (sweep.json)")
    return run(main, p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(cli())
