"""The single demonstration: one averaged stride of a condition, relative to the pelvis (thesis ch. 6.4, 7.2.2).

From every kept left stride (left foot strike to the next) of the chosen condition's trials, time-normalised
to 101 samples and averaged, in the progression frame with the origin at the mid hip joint centre:

- ``ankle`` and ``sole``: the left ankle joint centre and the sole point (between heel and toe markers,
  lowered so that it is at 0 when the foot is flat on the floor, then expressed relative to the pelvis) [m];
- ``cop``: the centre of pressure under both feet relative to the pelvis (Fig. 6.5) [m], from the strides
  whose whole cycle the plates saw; where no stride was seen whole (a real trial with two plates) it is
  modelled from the feet: under the stance foot, moving heel to toe, and across in double support;
- ``pelvis_height``: mid hip joint centre height [m];
- ``foot_clearance_m``: the thesis' foot clearance F_c (Table 5-3, Fig. 5.5): the heel marker's peak height
  above its floor level over the swing, mean over the strides [m];
- ``lift``: the left foot's clearance, the height of its lowest landmark (heel or toe, each lowered by its own
  height on the floor in stance) above the floor [m]. A flat robot sole at that height clears the floor as the human foot
  did. Unlike ``sole[:, 2]`` it is 0 at a heel-toe walk's foot off (toe on the floor, heel up) and at its
  strike (heel on the floor, toe up), so the robot's swing starts and ends on the floor;
- the events: opposite foot off, opposite foot strike and own foot off, as fractions of the cycle.

The right leg is the left trajectory half a cycle later, mirrored laterally (thesis 7.2.2). Each signal is
made exactly periodic: the end-to-start mismatch is removed by a linear ramp and a circular smoothing of one
sample, so there is no step at the seam. Time is rescaled to the mean cycle time.
"""
from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np
from scipy.ndimage import gaussian_filter1d

from pathlib import Path

from pipeline.errors import PipelineError
from pipeline.gait.parameters import standing_hip_height
from pipeline.gait.cop import contacts as plate_contacts
from pipeline.gait.cop import cop_in_foot_frame, grf_curves
from pipeline.gait.feet import foot_landmark
from pipeline.gait.strides import Stride, normalise
from pipeline.io.landmarks import landmark
from pipeline.kinematics.joint_centres import hip_joint_centres, leg_joint_centres

N = 101


class DemonstrationError(PipelineError):
    """No stride of the requested condition can make a demonstration."""


@dataclass
class Demonstration:
    """One periodic stride, left leg reference (see the module docstring). Arrays [101, …], SI units."""

    condition: str
    cycle_time_s: float
    phase: np.ndarray                 # [101] 0..1
    ankle: np.ndarray                 # [101, 3] left ankle joint centre rel. pelvis
    sole: np.ndarray                  # [101, 3] left sole point rel. pelvis (z: height above the floor)
    cop: np.ndarray                   # [101, 2] CoP rel. pelvis (x, y)
    pelvis_height: np.ndarray         # [101]
    opposite_off: float               # fractions of the cycle
    opposite_strike: float
    off: float
    n_strides: int
    cop_source: str
    hip_width_m: float                # measured distance between the hip joint centres
    stride_length_m: float = float("nan")  # mean forward distance between two strikes of a foot
    step_width_m: float = float("nan")     # mean lateral distance between the feet
    subject_height_m: float = float("nan")  # the demonstrator's stature and standing hip height, for scaling
    subject_leg_m: float = float("nan")
    trials: list[str] = field(default_factory=list)
    lift: np.ndarray | None = None    # [101] left foot clearance above the floor (module docstring)
    foot_clearance_m: float = float("nan")  # Table 5-3's F_c: the heel marker's peak height in swing

    @property
    def t(self) -> np.ndarray:
        return self.phase * self.cycle_time_s

    def right(self, signal: np.ndarray) -> np.ndarray:
        """The right leg's version of a left-leg signal [101, k]: half a cycle later, y mirrored."""
        return other_leg(signal)

    def double_support(self) -> list[tuple[float, float]]:
        """Double-support intervals as cycle fractions: [0, opposite off] and [opposite strike, off]."""
        return [(0.0, self.opposite_off), (self.opposite_strike, self.off)]


def other_leg(signal: np.ndarray) -> np.ndarray:
    """A left-leg cycle signal [101, k≥2] as the right leg's: half a cycle later, lateral (y) mirrored."""
    core = np.roll(np.asarray(signal, float)[:-1], (N - 1) // 2, axis=0)
    out = np.concatenate([core, core[:1]])
    out[:, 1] *= -1
    return out


def relative_stride_length(phase: np.ndarray, sole: np.ndarray, opposite_off: float, opposite_strike: float) -> float:
    """Stride length [m] from the stance foot's backward travel relative to the pelvis in single support,
    extrapolated over the cycle: the walking speed relative to the floor the foot stands on, overground or on
    a treadmill belt (where the feet's displacement over the room is nil)."""
    m = (phase >= opposite_off) & (phase <= opposite_strike)
    return float(-np.polyfit(phase[m], sole[m, 0], 1)[0])


def make_periodic(x: np.ndarray, sigma: float = 1.0) -> np.ndarray:
    """Remove the end-start mismatch of a [101, …] cycle by a linear ramp, then smooth it circularly."""
    x = np.asarray(x, float)
    ramp = np.linspace(0.0, 1.0, len(x)).reshape((-1,) + (1,) * (x.ndim - 1))
    y = x - ramp * (x[-1] - x[0])
    core = gaussian_filter1d(y[:-1], sigma, axis=0, mode="wrap") if sigma > 0 else y[:-1]
    return np.concatenate([core, core[:1]])


def _sole(trial, side: str) -> np.ndarray:
    s = "L" if side == "left" else "R"
    return 0.5 * (foot_landmark(trial, side, "HEE") + foot_landmark(trial, side, "TOE"))


def _left_foot_clearance(heel: np.ndarray, toe: np.ndarray, stance: np.ndarray,
                         swing: np.ndarray) -> tuple[np.ndarray, float]:
    """The left foot's clearance over one stride from its heel and toe marker heights [T] [m]: the height of its
    lowest landmark above the floor [T] (heel and toe each lowered by their height on the floor, the 10th
    percentile over ``stance``: a median would count the heel rise of push-off and the toe's lift after a heel
    strike as floor), and the heel's peak height above its floor level over ``swing`` (F_c; NaN if unseen)."""
    heel_floor = np.nanpercentile(heel[stance], 10)
    lift = np.fmin(heel - heel_floor, toe - np.nanpercentile(toe[stance], 10))
    seen = swing.any() and np.isfinite(heel[swing]).any()
    return lift, float(np.nanmax(heel[swing]) - heel_floor) if seen else float("nan")


def _total_cop(trial, t: np.ndarray, weight: float) -> np.ndarray | None:
    """CoP [len(t), 2] of the whole load at the marker times, or None where the plates missed part of it."""
    if not trial.plates:
        return None
    at = trial.analog_times
    fz = sum(np.nan_to_num(p.force[:, 2]) for p in trial.plates)
    mx = sum(np.where(np.isfinite(p.cop[:, 0]), p.cop[:, 0], 0.0) * np.nan_to_num(p.force[:, 2]) for p in trial.plates)
    my = sum(np.where(np.isfinite(p.cop[:, 1]), p.cop[:, 1], 0.0) * np.nan_to_num(p.force[:, 2]) for p in trial.plates)
    fzt, mxt, myt = (np.interp(t, at, v) for v in (fz, mx, my))
    if np.any(fzt < 0.8 * weight):
        return None  # part of the load was off the plates
    return np.column_stack([mxt / fzt, myt / fzt])


def _modelled_cop(sole_l: np.ndarray, sole_r: np.ndarray, foot_len: float, stride: Stride) -> np.ndarray:
    """CoP [101, 2] from the feet alone: heel to toe under the stance foot, across in double support."""
    phase = np.linspace(0, 1, N)
    f = lambda t: stride.fraction(t)
    oo, os_, of = f(stride.opposite_off_s), f(stride.opposite_strike_s), f(stride.off_s)
    cop = np.zeros((N, 2))
    # under the left foot from its strike to its off, heel → toe; under the right foot the rest
    for k, u in enumerate(phase):
        if u <= oo:             # opening double support: from the right toe to the left heel
            w = u / max(oo, 1e-6)
            a, b = sole_r[k, :2] + [0.35 * foot_len, 0], sole_l[k, :2] - [0.3 * foot_len, 0]
            cop[k] = (1 - w) * a + w * b
        elif u <= os_:          # left single support
            w = (u - oo) / max(os_ - oo, 1e-6)
            cop[k] = sole_l[k, :2] + [(-0.3 + 0.6 * w) * foot_len, 0]
        elif u <= of:           # closing double support: left toe to right heel
            w = (u - os_) / max(of - os_, 1e-6)
            a, b = sole_l[k, :2] + [0.3 * foot_len, 0], sole_r[k, :2] - [0.3 * foot_len, 0]
            cop[k] = (1 - w) * a + w * b
        else:                   # right single support
            w = (u - of) / max(1 - of, 1e-6)
            cop[k] = sole_r[k, :2] + [(-0.3 + 0.65 * w) * foot_len, 0]
    return cop


@dataclass
class StanceProfile:
    """Mean plate-measured stance of one foot: vertical load [101] (body weights) and CoP [101, 2] in foot
    coordinates (along the heel→toe axis from the heel marker, lateral to the left; a right foot's lateral
    coordinate is mirrored so both feet share the left foot's convention), and the heel→sole-point distance."""

    load_bw: np.ndarray
    cop_foot: np.ndarray
    heel_to_sole_m: float
    n: int


def _stance_contacts(trial, strides) -> list[tuple]:
    """Each plate contact of ``trial`` seen whole in its ``strides``: (vertical load [body weights, N samples], CoP
    in the foot frame [N, 2] (a right foot's mirrored), half the heel-toe distance [m])."""
    out = []
    for c in plate_contacts(trial, strides):
        cop, d = cop_in_foot_frame(trial, c)
        if not np.isfinite(d):
            continue
        if c.side == "right":
            cop = cop * [1, -1]
        out.append((grf_curves(trial, c)["grf_vertical_bw"], cop, d / 2))  # the sole point: midway heel to toe
    return out


def _profile(contacts: list[tuple]) -> StanceProfile | None:
    """The mean of :func:`_stance_contacts`' contacts; None without any."""
    if not contacts:
        return None
    loads, cops, dists = (list(x) for x in zip(*contacts))
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        cop = np.nanmean(cops, axis=0)
    # the first and last instants of a contact carry too little load for a CoP: hold the nearest value
    ok = np.isfinite(cop).all(axis=1)
    idx = np.arange(N)
    cop = np.column_stack([np.interp(idx, idx[ok], cop[ok, k]) for k in range(2)])
    return StanceProfile(np.mean(loads, axis=0), cop, float(np.median(dists)), len(loads))


def stance_profile(items) -> StanceProfile | None:
    """Average every plate contact seen whole in ``items`` ((trial, strides) pairs); None without any."""
    return _profile([c for trial, strides in items for c in _stance_contacts(trial, strides)])


def cop_from_profile(profile: StanceProfile, sole_l: np.ndarray, sole_r: np.ndarray, off: float,
                     opposite_strike: float, opposite_off: float) -> np.ndarray:
    """Whole-body CoP [101, 2] over the demonstration cycle from the mean stance of each foot.

    The left foot stands from 0 to ``off``, the right from ``opposite_strike`` to 1 + ``opposite_off``; at every
    instant the CoP is the load-weighted mean of the feet's CoPs (each at its sole point + its foot CoP).
    """
    phase = np.linspace(0, 1, N)
    total = np.zeros((N, 2))
    weight = np.zeros(N)
    for sole, start, end, lat in ((sole_l, 0.0, off, 1.0), (sole_r, opposite_strike, 1.0 + opposite_off, -1.0)):
        for shift in (0.0, -1.0):  # the right stance wraps around the cycle's start
            sigma = (phase - start - shift) / (end - start)
            on = (sigma >= 0) & (sigma <= 1)
            if not on.any():
                continue
            w = np.interp(sigma[on], np.linspace(0, 1, N), profile.load_bw)
            c = np.column_stack([np.interp(sigma[on], np.linspace(0, 1, N), profile.cop_foot[:, k]) for k in range(2)])
            point = sole[on, :2] + np.column_stack([c[:, 0] - profile.heel_to_sole_m, lat * c[:, 1]])
            total[on] += w[:, None] * point
            weight[on] += w
    weight = np.maximum(weight, 1e-9)
    return total / weight[:, None]


def extract_demonstration(items: Iterable[tuple[object, list[Stride]]], condition: str, *,
                          foot_length_m: float | None = None) -> Demonstration:
    """Average the left strides of ``items`` ((trial, kept strides) pairs, trials in the progression frame). The
    pairs are read once, in order, and only each stride's normalised curves are kept: ``items`` may be a generator
    that loads one trial at a time, so an archive's demonstration takes the memory of two trials (the one just
    used and the next), whatever the archive's size."""
    ankles, soles, cops, heights, modelled, events, durations, widths, names = [], [], [], [], [], [], [], [], []
    lifts, heel_peaks, contacts = [], [], []
    strides_len, widths_step, heights_subject = [], [], []
    for trial, strides in items:
        contacts.extend(_stance_contacts(trial, strides))
        left = [s for s in strides if s.side == "left"]
        if not left:
            continue
        jc = leg_joint_centres(trial)
        hjc = hip_joint_centres(trial)
        mid = 0.5 * (hjc["left"] + hjc["right"])
        widths.append(float(np.nanmedian(np.linalg.norm(hjc["left"] - hjc["right"], axis=1))))
        sole_l_abs, sole_r_abs = _sole(trial, "left"), _sole(trial, "right")
        heel_z, toe_z = foot_landmark(trial, "left", "HEE")[:, 2], foot_landmark(trial, "left", "TOE")[:, 2]
        t = trial.times
        for s in left:
            stance = (t >= s.start_s) & (t <= s.off_s)
            lift_l = np.nanmedian(sole_l_abs[stance, 2])
            r_stance = (t >= s.opposite_strike_s) & (t <= s.end_s)
            lift_r = np.nanmedian(sole_r_abs[r_stance, 2]) if r_stance.any() else lift_l
            m = normalise(t, mid, s)
            sl = normalise(t, sole_l_abs - [0, 0, lift_l], s)
            sr = normalise(t, sole_r_abs - [0, 0, lift_r], s)
            ank = normalise(t, jc["LAJC"], s)
            if not (np.isfinite(m).all() and np.isfinite(sl).all() and np.isfinite(ank).all()):
                continue
            rel = lambda x: np.column_stack([x[:, 0] - m[:, 0], x[:, 1] - m[:, 1], x[:, 2]])
            soles.append(rel(sl))
            lift, heel_peak = _left_foot_clearance(heel_z, toe_z, stance, (t >= s.off_s) & (t <= s.end_s))
            lift = normalise(t, lift[:, None], s)[:, 0]
            lifts.append(np.where(np.isfinite(lift), lift, sl[:, 2]))
            if np.isfinite(heel_peak):
                heel_peaks.append(heel_peak)
            ankles.append(np.column_stack([ank[:, :2] - m[:, :2], ank[:, 2] - m[:, 2]]))
            heights.append(m[:, 2])
            grid = np.linspace(s.start_s, s.end_s, N)
            cop = _total_cop(trial, grid, 9.81 * trial.subject_mass_kg)
            flen = foot_length_m or 0.152 * trial.subject_height_m
            if cop is not None:
                cops.append(cop - m[:, :2])
            else:
                modelled.append(_modelled_cop(rel(sl), rel(sr), flen, s)[:, :2])
            events.append((s.fraction(s.opposite_off_s), s.fraction(s.opposite_strike_s), s.fraction(s.off_s)))
            at = lambda x, tt: np.array([np.interp(tt, t, x[:, k]) for k in range(3)])
            strides_len.append(at(sole_l_abs, s.end_s)[0] - at(sole_l_abs, s.start_s)[0])
            widths_step.append(abs(at(sole_l_abs, s.start_s)[1] - at(sole_r_abs, s.opposite_strike_s)[1]))
            durations.append(s.duration_s)
            names.append(str(trial.meta.get("trial_id") or Path(trial.source).stem))
            heights_subject.append((float(trial.subject_height_m), standing_hip_height(trial)))
    if not soles:
        raise DemonstrationError(None, f"no complete left stride of condition {condition!r} with the landmarks the "
                                       f"demonstration needs (hip, knee, ankle, heel and toe markers)")
    ev = np.mean(events, axis=0)
    sole = np.mean(soles, axis=0)
    stride_length = float(np.mean(strides_len))
    belt = relative_stride_length(np.linspace(0, 1, N), sole, float(ev[0]), float(ev[1]))
    if stride_length < 0.5 * belt:
        # the feet hardly move over the room while the stance foot travels back under the pelvis: a treadmill
        # (its belt carries the stance foot); the stride is the belt's travel
        stride_length = belt
    sole[:, 2] = np.maximum(sole[:, 2], 0.0)
    lift = make_periodic(np.maximum(np.mean(lifts, axis=0), 0.0))
    profile = _profile(contacts)
    if cops:
        cop_source = f"plates ({len(cops)} strides with the whole load on the plates)"
        cop = np.mean(cops, axis=0)
    elif profile is not None:
        cop_source = f"plates, per foot ({profile.n} stances seen whole, combined by their loads)"
        cop = cop_from_profile(profile, sole, other_leg(sole), float(ev[2]), float(ev[1]),
                               float(ev[0]))
    else:
        cop_source = "modelled from the feet (no plate saw a whole stance)"
        cop = np.mean(modelled, axis=0)
    return Demonstration(
        condition=condition, cycle_time_s=float(np.mean(durations)), phase=np.linspace(0, 1, N),
        ankle=make_periodic(np.mean(ankles, axis=0)), sole=make_periodic(sole), cop=make_periodic(cop),
        pelvis_height=make_periodic(np.mean(heights, axis=0)), opposite_off=float(ev[0]),
        opposite_strike=float(ev[1]), off=float(ev[2]), n_strides=len(soles), cop_source=cop_source,
        hip_width_m=float(np.median(widths)), stride_length_m=stride_length,
        step_width_m=float(np.mean(widths_step)), subject_height_m=float(np.mean([h for h, _ in heights_subject])),
        subject_leg_m=float(np.mean([g for _, g in heights_subject])), trials=sorted(set(names)),
        lift=np.maximum(lift, 0.0), foot_clearance_m=float(np.mean(heel_peaks)) if heel_peaks else float("nan"))
