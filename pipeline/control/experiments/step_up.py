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


def _search(lab: Lab, kind: str, strategy: str | None, iters: int, resume=None) -> dict:
    """One bisection of :func:`run`: the largest block height a strategy walks over (``kind="height"``) or the
    smallest footprint of the discrete one on a 2 cm block (``kind="footprint"``, ``strategy`` None); each run
    continues the flat walk's checkpoint ``resume`` (:func:`approach_checkpoint`) when given."""
    trials = []
    if kind == "height":
        # the bisection range of each strategy: 4 × the thesis' figure on Asti (0.5, 2.5, 5 cm), 2 mm up
        ranges = {"none": 0.02, "rhythmic": 0.10, "rhythmic_flat": 0.10, "discrete": 0.20}

        def ok(h):
            res, _, good = run_terrain(lab, [block_on_landing(lab, *BLOCK_LANDING, h)], strategy, reset=False,
                                       resume=resume)
            trials.append({"height_m": h, "ok": good, "fell": res.fell, "fall_time_s": res.fall_time_s})
            log.info("step_up %s: %.1f cm %s", strategy, 100 * h, "ok" if good else "failed")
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


def runs(lab: Lab, short: bool) -> int:
    """Simulations of :func:`run` at most: the flat walk up to the block, each bisection's two ends and steps,
    then the series' walk."""
    return 1 + sum(2 + iters for _, _, iters in _tasks(short)) + 1


def run(lab: Lab, *, short: bool = False, jobs: int = 2) -> dict:
    """7.3.1-7.3.2: a block under one nominal left landing; the largest height walked over per strategy, and
    the smallest footprint with the discrete strategy. The searches are independent: they run on ``jobs``
    processes. Every run walks the same flat walk up to the double support before the swing onto the block: it
    is walked once, and each run continues from there (:func:`approach_checkpoint`)."""
    tasks = _tasks(short)
    strategies = tuple(st for kind, st, _ in tasks if kind == "height")
    side, index = BLOCK_LANDING
    cp = approach_checkpoint(lab, lab.landings(side)[index], reset=False)
    try:
        found = fork_map(lambda task: _search(lab, *task, resume=cp), tasks, jobs)
        out = {"strategies": dict(zip(strategies, found[:-1])), "footprint": found[-1]}
        # series of the discrete strategy at its largest height (Fig. 7.5)
        hmax = out["strategies"]["discrete"]["max_height_m"] or 0.0
        top = block_on_landing(lab, *BLOCK_LANDING, hmax)
        res, planner, good = run_terrain(lab, [top], "discrete", reset=False, resume=cp)
    finally:
        if cp is not None:
            cp.release()
    s = out["footprint"]["scale"]
    m = {k: v["max_height_m"] for k, v in out["strategies"].items()}
    order = all(m[a] is not None and m[b_] is not None and m[a] < m[b_]
                for a, b_ in (("none", "rhythmic"), ("rhythmic", "discrete")))
    fp = out["footprint"]["size_m"]
    return {"figures": {"max_height_m": m, "ordered": bool(order), "footprint_m": fp,
                        "footprint_foot_ratio": s},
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


EXPERIMENT = Experiment("step_up", run, plot, runs=runs, title="Stepping up on a block", thesis_figures="Figs. 7.3-7.7",
                        key=("largest block, discrete", "max_height_m.discrete", "max_height_m.discrete"))
