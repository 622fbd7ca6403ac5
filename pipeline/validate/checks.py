"""The pass/fail checks of a robot walk, in one place: the replay's balance and the PyBullet walk.

- ``replay <gait>``: the multibody ZMP of the kinematic replay inside the support polygon on every sample
  (``zmp_outside_frames == 0``; DESIGN §8, thesis ch. 6.2's ZMP criterion);
- ``dynamics <gait>``: the open-loop PyBullet walk does not fall and covers at least
  :data:`MIN_DISTANCE_RATIO` of the planned distance.

A check that fails is a failure: the stages that measure them exit 1 after writing their reports, and
``python -m stages.check`` prints one line per check and exits 1 if any failed.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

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
        out.append(Check(f"replay {gait}", n == 0,
                         f"multibody ZMP min margin {1e3 * m:.1f} mm, {n} of {g.get('n_frames', '?')} frames outside "
                         f"the support polygon"))
    return out


def dynamics_check(doc: dict) -> Check:
    """The check of a dynamics.json document."""
    ratio = doc.get("distance_ratio")
    ratio = float(ratio) if ratio is not None else 0.0
    fell = bool(doc.get("fell", True))
    ok = not fell and ratio >= MIN_DISTANCE_RATIO
    what = f"fell at {doc.get('fall_time_s', float('nan')):.2f} s ({doc.get('fall_reason')})" if fell else "walked"
    return Check(f"dynamics {doc.get('gait', 'nominal')}", ok,
                 f"{what}, distance ratio {ratio:.3f} (≥ {MIN_DISTANCE_RATIO:g} needed), walking speed "
                 f"{float(doc.get('walking_speed_mps') or 0.0):.3f} m/s (mean {float(doc.get('mean_speed_mps') or 0.0):.3f} "
                 f"m/s with the standing start and stop)")


def folder_checks(folder: Path) -> list[Check]:
    """The checks of one robot's folder (processed/robots/<robot>/): its replay.json per gait and its
    dynamics.json; a missing artifact is a failed check (the stage that writes it did not run)."""
    out = []
    for name, fn in (("replay.json", replay_checks), ("dynamics.json", lambda d: [dynamics_check(d)])):
        path = Path(folder) / name
        if not path.exists():
            out.append(Check(name.split(".")[0], False, f"{path} missing (its stage did not run)"))
            continue
        out.extend(fn(read_json(path)))
    return out
