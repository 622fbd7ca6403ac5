"""Stage `ik`: whole-body IK of the walking plan with the CoG-Jacobian (thesis eqs. 6.6-6.31) →
processed/robots/<robot>/joints.csv, joints_30hz.csv, feet.npz, ik.json.

    python -m stages.ik [--robot g1]

joints.csv: time [s], root position [m], root quaternion (x, y, z, w), one column per joint [rad], at the plan
rate; joints_30hz.csv the same columns at 30 Hz (configurations interpolated on the joint manifold).
feet.npz: the soles and the CoP relative to the pelvis (root frame) by forward kinematics of the result
(Fig. 6.6), for the DMP stage.
"""
from __future__ import annotations

import logging
import sys
from pathlib import Path


from pipeline.errors import InputError
from pipeline.io.layout import Artifact, RobotFolder, companion
from pipeline.io.robot_files import joint_columns, joints_csv, resample
from pipeline.transfer.ik import IKError, IKTargets, UnreachableError, solve_ik
from pipeline.transfer.robot import feet_relative_to_pelvis, load_robot
from stages._cli import parser, robot_options, run

log = logging.getLogger("stages.ik")
EXPORT_RATE = 30.0


def main(args) -> int:
    robot = load_robot(args.robot, robots_dir=args.robots)
    default = RobotFolder.of(args.out, robot.name)
    plan = default.plan if not args.plan else Artifact(Path(args.plan), default.plan.schema, "scale")
    plan_path = plan.path
    p = plan.read_npz()
    targets = IKTargets(t=p["t"], left_foot=p["left"], right_foot=p["right"], left_yaw=p["left_yaw"],
                        right_yaw=p["right_yaw"], cog_xy=p["cog_xy"], cog_z=p["cog_z"], support=p["support"])
    try:
        res = solve_ik(robot, targets)
    except IKError as e:
        # the plan and the robot config are the user's files: name them, and what would change the outcome
        if isinstance(e, UnreachableError):
            fix = "shorten the stride (--max-stride of the scale stage, or [walking] stride_max_m in"
        else:  # a joint at its limit, or a frame that does not converge: the plan asks too much of the legs
            fix = ("lower the stride or clearance, or move the pelvis (--max-stride / --max-clearance / "
                   "--pelvis-offset of the scale stage, without --no-fit its fit does this, or [walking] in")
        raise InputError(plan_path, f"{e.problem}; to change it, {fix} {robot.config_path})") from None
    folder = RobotFolder(plan_path.parent)
    cols = joint_columns(robot.model)
    folder.joints.write_text(joints_csv(res.t, res.q, cols))
    t30, q30 = resample(robot.model, res.t, res.q, EXPORT_RATE)
    folder.joints_30hz.write_text(joints_csv(t30, q30, cols))
    feet = feet_relative_to_pelvis(robot, res.q, p["cop"])
    folder.feet.write_npz({"t": res.t, "left": feet["left"], "right": feet["right"], "cop": feet["cop"],
                           "support": p["support"].astype(str)})
    summary = res.summary()
    meta = Artifact(companion(plan_path, ".json"), plan.schema, "scale")
    folder.ik.write_json({"schema": folder.ik.schema, "robot": robot.name, "method": res.method, **summary,
                          "frames": int(len(res.t)), "notes": res.notes, "limiting_joint": res.limiting_joint,
                          "columns": cols, "export_rate_hz": EXPORT_RATE,
                          "inputs": {"plan": str(plan_path), "plan_meta": meta.read_json().get("rule")}})
    log.info("%s: %d frames, foot error %.3f mm / %.3f°, CoG error %.3f mm, drift %.3f mm, time scale %.2f",
             robot.name, len(res.t), 1e3 * summary["foot_pos_err_m"], summary["foot_ori_err_deg"],
             1e3 * summary["cog_err_m"], 1e3 * summary["stance_drift_m"], summary["time_scale"])
    for n in res.notes:
        log.info("  %s", n)
    return 0


def cli(argv=None) -> int:
    p = parser("ik", __doc__)
    robot_options(p)
    p.add_argument("--plan", help="plan .npz (default processed/robots/<robot>/plan.npz)")
    return run(main, p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(cli())
