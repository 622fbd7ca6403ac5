"""Stage `motion`: each generated walk as one motion clip for downstream tools → processed/robots/<robot>/
motion_<gait>.npz (schema motion/1, docs/formats.md).

    python -m stages.motion [--robot g1] [--rate 50]

Reads walk_<gait>.npz (the walk stage's ``t``, ``q``) and writes, at ``--rate`` frames per second: fps, the root
link's position and quaternion (xyzw), joint names, positions and velocities in the robot's joint order, and
every link's position, orientation and velocity from forward kinematics (:mod:`pipeline.transfer.motion`).
"""
from __future__ import annotations

import logging
import math
import sys

from pipeline.errors import InputError
from pipeline.io.layout import GAITS, RobotFolder
from pipeline.transfer.motion import DEFAULT_RATE_HZ, motion_clip
from pipeline.transfer.robot import load_robot
from stages._cli import parser, robot_options, run

log = logging.getLogger("stages.motion")


def main(args) -> int:
    if not (math.isfinite(args.rate) and args.rate > 0):
        raise InputError("--rate", f"{args.rate:g} is not a positive number of frames per second")
    robot = load_robot(args.robot, robots_dir=args.robots)
    rf = RobotFolder.of(args.out, robot.name)
    for gait in GAITS:
        walk = rf.walk(gait).read_npz(("t", "q"))
        if walk["q"].ndim != 2 or walk["q"].shape[1] != robot.model.nq or len(walk["t"]) < 2:
            raise InputError(rf.walk(gait).path, f"q is not a walk of {robot.name} (expected frames × "
                                                 f"{robot.model.nq} configurations, at least 2 frames)")
        clip = motion_clip(robot.model, walk["t"], walk["q"], args.rate)
        rf.motion(gait).write_npz({**clip, "robot": robot.name, "gait": gait})
        log.info("%s %s: %d frames at %g fps, %d joints, %d links → %s", robot.name, gait, len(clip["root_pos"]),
                 args.rate, len(clip["joint_names"]), len(clip["body_names"]), rf.motion(gait).path)
    return 0


def cli(argv=None) -> int:
    p = parser("motion", __doc__)
    robot_options(p)
    p.add_argument("--rate", type=float, default=DEFAULT_RATE_HZ,
                   help=f"frames per second of the clips (default {DEFAULT_RATE_HZ:g})")
    return run(main, p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(cli())
