"""Stage `replay`: MuJoCo-free kinematic replay of the generated walks (DESIGN §8) →
processed/robots/<robot>/replay.json, replay_<gait>.npz, replay_<gait>.png and replay_<gait>.gif, and the robot
drawn with its own meshes: replay_<gait>_robot.png (snapshots) and replay_<gait>_robot.gif
(pipeline/validate/render.py), and replay_<gait>_viewer.html, an interactive 3D viewer of the walk that opens
offline (pipeline/validate/viewer.py).

    python -m stages.replay [--robot g1] [--gaits nominal,modulated]

Reads walk_<gait>.npz (stage walk) for each gait: foot position error against the targets, stance-foot slip,
ground penetration of the sole corners, joint position and velocity limit violations, the ZMP of the full
multibody model and its margin to the support polygon, swing-foot clearance, the soles' speed where they touch
the floor, and the joint torques by inverse dynamics (pipeline/transfer/torque.py); snapshots like the thesis'
Figs. 6.7/6.9 (PNG) and an animation (GIF). A walk whose multibody ZMP leaves the support polygon fails its
check: the stage says so and exits 1 after writing replay.json (pipeline/validate/checks.py).
"""
from __future__ import annotations

import logging
import sys

import numpy as np

from pipeline.errors import InputError
from pipeline.io.layout import RobotFolder
from pipeline.transfer.robot import load_robot
from pipeline.transfer.torque import walk_torques
from pipeline.validate.animation import draw_animation
from pipeline.validate.checks import replay_checks
from pipeline.validate.render import write_walk_renders
from pipeline.validate.viewer import write_viewer
from pipeline.validate.replay import draw_snapshots, replay_metrics, summary, walk_targets
from pipeline.io.robot_files import GAITS, load_walk
from stages._cli import parser, robot_options, run

log = logging.getLogger("stages.replay")
GIF_FPS = 10


def main(args) -> int:
    robot = load_robot(args.robot, robots_dir=args.robots)
    rf = RobotFolder.of(args.out, robot.name)
    gaits = [g.strip() for g in args.gaits.split(",") if g.strip()]
    bad = [g for g in gaits if g not in GAITS]
    if bad:
        raise InputError("--gaits", f"unknown gait(s) {bad}; known: {', '.join(GAITS)}")
    walks = {g: load_walk(rf.path, g) for g in gaits}
    doc = {"schema": rf.replay.schema, "robot": robot.name, "gaits": {}}
    for g, w in walks.items():
        t, q = w["t"], w["q"]
        if q.shape != (len(t), robot.model.nq):
            raise InputError(rf.walk(g).path, f"q has shape {q.shape}, the robot needs [N, {robot.model.nq}]")
        m = replay_metrics(robot, t, q, targets=walk_targets(w), support=w["support"])
        picks = np.linspace(0, len(t) - 1, args.snapshots).round().astype(int)
        png, gif = rf.replay_png(g).path, rf.replay_gif(g).path
        draw_snapshots(robot, q[picks], png, times=t[picks],
                       title=f"{robot.display_name}: kinematic replay, {g} gait")
        frames = np.arange(0, len(t), max(int(round(1.0 / (GIF_FPS * (t[1] - t[0])))), 1))
        draw_animation(robot, q[frames], gif, times=t[frames], fps=GIF_FPS,
                       title=f"{robot.display_name}: {g} gait")
        if not args.no_render:
            # the robot's own meshes, with the support polygon and the multibody ZMP on the floor
            write_walk_renders(robot, t, q, rf.replay_mesh_png(g).path, rf.replay_mesh_gif(g).path,
                               support=m["support"], zmp=m["zmp"])
            write_viewer(robot, t, q, rf.replay_viewer(g).path, zmp=m["zmp"],
                         title=f"{robot.display_name}: kinematic replay, {g} gait")
        task = rf.walk_meta(g).read_json().get("task", {}) if rf.walk_meta(g).exists() else {}
        torques = walk_torques(robot, t, q, m["support"], va=(m["v"], m["a"]))   # the replay's own differences
        rf.replay_series(g).write_npz({"t": t, "zmp": m["zmp"], "cop": w["cop"], "zmp_margin": m["zmp_margin"],
                   "support": np.asarray(m["support"]).astype(str), "com": m["com"], "tau": torques.tau,
                   "tau_joints": np.array(torques.joints), "effort": torques.effort,
                   "sole_z": m["sole_pos"][:, :, 2], "sole_floor_speed": m["sole_floor_speed"]})
        doc["gaits"][g] = {**summary(m), "task": task, "torque": torques.summary(), "contacts": m.get("contacts", []),
                           "swing_clearance": m.get("swing_clearance", []), "png": png.name,
                           "gif": gif.name, "inputs": {"walk": str(rf.walk(g).path)}}
        if not args.no_render:
            doc["gaits"][g]["robot_png"] = rf.replay_mesh_png(g).path.name
            doc["gaits"][g]["robot_gif"] = rf.replay_mesh_gif(g).path.name
            doc["gaits"][g]["viewer"] = rf.replay_viewer(g).path.name
        d = doc["gaits"][g]
        log.info("%s %s: foot error %.3f mm, slip %.3f mm, penetration %.2f mm, ZMP margin min %.1f mm (%d frames "
                 "outside), %d position / %d velocity limit violations", robot.name, g, 1e3 * d["foot_pos_err_m"],
                 1e3 * d["slip_m"], 1e3 * d["penetration_m"], 1e3 * d["zmp_margin_min_m"], d["zmp_outside_frames"],
                 d["position_limit_violations"], d["velocity_limit_violations"])
        log.info("%s %s: soles at the floor at %.3f m/s at most; inverse dynamics' peak %.2f × the effort of %s",
                 robot.name, g, d["sole_floor_speed_max_mps"], d["torque"]["peak_share"], d["torque"]["peak_joint"])
    rf.replay.write_json(doc)
    failed = [c for c in replay_checks(doc) if not c.ok]
    for c in failed:
        log.error("%s", c.line(robot.name))
    return 1 if failed else 0


def cli(argv=None) -> int:
    p = parser("replay", __doc__)
    robot_options(p)
    p.add_argument("--gaits", default=",".join(GAITS), help="walks to replay (default nominal,modulated)")
    p.add_argument("--snapshots", type=int, default=7, help="instants drawn in each PNG (default 7)")
    p.add_argument("--no-render", action="store_true",
                   help="skip the robot's mesh snapshots, animation and 3D viewer (replay_<gait>_robot.png, .gif, "
                        "replay_<gait>_viewer.html)")
    return run(main, p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(cli())
