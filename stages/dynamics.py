"""Stage `dynamics`: the robot walks its generated nominal walk in PyBullet under joint position control, open
loop (DESIGN §8; no postural feedback, as in the thesis' experiments) → processed/robots/<robot>/dynamics.json,
dynamics.npz, dynamics.png, and the simulated robot drawn with its own meshes (base pose and joint angles
sampled from the simulation; planned support polygon at the simulated feet, measured CoP as the dot):
dynamics_<gait>_robot.png (snapshots) and dynamics_<gait>_robot.gif (pipeline/validate/render.py).

    python -m stages.dynamics [--robot g1] [--gait nominal] [--no-box-soles] [--kp 0.1] [--friction 1.0]
                              [--no-render] [--balance]

A robot that falls is a result: the file says `fell: true` and when; the walk then fails its check (as does one
that covers less than 95 % of the planned distance), and the stage exits 1 after writing its files. The model and the
measurements are documented in pipeline/validate/pybullet_check/ and docs/decisions.md.
dynamics.npz (schema dynamics-series/1) holds the run at 100 Hz: t, root, root_plan, root_rpy_deg, cop, cop_ref,
fz_n, fz_bw, sole, support, q (the simulated robot's Pinocchio configurations).
"""
from __future__ import annotations

import logging
import sys

import numpy as np

from pipeline.progress import Progress
from pipeline.io.layout import GAITS, RobotFolder
from pipeline.io.robot_files import load_walk
from pipeline.transfer.generate import count_landings
from pipeline.transfer.robot import load_robot
from pipeline.validate.checks import dynamics_check, walking_speed
from pipeline.validate.dynamics_figure import draw_dynamics
from pipeline.validate.pybullet_check import run_check
from pipeline.validate.pybullet_check.balance import Balance
from pipeline.validate.render import write_walk_renders
from stages._cli import parser, robot_options, run

log = logging.getLogger("stages.dynamics")


BALANCE_FIGURES = ("fell", "fall_time_s", "fall_reason", "distance_ratio", "cop_rms_m", "cop_rms_filtered_m",
                   "tilt_max_deg", "slip_max_m", "tracking_leg_rms_rad", "saturation_fraction")
WALL_CLOCK = ("realtime_factor", "wall_s")   # in the log, never in the artifact: the same walk, the same bytes


def scalars(res: dict) -> dict:
    """The JSON part of a :func:`run_check` result: everything but the time series and the wall-clock figures."""
    return {k: v for k, v in res.items() if k != "series" and k not in WALL_CLOCK}


def main(args) -> int:
    robot = load_robot(args.robot, robots_dir=args.robots)
    rf = RobotFolder.of(args.out, robot.name)
    w = load_walk(rf.path, args.gait)
    total_s = float(w["t"][-1] - w["t"][0])
    with Progress(int(total_s), f"{robot.name} {args.gait} walk in PyBullet", log, unit="simulated second") as p:
        check_kw = dict(support=w["support"], cop_ref=w["cop"], box_soles=not args.no_box_soles, kp=args.kp,
                        friction=args.friction)
        res = run_check(robot, w["t"], w["q"], **check_kw, progress=p)
    steps = count_landings(w["support"])
    ser = res["series"]
    doc = {"schema": rf.dynamics.schema, "robot": robot.name, "gait": args.gait, **scalars(res),
           "steps_planned": steps, "strides_planned": steps // 2, "inputs": {"walk": str(rf.walk(args.gait).path)}}
    meta = rf.walk_meta(args.gait)
    speed = walking_speed((meta.read_json().get("task") or {}) if meta.exists() else {}, res.get("distance_ratio"))
    if speed is not None:
        doc["walking_speed_mps"] = speed
    rf.dynamics_series.write_npz({k: np.asarray(v) for k, v in ser.items()})
    draw_dynamics(ser, rf.dynamics_png.path, f"{robot.display_name}: PyBullet, {args.gait} gait"
                  + (f" — fell at {res['fall_time_s']:.2f} s" if res["fell"] else ""))
    if not args.no_render:
        # the run as it happened: the CoP of the contact forces (NaN while the feet carry < 20 % of the weight:
        # no dot) inside the planned support polygon, drawn at the simulated soles
        write_walk_renders(robot, ser["t"], ser["q"], rf.dynamics_mesh_png(args.gait).path,
                           rf.dynamics_mesh_gif(args.gait).path, support=ser.get("support"), zmp=ser["cop"])
        doc["robot_png"] = rf.dynamics_mesh_png(args.gait).path.name
        doc["robot_gif"] = rf.dynamics_mesh_gif(args.gait).path.name
    if args.balance:
        # the balance layer measured beside the open loop, on the same walk in the same world (issue 21)
        with Progress(int(total_s), f"{robot.name} {args.gait} walk in PyBullet, balance layer on", log,
                      unit="simulated second") as p:
            bal = run_check(robot, w["t"], w["q"], **check_kw, progress=p, balance=Balance())
        doc["balance"] = {k: bal[k] for k in BALANCE_FIGURES} | {"settings": bal["settings"]["balance"]}
        log.info("%s with the balance layer: %s; distance ratio %.3f, CoP RMS %.1f mm (10 Hz low-pass %.1f mm; "
                 "open loop %.1f / %.1f mm)", robot.name,
                 f"fell at {bal['fall_time_s']:.2f} s" if bal["fell"] else "did not fall", bal["distance_ratio"] or 0.0,
                 1e3 * (bal["cop_rms_m"] or np.nan), 1e3 * (bal["cop_rms_filtered_m"] or np.nan),
                 1e3 * (res["cop_rms_m"] or np.nan), 1e3 * (res["cop_rms_filtered_m"] or np.nan))
    rf.dynamics.write_json(doc)
    log.info("%s: %s; %d steps planned; distance %.3f of %.3f m planned (ratio %.3f), CoP RMS %.1f mm (10 Hz "
             "low-pass %.1f mm), max slip %.1f mm / %.2f°, real-time factor %.2f", robot.name,
             f"fell at {res['fall_time_s']:.2f} s ({res['fall_reason']})" if res["fell"] else "did not fall",
             steps, res["distance_m"], res["plan_distance_m"], res["distance_ratio"] or 0.0,
             1e3 * (res["cop_rms_m"] or np.nan), 1e3 * (res["cop_rms_filtered_m"] or np.nan),
             1e3 * res["slip_max_m"], res["slip_yaw_max_deg"], res.get("realtime_factor") or 0.0)
    check = dynamics_check(doc)
    if not check.ok:
        log.error("%s", check.line(robot.name))
    return 0 if check.ok else 1


def cli(argv=None) -> int:
    p = parser("dynamics", __doc__)
    robot_options(p)
    p.add_argument("--gait", default="nominal", choices=GAITS)
    p.add_argument("--no-box-soles", action="store_true", help="keep the URDF's own foot collision")
    p.add_argument("--kp", type=float, default=0.1, help="PyBullet positionGain of the joint servos (default 0.1)")
    p.add_argument("--friction", type=float, default=1.0, help="lateral friction coefficient (default 1.0)")
    p.add_argument("--balance", action="store_true",
                   help="also walk it with the balance layer (foot force difference control on the measured load "
                        "split; pipeline/validate/pybullet_check/balance.py), beside the open loop: dynamics.json's "
                        "'balance'; the check stays the open loop's, the thesis' method")
    p.add_argument("--no-render", action="store_true",
                   help="skip the simulated robot's mesh snapshots and animation (dynamics_<gait>_robot.png, .gif)")
    return run(main, p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(cli())
