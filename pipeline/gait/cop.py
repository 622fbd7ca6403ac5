"""Ground reactions and centre of pressure per foot contact (thesis ch. 5.4, Table 5-4; progression frame).

A contact counts when one plate carries the foot for its whole stance (the plate's vertical force exceeds the
threshold over at least 95 % of the stance) and the opposite foot is not on that plate meanwhile. The CoP is
recomputed from the plate's force and moment about its centre down to ``cop_threshold_n`` (default 5 N): the
20 N mask of the readers would trim the first and last instants of each contact, where the CoP is at the heel
and at the toes, and bias the dwell times.

Foot regions: the plantar outline is the segment from the heel marker (taken as the back of the heel) along
the heel→toe-marker direction, of the subject's foot length (manifest ``foot_length_m``, else 0.152 × stature,
Drillis & Contini), cut in three equal parts: rear, mid and fore.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from pipeline.gait.strides import Stride
from pipeline.io.landmarks import landmark

FOOT_LENGTH_FRACTION = 0.152
G = 9.81


def foot_length(trial) -> float:
    extra = trial.meta.get("subject_extra", {}) or {}
    return float(extra.get("foot_length_m") or FOOT_LENGTH_FRACTION * trial.subject_height_m)


@dataclass
class Contact:
    """One foot's stance on one plate: analog-rate signals in capture time."""

    side: str
    plate: int
    times: np.ndarray      # [N] s
    force: np.ndarray      # [N, 3] N
    cop: np.ndarray        # [N, 3] m (NaN below the threshold)
    foot_strike_s: float
    foot_off_s: float


def _plate_cop(plate, threshold: float) -> np.ndarray:
    with np.errstate(invalid="ignore", divide="ignore"):
        fz = plate.force[:, 2]
        cop = plate.centre + np.cross([0.0, 0.0, 1.0], plate.moment) / fz[:, None]
    if not np.isfinite(plate.centre).all():  # no geometry (CSV export): the file's own CoP
        cop = plate.cop.copy()
    cop[~(np.abs(plate.force[:, 2]) >= threshold)] = np.nan
    cop[:, 2] = plate.centre[2] if np.isfinite(plate.centre[2]) else cop[:, 2]
    return cop


def _over(plate, xy: np.ndarray, margin: float = 0.02) -> np.ndarray:
    c = plate.corners
    if not np.isfinite(c).all():
        return np.zeros(len(xy), bool)
    lo, hi = c[:, :2].min(0) - margin, c[:, :2].max(0) + margin
    return np.all((xy >= lo) & (xy <= hi), axis=1)


def contacts(trial, strides: list[Stride], *, threshold_n: float = 20.0, cop_threshold_n: float = 5.0) -> list[Contact]:
    """The stances of ``strides`` that one plate saw whole, one :class:`Contact` each (sorted by time)."""
    if not trial.plates:
        return []
    at = trial.analog_times
    out = []
    seen = set()
    for s in strides:
        key = (s.side, round(s.start_s, 4))
        if key in seen:
            continue
        seen.add(key)
        m = (at >= s.start_s) & (at <= s.off_s)
        if m.sum() < 10:
            continue
        other = "right" if s.side == "left" else "left"
        o_heel = _marker(trial, other)
        for k, p in enumerate(trial.plates):
            loaded = np.abs(p.force[m, 2]) >= threshold_n
            if loaded.mean() < 0.95:
                continue
            # the opposite foot must not stand on this plate during the stance
            mt = (trial.times >= s.start_s) & (trial.times <= s.off_s)
            if o_heel is not None and _over(p, o_heel[mt, :2], margin=0.0).any() and np.isfinite(p.corners).all():
                o_low = o_heel[mt, 2] < np.nanpercentile(o_heel[:, 2], 30)
                if (_over(p, o_heel[mt, :2], margin=0.0) & o_low).any():
                    continue
            out.append(Contact(s.side, k, at[m], p.force[m], _plate_cop(p, cop_threshold_n)[m], s.start_s, s.off_s))
            break
    return sorted(out, key=lambda c: c.foot_strike_s)


def _marker(trial, side: str, name: str = "HEE") -> np.ndarray | None:
    """``[T, 3]`` of the foot landmark itself, None when the file lacks it: no stand-in (the footprint's heel→toe
    axis and the other foot's heel over a plate need the heel, :mod:`pipeline.gait.feet`)."""
    try:
        return landmark(trial, ("L" if side == "left" else "R") + name)
    except Exception:
        return None


def region_times(trial, contact: Contact) -> dict[str, float] | None:
    """Percent of the contact the CoP spends in the rear, mid and fore thirds of the foot (Table 5-4)."""
    fp = footprint(trial, contact)
    if fp is None:
        return None
    h, axis, _ = fp
    cop = contact.cop[:, :2]
    ok = np.isfinite(cop).all(axis=1)
    if ok.sum() < 10:
        return None
    u = ((cop[ok] - h) @ axis) / foot_length(trial)
    return {"rear_pct": 100 * float(np.mean(u < 1 / 3)), "mid_pct": 100 * float(np.mean((u >= 1 / 3) & (u < 2 / 3))),
            "fore_pct": 100 * float(np.mean(u >= 2 / 3))}


def grf_curves(trial, contact: Contact, n: int = 101) -> dict[str, np.ndarray]:
    """Vertical, lateral and fore-aft GRF over the stance normalised to body weight, on ``n`` points."""
    bw = trial.subject_mass_kg * G
    grid = np.linspace(contact.foot_strike_s, contact.foot_off_s, n)
    f = np.column_stack([np.interp(grid, contact.times, contact.force[:, k]) for k in range(3)]) / bw
    return {"grf_vertical_bw": f[:, 2], "grf_lateral_bw": f[:, 1], "grf_foreaft_bw": f[:, 0]}


def footprint(trial, contact: Contact) -> tuple[np.ndarray, np.ndarray, float] | None:
    """Heel point [2], unit heel→toe axis [2] and heel-to-toe-marker distance [m] of a flat stance foot."""
    heel, toe = _marker(trial, contact.side, "HEE"), _marker(trial, contact.side, "TOE")
    if heel is None or toe is None:
        return None
    mt = (trial.times >= contact.foot_strike_s) & (trial.times <= contact.foot_off_s)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        z = heel[mt, 2]
        flat = z <= np.nanpercentile(z, 33)
        h, t = np.nanmedian(heel[mt][flat], 0)[:2], np.nanmedian(toe[mt][flat], 0)[:2]
    d = float(np.linalg.norm(t - h))
    if not np.isfinite(d) or d < 1e-3:
        return None
    return h, (t - h) / d, d


def cop_in_foot_frame(trial, contact: Contact, n: int = 101) -> tuple[np.ndarray, float]:
    """CoP [n, 2] over the stance in foot coordinates (along the heel→toe axis from the heel marker, and to
    the left of it) [m], and the heel-to-toe-marker distance [m]."""
    fp = footprint(trial, contact)
    if fp is None:
        return np.full((n, 2), np.nan), float("nan")
    h, ax, d = fp
    left = np.array([-ax[1], ax[0]])
    grid = np.linspace(contact.foot_strike_s, contact.foot_off_s, n)
    ok = np.isfinite(contact.cop[:, 0])
    if ok.sum() < 2:
        return np.full((n, 2), np.nan), d
    xy = np.column_stack([np.interp(grid, contact.times[ok], contact.cop[ok, k], left=np.nan, right=np.nan)
                          for k in range(2)])
    return np.column_stack([(xy - h) @ ax, (xy - h) @ left]), d
