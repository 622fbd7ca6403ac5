"""Stage `dynamics`: the robot walks its generated nominal walk in PyBullet under joint position control, open
loop (DESIGN §8; no postural feedback, as in the thesis' experiments) → processed/robots/<robot>/dynamics.json,
dynamics.npz, dynamics.png.

    python -m stages.dynamics [--robot g1] [--gait nominal] [--no-box-soles] [--kp 0.1] [--friction 1.0]

A robot that falls is a result: the file says `fell: true` and when; the walk then fails its check (as does one
that covers less than 95 % of the planned distance), and the stage exits 1 after writing its files. The model and the
measurements are documented in pipeline/validate/pybullet_check.py and docs/decisions.md.
dynamics.npz (schema dynamics-series/1) holds the run at 100 Hz: t, root, root_plan, root_rpy_deg, cop, cop_ref,
fz_n, fz_bw, sole, support.
"""
from __future__ import annotations

import logging
import sys
from pathlib import Path

import numpy as np

from pipeline.io.artifacts import read_json, write_json, write_npz
from pipeline.transfer.robot import load_robot
from pipeline.validate.checks import dynamics_check
from pipeline.validate.generate import count_landings
from pipeline.validate.pybullet_check import run_check
from pipeline.io.robot_files import GAITS, load_walk
from stages._cli import parser, robot_options, run

log = logging.getLogger("stages.dynamics")
SCHEMA = "dynamics/2"


WALL_CLOCK = ("realtime_factor", "wall_s")   # in the log, never in the artifact: the same walk, the same bytes


def scalars(res: dict) -> dict:
    """The JSON part of a :func:`run_check` result: everything but the time series and the wall-clock figures."""
    return {k: v for k, v in res.items() if k != "series" and k not in WALL_CLOCK}


def draw(series: dict, path: Path, title: str) -> None:
    """CoG (root) forward speed, CoP and contact forces against the plan, double support shaded."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from pipeline.io.artifacts import atomic_path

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
    ds = sup == "double"
    edges = np.flatnonzero(np.diff(np.concatenate([[0], ds.astype(int), [0]])))
    for a in ax:
        for i0, i1 in zip(edges[::2], edges[1::2]):
            a.axvspan(t[i0], t[min(i1, len(t) - 1)], color="0.85", lw=0)
        a.legend(loc="upper right", fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=90)
    plt.close(fig)


def main(args) -> int:
    robot = load_robot(args.robot, robots_dir=args.robots)
    folder = Path(args.out) / robot.name
    w = load_walk(folder, args.gait)
    res = run_check(robot, w["t"], w["q"], support=w["support"], cop_ref=w["cop"], box_soles=not args.no_box_soles,
                    kp=args.kp, friction=args.friction)
    steps = count_landings(w["support"])
    ser = res["series"]
    doc = {"schema": SCHEMA, "robot": robot.name, "gait": args.gait, **scalars(res), "steps_planned": steps,
           "strides_planned": steps // 2, "inputs": {"walk": str(folder / f"walk_{args.gait}.npz")}}
    # the steady walking speed: the gait's own (step length × cadence) times the share of the planned distance
    # walked; mean_speed_mps also counts the standing start and stop
    meta = folder / f"walk_{args.gait}.json"
    task = (read_json(meta).get("task") or {}) if meta.exists() else {}
    if task.get("step_length") and task.get("cadence") and res.get("distance_ratio") is not None:
        doc["walking_speed_mps"] = float(task["step_length"]) * float(task["cadence"]) / 60.0 * \
            float(res["distance_ratio"])
    write_npz(folder / "dynamics.npz", "dynamics-series/1", {k: np.asarray(v) for k, v in ser.items()})
    draw(ser, folder / "dynamics.png", f"{robot.display_name}: PyBullet, {args.gait} gait"
         + (f" — fell at {res['fall_time_s']:.2f} s" if res["fell"] else ""))
    write_json(folder / "dynamics.json", doc)
    log.info("%s: %s; %d steps planned; distance %.3f of %.3f m planned (ratio %.3f), CoP RMS %.1f mm (10 Hz "
             "low-pass %.1f mm), max slip %.1f mm / %.2f°, real-time factor %.2f", robot.name,
             f"fell at {res['fall_time_s']:.2f} s ({res['fall_reason']})" if res["fell"] else "did not fall",
             steps, res["distance_m"], res["plan_distance_m"], res["distance_ratio"] or 0.0,
             1e3 * (res["cop_rms_m"] or np.nan), 1e3 * (res["cop_rms_filtered_m"] or np.nan),
             1e3 * res["slip_max_m"], res["slip_yaw_max_deg"], res.get("realtime_factor") or 0.0)
    check = dynamics_check(doc)
    if not check.ok:
        log.error("%s", check.line(robot.name))
    return 0 if check.ok else 1


def cli(argv=None) -> int:
    p = parser("dynamics", __doc__)
    robot_options(p)
    p.add_argument("--gait", default="nominal", choices=GAITS)
    p.add_argument("--no-box-soles", action="store_true", help="keep the URDF's own foot collision")
    p.add_argument("--kp", type=float, default=0.1, help="PyBullet positionGain of the joint servos (default 0.1)")
    p.add_argument("--friction", type=float, default=1.0, help="lateral friction coefficient (default 1.0)")
    return run(main, p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(cli())
