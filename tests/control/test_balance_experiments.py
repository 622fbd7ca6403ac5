"""The ch. 7 terrain experiments with the balance layer (issue 21): step-up and stairs pass it to every run of
their second set, beside the open loop in the same run, and report it in ``figures.balance``. The searches and
walks are stubbed (what each receives is the point); one short real run stands in for the figures' walk."""
from __future__ import annotations

from types import SimpleNamespace

import pytest

pytest.importorskip("pybullet")

from pipeline.control.experiments import stairs, step_up  # noqa: E402
from pipeline.validate.pybullet_check.balance import Balance  # noqa: E402


@pytest.fixture(scope="module")
def short_result(lab):
    return lab.run(duration_s=0.3)


def _walk(calls, short_result, good=True):
    def run_terrain(lab, boxes, strategy, **kw):
        calls.append({"strategy": strategy, **kw})
        return short_result, SimpleNamespace(log=[]), good
    return run_terrain


class _Checkpoint:
    def __init__(self, balance):
        self.balance, self.released = balance, False

    def release(self):
        self.released = True


def test_step_up_bisects_the_strategies_again_with_the_layer(lab, short_result, monkeypatch):
    searches, walks, cps = [], [], []

    def approach(lab_, landing, reset, balance=None):
        cps.append(_Checkpoint(balance))
        return cps[-1]

    def search(lab_, kind, strategy, iters, resume=None, balance=None):
        searches.append((kind, strategy, resume, balance))
        h = {"none": 0.004, "rhythmic": 0.02, "discrete": 0.05, "rhythmic_flat": 0.01}.get(strategy)
        if kind == "footprint":
            return {"height_m": 0.02, "scale": 0.5, "trials": [], "size_m": [0.1, 0.038]}
        return {"max_height_m": h + (0.01 if balance else 0.0), "bounded": True, "trials": []}

    monkeypatch.setattr(step_up, "approach_checkpoint", approach)
    monkeypatch.setattr(step_up, "_search", search)
    monkeypatch.setattr(step_up, "run_terrain", _walk(walks, short_result))
    layer = Balance()
    out = step_up.run(lab, short=True, jobs=1, balance=layer)
    open_cp, layer_cp = cps
    assert open_cp.balance is None and layer_cp.balance is layer and open_cp.released and layer_cp.released
    assert sorted(s for k, s, r, b in searches if b is None and k == "height") == sorted(step_up.STRATEGIES)
    assert all(r is layer_cp for k, s, r, b in searches if b is layer)
    assert all(r is open_cp for k, s, r, b in searches if b is None)
    assert sorted(s for k, s, r, b in searches if b is layer) == sorted(step_up.STRATEGIES)
    f = out["figures"]
    assert f["max_height_m"] == {"none": 0.004, "rhythmic": 0.02, "discrete": 0.05}
    assert f["balance"]["max_height_m"] == pytest.approx({"none": 0.014, "rhythmic": 0.03, "discrete": 0.06})
    assert f["balance"]["settings"] == layer.as_dict() and walks[-1].get("balance") is None   # the figure's walk
    assert step_up.runs(lab, True, balance=True) > step_up.runs(lab, True)
    cps.clear()
    assert "balance" not in step_up.run(lab, short=True, jobs=1)["figures"] and len(cps) == 1


def test_stairs_are_walked_again_with_the_layer(lab, short_result, monkeypatch):
    walks = []
    monkeypatch.setattr(stairs, "_stairs_scene", lambda lab_: (0.26, [], []))
    monkeypatch.setattr(stairs, "run_terrain", _walk(walks, short_result))
    layer = Balance()
    out = stairs.run(lab, short=True, jobs=1, balance=layer)
    assert [(w["reset"], w["balance"]) for w in walks] == [(True, None), (False, None), (True, layer),
                                                          (False, layer)]
    f = out["figures"]
    assert f["balance"]["settings"] == layer.as_dict()
    assert f["balance"]["with_reset"]["completed"] is True and f["balance"]["without_reset"]["completed"] is True
    assert set(f) - {"balance"} == set(stairs.run(lab, short=True, jobs=1)["figures"])
    assert stairs.runs(lab, True, balance=True) == 1 + 2 * 2 and stairs.runs(lab, False) == 1 + 2 + 14
