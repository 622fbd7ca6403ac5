"""Gait events: foot strike and foot off of each foot, from force plates or from markers alone.

Every detector is a function ``(trial, **settings) -> list[Detection]`` registered by name in
:data:`DETECTORS`; :func:`detect` runs one by name. They expect a preprocessed trial (``trial.frame ==
"progression"``: x forward, y left, z up, filtered markers, see :mod:`pipeline.gait.preprocess`).

Time and frame
    ``Detection.time_s`` is *capture time* [s], the base of C3D ``EVENT:TIMES`` and of ``trial.events``
    (marker sample ``i`` is at ``trial.start_time_s + i / trial.point_rate``). Kinematic events are
    interpolated between marker samples and plate events between analog samples, so ``time_s`` is not
    rounded to a frame. ``Detection.frame`` is the 0-based index, into the trial's marker arrays, of the
    marker sample nearest to ``time_s`` (``round((time_s - start_time_s) * point_rate)``, clipped to the
    trial).

Detectors
    ``plates``
        The vertical plate force crossing a threshold (default 20 N) with hysteresis and a minimum contact
        time; each contact is given to the foot standing on the plate, or ignored (no foot; both feet) and
        reported (:func:`plate_contacts`).
    ``zeni``
        The coordinate method of Zeni et al. (2008): foot strike at the maxima of heel minus pelvis along the
        progression axis, foot off at the minima of toe minus pelvis.
    ``velocity``
        A foot-velocity method after Ghoussayni et al. (2004) and O'Connor et al. (2007): a foot is on the
        ground while its heel or its toe (or, ``points="sole"``, the slowest point of its sole) is slower than
        a threshold that scales with the walking speed; speeds are taken relative to the ground, on a treadmill
        the belt, whose speed is estimated. Foot strike is when the first of heel and toe comes to rest, foot
        off when the last one leaves, so a flat-foot (robot-like) landing, where heel and toe land together,
        is handled as well as a heel-toe one.
    ``kinematic``
        The marker-only choice for the gait seen in the trial: :func:`gait_profile` measures how the foot
        leaves the ground (peeling off about the toes, as human heel-toe gait does, or lifted as a whole, as
        in robot-like flat-foot gait and the synthetic lab's rigid foot) and :data:`KINEMATIC_SETTINGS` holds
        the velocity settings for each; Zeni is the fall-back when the walking speed cannot be told.
    ``auto``
        Plate events where a plate saw the contact, ``kinematic`` events elsewhere, each tagged with its
        ``source``.

Accuracy against labelled events is :func:`accuracy` (the matching rule of gaitkit, also that of the project's
external scorer); :func:`events_document` builds the ``events/1`` artifact (``processed/events/<trial>.json``):
``schema, trial, method, source, point_rate_hz, start_time_s, n_frames, frame_definition, settings,
landmark_fallbacks, kinematic (profile, detector, settings), plates (every contact, with its status), events,
labelled, accuracy`` (None without labelled events).

References
    Zeni JA, Richards JG, Higginson JS (2008). Two simple methods for determining gait events during
    treadmill and overground walking using kinematic data. Gait & Posture 27(4):710-714.
    O'Connor CM, Thorpe SK, O'Malley MJ, Vaughan CL (2007). Automatic detection of gait events using
    kinematic data. Gait & Posture 25(3):469-474.
    Ghoussayni S, Stevens C, Durham S, Ewins D (2004). Assessment and validation of a simple automated
    method for the detection of gait events and intervals. Gait & Posture 20(3):266-272.
"""
from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np
from scipy.signal import find_peaks

from pipeline.errors import InputError, MissingLandmarkError
from pipeline.gait.preprocess import body_centre
from pipeline.runs import runs as _runs
from pipeline.io.landmarks import resolve
from pipeline.trial import EVENT_KINDS, SIDES, Trial

log = logging.getLogger(__name__)

SCHEMA = "events/1"
DEFAULT_THRESHOLD_N = 20.0
TOLERANCES_S = (0.025, 0.05)  # gaitkit's F1 tolerances
SPAN_MARGIN_S = 0.3           # detections this far outside the labelled span do not count
_LETTER = {"left": "L", "right": "R"}


@dataclass(frozen=True, order=True)
class Detection:
    """One detected gait event.

    Attributes
    ----------
    time_s
        Capture time [s] (same base as C3D ``EVENT:TIMES``), interpolated between samples.
    side, kind
        ``"left"``/``"right"``; ``"foot_strike"``/``"foot_off"``.
    frame
        0-based index of the nearest marker sample in the trial arrays.
    source
        The detector that found it (``"plates"``, ``"zeni"``, ``"velocity"``).
    """

    time_s: float
    side: str
    kind: str
    frame: int
    source: str

    def as_dict(self) -> dict:
        return {"side": self.side, "kind": self.kind, "time_s": round(float(self.time_s), 6),
                "frame": int(self.frame), "source": self.source}


def frame_of(trial: Trial, time_s: float) -> int:
    """0-based index of the marker sample nearest to capture time ``time_s`` [s], clipped to the trial."""
    i = int(np.floor((time_s - trial.start_time_s) * trial.point_rate + 0.5))
    return int(min(max(i, 0), max(trial.n_frames - 1, 0)))


def _detection(trial: Trial, time_s: float, side: str, kind: str, source: str) -> Detection:
    return Detection(float(time_s), side, kind, frame_of(trial, time_s), source)


def _require_progression(trial: Trial) -> None:
    if trial.frame != "progression":
        raise InputError(trial.source or None, "the trial is not in the progression frame (x forward, z up); "
                                               "run it through stages.ingest first")


# -- signal helpers -------------------------------------------------------------------------------------------

def _nan_gradient(x: np.ndarray, rate: float) -> np.ndarray:
    """Time derivative along axis 0 [unit/s]; NaN next to any gap."""
    if len(x) < 2:
        return np.full_like(x, np.nan, dtype=float)
    return np.gradient(x, 1.0 / rate, axis=0)


def _crossing(y: np.ndarray, i: int, level: float) -> float:
    """Fractional index in [i-1, i] where ``y`` passes ``level`` between samples i-1 and i (linear)."""
    a, b = y[i - 1], y[i]
    if not (np.isfinite(a) and np.isfinite(b)) or a == b:
        return float(i)
    return float(i - 1 + np.clip((level - a) / (b - a), 0.0, 1.0))


def _parabolic(y: np.ndarray, i: int) -> float:
    """Sub-sample position of the extremum of ``y`` at sample ``i`` (parabola through i-1, i, i+1)."""
    if 0 < i < len(y) - 1:
        a, b, c = y[i - 1], y[i], y[i + 1]
        den = a - 2 * b + c
        if np.isfinite(den) and den != 0:
            return float(i + np.clip(0.5 * (a - c) / den, -0.5, 0.5))
    return float(i)


def _extrema(y: np.ndarray, rate: float, maxima: bool, rel_prominence: float = 0.3,
             min_distance_s: float = 0.25) -> list[float]:
    """Fractional sample indices of the prominent interior maxima (or minima) of ``y``.

    Each finite stretch of ``y`` is searched on its own; an extremum needs a prominence of ``rel_prominence``
    times the signal's 5-95 % range and ``min_distance_s`` [s] from the next; extrema at the ends of a stretch
    (where the true one may lie outside) are not reported.
    """
    s = y if maxima else -y
    finite = np.isfinite(s)
    if finite.sum() < 5:
        return []
    lo, hi = np.percentile(s[finite], [5, 95])
    out = []
    starts, ends = _runs(finite)
    for a, b in zip(starts, ends):
        seg = s[a:b]
        if len(seg) < 5:
            continue
        peaks, _ = find_peaks(seg, prominence=rel_prominence * (hi - lo), distance=max(1, int(min_distance_s * rate)))
        out += [a + _parabolic(seg, int(p)) for p in peaks if 0 < p < len(seg) - 1]
    return out


# -- landmarks ------------------------------------------------------------------------------------------------

@dataclass
class FootMarkers:
    """The markers of one foot the kinematic detectors use, ``[T, 3]`` [m], and the landmark each stands for."""

    side: str
    heel: np.ndarray
    toe: np.ndarray
    heel_from: str
    toe_from: str
    notes: list[str] = field(default_factory=list)


def _landmarks(trial: Trial) -> dict[str, int]:
    seen = np.isfinite(trial.markers).any(axis=(0, 2)) if trial.markers.size else np.zeros(0, bool)
    idx = resolve(trial.marker_names, trial.meta.get("landmarks", {}), seen)
    return {k: i for k, i in idx.items() if seen[i]}


def foot_markers(trial: Trial, side: str) -> FootMarkers:
    """Heel and toe trajectories of ``side``, with fall-backs.

    The heel is ``LHEE``/``RHEE`` (or an alias), else the ankle, else the toe; the toe is ``LTOE``/``RTOE``,
    else the ankle, else the heel. Each fall-back is listed in ``notes`` (:func:`landmark_notes` logs them).

    Raises
    ------
    MissingLandmarkError
        None of heel, ankle and toe has data on that side.
    """
    s = _LETTER[side]
    idx = _landmarks(trial)
    picks = {}
    notes = []
    for part, order in (("HEE", ("HEE", "ANK", "TOE")), ("TOE", ("TOE", "ANK", "HEE"))):
        found = next((s + o for o in order if s + o in idx), None)
        if found is None:
            others = " or ".join(s + o for o in order[1:])
            raise MissingLandmarkError(trial.source or None,
                                       f"landmark {s}{part} not found (nor {others}, or an alias): no {side} foot "
                                       f"marker to detect gait events from; name it in the manifest's landmarks "
                                       f"table")
        if found != s + part:
            notes.append(f"{side} foot: landmark {s}{part} missing, using {found} "
                         f"({trial.marker_names[idx[found]]}) instead")
        picks[part] = found
    return FootMarkers(side, trial.markers[:, idx[picks["HEE"]]], trial.markers[:, idx[picks["TOE"]]],
                       picks["HEE"], picks["TOE"], notes)


def landmark_notes(trial: Trial) -> list[str]:
    """The landmark fall-backs the kinematic detectors use on this trial, one line each, logged (info)."""
    notes = [n for side in SIDES for n in foot_markers(trial, side).notes]
    for n in notes:
        log.info("%s: %s", trial.source or "trial", n)
    return notes


# -- ground and walking speed ---------------------------------------------------------------------------------

def belt_speed(trial: Trial) -> float:
    """Speed [m/s] at which the ground moves backward (−x) under the subject: 0 overground.

    On a treadmill (``trial.meta["treadmill"]``) a foot on the belt moves backward at belt speed; the estimate
    is minus the median forward velocity of the heels over the frames where each heel is in the lowest 30 %
    of its heights (mid-stance), both feet pooled.
    """
    if not trial.meta.get("treadmill"):
        return 0.0
    vx = []
    for side in SIDES:
        heel = foot_markers(trial, side).heel
        v = _nan_gradient(heel[:, 0], trial.point_rate)
        z = heel[:, 2]
        ok = np.isfinite(z) & np.isfinite(v)
        if ok.sum() > 10:
            low = ok & (z <= np.percentile(z[ok], 30))
            vx.append(v[low])
    if not vx:
        return 0.0
    speed = float(-np.median(np.concatenate(vx)))
    return max(speed, 0.0)


def walking_speed(trial: Trial, belt: float | None = None) -> float:
    """Walking speed [m/s]: the belt speed on a treadmill, else the median forward speed of the body centre."""
    belt = belt_speed(trial) if belt is None else belt
    if trial.meta.get("treadmill"):
        return belt
    centre = body_centre(trial)[0][:, 0]
    v = _nan_gradient(centre, trial.point_rate)
    return float(np.nanmedian(v)) if np.isfinite(v).any() else float("nan")


# -- force plates ---------------------------------------------------------------------------------------------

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


def _round(x: float | None, nd: int = 6) -> float | None:
    return None if x is None else round(float(x), nd)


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


# -- kinematic detectors --------------------------------------------------------------------------------------

def detect_zeni(trial: Trial, rel_prominence: float = 0.3, min_distance_s: float = 0.25) -> list[Detection]:
    """The coordinate method of Zeni et al. (2008); source ``"zeni"``.

    Along the progression axis x [m]: foot strike at each maximum of heel x minus pelvis x (the heel is farthest
    ahead of the body), foot off at each minimum of toe x minus pelvis x (the toe is farthest behind). The
    pelvis is the centre of the pelvis landmarks (the body centre for cluster-only marker sets,
    :func:`~pipeline.gait.preprocess.body_centre`); extrema are refined to sub-frame times by a parabola and
    must stand out by ``rel_prominence`` of the signal's range, ``min_distance_s`` [s] apart. Works on a
    treadmill unchanged (the pelvis stays put, the feet move back and forth relative to it).
    """
    _require_progression(trial)
    pelvis = body_centre(trial)[0][:, 0]
    out = []
    for side in SIDES:
        foot = foot_markers(trial, side)
        for kind, marker, maxima in (("foot_strike", foot.heel, True), ("foot_off", foot.toe, False)):
            for i in _extrema(marker[:, 0] - pelvis, trial.point_rate, maxima, rel_prominence, min_distance_s):
                out.append(_detection(trial, trial.start_time_s + i / trial.point_rate, side, kind, "zeni"))
    return sorted(out)


def _rest_score(p: np.ndarray, rate: float, belt: float, h_thr: float, v_thr: float) -> np.ndarray:
    """Per frame, max(horizontal speed / ``h_thr``, |vertical speed| / ``v_thr``) of marker ``p`` [T, 3] relative
    to the ground (which moves at −``belt`` m/s along x): below 1 the marker rests. NaN where it is missing."""
    v = _nan_gradient(p, rate)
    return np.fmax(np.hypot(v[:, 0] + belt, v[:, 1]) / h_thr, np.abs(v[:, 2]) / v_thr)


def sole_speed(foot: FootMarkers, rate: float, belt: float = 0.0, sole_z: float = 0.0,
               margin_m: float = 0.03) -> np.ndarray:
    """Per frame, the speed [m/s] of the slowest point of the foot's sole, relative to the ground.

    The foot is taken as a rigid body moving in the sagittal (x-z) plane, its motion fitted to the heel and toe
    markers: translation of the heel plus the rotation rate that explains the toe's velocity relative to the
    heel. The sole is the segment at height ``sole_z`` [m] from ``margin_m`` behind the heel to ``margin_m``
    ahead of the toe; the lateral speed is interpolated between heel and toe. A foot rolling over its heel or
    its toe has a sole point at rest (the pivot) even though both markers move, which is what lets a heel
    strike, a flat-foot landing and a push-off all read as "on the ground".
    """
    h, t = foot.heel, foot.toe
    vh, vt = _nan_gradient(h, rate), _nan_gradient(t, rate)
    vh[:, 0] += belt
    vt[:, 0] += belt
    r = t - h
    with np.errstate(invalid="ignore", divide="ignore"):
        w = ((vt[:, 2] - vh[:, 2]) * r[:, 0] - (vt[:, 0] - vh[:, 0]) * r[:, 2]) / (r[:, 0] ** 2 + r[:, 2] ** 2)
    sign = np.sign(np.nanmedian(r[:, 0])) or 1.0

    def velocity(x: np.ndarray) -> np.ndarray:  # sagittal velocity of the sole point at (x, sole_z)
        dx, dz = x - h[:, 0], sole_z - h[:, 2]
        return np.stack([vh[:, 0] - w * dz, vh[:, 2] + w * dx], axis=1)

    va, vb = velocity(h[:, 0] - sign * margin_m), velocity(t[:, 0] + sign * margin_m)
    ya, yb = vh[:, 1], vt[:, 1]
    d, dy = vb - va, yb - ya
    with np.errstate(invalid="ignore", divide="ignore"):
        den = np.sum(d * d, axis=1) + dy ** 2
        s = np.clip(-(np.sum(va * d, axis=1) + ya * dy) / np.where(den > 0, den, 1.0), 0.0, 1.0)
    v = va + s[:, None] * d
    return np.sqrt(np.sum(v * v, axis=1) + (ya + s * dy) ** 2)


def _sole_height(trial: Trial, feet: list[FootMarkers]) -> float:
    """Height [m] of the sole line: 2 cm below the 2nd percentile of all heel and toe marker heights."""
    z = np.concatenate([np.concatenate([f.heel[:, 2], f.toe[:, 2]]) for f in feet])
    z = z[np.isfinite(z)]
    return float(np.percentile(z, 2)) - 0.02 if len(z) else 0.0


def _foot_runs(q_on: np.ndarray, q_off: np.ndarray, rate: float, min_contact_s: float, min_swing_s: float,
               edge_s: float = 0.04):
    """Contacts of a foot from its rest scores (below 1: at rest): strike where ``q_on`` drops below 1, off
    where ``q_off`` rises above 1. Yields (strike index or None, off index or None), fractional marker frames.

    Swings shorter than ``min_swing_s`` [s] are bridged, contacts shorter than ``min_contact_s`` dropped. At the
    edges of the recording and of marker gaps (where the filtered data are least reliable): a contact cut by
    an edge gives no event on that side and must last ``edge_s`` [s]; a strike needs the foot seen in the air
    for ``edge_s`` before it, an off for ``edge_s`` after it.
    """
    n = len(q_on)
    known = np.isfinite(q_on) & np.isfinite(q_off)
    with np.errstate(invalid="ignore"):
        contact = known & ((q_on < 1) | (q_off < 1))
    starts, ends = _runs(contact)
    runs: list[list[int]] = []
    for a, b in zip(starts, ends):
        if runs and a - runs[-1][1] < min_swing_s * rate and known[runs[-1][1]:a].all():
            runs[-1][1] = b
        else:
            runs.append([int(a), int(b)])
    edge = max(2, int(np.ceil(edge_s * rate)))
    unknown = np.flatnonzero(~known)

    def air(i: int, j: int) -> bool:  # frames [i, j) all known: the foot was seen in the air there
        return 0 <= i and j <= n and not ((unknown >= i) & (unknown < j)).any()

    for a, b in runs:
        cut = a == 0 or b == n or not known[a - 1] or not known[min(b, n - 1)]
        if b - a < (edge if cut else min_contact_s * rate):
            continue
        with np.errstate(invalid="ignore"):
            rest_on, rest_off = q_on[a:b] < 1, q_off[a:b] < 1
        on_idx = a + int(np.argmax(rest_on)) if rest_on.any() else a
        off_idx = a + int(np.flatnonzero(rest_off)[-1]) + 1 if rest_off.any() else b
        strike = _crossing(q_on, on_idx, 1.0) if on_idx > 0 and air(on_idx - edge, on_idx) else None
        off = _crossing(q_off, off_idx, 1.0) if off_idx < n and air(off_idx, off_idx + edge) else None
        yield strike, off


def detect_velocity(trial: Trial, strike_fraction: float = 0.35, off_fraction: float = 1.0,
                    strike_vertical_fraction: float = 0.175, off_vertical_fraction: float = 0.5,
                    points: str = "markers", min_threshold_m_s: float = 0.02, min_contact_s: float = 0.1,
                    min_swing_s: float = 0.1) -> list[Detection]:
    """Foot-velocity event detection (after Ghoussayni et al. 2004; O'Connor et al. 2007); source ``"velocity"``.

    Speeds are relative to the ground: on a treadmill the belt, moving backward at :func:`belt_speed`.
    Thresholds scale with the walking speed v (:func:`walking_speed`) and never go below ``min_threshold_m_s``
    [m/s]: horizontal ``strike_fraction`` × v and vertical ``strike_vertical_fraction`` × v for the strike,
    ``off_fraction`` × v and ``off_vertical_fraction`` × v for the off.

    ``points="markers"``
        A marker rests while its horizontal speed is below the horizontal threshold and its vertical speed
        below the vertical one (a marker still coming down has not landed, however slowly it moves forward,
        which matters for shuffling gait); the foot is on the ground while its heel *or* its toe rests. Foot strike is
        when the first of them comes to rest, foot off when the last one leaves: a heel-toe landing strikes on
        the heel, a flat-foot (robot-like) one on whichever lands first, a push-off ends on the toe.
    ``points="sole"``
        The foot is on the ground while the slowest point of its sole (:func:`sole_speed`, the pivot of a
        rigid foot fitted to heel and toe) is slower than the threshold.

    Crossings are interpolated between frames. Swings shorter than ``min_swing_s`` [s] are bridged and contacts
    shorter than ``min_contact_s`` [s] dropped; a contact under way at the start (end) of the recording or next
    to a marker gap gives no strike (off), and a strike (off) needs the foot seen in the air for 40 ms before
    (after) it (:func:`_foot_runs`).
    """
    _require_progression(trial)
    if points not in ("markers", "sole"):
        raise ValueError(f"points must be 'markers' or 'sole', got {points!r}")
    rate = trial.point_rate
    belt = belt_speed(trial)
    speed = walking_speed(trial, belt)
    if not np.isfinite(speed) or speed <= 0:
        raise InputError(trial.source or None, "cannot tell the walking speed (no forward motion of the body and "
                                               "no treadmill belt); the velocity method needs it")
    floor = min_threshold_m_s
    thresholds = {"on": (max(strike_fraction * speed, floor), max(strike_vertical_fraction * speed, floor)),
                  "off": (max(off_fraction * speed, floor), max(off_vertical_fraction * speed, floor))}
    feet = [foot_markers(trial, side) for side in SIDES]
    sole_z = _sole_height(trial, feet) if points == "sole" else 0.0
    out = []
    for foot in feet:
        q = {}
        if points == "sole":
            speed_sole = sole_speed(foot, rate, belt, sole_z)
            q = {k: speed_sole / thr[0] for k, thr in thresholds.items()}
        else:
            for k, (h_thr, v_thr) in thresholds.items():
                # np.minimum: NaN where either marker is missing, so that no event is timed on one marker
                # alone when the other (which might have landed first) is not seen
                q[k] = np.minimum(*(_rest_score(p, rate, belt, h_thr, v_thr) for p in (foot.heel, foot.toe)))
        for strike, off in _foot_runs(q["on"], q["off"], rate, min_contact_s, min_swing_s):
            if strike is not None:
                out.append(_detection(trial, trial.start_time_s + strike / rate, foot.side, "foot_strike", "velocity"))
            if off is not None:
                out.append(_detection(trial, trial.start_time_s + off / rate, foot.side, "foot_off", "velocity"))
    return sorted(out)


# -- the marker-only choice ----------------------------------------------------------------------------------

BRISK_HEEL_TRAVEL_S = 0.03  # heel travel during the roll-off / walking speed [s] below which a foot is lifted whole
ROLL_OFF_FROM, ROLL_OFF_TO = 0.05, 0.5  # roll-off: sole speed from / to these fractions of the walking speed
#: velocity settings per kind of foot lift (see :func:`kinematic_settings`)
KINEMATIC_SETTINGS = {
    # heel-toe human gait: impact at the strike, a long peel-off about the toes at the off. On the labelled
    # real recordings the filtered heel still moves at ~0.35 v when the plate feels the strike and the toe at
    # ~1 v when the plate is let go; thresholds relative to v keep this across 0.2-1.3 m/s and on a treadmill.
    "rolling": {"points": "markers", "strike_fraction": 0.35, "strike_vertical_fraction": 0.175,
                "off_fraction": 1.0, "off_vertical_fraction": 0.5},
    # the foot set down and picked up as a whole (robot-like flat-foot gait, the synthetic lab's rigid foot):
    # the sole's pivot point comes to rest and leaves it smoothly, so low thresholds time the contact.
    "brisk": {"points": "sole", "strike_fraction": 0.06, "off_fraction": 0.15},
}


def _roll_offs(trial: Trial, feet: list[FootMarkers], belt: float, speed: float) -> list[tuple[float, float]]:
    """Per foot off: (roll-off time [s], heel travel [m]) from the slowest sole point leaving 0.05 v to its
    reaching 0.5 v (v the walking speed), heel path length measured relative to the ground."""
    rate = trial.point_rate
    sole_z = _sole_height(trial, feet)
    out = []
    for foot in feet:
        v = sole_speed(foot, rate, belt, sole_z)
        vh = _nan_gradient(foot.heel, rate)
        vh[:, 0] += belt
        heel_speed = np.linalg.norm(vh, axis=1)
        rest = v / (ROLL_OFF_FROM * speed)
        for _, off in _foot_runs(rest, rest, rate, 0.1, 0.1):
            if off is None:
                continue
            i = int(np.ceil(off))
            with np.errstate(invalid="ignore"):
                fast = np.flatnonzero(v[i:i + int(0.4 * rate)] >= ROLL_OFF_TO * speed)
            if not len(fast):
                continue
            end = _crossing(v, i + int(fast[0]), ROLL_OFF_TO * speed)
            grid = np.linspace(off, end, 20)
            travel = np.trapezoid(np.interp(grid, np.arange(len(heel_speed)), heel_speed), grid) / rate
            if np.isfinite(travel):
                out.append(((end - off) / rate, float(travel)))
    return out


def gait_profile(trial: Trial) -> dict:
    """What the markers say about the gait, for choosing a kinematic detector.

    The feature is the *roll-off*: from the moment the slowest point of the sole (:func:`sole_speed`) leaves
    rest (0.05 v, v the walking speed) to the moment it moves at 0.5 v, and how far the heel travels meanwhile,
    divided by v (the time the body takes to walk as far). A human foot peels off about the toes: on the
    labelled real recordings (healthy overground and treadmill walking, Parkinsonian shuffling at 0.16 m/s)
    the roll-off lasts 50-250 ms and the heel, rising since mid-stance, travels 0.06-0.3 v·s. A foot picked up
    as a whole (the synthetic lab's rigid foot, normal and robot-like passes: its heel has finished rolling, or
    not started) leaves within 20-40 ms, the heel travelling 0.01-0.015 v·s. The boundary, 0.03 s, is a factor
    two from both.

    Returns
    -------
    dict
        ``treadmill`` (bool, from preprocessing), ``belt_speed_m_s``, ``walking_speed_m_s``; medians over the
        foot offs of ``roll_off_s`` [s], ``heel_travel_m`` [m] and ``heel_travel_s`` (= heel travel / v [s]),
        None if no off was seen; ``lift``: ``"brisk"`` when ``heel_travel_s`` < 0.03 s over at least two offs,
        else ``"rolling"`` (human gait, also when too few offs were seen to tell); ``n_offs``.
    """
    _require_progression(trial)
    belt = belt_speed(trial)
    speed = walking_speed(trial, belt)
    feet = [foot_markers(trial, side) for side in SIDES]
    rolls = _roll_offs(trial, feet, belt, speed) if np.isfinite(speed) and speed > 0 else []
    roll, travel = (np.median(np.array(rolls), axis=0) if rolls else (None, None))
    rel = None if travel is None else float(travel) / speed

    def r(x):
        return None if x is None else round(float(x), 4)

    return {"treadmill": bool(trial.meta.get("treadmill", False)), "belt_speed_m_s": round(belt, 4),
            "walking_speed_m_s": r(speed) if np.isfinite(speed) else None, "roll_off_s": r(roll),
            "heel_travel_m": r(travel), "heel_travel_s": r(rel),
            "lift": "brisk" if rel is not None and rel < BRISK_HEEL_TRAVEL_S and len(rolls) >= 2 else "rolling",
            "n_offs": len(rolls)}


def kinematic_settings(profile: dict) -> tuple[str, dict]:
    """The detector name and settings :func:`detect_kinematic` uses for a :func:`gait_profile`."""
    if profile.get("walking_speed_m_s") is None or profile["walking_speed_m_s"] <= 0:
        return "zeni", {}
    return "velocity", dict(KINEMATIC_SETTINGS[profile["lift"]])


def detect_kinematic(trial: Trial, profile: dict | None = None) -> list[Detection]:
    """The best marker-only events for this trial's gait.

    The foot-velocity method (:func:`detect_velocity`, speeds relative to the ground, so treadmill trials work
    as they are) with the settings of the trial's kind of foot lift (:func:`gait_profile`,
    :data:`KINEMATIC_SETTINGS`): ``"rolling"`` (human heel-toe gait, the toe peels off over ~0.1-0.25 s) or
    ``"brisk"`` (the foot set down and lifted as a whole, robot-like). Zeni's method is the fall-back when the
    walking speed cannot be told: on the labelled recordings its strikes come 20-45 ms early (the heel is
    farthest ahead of the pelvis before it lands), and 50 ms early on flat-foot gait.
    """
    profile = gait_profile(trial) if profile is None else profile
    name, settings = kinematic_settings(profile)
    log.info("%s: kinematic events by %s %s (foot lift %s: roll-off %s s, heel travel %s m = %s v·s; %s)",
             trial.source or "trial", name, settings, profile["lift"], profile["roll_off_s"], profile["heel_travel_m"],
             profile["heel_travel_s"],
             "treadmill" if profile["treadmill"] else "overground")
    return DETECTORS[name](trial, **settings)


def detect_auto(trial: Trial, threshold_n: float = DEFAULT_THRESHOLD_N, window_s: float = 0.1,
                profile: dict | None = None, **plate_settings) -> list[Detection]:
    """Plate events where a plate saw the contact, :func:`detect_kinematic` events elsewhere.

    For every plate contact given to a foot (:func:`plate_contacts`, status ``"ok"``) whose strike the plate saw
    (``strike_seen``), that foot's kinematic strikes from ``window_s`` [s] before the plate's strike to
    ``window_s`` after its off are replaced by the plate's strike; likewise for the off. A contact already (or
    still) under way at the start (end) of the recording covers the time from the start (to the end). Each
    event keeps its ``source``: ``"plates"`` or the kinematic detector's name.
    """
    kin = detect_kinematic(trial, profile)
    if not trial.plates:
        return kin
    contacts = [c for c in plate_contacts(trial, threshold_n, **plate_settings) if c.status == "ok"]
    plates = _plate_events(trial, contacts)

    def covered(d: Detection) -> bool:
        for c in contacts:
            lo = -np.inf if c.on_s is None else c.on_s - window_s
            hi = np.inf if c.off_s is None else c.off_s + window_s
            if c.side != d.side or not lo <= d.time_s <= hi:
                continue
            if d.kind == "foot_strike" and (c.on_s is None or c.strike_seen):
                return True
            if d.kind == "foot_off" and (c.off_s is None or c.off_seen):
                return True
        return False

    return _alternating(sorted([d for d in kin if not covered(d)] + plates))


def _alternating(events: list[Detection]) -> list[Detection]:
    """Per foot, strikes and offs alternate: where a plate event and a kinematic one of the same kind follow each
    other with no event of the other kind between (one stance's off seen twice: the plate's at 2.078 s, the
    foot velocity's at 2.202 s, beyond the ``window_s`` of :func:`detect_auto`), the plate's is kept."""
    drop: set[int] = set()
    for side in SIDES:
        last = None                      # index of the foot's last kept event
        for i in (i for i, d in enumerate(events) if d.side == side):
            prev = events[last] if last is not None else None
            if prev is not None and prev.kind == events[i].kind \
                    and (prev.source == "plates") != (events[i].source == "plates"):
                if events[i].source == "plates":
                    drop.add(last)
                else:
                    drop.add(i)
                    continue
            last = i
    return [d for i, d in enumerate(events) if i not in drop]


DETECTORS = {"plates": detect_plates, "zeni": detect_zeni, "velocity": detect_velocity,
             "kinematic": detect_kinematic, "auto": detect_auto}
METHODS = tuple(DETECTORS)


def detect(trial: Trial, method: str = "auto", **settings) -> list[Detection]:
    """Run the detector registered as ``method`` in :data:`DETECTORS`; events sorted by time."""
    if method not in DETECTORS:
        raise ValueError(f"unknown event detector {method!r}; known: {', '.join(METHODS)}")
    return sorted(DETECTORS[method](trial, **settings))


# -- accuracy -------------------------------------------------------------------------------------------------

def _as_tuple(e) -> tuple[str, str, float]:
    if isinstance(e, dict):
        return e["side"], e["kind"], float(e["time_s"])
    if isinstance(e, (tuple, list)):
        return str(e[0]), str(e[1]), float(e[2])
    return e.side, e.kind, float(e.time_s)


def _dedupe(events: list[tuple[str, str, float]], within_s: float = 1e-3) -> list[tuple[str, str, float]]:
    """Drop repeated labels (same side and kind within ``within_s``): some files label one event twice under
    two names (Fukuchi's ``RHS`` and ``RON``)."""
    out: list[tuple[str, str, float]] = []
    for side, kind, t in sorted(events, key=lambda e: (e[0], e[1], e[2])):
        if out and out[-1][0] == side and out[-1][1] == kind and t - out[-1][2] < within_s:
            continue
        out.append((side, kind, t))
    return sorted(out, key=lambda e: e[2])


def _prf(tp: int, fp: int, fn: int) -> dict:
    p = tp / (tp + fp) if tp + fp else 0.0
    r = tp / (tp + fn) if tp + fn else 0.0
    return {"tp": tp, "fp": fp, "fn": fn, "precision": round(p, 4), "recall": round(r, 4),
            "f1": round(2 * p * r / (p + r), 4) if p + r else 0.0}


def _match(truth: list[float], found: list[float], tol: float) -> tuple[list[float], int, int, int]:
    """Each truth time, in order, takes the nearest unused detection within ``tol``; (signed errors, tp, fp,
    fn)."""
    used: set[int] = set()
    errors = []
    for t in truth:
        cand = [(abs(f - t), i) for i, f in enumerate(found) if i not in used]
        if cand and min(cand)[0] <= tol:
            d, i = min(cand)
            used.add(i)
            errors.append(found[i] - t)
    tp = len(errors)
    return errors, tp, len(found) - tp, len(truth) - tp


def accuracy(labelled, detected, tolerances_s=TOLERANCES_S, margin_s: float = SPAN_MARGIN_S) -> dict:
    """Score ``detected`` events against ``labelled`` ones (pure function).

    Both are sequences of events with ``side``, ``kind`` and ``time_s`` [s] (objects, dicts or tuples
    ``(side, kind, time_s)``), on the same time base. Rule (gaitkit's, and the project's external scorer's):
    per side and kind, each labelled event in time order is matched to the nearest still-unused detection
    within the tolerance; unmatched labels are false negatives, unmatched detections false positives. Only
    detections inside the labelled span (first to last label of any kind, ± ``margin_s``) count. Repeated
    labels (same side and kind within 1 ms) count once.

    Returns
    -------
    dict
        ``{"n_labelled", "span_s": [t0, t1], "tolerances_ms": [...], "foot_strike": {...}, "foot_off": {...},
        "all": {...}}``; per kind ``n`` (labels), ``mae_ms`` and ``bias_ms`` (mean absolute and mean signed
        error [ms] of the matches at the largest tolerance; None without matches), ``max_ms``, and per
        tolerance ``"at25"``, ``"at50"``: ``tp``, ``fp``, ``fn``, ``precision``, ``recall``, ``f1``.
        Empty labels give ``{"n_labelled": 0}``.
    """
    truth = _dedupe([_as_tuple(e) for e in labelled])
    if not truth:
        return {"n_labelled": 0}
    found = [_as_tuple(e) for e in detected]
    span = (min(t for *_, t in truth) - margin_s, max(t for *_, t in truth) + margin_s)
    found = [e for e in found if span[0] <= e[2] <= span[1]]
    tols = sorted(tolerances_s)
    out: dict = {"n_labelled": len(truth), "span_s": [round(span[0], 6), round(span[1], 6)],
                 "tolerances_ms": [round(1000 * t, 3) for t in tols]}
    pooled = {tol: [0, 0, 0] for tol in tols}
    pooled_err: list[float] = []
    for kind in EVENT_KINDS:
        res: dict = {"n": sum(1 for _, k, _ in truth if k == kind)}
        errors: list[float] = []
        for tol in tols:
            tp = fp = fn = 0
            for side in SIDES:
                T = sorted(t for s, k, t in truth if s == side and k == kind)
                F = sorted(t for s, k, t in found if s == side and k == kind)
                err, a, b, c = _match(T, F, tol)
                tp, fp, fn = tp + a, fp + b, fn + c
                if tol == tols[-1]:
                    errors += err
            res[f"at{round(1000 * tol)}"] = _prf(tp, fp, fn)
            for j, v in enumerate((tp, fp, fn)):
                pooled[tol][j] += v
        res.update(_errors(errors))
        pooled_err += errors
        out[kind] = res
    out["all"] = {"n": len(truth), **{f"at{round(1000 * tol)}": _prf(*pooled[tol]) for tol in tols},
                  **_errors(pooled_err)}
    return out


def _errors(errors: list[float]) -> dict:
    if not errors:
        return {"mae_ms": None, "bias_ms": None, "max_ms": None}
    e = 1000 * np.asarray(errors)
    return {"mae_ms": round(float(np.abs(e).mean()), 2), "bias_ms": round(float(e.mean()), 2),
            "max_ms": round(float(np.abs(e).max()), 2)}


# -- the artifact ---------------------------------------------------------------------------------------------

FRAME_NOTE = ("frame: 0-based index into the trial arrays of the marker sample nearest to time_s, "
              "round((time_s - start_time_s) * point_rate_hz); time_s: capture time [s], the base of C3D "
              "EVENT:TIMES, interpolated between samples")


def _check_sides(trial: Trial, method: str, detections: list[Detection]) -> None:
    sides = {d.side for d in detections}
    if not detections:
        raise InputError(trial.source or None, f"no gait events found by method {method!r}")
    if len(sides) == 1:
        side = sides.pop()
        other = "right" if side == "left" else "left"
        raise InputError(trial.source or None,
                         f"method {method!r} found events for the {side} foot only ({len(detections)} events, none "
                         f"for the {other}); check the {other} foot's markers, or the plates")


def events_document(trial: Trial, method: str = "auto", *, threshold_n: float = DEFAULT_THRESHOLD_N,
                    trial_id: str | None = None) -> dict:
    """The ``events/1`` artifact of one trial: detections by ``method``, the file's labelled events, and the
    :func:`accuracy` of the first against the second (None without labels).

    Raises
    ------
    InputError
        No events, or events on one side only; ``plates`` on a trial without plates.
    MissingLandmarkError
        No usable foot marker (kinematic methods and plate assignment).
    """
    if method not in DETECTORS:
        raise ValueError(f"unknown event detector {method!r}; known: {', '.join(METHODS)}")
    _require_progression(trial)
    notes = landmark_notes(trial)
    extra: dict = {}
    settings: dict = {}
    if method in ("plates", "auto"):
        settings["threshold_n"] = threshold_n
    if method in ("kinematic", "auto"):
        profile = gait_profile(trial)
        name, chosen = kinematic_settings(profile)
        extra["kinematic"] = {"profile": profile, "detector": name, "settings": chosen}
        settings["profile"] = profile
    detections = detect(trial, method, **settings)
    _check_sides(trial, method, detections)
    if method in ("plates", "auto") and trial.plates:
        contacts = plate_contacts(trial, threshold_n)
        extra["plates"] = [c.as_dict() for c in contacts]
        ignored = [c for c in contacts if c.status != "ok"]
        for c in ignored:
            log.info("%s: %s contact %s-%s s ignored (%s): %s", trial.source or "trial", c.name, _round(c.on_s, 3),
                     _round(c.off_s, 3), c.status, c.how)
    labelled = [{"side": e.side, "kind": e.kind, "time_s": round(float(e.time_s), 6),
                 "frame": frame_of(trial, e.time_s)} for e in trial.events]
    return {
        "schema": SCHEMA,
        "trial": trial_id or trial.meta.get("trial_id") or "",
        "method": method,
        "source": trial.source,
        "point_rate_hz": trial.point_rate,
        "start_time_s": trial.start_time_s,
        "n_frames": trial.n_frames,
        "frame_definition": FRAME_NOTE,
        "settings": {"threshold_n": threshold_n} if "threshold_n" in settings else {},
        "landmark_fallbacks": notes,
        **extra,
        "events": [d.as_dict() for d in detections],
        "labelled": labelled,
        "accuracy": accuracy(trial.events, detections) if trial.events else None,
    }
