"""7.3.1-7.3.2, Figs. 7.5-7.7: a block under one nominal left landing; the largest height walked over per
strategy (none, rhythmic, discrete; the literal rhythmic variant beside them) and the smallest footprint with the
discrete strategy. Heights and footprints are bisected (:func:`pipeline.validate.sweep.bisect`)."""
from __future__ import annotations

import logging
from pathlib import Path

from pipeline.control.experiments.common import (Experiment, approach_checkpoint, block_on_landing, fork_map,
                                                    plot_walk, render_track, run_terrain, series)
from pipeline.control.lab import Lab
from pipeline.thesis_reference import ASTI_FOOT_M, CH7_STEP_UP_FOOTPRINT_M, CH7_STEP_UP_MAX_HEIGHT_M
from pipeline.validate.sweep import bisect

log = logging.getLogger(__name__)
STRATEGIES = ("none", "rhythmic", "discrete")      # ranked as in the thesis (7.3.1-7.3.2)
VARIANTS = ("rhythmic_flat",)                       # measured beside them (TerrainPlanner)


BLOCK_LANDING = ("left", 2)     # the nominal landing the block lies under: (side, index among that side's)


def _search(lab: Lab, kind: str, strategy: str | None, iters: int, resume=None, balance=None) -> dict:
    """One bisection of :func:`run`: the largest block height a strategy walks over (``kind="height"``) or the
    smallest footprint of the discrete one on a 2 cm block (``kind="footprint"``, ``strategy`` None); each run
    continues the flat walk's checkpoint ``resume`` (:func:`approach_checkpoint`) when given; ``balance``: the
    balance layer under the controller (heights only)."""
    trials = []
    if kind == "height":
        # the bisection range of each strategy: 4 × the thesis' figure on Asti (0.5, 2.5, 5 cm), 2 mm up
        ranges = {"none": 0.02, "rhythmic": 0.10, "rhythmic_flat": 0.10, "discrete": 0.20}

        def ok(h):
            res, _, good = run_terrain(lab, [block_on_landing(lab, *BLOCK_LANDING, h)], strategy, reset=False,
                                       resume=resume, balance=balance)
            trials.append({"height_m": h, "ok": good, "fell": res.fell, "fall_time_s": res.fall_time_s})
            log.info("step_up %s%s: %.1f cm %s", strategy, " with the balance layer" if balance else "", 100 * h,
                     "ok" if good else "failed")
            return good

        b = bisect(ok, 0.002, ranges[strategy], iters)
        return {"max_height_m": b["last_ok"], "bounded": b["bounded"], "trials": trials}

    def ok_fp(s):
        # scale of the foot's support rectangle, no margin
        res, _, good = run_terrain(lab, [block_on_landing(lab, *BLOCK_LANDING, 0.02, scale=s, margin=0.0)],
                                    "discrete", reset=False, resume=resume)
        trials.append({"scale": s, "ok": good})
        return good

    b = bisect(ok_fp, 1.0, 0.1, iters)
    s = b["last_ok"]
    return {"height_m": 0.02, "scale": s, "trials": trials,
            "size_m": None if s is None else [s * v for v in lab.robot.contact_size_m]}


def _tasks(short: bool) -> list[tuple]:
    """The searches of :func:`run`: (kind, strategy, bisection steps)."""
    strategies = STRATEGIES + (() if short else VARIANTS)
    return [("height", st, 3 if short else 6) for st in strategies] + [("footprint", None, 1 if short else 5)]


def _balance_tasks(short: bool) -> list[tuple]:
    """The searches of :func:`run` repeated with the balance layer: the thesis' three strategies' heights."""
    return [t for t in _tasks(short) if t[0] == "height" and t[1] in STRATEGIES]


def runs(lab: Lab, short: bool, balance: bool = False) -> int:
    """Simulations of :func:`run` at most: the flat walk up to the block, each bisection's two ends and steps
    (and, with the balance layer, its own flat walk and searches), then the series' walk."""
    layered = (1 + sum(2 + iters for _, _, iters in _balance_tasks(short))) if balance else 0
    return 1 + sum(2 + iters for _, _, iters in _tasks(short)) + 1 + layered


def run(lab: Lab, *, short: bool = False, jobs: int = 2, balance=None) -> dict:
    """7.3.1-7.3.2: a block under one nominal left landing; the largest height walked over per strategy, and
    the smallest footprint with the discrete strategy. The searches are independent: they run on ``jobs``
    processes. Every run walks the same flat walk up to the double support before the swing onto the block: it
    is walked once, and each run continues from there (:func:`approach_checkpoint`).

    ``balance`` (issue 21): the three strategies' heights are bisected again with the balance layer under the
    controller, in the same run (``figures.balance``); the open-loop figures are the same without it."""
    tasks = _tasks(short)
    strategies = tuple(st for kind, st, _ in tasks if kind == "height")
    side, index = BLOCK_LANDING
    cp = approach_checkpoint(lab, lab.landings(side)[index], reset=False)
    extra = _balance_tasks(short) if balance is not None else []
    cp_b = approach_checkpoint(lab, lab.landings(side)[index], reset=False, balance=balance) if extra else None
    try:
        found = fork_map(lambda task: _search(lab, *task[:3], resume=cp_b if task[3] else cp,
                                              balance=balance if task[3] else None),
                         [(*t, False) for t in tasks] + [(*t, True) for t in extra], jobs)
        layered, found = found[len(tasks):], found[:len(tasks)]
        out = {"strategies": dict(zip(strategies, found[:-1])), "footprint": found[-1]}
        # series of the discrete strategy at its largest height (Fig. 7.5)
        hmax = out["strategies"]["discrete"]["max_height_m"] or 0.0
        top = block_on_landing(lab, *BLOCK_LANDING, hmax)
        res, planner, good = run_terrain(lab, [top], "discrete", reset=False, resume=cp)
    finally:
        for c in (cp, cp_b):
            if c is not None:
                c.release()
    s = out["footprint"]["scale"]
    m = {k: v["max_height_m"] for k, v in out["strategies"].items()}
    order = all(m[a] is not None and m[b_] is not None and m[a] < m[b_]
                for a, b_ in (("none", "rhythmic"), ("rhythmic", "discrete")))
    fp = out["footprint"]["size_m"]
    figures = {"max_height_m": m, "ordered": bool(order), "footprint_m": fp, "footprint_foot_ratio": s}
    if extra:
        figures["balance"] = {"settings": balance.as_dict(),
                              "max_height_m": {t[1]: f["max_height_m"] for t, f in zip(extra, layered)}}
        out["balance"] = {t[1]: f for t, f in zip(extra, layered)}
    return {"figures": figures,
            "thesis": {"max_height_m": dict(CH7_STEP_UP_MAX_HEIGHT_M),
                       "footprint_m": list(CH7_STEP_UP_FOOTPRINT_M),
                       "footprint_foot_ratio": [CH7_STEP_UP_FOOTPRINT_M[0] / ASTI_FOOT_M[0],
                                                CH7_STEP_UP_FOOTPRINT_M[1] / ASTI_FOOT_M[1]]},
            "outcome": "ok" if order and (m["discrete"] or 0) >= CH7_STEP_UP_MAX_HEIGHT_M["discrete"] else "failed",
            "detail": out, "series": series(res, planner), "boxes": [top.as_dict()],
            "render": render_track(res, f"the discrete strategy over its largest block walked ({100 * hmax:.1f} cm, "
                                        f"the figure's run)")}


def plot(doc: dict, path: Path) -> None:
    """The discrete strategy's walk over its largest block (Fig. 7.5), side view."""
    plot_walk(doc, path)


EXPERIMENT = Experiment("step_up", run, plot, runs=runs, balance=True, title="Stepping up on a block",
                        thesis_figures="Figs. 7.3-7.7",
                        key=("largest block, discrete", "max_height_m.discrete", "max_height_m.discrete"))
