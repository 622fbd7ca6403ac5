"""Stage `dmp`: rhythmic and discrete DMPs of the feet and the CoP (thesis ch. 7.2.2-7.2.3) from the robot's
single demonstration → processed/robots/<robot>/dmp.json, dmp.npz (schema gait-dmp/1, docs/dmp_format.md).

    python -m stages.dmp [--robot g1]

Reads processed/robots/<robot>/feet.npz (feet/1) and plan.json (cycle time, left strike times); logs the fit
RMS per axis and the model's nominal task parameters.
"""
from __future__ import annotations

import logging
import sys
from pathlib import Path

import numpy as np

from pipeline.dmp import export
from pipeline.dmp.gait_dmp import fit_from_feet, on_ik_clock
from pipeline.errors import InputError
from pipeline.io.artifacts import read_json, sha256_file
from pipeline.io.layout import RobotFolder, companion
from stages._cli import about, parser, robot_options, run

log = logging.getLogger("stages.dmp")


def main(args) -> int:
    folder = RobotFolder.of(args.out, args.robot)
    feet_path, plan_path = folder.feet.path, folder.plan_meta.path
    feet = folder.feet.read_npz(required=("t", "left", "right", "cop", "support"))
    plan = folder.plan_meta.read_json()
    try:
        cycle = float(plan["cycle_time_s"])
        strikes = np.array([f["strike_s"] for f in plan.get("footholds", []) if f.get("side") == "left"], float)
    except (KeyError, TypeError, ValueError) as e:
        raise InputError(plan_path, f"no usable cycle_time_s / footholds ({e})") from None
    if not cycle > 0:
        raise InputError(plan_path, f"cycle_time_s must be positive, is {cycle}")
    scale = float(folder.ik.read_json().get("time_scale", 1.0)) if folder.ik.exists() else 1.0
    cycle, strikes = on_ik_clock(cycle, strikes, float(np.asarray(feet["t"])[0]), scale)
    with about(feet_path):
        model, stride = fit_from_feet(feet, cycle, left_strikes=strikes if strikes.size else None)
    rms = model.fit_rms()
    source = {"robot": args.robot, "feet_npz": str(feet_path), "feet_npz_sha256": sha256_file(feet_path),
              "plan_json_sha256": sha256_file(plan_path), "cycle_time_s": cycle,
              "strides_used_start_s": stride["strides"].tolist(), "stride_spread_m": stride["spread"],
              "samples_per_cycle": int(stride["t"].size),
              "other_strike_phase_rad": stride["other_strike_phase"]}
    # provenance: the demonstration the plan was scaled from (plan.json records it), and its human trials
    demo_path = Path((plan.get("inputs") or {}).get("demo", ""))
    if demo_path.suffix and companion(demo_path, ".json").exists():
        demo = read_json(companion(demo_path, ".json"), "demo/1")
        # where the demonstration came from: the human trials and their condition
        source.update({"trials": demo.get("trials", []), "condition": demo.get("condition"),
                       "demo_sha256": sha256_file(demo_path)})
    export.save(model, folder.path, source=source, fit_rms=rms)
    log.info("%s: %d steady strides, period %.4f s; fit RMS per axis [mm]: %s", args.robot,
             len(stride["strides"]), cycle, ", ".join(f"{k} {1e3 * v:.3f}" for k, v in rms.items()))
    log.info("  nominal: %s", ", ".join(f"{k} {v:.4g}" for k, v in model.nominal.items()))
    log.info("  wrote %s, %s", folder.dmp.path, folder.dmp_npz.path)
    return 0


def cli(argv=None) -> int:
    p = parser("dmp", __doc__)
    robot_options(p, robots=False)
    return run(main, p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(cli())
