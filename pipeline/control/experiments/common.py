"""What the ch. 7 experiments share: the registry entry of an experiment (:class:`Experiment`: its ``run`` and
its ``plot``), running independent simulations on forked processes (:func:`fork_map`), the terrain runs
(:func:`run_terrain`, :func:`block_on_landing`), the series an experiment reports (:func:`series`), the run its
mesh renders draw (:func:`render_track`) and the figure of a walk (:func:`plot_walk`).

Every experiment is ``run(lab, *, short, jobs) -> dict`` (``short``: the reduced version the tests run; ``jobs``:
how many simulations may run at once, for the experiments whose simulations are independent; the others run one
at a time) and ``plot(doc, path)``, the PNG of its document (the stage's ``experiment/1``: ``name``, ``outcome``,
``series``, ``boxes``, ``figures``). ``run`` also returns ``render`` (:func:`render_track`), the run its figure
shows, which the stage draws with the robot's meshes and keeps out of the JSON. Lengths [m], world frame
(x forward, y left, z up); times [s].
"""
from __future__ import annotations

import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from pipeline.control.lab import Lab, Planner, phase_difference_deg, survived
from pipeline.control.sim import Box, block
from pipeline.control.experiments.planners import TerrainPlanner
from pipeline import progress
from pipeline.io.artifacts import atomic_path


@dataclass(frozen=True)
class Experiment:
    """One registered experiment: ``run(lab, *, short, jobs) -> dict``, ``plot(doc, path)`` (its PNG), its
    report row: ``title``, the thesis figures it mirrors (``thesis_figures``) and its key figure ``key`` (label,
    dotted path in the document's ``figures``, dotted path in its ``thesis``); and ``runs(lab, short)``, how
    many simulations it runs at most (the total its progress shows). ``balance``: ``run`` also takes
    ``balance=`` (a :class:`~pipeline.validate.pybullet_check.balance.Balance`) and measures the balance layer
    beside the open loop, and ``runs`` takes ``balance=True`` to count those runs too (issue 21)."""

    name: str
    run: Callable[..., dict]
    plot: Callable[[dict, Path], None]
    title: str
    thesis_figures: str
    key: tuple[str, str, str]
    runs: Callable[..., int] = lambda lab, short: 1   # simulations it runs at most (its progress' total)
    balance: bool = False


def fork_map(fn, items, jobs: int) -> list:
    """``[fn(a) for a in items]`` on up to ``jobs`` forked processes, results in the order of ``items``.

    The forks inherit ``fn`` and ``items`` (so ``fn`` may be a closure over the lab, which is not pickled); only the
    items' indices and the results cross between processes. A worker's exception is raised here (as it was, or as
    a RuntimeError with its traceback when it cannot be pickled); a worker that dies is a RuntimeError.
    """
    items = list(items)
    if jobs <= 1 or len(items) <= 1:
        return [fn(a) for a in items]
    import multiprocessing as mp
    import queue
    ctx = mp.get_context("fork")
    tasks, results = ctx.Queue(), ctx.Queue()
    n = min(jobs, len(items))
    for i in range(len(items)):
        tasks.put(i)
    for _ in range(n):
        tasks.put(None)

    def work():
        while (i := tasks.get()) is not None:
            try:
                results.put((i, True, fn(items[i])))
            except BaseException as e:          # noqa: BLE001 - handed to the parent
                try:
                    import pickle
                    pickle.dumps(e)
                    results.put((i, False, e))
                except Exception:
                    results.put((i, False, RuntimeError(traceback.format_exc())))

    procs = [ctx.Process(target=work, daemon=True) for _ in range(n)]
    for p in procs:
        p.start()
    out: dict = {}
    try:
        while len(out) < len(items):
            progress.poll()     # the runs the workers finished so far (pipeline.progress)
            try:
                i, ok, value = results.get(timeout=1.0)
            except queue.Empty:
                if not any(p.is_alive() for p in procs) and results.empty():
                    raise RuntimeError(f"fork_map: the workers died with {len(items) - len(out)} of "
                                       f"{len(items)} results missing") from None
                continue
            if not ok:
                raise value
            out[i] = value
    finally:
        for p in procs:
            if p.is_alive() and len(out) < len(items):
                p.terminate()
            p.join()
    return [out[i] for i in range(len(items))]


def run_terrain(lab: Lab, boxes, strategy: str, *, reset: bool, lateral: bool = False, after_s: float = 3.0,
                 step_length: float | None = None, landings: list | None = None, resume=None, balance=None):
    """One walk over terrain ``boxes`` with the :class:`TerrainPlanner` of ``strategy``, until ``after_s`` [s]
    past the last landing short of 0.3 m beyond the boxes: (result, planner, survived past them). ``resume``: the
    flat walk's checkpoint before the swing onto the first box (:func:`approach_checkpoint`), continued instead of
    walking up to it again; ``balance``: the balance layer under the controller (None: open loop)."""
    lands = lab.calibration["landings"] if landings is None else landings
    planner = TerrainPlanner(lab, boxes, strategy, lateral, step_length=step_length, landings=lands)
    x_end = max(b.x_range()[1] for b in boxes)
    t_last = max(l["t_s"] for l in lands if l["x_m"] < x_end + 0.3)
    res = lab.run(duration_s=t_last + after_s, boxes=boxes, planner=planner, phase_reset=reset, resume=resume,
                  balance=balance)
    return res, planner, survived(res, x_end + 0.1)


APPROACH_LEAD_S = 0.1   # the checkpoint's lead on the double support before the swing onto the terrain [s]


def approach_checkpoint(lab: Lab, landing: dict, reset: bool, balance=None):
    """The flat walk paused :data:`APPROACH_LEAD_S` before the other leg's landing that precedes ``landing`` (a
    calibration landing: its ``t_s``), i.e. before the double support where a :class:`TerrainPlanner` issues its
    first directive for a box under ``landing``, and before a foot can reach that box (a
    :class:`~pipeline.control.sim.Checkpoint`; ``reset``: the phase reset setting of the runs it serves). The runs
    of one bisection share it: each continues from it with its own box and planner, to the bit the run walked
    from the hand-over (test). ``None`` when the flat walk fell before it. Release it when done. ``balance``: the
    balance layer of those runs (None: open loop)."""
    t = max(l["t_s"] for l in lab.calibration["landings"] if l["t_s"] < landing["t_s"]) - APPROACH_LEAD_S
    res = lab.run(duration_s=t + 0.05, planner=Planner(), phase_reset=reset, checkpoints=[t], balance=balance)
    return res.checkpoints.get(t)


def block_on_landing(lab: Lab, side: str, index: int, height: float, scale: float = 1.0, name: str = "block",
                      dy: float = 0.0, margin: float = 0.04) -> Box:
    """A block under the ``index``-th nominal landing of ``side``: ``scale`` × the simulated sole plus ``margin``."""
    l = lab.landings(side)[index]
    length, width = lab.robot.contact_size_m
    return block(name, l["x_m"] - 0.5 * (scale * length + margin), scale * length + margin,
                 l["y_m"] + dy, scale * width + margin, height)



def series(res, planner=None, every: int = 2) -> dict:
    s = res.series
    sl = slice(None, None, every)
    out = {"t": s["t"][sl], "root": s["root"][sl], "com": s["com"][sl], "com_vel": s["com_vel"][sl],
           "feet_cmd": s["feet_cmd"][sl], "soles": s["soles"][sl], "fz": s["fz"][sl],
           "phase_difference_deg": phase_difference_deg(res)[sl], "push": s["push"][sl]}
    out = {k: np.round(np.asarray(v, float), 5).tolist() for k, v in out.items()}
    out["contacts"] = res.contacts
    out["directives"] = planner.log if planner is not None else []
    out["fell"], out["fall_time_s"] = res.fell, res.fall_time_s
    return out


RENDER_HZ = 25.0   # the mesh renders' track: 4 snapshots and a 4 frames/s animation need no more


def render_track(res, caption: str, hz: float = RENDER_HZ) -> dict:
    """The run ``res`` to draw with the robot's meshes (the stage's ``<name>_robot.png``/``.gif``): ``t`` [s],
    ``q`` (Pinocchio configurations, world frame), ``com`` [m] and ``push`` (x, y) [N] every ``1 / hz`` s, and
    the ``caption`` saying which run it is. ``push`` holds the strongest force of the control steps since the
    previous sample, so that a push shorter than the sampling interval still shows."""
    s = res.series
    t = np.asarray(s["t"], float)
    every = max(int(round(1.0 / (hz * (t[1] - t[0])))), 1) if t.size > 1 else 1
    picks = np.arange(0, t.size, every)
    push = np.asarray(s["push"], float)
    mag = np.linalg.norm(push, axis=1)
    strongest = [max(range(max(k - every + 1, 0), k + 1), key=lambda i: mag[i]) for k in picks]
    return {"t": t[picks], "q": np.asarray(s["q"], float)[picks], "com": np.asarray(s["com"], float)[picks],
            "push": push[strongest], "caption": caption}


def _mark(ax, series):
    for t, text in series.get("directives", []):
        ax.axvline(t, color="k", ls="--", lw=0.6)


def plot_walk(doc: dict, path: Path, *, plan_view: bool = False) -> None:
    """The figure of one walk (the ch. 7 figures' quantities): the feet in the root frame with the directives, and
    the CoM path with the boxes, seen from the side (``plan_view``: from above)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = doc["series"]
    t = np.array(s["t"])
    fig, ax = plt.subplots(3, 1, figsize=(8, 9))
    feet = np.array(s["feet_cmd"])
    for i, side in enumerate(("left", "right")):
        ax[0].plot(t, feet[:, i, 2], label=f"{side} z")
        ax[1].plot(t, feet[:, i, 0], label=f"{side} x")
    ax[0].set_ylabel("foot z in root frame [m]")
    ax[1].set_ylabel("foot x in root frame [m]")
    for a in ax[:2]:
        _mark(a, s)
        a.legend(fontsize=7)
    com = np.array(s["com"])
    if plan_view:
        ax[2].plot(com[:, 0], com[:, 1], "k")
        ax[2].set_xlabel("x [m]")
        ax[2].set_ylabel("CoM y [m]")
        ax[2].set_aspect("equal", adjustable="datalim")
        for b in doc["boxes"]:
            (cx, cy, _), (lx, ly, _) = b["centre_m"], b["size_m"]
            ax[2].add_patch(plt.Rectangle((cx - lx / 2, cy - ly / 2), lx, ly, color="0.4"))
    else:
        ax[2].plot(com[:, 0], com[:, 2], "k", label="CoM")
        ax[2].plot(np.array(s["root"])[:, 0], np.array(s["root"])[:, 2], "0.5", label="pelvis")
        for b in doc["boxes"]:
            (cx, _, cz), (lx, _, lz) = b["centre_m"], b["size_m"]
            ax[2].add_patch(plt.Rectangle((cx - lx / 2, 0), lx, 2 * cz if lz == 0 else lz, color="0.4"))
        soles = np.array(s["soles"])
        for i in range(2):
            ax[2].plot(soles[:, i, 0], soles[:, i, 2], lw=0.8)
        ax[2].set_xlabel("x [m]")
        ax[2].set_ylabel("z [m]")
        ax[2].legend(fontsize=7)
    save_figure(fig, doc, path)


def save_figure(fig, doc: dict, path: Path) -> None:
    """Title a figure with the experiment's name and outcome, write it to ``path`` (PNG, 80 dpi) and close it."""
    import matplotlib.pyplot as plt

    fig.suptitle(f"{doc['name']}: {doc['outcome']}")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=80)
    plt.close(fig)
