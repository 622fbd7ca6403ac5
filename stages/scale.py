"""Stage `scale`: the demonstration in the robot's proportions, fitted to what the robot can walk, a walking
plan of N strides, and the CoG from the plan's CoP by the linear inverted pendulum (thesis ch. 6.1.1, eq. 6.2)
→ processed/robots/<robot>/plan.npz + plan.json.

    python -m stages.scale [--robot g1] [--rule height|leg|froude] [--strides 10] [--no-fit] [--no-sim] [--keep-cadence]

The fit (pipeline/transfer/fit.py) is one constrained search over stride, clearance, cadence, step width, hip
height and the pelvis' oscillation: it keeps first the scaled demonstration's speed, then its shape, within
what the robot's kinematics, joint limits and balance allow; plan.json records each adaptation with the
constraint that binds it (``fit.lines``). The fit ends by walking the nominal walk the walk stage will generate
in PyBullet, open loop as the dynamics stage does; a walk that falls rules out the gaits at least as long,
quick and wide, and the search runs again (``fit.simulation`` records the last run; ``--no-sim`` skips it). The robot config's ``[walking]`` caps and ``--max-stride`` / ``--max-clearance`` /
``--pelvis-offset`` are user overrides: the fit never exceeds them.
"""
from __future__ import annotations

import logging
import sys
from pathlib import Path

import numpy as np

from pipeline.errors import InputError
from pipeline.io.layout import DEMO, RobotFolder
from pipeline.transfer.fit import FitError, cop_box, fit_gait, plan_cog
from pipeline.transfer.robot import load_robot
from pipeline.transfer.scaling import GaitSize, make_plan, scale_demonstration, scale_factors
from stages._cli import parser, robot_options, rule_option, run
from pipeline.io.demo_file import load_demo

log = logging.getLogger("stages.scale")


def main(args) -> int:
    robot = load_robot(args.robot, robots_dir=args.robots)
    demo_path = Path(args.demo)
    if not demo_path.exists():
        raise InputError(demo_path, "demonstration missing (run the demo stage first)")
    demo = load_demo(demo_path)
    height, leg = float(demo.subject_height_m), float(demo.subject_leg_m)
    if not (np.isfinite(height) and np.isfinite(leg)):
        raise InputError(demo_path, "the demonstration does not record the subject's height and leg length")
    s = scale_factors(height, leg, demo.hip_width_m, robot.height_m, robot.leg_length_m, robot.hip_width_m, args.rule)
    scaled = scale_demonstration(demo, s)
    walking = robot.config.get("walking", {}) if isinstance(robot.config, dict) else {}
    cap = args.max_clearance if args.max_clearance is not None else walking.get("foot_clearance_max_m")
    stride_cap = args.max_stride if args.max_stride is not None else walking.get("stride_max_m")
    raise_m = args.pelvis_offset if args.pelvis_offset is not None else float(walking.get("pelvis_offset_m", 0.0))
    fit = None
    if args.no_fit:
        size = GaitSize.of(scaled)
    else:
        try:
            fit = fit_gait(robot, scaled, demo, dt=1.0 / args.rate, pelvis_offset_m=raise_m,
                           caps={"stride_m": stride_cap, "clearance_m": cap}, walk_strides=args.strides,
                           simulate=not args.no_sim, sim_strides=args.sim_strides,
                           keep_speed=not args.keep_cadence)
        except FitError as e:
            raise InputError(demo_path, f"{e.problem} (robot config {robot.config_path})") from None
        size = fit.size
        raise_m = fit.pelvis_offset_m
        for line in fit.as_dict()["lines"]:
            log.info("  %s", line)
        for note in fit.notes:
            log.info("  (%s)", note)
    plan = make_plan(scaled, n_strides=args.strides, dt=1.0 / args.rate, max_clearance_m=cap, max_stride_m=stride_cap,
                     size=size, cop_box_m=cop_box(robot))
    # CoG from the desired CoP: the vertical motion is the pelvis' sine fitted over the steady strides
    cog, height_model, pelvis_z = plan_cog(robot, plan, raise_m)
    rf = RobotFolder.of(args.out, robot.name)
    rf.plan.write_npz({"t": plan.t, "left": plan.left, "right": plan.right, "left_yaw": plan.left_yaw,
                       "right_yaw": plan.right_yaw, "support": plan.support.astype(str), "cop": plan.cop,
                       "pelvis_z": pelvis_z, "cog_xy": cog.pos, "cog_z": cog.height, "cog_vel": cog.vel,
                       "cog_acc": cog.acc, "zmp": cog.zmp})
    rf.plan_meta.write_json({
        "schema": rf.plan_meta.schema, "robot": robot.name, "rule": s.rule,
        "scale": {"vertical": s.vertical, "lateral": s.lateral, "time": s.time},
        "human": {"height_m": height, "leg_length_m": leg, "hip_width_m": demo.hip_width_m},
        "robot_dims": {"height_m": robot.height_m, "leg_length_m": robot.leg_length_m, "hip_width_m": robot.hip_width_m},
        "strides": args.strides, "rate_hz": args.rate, "stride_length_m": plan.stride_length_m,
        "step_width_m": plan.step_width_m, "cycle_time_s": plan.cycle_time_s, "foot_clearance_m": plan.foot_clearance_m,
        "foot_clearance_cap_m": cap, "stride_cap_m": stride_cap, "pelvis_offset_m": raise_m,
        "fit": fit.as_dict() if fit is not None else None,
        "footholds": [{"side": a, "x_m": b, "y_m": c, "strike_s": d} for a, b, c, d in plan.footholds],
        "cog_height": {"mean_m": height_model.mean_m, "amplitude_m": height_model.amplitude_m},
        "zmp_error_max_m": float(np.max(np.abs(cog.zmp[1:-1] - plan.cop[1:-1]))),
        "inputs": {"demo": str(demo_path)}})
    log.info("%s: %d strides of %.3f m in %.3f s (scale %.3f vertical, %.3f lateral, rule %s), %d samples",
             robot.name, args.strides, plan.stride_length_m, plan.cycle_time_s, s.vertical, s.lateral, s.rule,
             len(plan.t))
    return 0


def cli(argv=None) -> int:
    p = parser("scale", __doc__)
    robot_options(p)
    rule_option(p)
    p.add_argument("--strides", type=int, default=10, help="strides in the plan (default 10)")
    p.add_argument("--rate", type=float, default=100.0, help="plan rate [Hz] (default 100)")
    p.add_argument("--max-clearance", type=float,
                   help="cap on the swing foot's height [m] (default: the robot config's [walking] "
                        "foot_clearance_max_m, else none)")
    p.add_argument("--max-stride", type=float,
                   help="cap on the stride length [m] (default: the robot config's [walking] stride_max_m)")
    p.add_argument("--pelvis-offset", type=float,
                   help="raise (+) or lower (−) the walking pelvis from the nominal posture's height [m] "
                        "(default: the robot config's [walking] pelvis_offset_m, else 0)")
    p.add_argument("--no-fit", action="store_true",
                   help="plan the scaled demonstration as it is (within the caps), without fitting it to the robot")
    p.add_argument("--keep-cadence", action="store_true",
                   help="walk at most at the scaled cadence (default: the search may quicken the rhythm to keep "
                        "the scaled speed where the stride is cut, or where a slow rhythm is too slow for the "
                        "robot's soles)")
    p.add_argument("--no-sim", action="store_true",
                   help="fit without walking the nominal walk in PyBullet (faster; the dynamics stage may then "
                        "find a fall the fit would have searched its way out of)")
    p.add_argument("--sim-strides", type=int,
                   help="strides of the fit's PyBullet walk: the walk stage's --strides (default: --strides)")
    p.add_argument("--demo", default=str(DEMO))
    return run(main, p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(cli())
