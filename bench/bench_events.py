"""Benchmark of the gait-event detectors (pipeline.gait.events): marker frames per second.

The baseline is Zeni's coordinate method on the same trial in the same run (the simplest detector: two peak
searches per foot), so the ratios (baseline time / our time) compare the detectors' costs on any machine.
``python -m bench events`` runs it alone.
"""
from __future__ import annotations


from bench.timing import best_of
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]




def bench_events(rows: list) -> None:
    """Append ``(bench, what, input, rate, unit, ratio)`` rows: each detector on a synthetic robot-like pass
    (raw/S01_robot_03.c3d, with plates) and, when ../shared/data is there, on the 30 s Fukuchi treadmill trial."""
    from pipeline.gait import events as E
    from pipeline.gait.preprocess import preprocess
    from pipeline.io.readers import read_trial

    inputs = [ROOT / "raw" / "S01_robot_03.c3d",
              ROOT.parent / "shared" / "data" / "gaitkit" / "fukuchi_WBDS19walkT01.c3d"]
    for path in inputs:
        if not path.exists():
            continue
        trial = preprocess(read_trial(path))
        n = trial.n_frames
        repeat = 5 if n < 2000 else 3
        t_base = best_of(lambda: E.detect_zeni(trial), repeat)
        rows.append(("events", "zeni (baseline)", path.name, n / t_base, "frames/s", 1.0))
        for name, fn in (("velocity", lambda: E.detect_velocity(trial)),
                         ("gait_profile", lambda: E.gait_profile(trial)),
                         ("kinematic (profile + velocity)", lambda: E.detect_kinematic(trial)),
                         ("plates", lambda: E.detect_plates(trial)),
                         ("auto", lambda: E.detect_auto(trial)),
                         ("events_document (auto, with accuracy)", lambda: E.events_document(trial, "auto"))):
            t = best_of(fn, repeat)
            rows.append(("events", name, path.name, n / t, "frames/s", t_base / t))

