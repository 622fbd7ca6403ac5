"""The figure of a PyBullet run (the dynamics stage's ``dynamics.png``)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from pipeline.io.artifacts import atomic_path
from pipeline.runs import run_list


def draw_dynamics(series: dict, path: Path, title: str) -> None:
    """The PyBullet run's figure (``dynamics.png``): CoG (root) forward speed [m/s], CoP x (relative to the
    planned root) and y [m] and the normal contact forces [body weights] against the plan, double support
    shaded; ``series`` is :func:`pipeline.validate.pybullet_check.run_check`'s."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = series["t"]
    sup = series["support"]
    fig, ax = plt.subplots(4, 1, figsize=(9, 9), sharex=True)
    dt = float(t[1] - t[0]) if len(t) > 1 else 0.01
    k = max(int(round(0.1 / dt)), 1)
    box = np.ones(k) / k
    for key, style, lab in (("root", "-", "simulated"), ("root_plan", "--", "plan")):
        v = np.gradient(series[key][:, 0], t)
        ax[0].plot(t, np.convolve(v, box, mode="same"), style, label=lab)
    ax[0].set_ylabel("forward speed [m/s]")
    for i, name in enumerate("xy"):
        # x relative to the planned root, or the walk's progression would hide the step-to-step pattern
        base = series["root_plan"][:, 0] if i == 0 else 0.0
        ax[1 + i].plot(t, series["cop_ref"][:, i] - base, "--", color="k", lw=1, label="reference")
        ax[1 + i].plot(t, series["cop"][:, i] - base, lw=0.8, label="contact forces (10 ms)")
        ax[1 + i].set_ylabel(f"CoP {name} [m]" if i else "CoP x − planned root x [m]")
    ax[3].plot(t, series["fz_bw"][:, 0], label="left")
    ax[3].plot(t, series["fz_bw"][:, 1], label="right")
    ax[3].set_ylabel("normal force [BW]")
    ax[3].set_xlabel("time [s]")
    for a in ax:
        for i0, i1 in run_list(sup == "double"):
            a.axvspan(t[i0], t[min(i1, len(t) - 1)], color="0.85", lw=0)
        a.legend(loc="upper right", fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=90)
    plt.close(fig)
