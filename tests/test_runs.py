"""pipeline.runs: the runs of True in a boolean array, checked against the mask they come from."""
from __future__ import annotations

import numpy as np

from pipeline.runs import run_list, runs


def test_runs_rebuild_the_mask():
    rng = np.random.default_rng(0)
    for n in (1, 2, 7, 100):
        for _ in range(50):
            mask = rng.random(n) < rng.random()
            starts, ends = runs(mask)
            rebuilt = np.zeros(n, bool)
            for a, b in zip(starts, ends):
                assert a < b and mask[a:b].all()                            # each run is all True ...
                assert (a == 0 or not mask[a - 1]) and (b == n or not mask[b])   # ... and maximal
                rebuilt[a:b] = True
            assert np.array_equal(rebuilt, mask)
            assert (starts[1:] > ends[:-1]).all()                           # separated by a False


def test_edges_and_inclusive_ends():
    s, e = runs([])
    assert s.size == 0 and e.size == 0
    assert [list(x) for x in runs([True, True, True])] == [[0], [3]]
    assert [list(x) for x in runs([False, False])] == [[], []]
    mask = [True, False, True, True, False, False, True]
    assert run_list(mask) == [(0, 1), (2, 4), (6, 7)]
    assert run_list(mask, inclusive=True) == [(0, 0), (2, 3), (6, 6)]
    assert all(type(a) is int and type(b) is int for a, b in run_list(np.array(mask)))
    assert run_list(np.array([0, 2, 0, -1])) == [(1, 2), (3, 4)]            # any non-zero counts as True
