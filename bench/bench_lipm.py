"""Benchmark of the LIPM CoG plan (pipeline.transfer.lipm): 10^6 samples, finite and periodic.

The baseline is scipy.sparse.linalg.spsolve (SuperLU) on the same tridiagonal (resp. cyclic) system, both
axes at once, with the sparse matrix built before the clock starts; the ratios are baseline time / our time.
``python -m bench lipm`` runs it alone.
"""
from __future__ import annotations


from bench.timing import best_of

import numpy as np

N = 1_000_000
FS = 1000.0  # [Hz]: 10^6 samples are 1000 s of walking




def _inputs(n: int = N):
    from pipeline.transfer.lipm import SineHeight

    t = np.arange(n) / FS
    w = 2 * np.pi * 1.0  # 1 Hz stride
    cop = np.column_stack([0.3 * t + 0.03 * np.sin(2 * w * t), 0.05 * np.tanh(4 * np.sin(w * t))])
    height = SineHeight(0.75, 0.012, 2 * w, 0.4)
    return t, cop, height


def bench_lipm(rows: list) -> None:
    import scipy.sparse as sp
    from scipy.linalg import solve_banded
    from scipy.sparse.linalg import spsolve

    from pipeline.transfer.lipm import G, cog_from_cop

    t, cop, height = _inputs()
    n, dt = t.size, 1.0 / FS
    c = height.z(t) / ((G + height.zdd(t)) * dt * dt)
    lower, upper = -c[1:].copy(), -c[:-1].copy()
    lower[-1] *= 2.0
    upper[0] *= 2.0                              # zero-velocity (mirror) ends, as cog_from_cop
    ab = np.zeros((3, n))
    ab[0, 1:], ab[1], ab[2, :-1] = upper, 1.0 + 2.0 * c, lower
    a_fin = sp.diags([lower, 1.0 + 2.0 * c, upper], [-1, 0, 1], format="csc")
    a_cyc = sp.diags([-c[1:], 1.0 + 2.0 * c, -c[:-1]], [-1, 0, 1], format="lil")
    a_cyc[0, n - 1], a_cyc[n - 1, 0] = -c[0], -c[-1]
    a_cyc = a_cyc.tocsc()
    advance = np.array([0.3 * n / FS, 0.0])      # the CoP below is periodic over the run, plus this progression
    rhs_cyc = cop.copy()
    rhs_cyc[0] -= c[0] * advance
    rhs_cyc[-1] += c[-1] * advance

    # correctness in the same run: each baseline and our solution agree
    x_sp = spsolve(a_fin, cop)
    x_band = solve_banded((1, 1), ab, cop, check_finite=False)
    x_plan = cog_from_cop(t, cop, height).pos
    assert np.abs(x_sp - x_band).max() < 1e-9 and np.abs(x_plan - x_band).max() < 1e-9
    x_spc = spsolve(a_cyc, rhs_cyc)
    x_cyc = cog_from_cop(t, cop, height, periodic=True, advance_xy=advance).pos
    assert np.abs(x_spc - x_cyc).max() < 1e-9

    label = f"{n:,} samples at {FS:.0f} Hz"
    t_sp = best_of(lambda: spsolve(a_fin, cop), 3)
    t_band = best_of(lambda: solve_banded((1, 1), ab, cop, check_finite=False))
    t_plan = best_of(lambda: cog_from_cop(t, cop, height))
    rows.append(("lipm", "spsolve tridiagonal (baseline)", label + ", finite", n / t_sp, "samples/s", 1.0))
    rows.append(("lipm", "solve_banded tridiagonal", label + ", finite", n / t_band, "samples/s", t_sp / t_band))
    rows.append(("lipm", "cog_from_cop finite (all outputs)", label + ", finite", n / t_plan, "samples/s",
                 t_sp / t_plan))

    t_spc = best_of(lambda: spsolve(a_cyc, rhs_cyc), 3)
    t_cyc = best_of(lambda: cog_from_cop(t, cop, height, periodic=True, advance_xy=advance))
    rows.append(("lipm", "spsolve cyclic (baseline)", label + ", periodic", n / t_spc, "samples/s", 1.0))
    rows.append(("lipm", "cog_from_cop periodic (Sherman-Morrison)", label + ", periodic", n / t_cyc, "samples/s",
                 t_spc / t_cyc))

