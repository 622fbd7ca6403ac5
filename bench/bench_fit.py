"""Benchmark of the automatic fit of a demonstration to a robot (pipeline.transfer.fit), per robot.

The demonstration is the synthetic lab's normal walk (heel-toe, the kind a real lab records) of the default
subject, made in a temporary folder. The figure is the wall time of one :func:`fit_gait` (target: at most 60 s
per robot and demonstration on the 2-core machine, issue 16) as the scale stage runs it: the robot config's
``[walking]`` caps, a 10-stride walk, and its PyBullet walk (``simulate``); the baseline, measured in the same run, is one :func:`evaluate` of the fitted gait
(a test that passes, so every step of it runs), and the ratio (baseline / fit) is one over the number of such
tests the whole fit costs. ``python -m bench fit`` runs it alone.
"""
from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

ROBOTS = ("g1", "talos", "romeo", "icub")
ROOT = Path(__file__).resolve().parents[1]


def _normal_demo(folder: Path) -> Path:
    from pipeline.io import layout
    from stages import demo, events, ingest

    trials, ev = folder / "trials", folder / "events"
    assert ingest.cli(["-q", "--manifest", str(ROOT / layout.MANIFEST), "--out", str(trials)]) == 0
    assert events.cli(["-q", "--method", "auto", "--trials", str(trials), "--out", str(ev)]) == 0
    assert demo.cli(["-q", "--condition", "normal", "--trials", str(trials), "--events-dir", str(ev),
                     "-o", str(folder / layout.DEMO.name)]) == 0
    return folder / layout.DEMO.name


def timed_fit(robot, scaled, demo, what: str, **kw):
    """One :func:`fit_gait` of ``scaled`` on ``robot`` (``kw`` its options) and one :func:`evaluate` of the gait
    it kept: ``(fit, fit seconds, evaluate seconds)``, or None (printed, naming ``what``) where the fit refuses."""
    from pipeline.errors import PipelineError
    from pipeline.transfer.fit import evaluate, fit_gait

    t0 = time.perf_counter()
    try:
        fit = fit_gait(robot, scaled, demo, **kw)
    except PipelineError as e:
        print(f"bench: {what}: {e.problem}", file=sys.stderr)
        return None
    t_fit = time.perf_counter() - t0
    t0 = time.perf_counter()
    evaluate(robot, scaled, fit.size, pelvis_offset_m=fit.pelvis_offset_m)
    return fit, t_fit, time.perf_counter() - t0


def bench_fit(rows: list) -> None:
    from pipeline.io.demo_file import load_demo
    from pipeline.transfer.robot import load_robot
    from pipeline.transfer.scaling import scale_demonstration, scale_factors

    with tempfile.TemporaryDirectory() as tmp:
        demo = load_demo(_normal_demo(Path(tmp)))
    for name in ROBOTS:
        robot = load_robot(name)
        s = scale_factors(demo.subject_height_m, demo.subject_leg_m, demo.hip_width_m, robot.height_m,
                          robot.leg_length_m, robot.hip_width_m, "height")
        scaled = scale_demonstration(demo, s)
        walking = robot.config.get("walking", {}) if isinstance(robot.config, dict) else {}
        caps = {"stride_m": walking.get("stride_max_m"), "clearance_m": walking.get("foot_clearance_max_m")}
        done = timed_fit(robot, scaled, demo, name, caps=caps, walk_strides=10, simulate=True,
                         pelvis_offset_m=float(walking.get("pelvis_offset_m", 0.0)))
        if done is None:
            continue
        fit, t_fit, t_one = done
        label = f"{name}: synthetic normal walk"
        rows.append(("fit", "evaluate: one passing test of the fitted gait (baseline)", label, t_one, "s", 1.0))
        sim = "walks" if fit.passed else "fails"
        rows.append(("fit", f"fit_gait ({fit.tests} tests, stride ×{fit.fractions['stride']:.2f}, PyBullet {sim}; "
                            f"target ≤ 60 s)",
                     label, t_fit, "s", t_one / t_fit))
