"""Stage `replay`: MuJoCo-free kinematic replay of the robot's joint trajectory (DESIGN §8) →
processed/robots/<robot>/replay.json and replay.png (snapshots like thesis Figs. 6.7, 6.9).

    python -m stages.replay [--robot g1]

Reads joints.csv (ik) and plan.npz (scale): foot position error against the plan, stance-foot slip, ground
penetration of the sole corners, joint position and velocity limit violations, the ZMP of the full multibody
model and its margin to the support polygon, swing-foot clearance.
"""
from __future__ import annotations

import logging
import sys
from pathlib import Path

import numpy as np

from pipeline.errors import InputError
from pipeline.io.artifacts import read_npz, write_json
from pipeline.transfer.ik import IKTargets
from pipeline.transfer.robot import load_robot
from pipeline.validate.replay import draw_snapshots, read_joints_csv, replay_metrics, summary
from stages._cli import parser, run

log = logging.getLogger("stages.replay")
SCHEMA = "replay/1"


def plan_targets(plan: dict, t: np.ndarray) -> IKTargets:
    """The plan's targets on the trajectory's (possibly time-stretched) clock, sample for sample."""
    return IKTargets(t=t, left_foot=plan["left"], right_foot=plan["right"], left_yaw=plan["left_yaw"],
                     right_yaw=plan["right_yaw"], cog_xy=plan["cog_xy"], cog_z=plan["cog_z"], support=plan["support"])


def load_trajectory(args):
    """The robot, its folder, the paths of joints.csv and plan.npz, the trajectory ``t, q`` and the plan."""
    robot = load_robot(args.robot, robots_dir=args.robots)
    folder = Path(args.out) / robot.name
    joints, plan_path = folder / "joints.csv", folder / "plan.npz"
    for p, stage in ((joints, "ik"), (plan_path, "scale")):
        if not p.exists():
            raise InputError(p, f"missing (run the {stage} stage first)")
    t, q = read_joints_csv(robot, joints)
    plan = read_npz(plan_path, "plan/1")
    if len(plan["t"]) != len(t):
        raise InputError(joints, f"{len(t)} rows, but the plan has {len(plan['t'])} samples (rerun the ik stage)")
    return robot, folder, joints, plan_path, t, q, plan


def main(args) -> int:
    robot, folder, joints, plan_path, t, q, plan = load_trajectory(args)
    m = replay_metrics(robot, t, q, targets=plan_targets(plan, t), support=plan["support"])
    picks = np.linspace(0, len(t) - 1, args.snapshots).round().astype(int)
    draw_snapshots(robot, q[picks], folder / "replay.png", times=t[picks],
                   title=f"{robot.display_name}: kinematic replay of the walking plan")
    doc = {"schema": SCHEMA, "robot": robot.name, **summary(m), "contacts": m.get("contacts", []),
           "swing_clearance": m.get("swing_clearance", []), "inputs": {"joints": str(joints), "plan": str(plan_path)}}
    write_json(folder / "replay.json", doc)
    log.info("%s: foot error %.3f mm, slip %.3f mm, penetration %.2f mm, ZMP margin min %.1f mm (%d frames "
             "outside), %d position / %d velocity limit violations", robot.name, 1e3 * doc["foot_pos_err_m"],
             1e3 * doc["slip_m"], 1e3 * doc["penetration_m"], 1e3 * doc["zmp_margin_min_m"],
             doc["zmp_outside_frames"], doc["position_limit_violations"], doc["velocity_limit_violations"])
    return 0


def cli(argv=None) -> int:
    p = parser("replay", __doc__)
    p.add_argument("--robot", default="g1")
    p.add_argument("--robots", default="robots")
    p.add_argument("--out", default="processed/robots")
    p.add_argument("--snapshots", type=int, default=7, help="instants drawn in replay.png (default 7)")
    return run(main, p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(cli())
