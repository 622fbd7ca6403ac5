"""Benchmark of the robot checks (pipeline.validate, DESIGN §8) on a generated 2-stride G1 walk at 100 Hz.

Rows:

- **replay**: frames/s of :func:`pipeline.validate.replay.replay_metrics` (with the walk's targets). Baseline: a bare
  Pinocchio loop of ``forwardKinematics`` + ``updateFramePlacements`` over the same ``q`` (the least any replay
  does per frame), in the same run; the ratio is baseline time / our time (below 1: what the multibody ZMP,
  the limits and the support polygons cost on top of kinematics).
- **pybullet**: real-time factor (simulated s per wall s, settling included) of
  :func:`pipeline.validate.pybullet_check.run_check` on the walk, as the function reports it (wall time from
  the connection to the last step, URDF copy and loading included). Baseline: the same simulation copy of the
  robot (:func:`write_sim_urdf`, same step, solver iterations, plane) loaded the same way and standing under
  servos set once, with nothing but ``p.stepSimulation()`` for the same simulated time; the ratio is
  our factor / the baseline's (what the per-step commands, contact queries and measurements cost).

The walk is ``generate_walk(robot, export.load("processed/robots/g1/dmp.json"), strides=2)``; without that file,
the gait DMP is fitted from ``processed/robots/g1/feet.npz`` and ``plan.json``; without those, the bench is
skipped with a message. ``python -m bench.bench_validate`` prints the rows alone.
"""
from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path

from bench.timing import best_of

ROOT = Path(__file__).resolve().parents[1]
ROBOT = "g1"
STRIDES = 2


def _gait(folder: Path):
    """The robot's gait DMP from its export, else fitted from its feet; None when neither exists."""
    from pipeline.dmp import export

    if (folder / "dmp.json").exists():
        return export.load(folder / "dmp.json")
    if (folder / "feet.npz").exists() and (folder / "plan.json").exists():
        from pipeline.dmp.gait_dmp import fit_from_feet
        from pipeline.io.artifacts import read_npz

        plan = json.loads((folder / "plan.json").read_text())
        strikes = [f["strike_s"] for f in plan["footholds"] if f["side"] == "left"]
        model, _ = fit_from_feet(read_npz(folder / "feet.npz", "feet/1"), plan["cycle_time_s"], left_strikes=strikes)
        return model
    return None


def _bare_pybullet(robot, q0, sim_s: float, dt: float = 1e-3, solver_iterations: int = 100) -> tuple[float, float]:
    """Wall time [s] of loading the simulation copy of ``robot`` at ``q0`` and stepping it ``sim_s`` seconds with
    nothing else per step, and the root height at the end [m] (did it stand)."""
    import numpy as np
    import pinocchio as pin
    import pybullet as p
    import pybullet_data

    from pipeline.validate.pybullet_check import write_sim_urdf

    model = robot.model
    joints = [model.names[j] for j in range(2, model.njoints) if model.joints[j].nq == 1]
    qj = {n: float(q0[model.joints[model.getJointId(n)].idx_q]) for n in joints}
    wall0 = time.perf_counter()
    tmp = tempfile.TemporaryDirectory(prefix="bench_validate_")
    cid = p.connect(p.DIRECT)
    try:
        p.resetSimulation(physicsClientId=cid)
        p.setGravity(0, 0, -9.81, physicsClientId=cid)
        p.setPhysicsEngineParameter(fixedTimeStep=dt, numSubSteps=1, numSolverIterations=solver_iterations,
                                    deterministicOverlappingPairs=1, physicsClientId=cid)
        p.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=cid)
        p.loadURDF("plane.urdf", physicsClientId=cid)
        urdf, _ = write_sim_urdf(robot, Path(tmp.name), box_soles=True)
        M0 = pin.XYZQUATToSE3(q0[:7])
        body = p.loadURDF(str(urdf), M0.translation.tolist(), pin.Quaternion(M0.rotation).coeffs().tolist(),
                          flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=cid)
        idx, targets, forces = [], [], []
        for j in range(p.getNumJoints(body, physicsClientId=cid)):
            info = p.getJointInfo(body, j, physicsClientId=cid)
            name = info[1].decode()
            if info[2] in (p.JOINT_REVOLUTE, p.JOINT_PRISMATIC) and name in qj:
                p.resetJointState(body, j, qj[name], 0.0, physicsClientId=cid)
                idx.append(j)
                targets.append(qj[name])
                forces.append(float(info[10]) if info[10] > 0 else 1e3)
        p.setJointMotorControlArray(body, idx, p.POSITION_CONTROL, targetPositions=targets, forces=forces,
                                    positionGains=[0.1] * len(idx), velocityGains=[1.0] * len(idx),
                                    physicsClientId=cid)
        for _ in range(int(round(sim_s / dt))):
            p.stepSimulation(physicsClientId=cid)
        wall = time.perf_counter() - wall0
        z = float(np.asarray(p.getBasePositionAndOrientation(body, physicsClientId=cid)[0])[2])
    finally:
        p.disconnect(physicsClientId=cid)
        tmp.cleanup()
    return wall, z


def bench_validate(rows: list) -> None:
    import pinocchio as pin

    from pipeline.transfer.robot import RobotConfigError, load_robot
    from pipeline.validate.generate import generate_walk
    from pipeline.validate.replay import replay_metrics

    try:
        robot = load_robot(ROBOT)
    except RobotConfigError as exc:
        print(f"bench_validate: skipped: {exc}", file=sys.stderr)
        return
    folder = ROOT / "processed" / "robots" / ROBOT
    gait = _gait(folder)
    if gait is None:
        print(f"bench_validate: skipped: no gait DMP for {ROBOT} ({folder}/dmp.json, or feet.npz and plan.json; "
              f"run `make dmp`)", file=sys.stderr)
        return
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

    res = run_check(robot, t, q, support=w.support, cop_ref=w.cop)
    sim_s = res["realtime_factor"] * res["wall_s"]          # simulated seconds, settling included
    wall_b, z_end = _bare_pybullet(robot, q[0], sim_s)
    rtf_b = sim_s / wall_b
    rtf = res["realtime_factor"]
    plab = f"{ROBOT}: {sim_s:.2f} s simulated at 1 kHz"
    rows.append(("validate", "PyBullet stepSimulation only, standing (baseline)", plab, rtf_b, "× real time", 1.0))
    rows.append(("validate", "run_check (servos, contacts, measurements)"
                 + (f"; fell at {res['fall_time_s']:.2f} s" if res["fell"] else ""), plab, rtf, "× real time",
                 rtf / rtf_b))
    if z_end < 0.5 * float(q[0, 2]):
        print(f"bench_validate: note: the standing baseline fell (root at {z_end:.2f} m)", file=sys.stderr)


if __name__ == "__main__":
    out: list = []
    bench_validate(out)
    for b, w_, i, r, u, x in out:
        print(f"{b:8s}  {w_:60s}  {i:40s}  {r:>10,.3g}  {u}  {x:6.2f}")
