"""Runs of True in a 1-D boolean array (contacts, gaps, support phases): one helper for the whole package."""
from __future__ import annotations

import numpy as np


def runs(mask) -> tuple[np.ndarray, np.ndarray]:
    """Starts and exclusive ends of the runs of True in ``mask``."""
    d = np.diff(np.concatenate(([0], np.asarray(mask, bool).astype(np.int8), [0])))
    return np.flatnonzero(d == 1), np.flatnonzero(d == -1)


def run_list(mask, inclusive: bool = False) -> list[tuple[int, int]]:
    """``[(start, end)]`` of the runs of True, ``end`` exclusive, or the last index with ``inclusive``."""
    starts, ends = runs(mask)
    return [(int(a), int(b) - (1 if inclusive else 0)) for a, b in zip(starts, ends)]


def double_support_spans(t, support) -> list[tuple[float, float]]:
    """``[(t_first, t_last)]`` [s] of each run of double support (``support == "double"``), from its first to its
    last sample: the one definition the figures shade."""
    t = np.asarray(t, float)
    return [(float(t[a]), float(t[b])) for a, b in run_list(np.asarray(support).astype(str) == "double",
                                                            inclusive=True)]
