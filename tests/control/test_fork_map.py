"""fork_map (pipeline.control.experiments.common): the experiments' parallel runs, a closure over the lab on
forked processes, the results in the items' order, a worker's error raised in the caller."""
from __future__ import annotations

import os

import pytest

from pipeline.control.experiments.common import fork_map


def test_results_in_order_from_a_closure_on_forked_processes():
    offset = 7                                   # a closure: nothing but the items' indices is pickled
    out = fork_map(lambda a: (a + offset, os.getpid()), list(range(9)), jobs=2)
    assert [v for v, _ in out] == [a + 7 for a in range(9)]
    assert os.getpid() not in {pid for _, pid in out}           # every item ran in a fork
    assert fork_map(lambda a: (a, os.getpid()), [1], jobs=2) == [(1, os.getpid())]   # one item: in process
    assert fork_map(lambda a: a * a, [1, 2, 3], jobs=1) == [1, 4, 9]


def test_a_workers_error_is_raised_in_the_caller():
    def f(a):
        if a == 3:
            raise ValueError(f"bad item {a}")
        return a

    with pytest.raises(ValueError, match="bad item 3"):
        fork_map(f, range(6), jobs=2)


def test_a_worker_that_dies_is_an_error_not_a_hang():
    with pytest.raises(RuntimeError, match="workers died"):
        fork_map(lambda a: os._exit(1), range(4), jobs=2)
