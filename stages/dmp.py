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
from pipeline.dmp.gait_dmp import fit_from_feet
from pipeline.errors import InputError
from pipeline.io.artifacts import read_json, read_npz, sha256_file
from stages._cli import about, parser, robot_options, run

log = logging.getLogger("stages.dmp")


def main(args) -> int:
    folder = Path(args.out) / args.robot
    feet_path, plan_path = folder / "feet.npz", folder / "plan.json"
    for p, stage in ((feet_path, "ik"), (plan_path, "scale")):
        if not p.exists():
            raise InputError(p, f"missing (run the {stage} stage first)")
    feet = read_npz(feet_path, "feet/1")
    plan = read_json(plan_path, "plan/1")
    for k in ("t", "left", "right", "cop", "support"):
        if k not in feet:
            raise InputError(feet_path, f"array {k!r} missing")
    try:
        cycle = float(plan["cycle_time_s"])
        strikes = np.array([f["strike_s"] for f in plan.get("footholds", []) if f.get("side") == "left"], float)
    except (KeyError, TypeError, ValueError) as e:
        raise InputError(plan_path, f"no usable cycle_time_s / footholds ({e})") from None
    if not cycle > 0:
        raise InputError(plan_path, f"cycle_time_s must be positive, is {cycle}")
    # feet.npz is on the IK's clock, which stretches the plan's uniformly where a joint would exceed its
    # velocity limit (ik.json time_scale, t = t0 + s (t_plan - t0)): the cycle and the strikes stretch with it
    ik_path = folder / "ik.json"
    scale = float(read_json(ik_path, "ik/1").get("time_scale", 1.0)) if ik_path.exists() else 1.0
    t0 = float(np.asarray(feet["t"])[0])
    cycle *= scale
    strikes = t0 + scale * (strikes - t0)
    with about(feet_path):
        model, stride = fit_from_feet(feet, cycle, left_strikes=strikes if strikes.size else None)
    rms = model.fit_rms()
    source = {"robot": args.robot, "feet_npz": str(feet_path), "feet_npz_sha256": sha256_file(feet_path),
              "plan_json_sha256": sha256_file(plan_path), "cycle_time_s": cycle,
              "strides_used_start_s": stride["strides"].tolist(), "stride_spread_m": stride["spread"],
              "samples_per_cycle": int(stride["t"].size),
              "other_strike_phase_rad": stride["other_strike_phase"]}
    demo_path = Path((plan.get("inputs") or {}).get("demo", ""))
    if demo_path.suffix and demo_path.with_suffix(".json").exists():
        demo = read_json(demo_path.with_suffix(".json"), "demo/1")
        # where the demonstration came from: the human trials and their condition
        source.update({"trials": demo.get("trials", []), "condition": demo.get("condition"),
                       "demo_sha256": sha256_file(demo_path)})
    export.save(model, folder, source=source, fit_rms=rms)
    log.info("%s: %d steady strides, period %.4f s; fit RMS per axis [mm]: %s", args.robot,
             len(stride["strides"]), cycle, ", ".join(f"{k} {1e3 * v:.3f}" for k, v in rms.items()))
    log.info("  nominal: %s", ", ".join(f"{k} {v:.4g}" for k, v in model.nominal.items()))
    log.info("  wrote %s, %s", folder / "dmp.json", folder / "dmp.npz")
    return 0


def cli(argv=None) -> int:
    p = parser("dmp", __doc__)
    robot_options(p, robots=False)
    return run(main, p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(cli())
