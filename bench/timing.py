"""Timing shared by the benchmarks."""
from __future__ import annotations

import time


def best_of(fn, repeat: int = 5) -> float:
    """Best wall time [s] of ``repeat`` calls of ``fn()`` (the run least disturbed by the rest of the machine)."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)
