"""Benchmark of the DMPs (pipeline.dmp): fit time and rollout rate for one leg (3 DoFs, rhythmic, 50 basis).

Fit rows: samples/s of learning; the baseline is the batch LWR of eq. 4.8 (``fit(method="batch")``), RLS
(eq. 4.10) is compared to it. Rollout rows: integration steps/s at 100 Hz (dt = 0.01 s) of 3 DoFs; the baseline
is the Python step loop (what a controller calls each tick), the vectorised batch rollout is compared to it.
``python -m bench dmp`` runs it alone.
"""
from __future__ import annotations


import numpy as np

from bench.timing import best_of




def bench_dmp(rows: list) -> None:
    from pipeline.dmp import DiscreteDMP, PhaseOscillators, RhythmicDMP

    period, fs = 1.0, 1000.0
    t = np.arange(0.0, period, 1.0 / fs)
    w = 2 * np.pi / period
    y = np.column_stack([np.sin(w * t) + np.sin(3 * w * t) / 3, 0.1 * np.cos(w * t) - 0.7,
                         0.05 * np.sin(2 * w * t)])
    label = f"{t.size} samples x 3 DoF, N=50"
    t_b = best_of(lambda: RhythmicDMP().fit(t, y, period))
    t_r = best_of(lambda: RhythmicDMP().fit(t, y, period, method="rls"), 3)
    rows.append(("dmp", "rhythmic fit batch LWR eq. 4.8 (baseline)", label, t.size / t_b, "samples/s", 1.0))
    rows.append(("dmp", "rhythmic fit RLS eq. 4.10", label, t.size / t_r, "samples/s", t_b / t_r))
    td = np.linspace(0, 1, 1001)
    s = 10 * td ** 3 - 15 * td ** 4 + 6 * td ** 5
    yd = np.column_stack([0.3 * s, -0.2 * s, 0.1 * s])
    t_db = best_of(lambda: DiscreteDMP().fit(td, yd))
    rows.append(("dmp", "discrete fit batch LWR eq. 4.8", f"{td.size} samples x 3 DoF, N=30", td.size / t_db,
                 "samples/s", (td.size / t_db) / (t.size / t_b)))

    d = RhythmicDMP().fit(t, y, period)
    dt, n = 0.01, 2000
    lab = f"{n} steps at 100 Hz, 3 DoF"

    def loop():
        d.reset()
        for _ in range(n):
            d.step(dt)

    def batch():
        d.reset()
        d.rollout(dt, n * dt)

    t_loop = best_of(loop, 3)
    t_batch = best_of(batch)
    rows.append(("dmp", "rhythmic step() loop (baseline)", lab, n / t_loop, "steps/s", 1.0))
    rows.append(("dmp", "rhythmic batch rollout", lab, n / t_batch, "steps/s", t_loop / t_batch))
    osc = PhaseOscillators(K_phi=2.0)
    t_osc = best_of(lambda: osc.run(dt, n), 3)
    rows.append(("dmp", "PhaseOscillators.step (eq. 7.1)", f"{n} steps", n / t_osc, "steps/s", t_loop / t_osc))

