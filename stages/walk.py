"""Stage `walk`: robot joint trajectories generated from the gait DMPs (thesis ch. 6.1.2; generation path of
pipeline/transfer/generate.py) → processed/robots/<robot>/walk_<gait>.npz, walk_<gait>.json, walk_<gait>.csv.

    python -m stages.walk [--robot g1] [--strides 10] [--modulated "step_length=*1.2,foot_clearance=*0.8"]

Two gaits: `nominal` (the demonstration's task parameters) and `modulated` (``--modulated``: comma-separated
task parameters, ``name=value`` in SI units / steps per minute, or ``name=*factor`` relative to the nominal
value; names: step_length, foot_clearance, hip_height, lateral_offset, cadence). Each walk starts standing,
walks ``--strides`` full strides and stops standing.

walk_<gait>.csv has the columns of joints.csv (time, root pose, one column per joint [rad]); walk_<gait>.npz
(schema walk/1) the targets and checks: t, q, support, cop, left, right, pelvis, cog_xy, cog_z, cog_lipm, zmp,
phases.
"""
from __future__ import annotations

import logging
import sys


from pipeline.dmp.gait_dmp import TASK_PARAMETERS
from pipeline.errors import DataError, InputError
from pipeline.io.layout import GAITS, RobotFolder
from pipeline.io.robot_files import joint_columns, joints_csv, load_gait
from pipeline.transfer.generate import generate_walk
from pipeline.transfer.ik import IKError
from pipeline.transfer.robot import load_robot
from stages._cli import parser, robot_options, run

log = logging.getLogger("stages.walk")
DEFAULT_MODULATION = "step_length=*1.2,foot_clearance=*0.8"


def parse_task(spec: str, nominal: dict, where: str = "--modulated") -> dict:
    """``"step_length=*1.2,cadence=100"`` → task parameters (``*f`` relative to ``nominal``)."""
    task = {}
    for item in filter(None, (s.strip() for s in spec.split(","))):
        name, sep, val = item.partition("=")
        name = name.strip()
        if not sep or name not in TASK_PARAMETERS:
            raise InputError(where, f"{item!r} is not name=value with a name among {', '.join(TASK_PARAMETERS)}")
        val = val.strip()
        try:
            task[name] = float(nominal[name]) * float(val[1:]) if val.startswith("*") else float(val)
        except ValueError:
            raise InputError(where, f"{item!r}: {val!r} is not a number or *factor") from None
    return task


def main(args) -> int:
    robot = load_robot(args.robot, robots_dir=args.robots)
    rf = RobotFolder.of(args.out, robot.name)
    dmp_path, gait = load_gait(rf.path)
    tasks = {"nominal": {}, "modulated": parse_task(args.modulated, gait.nominal)}
    cols = joint_columns(robot.model)
    for name in GAITS:
        try:
            w = generate_walk(robot, gait, strides=args.strides, task=tasks[name], dt=1.0 / args.rate)
        except (IKError, DataError) as e:   # the gait asks what the robot cannot do: name the DMP file
            raise InputError(dmp_path, f"{name} gait cannot be generated for {robot.name}: {e.problem}") from None
        walk, meta = rf.walk(name), rf.walk_meta(name)
        walk.write_npz({
            "t": w.t, "q": w.q, "support": w.support.astype(str), "cop": w.cop, "left": w.world.left,
            "right": w.world.right, "pelvis": w.world.pelvis, "cog_xy": w.targets.cog_xy, "cog_z": w.targets.cog_z,
            "cog_lipm": w.cog_lipm, "zmp": w.zmp, "phases": w.world.phases})
        rf.walk_csv(name).write_text(joints_csv(w.t, w.q, cols))
        summ = w.summary()
        meta.write_json({"schema": meta.schema, "robot": robot.name, "gait": name, **summ, "notes": w.notes,
                                   "inputs": {"dmp": str(dmp_path)}})
        log.info("%s %s: %d strides, %.2f m in %.1f s (%.3f m/s); multibody ZMP − CoP RMS %s mm over the "
                 "dynamics-filter passes", robot.name, name, args.strides, summ["distance_m"], summ["duration_s"],
                 summ["mean_speed_mps"], " → ".join(f"{1e3 * x:.1f}" for x in summ["zmp_err_rms_m"]))
        for n in w.notes:
            log.info("  %s", n)
    return 0


def cli(argv=None) -> int:
    p = parser("walk", __doc__)
    robot_options(p)
    p.add_argument("--strides", type=int, default=10, help="full strides of each walk (default 10)")
    p.add_argument("--rate", type=float, default=100.0, help="output and IK rate [Hz] (default 100)")
    p.add_argument("--modulated", default=DEFAULT_MODULATION,
                   help=f"task parameters of the modulated gait (default {DEFAULT_MODULATION!r})")
    return run(main, p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(cli())
