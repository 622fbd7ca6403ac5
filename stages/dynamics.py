"""Stage `dynamics`: the robot walks its joint trajectory in PyBullet under joint position control (DESIGN §8)
→ processed/robots/<robot>/dynamics.json.

    python -m stages.dynamics [--robot g1] [--no-box-soles] [--stabiliser]

A robot that falls is a result: the file says `fell: true` and when, and the stage exits 0.
"""
from __future__ import annotations

import logging
import sys

from pipeline.io.artifacts import write_json
from pipeline.validate.pybullet_check import run_check
from stages._cli import parser, run
from stages.replay import load_trajectory

log = logging.getLogger("stages.dynamics")
SCHEMA = "dynamics/1"


def _jsonable(d):
    import numpy as np

    if isinstance(d, dict):
        return {k: _jsonable(v) for k, v in d.items() if not isinstance(v, np.ndarray) or v.size <= 16}
    if isinstance(d, (list, tuple)):
        return [_jsonable(v) for v in d]
    return d


def main(args) -> int:
    robot, folder, joints, plan_path, t, q, plan = load_trajectory(args)
    res = run_check(robot, t, q, support=plan["support"], cop_ref=plan["cop"], box_soles=not args.no_box_soles,
                    stabiliser=args.stabiliser)
    write_json(folder / "dynamics.json", {"schema": SCHEMA, "robot": robot.name, **_jsonable(res),
                                          "inputs": {"joints": str(joints), "plan": str(plan_path)}})
    log.info("%s: %s; distance %.3f of %.3f m planned, CoP RMS %s, max slip %s, real-time factor %.2f", robot.name,
             f"fell at {res['fall_time_s']:.2f} s ({res['fall_reason']})" if res["fell"] else "did not fall",
             res["distance_m"], res["plan_distance_m"], res.get("cop_rms_m"), res.get("slip_max_m"),
             res.get("realtime_factor") or 0.0)
    return 0


def cli(argv=None) -> int:
    p = parser("dynamics", __doc__)
    p.add_argument("--robot", default="g1")
    p.add_argument("--robots", default="robots")
    p.add_argument("--out", default="processed/robots")
    p.add_argument("--no-box-soles", action="store_true", help="keep the URDF's own foot collision")
    p.add_argument("--stabiliser", action="store_true", help="experimental trunk-attitude stabiliser (off: the "
                                                              "thesis' experiments run without postural feedback)")
    return run(main, p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(cli())
