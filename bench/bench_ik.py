"""Benchmark of the whole-body IK (pipeline.transfer.ik): frames/s per robot on a 12-step walk at 100 Hz.

The baseline is :func:`pipeline.transfer.ik.generic_ik` — a plain floating-base damped-least-squares Newton loop
in numpy on the full Pinocchio model (stacked sole, CoM and trunk Jacobians, one 18×18 solve per iteration,
warm start from the previous frame) — on the same targets, to the same tolerance, in the same run; the ratio is
baseline time / our time. Both timings cover the whole call (every frame, the velocity and time-scaling pass).
Rows: the baseline; :func:`solve_ik` with the gain of eqs. 6.21-6.31 recomputed at every Newton iteration
(``reuse=False``); :func:`solve_ik` as the pipeline calls it (gain reused while it contracts, chord-Newton).
A second baseline, the floor of any IK on that walk: a bare Pinocchio loop of ``forwardKinematics`` +
``updateFramePlacements`` of the full model over the solved configurations, in the same run; the last row is
:func:`solve_ik`'s time against it (fk time / our time; issue 22 asks for at least 0.1).
Before timing, the solutions are checked to agree. ``python -m bench ik`` runs it alone.
"""
from __future__ import annotations

import sys

from bench.timing import best_of

import numpy as np

ROBOTS = ("g1", "talos", "romeo", "icub")
STEPS = 12
RATE_HZ = 100.0




def bench_ik(rows: list) -> None:
    import pinocchio as pin

    from pipeline.transfer.ik import example_walk, generic_ik, solve_ik
    from pipeline.transfer.robot import RobotConfigError, load_robot

    for name in ROBOTS:
        try:
            robot = load_robot(name)
        except RobotConfigError as exc:  # e.g. a URDF the installed example-robot-data lacks
            print(f"bench_ik: skipping {name}: {exc}", file=sys.stderr)
            continue
        tg = example_walk(robot, steps=STEPS, rate_hz=RATE_HZ)
        ours, base = solve_ik(robot, tg), generic_ik(robot, tg)   # also warms up caches
        assert np.abs(ours.q - base.q).max() < 1e-3, f"{name}: solve_ik and generic_ik disagree"
        label = f"{name}: {STEPS}-step walk, {tg.n} frames at {RATE_HZ:.0f} Hz"
        t_base = best_of(lambda: generic_ik(robot, tg), 5)
        t_newton = best_of(lambda: solve_ik(robot, tg, reuse=False), 5)
        t_ours = best_of(lambda: solve_ik(robot, tg), 5)
        model, data, Q = robot.model, robot.model.createData(), ours.q

        def bare_fk():
            for qk in Q:
                pin.forwardKinematics(model, data, qk)
                pin.updateFramePlacements(model, data)

        t_fk = best_of(bare_fk, 5)
        rows.append(("ik", "generic_ik: floating-base DLS, full model (baseline)", label, tg.n / t_base,
                     "frames/s", 1.0))
        rows.append(("ik", "solve_ik(reuse=False): embedded-motion Newton", label, tg.n / t_newton, "frames/s",
                     t_base / t_newton))
        rows.append(("ik", "solve_ik: embedded-motion chord-Newton", label, tg.n / t_ours, "frames/s",
                     t_base / t_ours))
        rows.append(("ik", "forwardKinematics + updateFramePlacements loop (baseline 2)", label, tg.n / t_fk,
                     "frames/s", 1.0))
        rows.append(("ik", "solve_ik against the bare FK loop", label, tg.n / t_ours, "frames/s", t_fk / t_ours))

