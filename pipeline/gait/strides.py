"""Gait cycles (strides) and their time normalisation (thesis ch. 5.2.2-5.3).

A stride of one foot runs from its foot strike to its next foot strike. Inside it a complete cycle has, in
order, the opposite foot off, the opposite foot strike and the own foot off (ch. 5.1, Fig. 5.1). Strides that
miss one of these events, last much longer than the others (a missed strike), run past the recorded frames or
cross a gap that preprocessing could not fill are dropped, each with its reason.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pipeline.io.landmarks import resolve
from pipeline.runs import run_list

N_POINTS = 101  # samples of a time-normalised stride (0, 1, …, 100 %)
OTHER = {"left": "right", "right": "left"}


@dataclass(frozen=True)
class Stride:
    """One gait cycle; times are capture times [s]."""

    side: str
    start_s: float          # own foot strike
    end_s: float            # next own foot strike
    opposite_off_s: float
    opposite_strike_s: float
    off_s: float            # own foot off

    @property
    def duration_s(self) -> float:
        return self.end_s - self.start_s

    def fraction(self, t: float) -> float:
        """Where capture time ``t`` falls in the cycle, 0 at the start and 1 at the end."""
        return (t - self.start_s) / self.duration_s


@dataclass
class StrideSet:
    kept: list[Stride] = field(default_factory=list)
    dropped: list[dict] = field(default_factory=list)  # {"side", "start_s", "reason"}

    def reasons(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for d in self.dropped:
            out[d["reason"]] = out.get(d["reason"], 0) + 1
        return dict(sorted(out.items()))


def _times(events, side: str, kind: str) -> np.ndarray:
    return np.array(sorted(float(e["time_s"]) for e in events if e["side"] == side and e["kind"] == kind))


def _between(t: np.ndarray, a: float, b: float) -> np.ndarray:
    return t[(t > a) & (t < b)]


FEET = ("LHEE", "RHEE", "LTOE", "RTOE")
POSTERIOR = "SACR or LPSI/RPSI"


def landmark_gaps(trial) -> list[tuple[float, float, str]]:
    """The unfilled gaps ``(start_s, end_s, landmark)`` [s, capture time] of what the stride analysis needs:
    each foot marker, each ASIS, and a posterior pelvis point (the mid-PSIS or the sacrum: either is enough,
    as for the hip joint centres, :func:`pipeline.kinematics.joint_centres.pelvis_frame`). Landmarks the
    file does not have at all are not gaps (their absence is reported where they are needed)."""
    idx = resolve(trial.marker_names, trial.meta.get("landmarks", {}),
                  np.isfinite(trial.markers).any(axis=(0, 2)) if trial.markers.size else None)
    seen = {k: np.isfinite(trial.markers[:, i]).all(axis=1) for k, i in idx.items()}
    need = {k: seen[k] for k in ("LASI", "RASI", *FEET) if k in seen}
    if {"SACR", "LPSI", "RPSI"} & set(seen):
        no = np.zeros(trial.n_frames, bool)
        need[POSTERIOR] = seen.get("SACR", no) | (seen.get("LPSI", no) & seen.get("RPSI", no))
    t, dt = trial.times, 1.0 / trial.point_rate
    return sorted((float(t[a]), float(t[b - 1] + dt), name) for name, ok in need.items() for a, b in run_list(~ok))


def find_strides(events: list[dict], *, t_first: float, t_last: float,
                 gaps: list[tuple[float, float] | tuple[float, float, str]] = (),
                 max_duration_ratio: float = 1.5) -> StrideSet:
    """Strides of both feet from ``events`` (dicts with side, kind, time_s).

    ``t_first``/``t_last`` bound the recorded (kept) frames [s]; ``gaps`` are unfilled marker gaps
    ``(start_s, end_s[, landmark])`` of the landmarks the analysis needs (:func:`landmark_gaps`); a stride
    that crosses one is dropped, the reason naming the landmark.
    """
    out = StrideSet()
    candidates = []
    for side in ("left", "right"):
        strikes = _times(events, side, "foot_strike")
        offs = _times(events, side, "foot_off")
        o_strikes, o_offs = _times(events, OTHER[side], "foot_strike"), _times(events, OTHER[side], "foot_off")
        for a, b in zip(strikes[:-1], strikes[1:]):
            own_off, opp_off, opp_strike = _between(offs, a, b), _between(o_offs, a, b), _between(o_strikes, a, b)
            if len(own_off) != 1 or len(opp_off) != 1 or len(opp_strike) != 1:
                out.dropped.append({"side": side, "start_s": float(a), "reason": "incomplete cycle (missing or extra events)"})
                continue
            if not opp_off[0] < opp_strike[0] < own_off[0]:
                out.dropped.append({"side": side, "start_s": float(a), "reason": "events out of order"})
                continue
            candidates.append(Stride(side, float(a), float(b), float(opp_off[0]), float(opp_strike[0]), float(own_off[0])))
    if candidates:
        median = float(np.median([s.duration_s for s in candidates]))
    for s in candidates:
        if s.start_s < t_first or s.end_s > t_last:
            out.dropped.append({"side": s.side, "start_s": s.start_s, "reason": "outside the recorded frames"})
        elif s.duration_s > max_duration_ratio * median:
            out.dropped.append({"side": s.side, "start_s": s.start_s, "reason": "too long (a strike was missed?)"})
        elif crossed := sorted({g[2] if len(g) > 2 else "" for g in gaps if g[0] < s.end_s and g[1] > s.start_s}):
            what = ", ".join(c for c in crossed if c)
            out.dropped.append({"side": s.side, "start_s": s.start_s,
                                "reason": f"crosses a gap in {what}" if what else "crosses a marker gap"})
        else:
            out.kept.append(s)
    out.kept.sort(key=lambda s: (s.start_s, s.side))
    out.dropped.sort(key=lambda d: (d["start_s"], d["side"]))
    return out


def normalise(times: np.ndarray, values: np.ndarray, stride: Stride, n: int = N_POINTS) -> np.ndarray:
    """Resample ``values`` [T, ...] sampled at capture ``times`` [T] onto ``n`` points from strike to strike."""
    grid = np.linspace(stride.start_s, stride.end_s, n)
    v = np.asarray(values, float).reshape(len(times), -1)
    out = np.column_stack([np.interp(grid, times, v[:, k], left=np.nan, right=np.nan) for k in range(v.shape[1])])
    return out.reshape((n,) + np.asarray(values).shape[1:])


def summary(curves: np.ndarray) -> dict[str, np.ndarray]:
    """Mean, SD and full range over strides of ``curves`` [S, 101, ...]."""
    c = np.asarray(curves, float)
    return {"mean": np.nanmean(c, 0), "sd": np.nanstd(c, 0, ddof=1) if len(c) > 1 else np.zeros(c.shape[1:]),
            "min": np.nanmin(c, 0), "max": np.nanmax(c, 0), "n": np.array(len(c))}
