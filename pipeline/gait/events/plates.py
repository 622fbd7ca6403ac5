"""Gait events from force plates: each plate's contacts (vertical force over a threshold, with hysteresis),
each given to the foot that stood on the plate or ignored (no foot; both feet), and the strikes and offs the
plate saw (source ``"plates"``).

Units: force [N], capture time [s], positions [m] in the progression frame (x forward, y left, z up).
"""
from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from pipeline.errors import InputError
from pipeline.gait.events.base import (DEFAULT_THRESHOLD_N, Detected, Detection, _crossing, _detection,
                                       _require_progression, _round, frame_of)
from pipeline.gait.events.markers import _rest_score, belt_speed, foot_markers, walking_speed
from pipeline.runs import runs as _runs
from pipeline.trial import SIDES, Trial

log = logging.getLogger(__name__)


@dataclass
class PlateContact:
    """One loading of one plate.

    ``on_s``/``off_s`` are capture times [s] of the threshold crossings (None when the contact was already
    under way when the recording started, or still under way when it ended). ``side`` is the foot it was given
    to (None when ignored) and ``status`` one of ``"ok"``, ``"no_foot"`` (no foot stood on the plate: a load
    from something else, a plate nobody touched) or ``"both_feet"`` (both feet stood on it during the one
    contact, so neither strike nor off can be told apart). ``strike_seen``/``off_seen``: whether the crossing
    is the foot's event, i.e. the foot landed on the plate (heel over it, foot in the air just before) and left
    from it (toe over it, foot in the air just after); a foot landing beside the plate loads it only when its
    centre of pressure rolls on. ``how`` says how the foot was chosen.
    """

    plate: int
    name: str
    on_s: float | None
    off_s: float | None
    side: str | None
    status: str
    how: str
    strike_seen: bool = True
    off_seen: bool = True

    def as_dict(self) -> dict:
        return {"plate": self.plate + 1, "name": self.name, "on_s": _round(self.on_s), "off_s": _round(self.off_s),
                "side": self.side, "status": self.status, "strike_seen": self.strike_seen,
                "off_seen": self.off_seen, "how": self.how}



def _baseline(fz: np.ndarray, threshold: float) -> float:
    """A positive unloaded reading of a plate [N] (0 when there is none): the median of the samples below
    ``threshold`` when at least a tenth of the recording is there, they agree (interquartile range below
    ``threshold`` / 2) and their median is above 1 N. A plate that reads a few tens of newtons when empty would
    otherwise look loaded all the time; a negative reading (Fukuchi's treadmill: −27 N) cannot fake a contact
    and is left alone, since labs time events on the reading as it is."""
    low = fz[fz < threshold]
    if len(low) < max(0.1 * len(fz), 10):
        return 0.0
    b = float(np.median(low))
    spread = float(np.subtract(*np.percentile(low, [75, 25])))
    return b if b > 1.0 and spread < threshold / 2 else 0.0


def contact_intervals(load: np.ndarray, rate: float, threshold: float = DEFAULT_THRESHOLD_N,
                      hysteresis: float = 5.0, min_contact_s: float = 0.05) -> list[tuple[float | None, float | None]]:
    """Contacts of a load signal ``load`` [N] sampled at ``rate`` [Hz], as fractional sample indices.

    A contact is a run of samples at or above ``threshold``. Runs separated by dips that stay above
    ``threshold - hysteresis`` are one contact; a run that never reaches ``threshold + hysteresis`` or lasts
    less than ``min_contact_s`` [s] is noise. The start and end are the linearly interpolated crossings of
    ``threshold``; None when the run touches the start or the end of the signal (the contact began before, or
    ends after, the recording).
    """
    x = np.nan_to_num(np.asarray(load, float))
    starts, ends = _runs(x >= threshold)
    merged: list[list[int]] = []
    for a, b in zip(starts, ends):
        if merged and (x[merged[-1][1]:a] >= threshold - hysteresis).all():
            merged[-1][1] = b
        else:
            merged.append([int(a), int(b)])
    out = []
    n = len(x)
    for a, b in merged:
        if b - a < min_contact_s * rate or x[a:b].max() < threshold + hysteresis:
            continue
        on = None if a == 0 else _crossing(x, a, threshold)
        off = None if b == n else _crossing(x, b, threshold)
        out.append((on, off))
    return out


def _inside(points: np.ndarray, corners: np.ndarray, margin: float) -> np.ndarray:
    """Per point [N, 2]: inside the convex polygon ``corners`` [4, 2] grown by ``margin`` [m] (shrunk if < 0)?"""
    centre = corners.mean(axis=0)
    c, p = corners - centre, points - centre
    edges = np.roll(c, -1, axis=0) - c
    normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    offsets = np.einsum("ij,ij->i", normals, c)
    normals, offsets = normals * np.sign(offsets)[:, None], np.abs(offsets)  # outward normals
    with np.errstate(invalid="ignore"):
        return np.all(p @ normals.T - offsets[None, :] <= margin, axis=1)


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Per row: distance [m] from point ``p`` to the segment ``a``-``b`` (all [N, 2])."""
    d = b - a
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.clip(np.sum((p - a) * d, axis=1) / np.sum(d * d, axis=1), 0.0, 1.0)
    return np.linalg.norm(p - (a + s[:, None] * d), axis=1)


@dataclass
class _PlateSettings:
    margin_m: float = 0.02        # a marker this far outside the plate edge still counts as over it
    strike_margin_m: float = 0.04  # a strike counts if the heel marker is at most this far outside the plate
    off_margin_m: float = -0.01    # an off counts if the toe marker is at least 1 cm inside the plate
    still_m_s: float = 0.5        # a foot marker slower than this (relative to the ground) is standing
    own_fraction: float = 0.3     # share of the contact a foot must stand on the plate to own it
    other_fraction: float = 0.1   # share of the contact the other foot may carry load on it
    cop_distance_m: float = 0.25  # farthest CoP-to-foot distance at which the CoP can be that foot's
    airborne_s: float = 0.06      # the foot must be in the air this long before a strike / after an off ...
    airborne_fraction: float = 0.25  # ... i.e. heel and toe faster than this fraction of the walking speed


@dataclass
class _FootTrack:
    """A foot at marker frames: heel and toe [T, 2] in the horizontal plane and their horizontal speeds [T]
    [m/s] relative to the ground."""

    heel: np.ndarray
    toe: np.ndarray
    heel_speed: np.ndarray
    toe_speed: np.ndarray

    def still(self, limit: float) -> tuple[np.ndarray, np.ndarray]:
        with np.errstate(invalid="ignore"):
            return self.heel_speed < limit, self.toe_speed < limit


def _track(trial: Trial, side: str, belt: float) -> _FootTrack:
    foot = foot_markers(trial, side)
    speeds = [_rest_score(p, trial.point_rate, belt, 1.0, np.inf) for p in (foot.heel, foot.toe)]
    return _FootTrack(foot.heel[:, :2], foot.toe[:, :2], *speeds)


def _cop_at_frames(trial: Trial, plate, frames: np.ndarray) -> np.ndarray:
    ratio = trial.analog_rate / trial.point_rate
    return plate.cop[np.clip(np.round(frames * ratio).astype(int), 0, len(plate.cop) - 1), :2]


def _assign(trial: Trial, plate, k: int, frames: np.ndarray, feet: dict[str, _FootTrack],
            settings: _PlateSettings) -> tuple[str | None, str, str]:
    """(side or None, status, how) for the contact of plate ``k`` spanning marker ``frames``.

    Per foot and frame: *on the plate* when its heel or toe stands still (slower than ``still_m_s``) over the
    plate (plates without corners: when it stands still and the CoP is nearer to it than to the other foot,
    within ``cop_distance_m``). The foot on the plate for ``own_fraction`` of the contact owns it; the
    contact is ``both_feet`` when the other foot was on the plate *and* nearer the CoP than the owner for
    ``other_fraction`` of it.
    """
    hint = trial.meta.get("plate_hints", {}).get(str(k + 1))
    if hint in SIDES:
        return hint, "ok", f"manifest plate hint {hint!r}"
    if hint == "none":
        return None, "no_foot", "manifest plate hint 'none'"
    if len(frames) == 0:
        return None, "no_foot", "contact between two marker frames"
    corners = np.asarray(plate.corners, float)
    geometry = corners.shape == (4, 3) and np.isfinite(corners).all()
    cop = _cop_at_frames(trial, plate, frames)
    dist = {s: _segment_distance(cop, f.heel[frames], f.toe[frames]) for s, f in feet.items()}
    on = {}
    for side, f in feet.items():
        other = dist["right" if side == "left" else "left"]
        with np.errstate(invalid="ignore"):
            nearer = (dist[side] <= other) & (dist[side] < settings.cop_distance_m)
        heel_still, toe_still = (x[frames] for x in f.still(settings.still_m_s))
        if geometry:
            over_heel = _inside(f.heel[frames], corners[:, :2], settings.margin_m)
            over_toe = _inside(f.toe[frames], corners[:, :2], settings.margin_m)
            stands = (over_heel & heel_still) | (over_toe & toe_still)
            on[side] = (stands, stands & nearer)
        else:
            stands = heel_still | toe_still
            on[side] = (stands & nearer, stands & nearer)
    share = {s: float(v[0].mean()) for s, v in on.items()}
    side = max(SIDES, key=lambda s: share[s])
    other = "right" if side == "left" else "left"
    shared = float(on[other][1].mean())
    how = ("standing over the plate" if geometry else "standing nearest the CoP (plate without corners)")
    detail = f"{how}: left {share['left']:.0%}, right {share['right']:.0%} of the contact"
    if share[side] < settings.own_fraction:
        return None, "no_foot", detail
    if shared >= settings.other_fraction:
        return None, "both_feet", detail + f"; the {other} foot carried load for {shared:.0%} of it"
    return side, "ok", detail


def _over(trial: Trial, plate, marker: np.ndarray, time_s: float | None, margin: float) -> bool:
    """Was ``marker`` [T, 2] over the plate (edge grown by ``margin`` [m]) at ``time_s``? True for plates
    without corners, or when the time or the marker is unknown (nothing says otherwise)."""
    corners = np.asarray(plate.corners, float)
    if time_s is None or corners.shape != (4, 3) or not np.isfinite(corners).all():
        return True
    p = marker[frame_of(trial, time_s)]
    return bool(not np.isfinite(p).all() or _inside(p[None, :], corners[:, :2], margin)[0])


def _airborne(trial: Trial, foot: _FootTrack, time_s: float | None, limit: float) -> bool:
    """Were heel and toe both moving (faster than ``limit`` [m/s]) at ``time_s``? True outside the recording or
    where a marker is missing (nothing says otherwise)."""
    if time_s is None:
        return True
    i = int(np.floor((time_s - trial.start_time_s) * trial.point_rate + 0.5))
    if not 0 <= i < trial.n_frames:
        return True
    with np.errstate(invalid="ignore"):
        return not bool(foot.heel_speed[i] < limit or foot.toe_speed[i] < limit)


def plate_contacts(trial: Trial, threshold_n: float = DEFAULT_THRESHOLD_N, hysteresis_n: float = 5.0,
                   min_contact_s: float = 0.05, **assign) -> list[PlateContact]:
    """Every contact of every plate, given to the foot that stood on it (or marked as ignored).

    The load is the vertical force Fz [N] itself rather than |Fz|: by the Trial's contract Fz is the reaction on
    the subject, positive under load, and a negative reading (Fukuchi's treadmill plate reads −27 N when empty)
    must not count as a contact. A positive unloaded offset, if the plate has one, is removed first
    (:func:`_baseline`). Contacts follow
    :func:`contact_intervals` (``threshold_n``, ``hysteresis_n`` [N], ``min_contact_s`` [s]); the foot
    :func:`_assign` (horizontal plane, markers 2 cm beyond the edge still count; plates without corners, as in
    Nexus CSV exports, by the foot nearest the CoP); a manifest plate hint (``plates = {1 = "left"}``, plates
    numbered from 1) overrides it. A strike counts only if the heel marker was over the plate when it landed
    (4 cm outside the edge still is: the heel pad is ahead of the marker), an off only if the toe marker was 1 cm
    inside it when it left (the toes reach beyond the marker); and a strike only if the foot was in the air 60 ms
    before (heel and toe faster than a quarter of the walking speed), an off only if it is in the air 60 ms
    after: a foot that landed beside the plate and rolled onto it loads the plate well after its strike.
    """
    _require_progression(trial)
    settings = _PlateSettings(**assign)
    if not trial.plates:
        return []
    belt = belt_speed(trial)
    feet = {side: _track(trial, side, belt) for side in SIDES}
    speed = walking_speed(trial, belt)
    limit = settings.airborne_fraction * speed if np.isfinite(speed) and speed > 0 else 0.0
    ratio = trial.analog_rate / trial.point_rate
    out = []
    for k, plate in enumerate(trial.plates):
        fz = np.nan_to_num(np.asarray(plate.force, float)[:, 2])
        b = _baseline(fz, threshold_n)
        if b != 0.0:
            log.debug("%s: plate %d reads %+.1f N unloaded; threshold applied to Fz - %.1f N",
                      trial.source or "trial", k + 1, b, b)
        for on, off in contact_intervals(fz - b, trial.analog_rate, threshold_n, hysteresis_n, min_contact_s):
            first = 0 if on is None else int(np.ceil(on / ratio))
            last = trial.n_frames if off is None else int(np.floor(off / ratio)) + 1
            frames = np.arange(max(first, 0), min(last, trial.n_frames))
            side, status, how = _assign(trial, plate, k, frames, feet, settings)
            on_s = None if on is None else float(trial.start_time_s + on / trial.analog_rate)
            off_s = None if off is None else float(trial.start_time_s + off / trial.analog_rate)
            contact = PlateContact(k, plate.name or f"plate {k + 1}", on_s, off_s, side, status, how)
            if side is not None and status == "ok" and "hint" not in how:
                f, dt = feet[side], settings.airborne_s
                contact.strike_seen = (_over(trial, plate, f.heel, on_s, settings.strike_margin_m)
                                       and _airborne(trial, f, None if on_s is None else on_s - dt, limit))
                contact.off_seen = (_over(trial, plate, f.toe, off_s, settings.off_margin_m)
                                    and _airborne(trial, f, None if off_s is None else off_s + dt, limit))
            out.append(contact)
    return out


def detect_plates(trial: Trial, threshold_n: float = DEFAULT_THRESHOLD_N, **settings) -> list[Detection]:
    """Foot strike and foot off from force plates (:func:`plate_contacts`); source ``"plates"``.

    ``time_s`` is the crossing of ``threshold_n`` [N], interpolated between analog samples. A contact already
    under way at the start of the recording gives no strike, one still under way at the end no off; ignored
    contacts (no foot, both feet) give nothing, nor does the edge of a contact the foot made half off the plate.

    Raises
    ------
    InputError
        The trial has no force plates.
    """
    if not trial.plates:
        raise InputError(trial.source or None, "the trial has no force plates (use --method kinematic)")
    return _plate_events(trial, plate_contacts(trial, threshold_n, **settings))


def _plate_events(trial: Trial, contacts: list[PlateContact]) -> list[Detection]:
    out = []
    for c in contacts:
        if c.status != "ok":
            continue
        if c.on_s is not None and c.strike_seen:
            out.append(_detection(trial, c.on_s, c.side, "foot_strike", "plates"))
        if c.off_s is not None and c.off_seen:
            out.append(_detection(trial, c.off_s, c.side, "foot_off", "plates"))
    return sorted(out)



def run_plates(trial: Trial, *, threshold_n: float = DEFAULT_THRESHOLD_N, **settings) -> Detected:
    """:func:`detect_plates`, with every contact judged (``contacts``) and the threshold used (``settings``)."""
    if not trial.plates:
        raise InputError(trial.source or None, "the trial has no force plates (use --method kinematic)")
    contacts = plate_contacts(trial, threshold_n, **settings)
    return Detected(_plate_events(trial, contacts), {"threshold_n": threshold_n}, contacts=contacts)
