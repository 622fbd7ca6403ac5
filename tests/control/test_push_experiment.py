"""The push experiment of ch. 7.5.2 (short version) on G1 in PyBullet: its own file, so that `make test`'s
workers (one test file each at a time) run it beside the other experiments."""
from __future__ import annotations

import logging

import pytest

pytest.importorskip("pybullet")

from pipeline.control import experiments as E  # noqa: E402
from pipeline.progress import Progress  # noqa: E402


def test_push_phase_reset_raises_the_forward_force(lab):
    total = E.push.runs(lab, True)
    try:
        with Progress(total, "push", logging.getLogger("tests")) as lab.progress:
            out = E.push.run(lab, short=True, jobs=2)
        counted = lab.progress.n
    finally:
        lab.progress = None
    assert 0 < counted <= total          # its progress' total bounds the simulations it ran (forked ones too)
    g = {x["direction"]: x for x in out["figures"]["gains"]}
    assert g["forward"]["with_n"] > g["forward"]["without_n"]        # Fig. 7.20's shape, early swing
    assert g["forward"]["early_contacts_with_reset"] >= 1             # the gain comes from resets
    assert out["figures"]["fig_7_21"]["phase_difference_max_deg"] > 185.0   # the reset moves the phase offset
    assert len(out["series"]["with_reset"]["t"]) > 100
