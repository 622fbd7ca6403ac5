"""7.5.1, Fig. 7.19: two steps up and two down across the whole path, with and without phase reset."""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from pipeline.control.experiments.common import (Experiment, fork_map, plot_walk, render_track,
                                                    run_terrain, series)
from pipeline.control.experiments.planners import TerrainPlanner
from pipeline.control.lab import Lab, landing_positions
from pipeline.control.sim import block
from pipeline.thesis_reference import CH7_STAIR_RISE_M

STAIR_RISE_M = CH7_STAIR_RISE_M     # each step of the stairs (7.5.1: "each one with 2 cm high")

PERCEPTION_SEEDS = 7   # further perception-noise seeds of the full run (each with and without reset)

def _stairs_scene(lab: Lab):
    """The stairs' walk step, the landings of a flat run with it and the three treads (:func:`run`)."""
    step = lab.robot.contact_size_m[0] + 0.06
    flat = landing_positions(lab.run(duration_s=8.0, planner=TerrainPlanner(lab, [], "discrete", step_length=step)))
    xs = [l["x_m"] for l in sorted(flat, key=lambda l: l["t_s"]) if l["t_s"] > 1.5]
    edges = [0.5 * (xs[2 * i] + xs[2 * i + 1]) for i in range(4)]
    heights = [STAIR_RISE_M, 2 * STAIR_RISE_M, STAIR_RISE_M]
    boxes = [block(f"tread_{i}", edges[i], edges[i + 1] - edges[i], 0.0, 0.6, h) for i, h in enumerate(heights)]
    return step, flat, boxes


def _stairs_walk(lab: Lab, reset: bool, step, flat, boxes, balance=None):
    """One walk over the stairs of :func:`_stairs_scene` (``balance``: with the balance layer): the run, its
    planner and its outcome."""
    res, planner, good = run_terrain(lab, boxes, "discrete", reset=reset, step_length=step, landings=flat,
                                     balance=balance)
    return res, planner, {"completed": bool(good), "fell": res.fell, "fall_time_s": res.fall_time_s}


def _stairs_trial(lab: Lab, seed: int, reset: bool, step, flat, boxes, balance=None) -> dict:
    """One stairs walk of ``lab`` with perception seed ``seed`` (with or without reset)."""
    _, _, walked = _stairs_walk(replace(lab, seed=seed), reset, step, flat, boxes, balance)
    return {"seed": seed, "phase_reset": reset, **walked}


def runs(lab: Lab, short: bool, balance: bool = False) -> int:
    """Simulations of :func:`run` at most: the flat walk, the stairs with and without reset (and the seeds'
    walks when not ``short``), twice those with the balance layer."""
    walks = 2 + (0 if short else 2 * PERCEPTION_SEEDS)
    return 1 + walks * (2 if balance else 1)


def _seeded(lab: Lab, jobs: int, step, flat, boxes, first: dict, balance=None) -> dict:
    """The stairs walked with the perception noise of the next seeds, with and without reset, beside ``first``
    (``{"with_reset": ..., "without_reset": ...}`` of the lab's own seed): per case the seeds completed; the
    trials."""
    seeds = [lab.seed + k for k in range(1, PERCEPTION_SEEDS + 1)]
    trials = fork_map(lambda a: _stairs_trial(lab, *a), [(sd, r, step, flat, boxes, balance) for sd in seeds
                                                          for r in (True, False)], jobs)
    for r, key in ((True, "with_reset"), (False, "without_reset")):
        done = [first[key]["completed"]] + [t["completed"] for t in trials if t["phase_reset"] == r]
        first[key]["seeds_completed"] = sum(done)
    return {"seeds": len(seeds) + 1, "perception_seeds": trials}


def run(lab: Lab, *, short: bool = False, jobs: int = 2, balance=None) -> dict:
    """7.5.1, Fig. 7.19: two steps up and two down, 2 cm each, across the whole path, each tread one stride
    deep (two footholds); clearance and step size from perception; with and without phase reset.

    The step size for the stairs: the sole (0.20 m on the default robot) is longer than the demonstration's
    step (0.18 m), so consecutive footprints overlap along x and any tread edge would lie under a foot; the
    walk takes steps of the sole's length + 6 cm from the start (the thesis' "modify the basic gait pattern
    (foot clearance and step size)"), the tread edges midway in the toe-to-heel gaps of a flat run with them.

    The full run also walks the stairs with the perception noise of the next seven seeds (``perception_seeds``):
    whether it completes depends on the draw, so one seed alone says little.

    ``balance`` (issue 21): every walk again with the balance layer under the controller, in the same run
    (``figures.balance``); the open-loop figures are the same without it."""
    step, flat, boxes = _stairs_scene(lab)
    out = {"step_height_m": STAIR_RISE_M, "step_length_m": step}
    keep = None
    for reset in (True, False):
        res, planner, walked = _stairs_walk(lab, reset, step, flat, boxes)
        out["with_reset" if reset else "without_reset"] = {
            **walked, "resets": sum(1 for c in res.contacts if c["reset"]),
            "early_contacts": sum(1 for c in res.contacts if c["early"])}
        if reset:
            keep = (res, planner)
    if not short:
        out.update(_seeded(lab, jobs, step, flat, boxes, out))
    if balance is not None:
        layered = {"settings": balance.as_dict()}
        for reset in (True, False):
            res, _, walked = _stairs_walk(lab, reset, step, flat, boxes, balance)
            layered["with_reset" if reset else "without_reset"] = {
                **walked, "resets": sum(1 for c in res.contacts if c["reset"])}
        if not short:
            layered.update(_seeded(lab, jobs, step, flat, boxes, layered, balance))
        out["balance"] = layered
    return {"figures": out, "thesis": {"with_reset": {"completed": True}, "step_height_m": STAIR_RISE_M},
            "outcome": "ok" if out["with_reset"]["completed"] else "failed",
            "series": series(*keep), "boxes": [b.as_dict() for b in boxes],
            "render": render_track(keep[0], f"two {100 * STAIR_RISE_M:.0f} cm steps up and two down, with phase "
                                            f"reset (perception seed {lab.seed})")}


def plot(doc: dict, path: Path) -> None:
    """The walk over the stairs with phase reset, side view."""
    plot_walk(doc, path)


EXPERIMENT = Experiment("stairs", run, plot, title="Stairs up and down", thesis_figures="Fig. 7.19",
                        key=("completed with reset", "with_reset.completed", "with_reset.completed"),
                        runs=runs, balance=True)
