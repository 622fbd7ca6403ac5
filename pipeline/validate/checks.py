"""The pass/fail checks of a robot walk, in one place: the replay's balance and the PyBullet walk.

- ``replay <gait>``: the multibody ZMP of the kinematic replay inside the support polygon on every sample
  (``zmp_outside_frames == 0``; DESIGN §8, thesis ch. 6.2's ZMP criterion), and the walk going where its feet
  point with the left foot on the left (``forward_progress_m > 0``, ``feet_crossed_frames == 0``:
  :func:`pipeline.validate.replay.gait_orientation`; a replay.json without them fails: it predates the check);
- ``dynamics <gait>``: the open-loop PyBullet walk does not fall and covers at least
  :data:`MIN_DISTANCE_RATIO` of the planned distance.

A check that fails is a failure: the stages that measure them exit 1 after writing their reports, and
``python -m stages.check`` prints one line per check and exits 1 if any failed.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from pipeline.io.layout import RobotFolder
from pipeline.io.artifacts import read_json

MIN_DISTANCE_RATIO = 0.95


@dataclass(frozen=True)
class Check:
    """One check: its name, whether it passed, and the figure it was judged on (one line of text)."""

    name: str
    ok: bool
    figure: str

    def line(self, robot: str = "") -> str:
        who = f"{robot} " if robot else ""
        return f"{'PASS' if self.ok else 'FAIL'}  {who}{self.name}: {self.figure}"


def replay_checks(doc: dict) -> list[Check]:
    """One check per gait of a replay.json document."""
    out = []
    for gait, g in sorted((doc.get("gaits") or {}).items()):
        n = int(g.get("zmp_outside_frames", -1))
        m = float(g.get("zmp_margin_min_m", float("nan")))
        figure = (f"multibody ZMP min margin {1e3 * m:.1f} mm, {n} of {g.get('n_frames', '?')} frames outside "
                  f"the support polygon")
        progress, crossed = g.get("forward_progress_m"), g.get("feet_crossed_frames")
        if progress is None or crossed is None:
            oriented, figure = False, figure + "; the walk's direction and feet not measured (rebuild the replay)"
        else:
            oriented = float(progress) > 0 and int(crossed) == 0
            if not oriented:
                figure += (f"; the walk goes {float(progress):+.2f} m along its feet's heading, the feet crossed "
                           f"on {int(crossed)} frames (a root frame read with the wrong axes?)")
        out.append(Check(f"replay {gait}", n == 0 and oriented, figure))
    return out


def dynamics_check(doc: dict) -> Check:
    """The check of a dynamics.json document."""
    ratio = doc.get("distance_ratio")
    ratio = float(ratio) if ratio is not None else 0.0
    fell = bool(doc.get("fell", True))
    ok = not fell and ratio >= MIN_DISTANCE_RATIO
    t_fall = doc.get("fall_time_s")
    when = f"at {float(t_fall):.2f} s" if t_fall is not None else "(time not recorded)"
    what = f"fell {when} ({doc.get('fall_reason') or 'reason not recorded'})" if fell else "walked"
    return Check(f"dynamics {doc.get('gait', 'nominal')}", ok,
                 f"{what}, distance ratio {ratio:.3f} (≥ {MIN_DISTANCE_RATIO:g} needed), walking speed "
                 f"{float(doc.get('walking_speed_mps') or 0.0):.3f} m/s (mean {float(doc.get('mean_speed_mps') or 0.0):.3f} "
                 f"m/s with the standing start and stop)")


def folder_checks(folder: Path) -> list[Check]:
    """The checks of one robot's folder (processed/robots/<robot>/): its replay.json per gait and its
    dynamics.json; a missing artifact is a failed check (the stage that writes it did not run)."""
    rf = RobotFolder(Path(folder))
    out = []
    for art, fn in ((rf.replay, replay_checks), (rf.dynamics, lambda d: [dynamics_check(d)])):
        if not art.exists():
            out.append(Check(art.made_by, False, f"{art.path} missing (its stage did not run)"))
            continue
        out.extend(fn(read_json(art.path)))
    return out


def walk_figures(plan: dict, replay: dict | None, dynamics: dict | None) -> dict:
    """The figures a robot walk is judged on, from its plan.json, replay.json and dynamics.json documents (None
    where not built): the fit's kept fractions of the scaled stride, clearance, cadence and step width, the
    replay's least multibody ZMP margin per gait [m], PyBullet's fall and distance ratio, the walking speed
    [m/s], and the scaled demonstration's speed [m/s] (its stride × cadence by the scaling rule, before the
    fit)."""
    fit = plan.get("fit") or {}
    scaled = {a["parameter"]: a["scaled"] for a in fit.get("adaptations", [])}
    out = {"fractions": fit.get("fractions"), "stride_m": plan.get("stride_length_m"),
           "cycle_time_s": plan.get("cycle_time_s"), "step_width_m": plan.get("step_width_m"),
           "scaled_speed_mps": scaled["stride"] * scaled["cadence"] / 120.0 if "stride" in scaled else None}
    if replay is not None:
        gaits = replay.get("gaits") or {}
        out["zmp_margin_min_m"] = {g: v.get("zmp_margin_min_m") for g, v in sorted(gaits.items())}
    if dynamics is not None:
        d = dynamics
        out.update(fell=d.get("fell"), fall_time_s=d.get("fall_time_s"), distance_ratio=d.get("distance_ratio"),
                   walking_speed_mps=d.get("walking_speed_mps"))
    return out


def walking_speed(task: dict, distance_ratio: float | None) -> float | None:
    """The steady walking speed [m/s] of a PyBullet run: the gait's own, step length [m] × cadence
    [steps/min] / 60, times the share of the planned distance walked (``mean_speed_mps`` of the run also counts
    the standing start and stop); None without a task or a distance."""
    if not (task.get("step_length") and task.get("cadence")) or distance_ratio is None:
        return None
    return float(task["step_length"]) * float(task["cadence"]) / 60.0 * float(distance_ratio)
