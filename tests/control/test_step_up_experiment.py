"""The step-up experiment (thesis 7.3.1-7.3.2), short version, on G1 in PyBullet: in its own file, so that
`make test` (pytest-xdist, one file per worker) runs its 3-minute search beside the other experiments, not
after them."""
from __future__ import annotations

import logging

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
