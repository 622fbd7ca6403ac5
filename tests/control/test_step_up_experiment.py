"""The step-up experiment (thesis 7.3.1-7.3.2), short version, on G1 in PyBullet: in its own file, so that
`make test` (pytest-xdist, one file per worker) runs its 3-minute search beside the other experiments, not
after them."""
from __future__ import annotations

import logging

import numpy as np

import pytest

pytest.importorskip("pybullet")

from pipeline.control import experiments as E  # noqa: E402
from pipeline.progress import Progress  # noqa: E402


def test_step_up_short_reports_each_strategy(lab):
    total = E.step_up.runs(lab, True)
    try:
        with Progress(total, "step_up", logging.getLogger("tests")) as lab.progress:
            out = E.step_up.run(lab, short=True)
        counted = lab.progress.n
    finally:
        lab.progress = None
    assert 0 < counted <= total          # its progress' total bounds the simulations it ran (forked ones too)
    m = out["figures"]["max_height_m"]
    assert set(m) == set(E.STRATEGIES)                   # the literal variant runs in the full version only
    assert m["none"] is None or m["none"] < 0.01          # without modulation a centimetre is too much (7.3.1)
    # the thesis' ranking, and the discrete switch walks over at least 5 cm (done-when of issue 7)
    assert out["figures"]["ordered"] and m["discrete"] >= 0.05
    assert out["outcome"] == "ok" and out["series"]["t"]


def test_a_run_continued_from_the_approach_is_the_run_walked_whole(lab):
    """Exact: a terrain run continued from the flat walk's checkpoint before the block (its box added there and
    its planner taking over) is the run walked from the hand-over, to the bit: series, contacts and directives;
    with no directive ("none" on 6 mm) and with the planner's step, clearance and baseline directives ("rhythmic" on
    3 cm), each until a second past its last landing near the block."""
    cp = E.common.approach_checkpoint(lab, lab.landings("left")[2], reset=False)
    try:
        assert cp is not None and 0 < cp.t < lab.landings("left")[2]["t_s"]
        for strategy, h in (("none", 0.006), ("rhythmic", 0.03)):
            box = E.common.block_on_landing(lab, "left", 2, h)
            kw = dict(reset=False, after_s=1.0)
            (whole, p1, ok1), (resumed, p2, ok2) = (E.common.run_terrain(lab, [box], strategy, **kw),
                                                    E.common.run_terrain(lab, [box], strategy, **kw, resume=cp))
            assert whole.contacts == resumed.contacts and p1.log == p2.log and ok1 == ok2
            assert bool(p1.log) == (strategy != "none")                    # "none" issues nothing
            assert whole.fell == resumed.fell and whole.touched == resumed.touched
            for k, v in whole.series.items():
                assert np.array_equal(v, resumed.series[k]), (strategy, k)
    finally:
        if cp is not None:
            cp.release()
