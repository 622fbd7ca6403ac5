"""Benchmark of the robot checks (pipeline.validate, DESIGN §8) on a generated 2-stride G1 walk at 100 Hz.

Rows:

- **replay**: frames/s of :func:`pipeline.validate.replay.replay_metrics` (with the walk's targets). Baseline: a bare
  Pinocchio loop of ``forwardKinematics`` + ``updateFramePlacements`` over the same ``q`` (the least any replay
  does per frame), in the same run; the ratio is baseline time / our time (below 1: what the multibody ZMP,
  the limits and the support polygons cost on top of kinematics).
- **pybullet**: real-time factor (simulated s per wall s, settling included) of
  :func:`pipeline.validate.pybullet_check.run_check` on the walk, as the function reports it (wall time from
  the connection to the last step, URDF copy and loading included). Baseline: the same simulation copy of the
  robot in the same world (:func:`sim_world`: same step, solver iterations, plane) standing under
  servos set once, with nothing but ``p.stepSimulation()`` for the same simulated time; the ratio is
  our factor / the baseline's (what the per-step commands, contact queries and measurements cost).

The walk is ``generate_walk(robot, export.load("processed/robots/g1/dmp.json"), strides=2)``; without that file
the bench is skipped with a message (`make dmp` writes it). The PyBullet rows are the best of
:data:`REPEAT` runs of each, alternated. ``python -m bench validate`` runs it alone.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

from bench.timing import best_of

ROOT = Path(__file__).resolve().parents[1]
ROBOT = "g1"
STRIDES = 2
REPEAT = 3          # PyBullet rows: best of 3 runs of each


def _bare_pybullet(robot, q0, sim_s: float, dt: float = 1e-3, solver_iterations: int = 100) -> tuple[float, float]:
    """Wall time [s] of opening the same world as run_check (:func:`sim_world`) with ``robot`` at ``q0`` and
    stepping it ``sim_s`` seconds under servos set once, and the root height at the end [m] (did it stand)."""
    from pipeline.validate.pybullet_check import sim_world

    model = robot.model
    wall0 = time.perf_counter()
    with sim_world(robot, q0, dt=dt, solver_iterations=solver_iterations) as w:
        p, names = w.p, [model.names[j] for j in range(2, model.njoints) if model.joints[j].nq == 1]
        names = [n for n in names if n in w.joints]
        idx = [w.joints[n] for n in names]
        targets = [float(q0[model.joints[model.getJointId(n)].idx_q]) for n in names]
        forces = [w.effort[n] if w.effort[n] > 0 else 1e3 for n in names]
        p.setJointMotorControlArray(w.body, idx, p.POSITION_CONTROL, targetPositions=targets, forces=forces,
                                    positionGains=[0.1] * len(idx), velocityGains=[1.0] * len(idx),
                                    physicsClientId=w.cid)
        for _ in range(int(round(sim_s / dt))):
            p.stepSimulation(physicsClientId=w.cid)
        wall = time.perf_counter() - wall0
        z = float(w.root_pose().translation[2])
    return wall, z


def bench_validate(rows: list) -> None:
    import pinocchio as pin

    from pipeline.transfer.generate import generate_walk
    from pipeline.transfer.robot import RobotConfigError, load_robot
    from pipeline.io.layout import ROBOTS, RobotFolder
    from pipeline.validate.replay import replay_metrics

    try:
        robot = load_robot(ROBOT)
    except RobotConfigError as exc:
        print(f"bench_validate: skipped: {exc}", file=sys.stderr)
        return
    dmp = RobotFolder.of(ROOT / ROBOTS, ROBOT).dmp.path
    if not dmp.exists():
        print(f"bench_validate: skipped: no gait DMP for {ROBOT} ({dmp}; run `make dmp`)", file=sys.stderr)
        return
    from pipeline.dmp import export

    gait = export.load(dmp)
    w = generate_walk(robot, gait, strides=STRIDES)
    t, q = w.t, w.q
    n = len(t)
    label = f"{ROBOT}: {STRIDES}-stride walk, {n} frames at {1 / (t[1] - t[0]):.0f} Hz"

    model = robot.model
    data = model.createData()

    def bare_fk():
        for qk in q:
            pin.forwardKinematics(model, data, qk)
            pin.updateFramePlacements(model, data)

    replay_metrics(robot, t, q, targets=w.targets)   # warm-up
    t_fk = best_of(bare_fk, 5)
    t_rep = best_of(lambda: replay_metrics(robot, t, q, targets=w.targets), 3)
    rows.append(("validate", "forwardKinematics + updateFramePlacements loop (baseline)", label, n / t_fk,
                 "frames/s", 1.0))
    rows.append(("validate", "replay_metrics (FK, multibody ZMP, limits, polygons)", label, n / t_rep, "frames/s",
                 t_fk / t_rep))

    try:
        import pybullet  # noqa: F401
    except ImportError:
        print("bench_validate: PyBullet rows skipped: pybullet is not installed", file=sys.stderr)
        return
    from pipeline.validate.pybullet_check import run_check

    # best of REPEAT each, alternating: one run of each swings by ±30 % on a shared machine (the bare baseline
    # once 1.0×, once 1.7× real time), more than the difference measured
    runs, bare = [], []
    for _ in range(REPEAT):
        runs.append(run_check(robot, t, q, support=w.support, cop_ref=w.cop))
        sim_s = runs[-1]["realtime_factor"] * runs[-1]["wall_s"]          # simulated seconds, settling included
        bare.append(_bare_pybullet(robot, q[0], sim_s))
    res = max(runs, key=lambda r: r["realtime_factor"])
    wall_b, z_end = min(bare)
    rtf_b = sim_s / wall_b
    rtf = res["realtime_factor"]
    plab = f"{ROBOT}: {sim_s:.2f} s simulated at 1 kHz"
    rows.append(("validate", "PyBullet stepSimulation only, standing (baseline)", plab, rtf_b, "× real time", 1.0))
    rows.append(("validate", "run_check (servos, contacts, measurements)"
                 + (f"; fell at {res['fall_time_s']:.2f} s" if res["fell"] else ""), plab, rtf, "× real time",
                 rtf / rtf_b))
    if z_end < 0.5 * float(q[0, 2]):
        print(f"bench_validate: note: the standing baseline fell (root at {z_end:.2f} m)", file=sys.stderr)

