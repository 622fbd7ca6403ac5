"""Benchmark of the strides stage's work: cycles, per-stride parameters and curves, plate contacts and CoP
regions, on one default trial, beside ingest (read + preprocess) of the same trial."""
from __future__ import annotations

from pathlib import Path

from bench.timing import best_of

ROOT = Path(__file__).resolve().parents[1]


def bench_strides(rows: list) -> None:
    from pipeline.gait.cop import contacts, region_times
    from pipeline.gait.parameters import stride_curves, stride_parameters
    from pipeline.gait.preprocess import preprocess
    from pipeline.gait.strides import find_strides
    from pipeline.io.c3d import read_c3d
    from pipeline.kinematics.joint_centres import hip_joint_centres

    path = ROOT / "raw" / "S01_robot_03.c3d"
    trial = read_c3d(path)
    trial.subject_height_m, trial.subject_mass_kg = 1.85, 76.0
    trial = preprocess(trial)
    events = [{"side": e.side, "kind": e.kind, "time_s": e.time_s} for e in trial.events]

    def analyse():
        kept = find_strides(events, t_first=trial.times[0], t_last=trial.times[-1]).kept
        hjc = hip_joint_centres(trial)
        for s in kept:
            stride_parameters(trial, s, hjc=hjc)
            stride_curves(trial, s, hjc=hjc)
        for c in contacts(trial, kept):
            region_times(trial, c)
        return len(kept)

    n = analyse()
    t_ingest = best_of(lambda: preprocess(read_c3d(path)), 3)
    t = best_of(analyse, 3)
    rows.append(("strides", "ingest of the same trial (baseline)", path.name, trial.n_frames / t_ingest, "frames/s", 1.0))
    rows.append(("strides", f"strides + parameters + curves + CoP regions ({n} strides)", path.name,
                 trial.n_frames / t, "frames/s", t_ingest / t))
    rows.append(("strides", "the same, per stride", path.name, n / t, "strides/s", t_ingest / t))
