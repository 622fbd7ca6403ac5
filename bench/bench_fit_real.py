"""Benchmark of the fit on real captures: one :func:`pipeline.transfer.fit.fit_gait` per usable capture of
../shared/data on G1, as the scale stage of ``retarget`` runs it (10-stride plan, its PyBullet walk), and the
median over the captures (target: at most 30 s on the 2-core machine). The baseline, measured in the same run
on the same capture, is one :func:`~pipeline.transfer.fit.evaluate` of the fitted gait; the ratio (baseline /
fit) is one over the number of such tests a fit costs. Captures that give no demonstration are skipped with
their reason. ``python -m bench fit_real`` runs it alone (about 15 minutes).
"""
from __future__ import annotations

import statistics
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared" / "data"
ROBOT = "g1"


def _demo(capture: Path, static: Path | None, folder: Path) -> Path | None:
    """The demonstration of ``capture`` as ``retarget`` makes it (1.75 m, 70 kg), or None where it gives none."""
    from pipeline.io.layout import DEMO, RunFolder, events_json, trial_npz
    from stages import demo, events, ingest

    run = RunFolder(folder)
    trial, ev, out = trial_npz(run.trials, capture.stem), events_json(run.events, capture.stem), folder / DEMO.name
    extra = ["--static", str(static)] if static else []
    steps = [(ingest, ["-q", str(capture), "-o", str(trial), "--condition", "normal", "--height", "1.75",
                       "--mass", "70", *extra]),
             (events, ["-q", str(trial), "--method", "auto", "-o", str(ev)]),
             (demo, ["-q", str(trial), "--events-dir", str(ev.parent), "-o", str(out)])]
    for stage, argv in steps:
        if stage.cli(argv) != 0:
            return None
    return out


def bench_fit_real(rows: list) -> None:
    from bench.bench_fit import timed_fit
    from pipeline.io.demo_file import load_demo
    from pipeline.io.layout import is_static_trial, static_trial_beside
    from pipeline.transfer.robot import load_robot
    from pipeline.transfer.scaling import scale_demonstration, scale_factors
    from stages.survey import captures

    if not SHARED.is_dir():
        print(f"bench_fit_real: {SHARED} is absent: skipped", file=sys.stderr)
        return
    found = captures([str(SHARED)])
    robot = load_robot(ROBOT)
    times = []
    for capture in (f for f in found if not is_static_trial(f)):
        with tempfile.TemporaryDirectory() as tmp:
            path = _demo(capture, static_trial_beside(capture, found), Path(tmp))
            if path is None:
                continue
            demo = load_demo(path)
        s = scale_factors(demo.subject_height_m, demo.subject_leg_m, demo.hip_width_m, robot.height_m,
                          robot.leg_length_m, robot.hip_width_m, "height")
        scaled = scale_demonstration(demo, s)
        done = timed_fit(robot, scaled, demo, capture.name, walk_strides=10, simulate=True, sim_strides=10)
        if done is None:
            continue
        fit, t_fit, t_one = done
        times.append(t_fit)
        speed = fit.fractions["stride"] * fit.fractions["cadence"]
        rows.append(("fit_real", f"fit_gait ({fit.tests} tests, speed × {speed:.2f} of the scaled, PyBullet "
                                 f"{'walks' if fit.passed else 'fails'})", f"{ROBOT}: {capture.name}", t_fit, "s",
                     t_one / t_fit))
    if times:
        rows.append(("fit_real", f"median fit over {len(times)} real captures (target ≤ 30 s)", ROBOT,
                     statistics.median(times), "s", 1.0))
