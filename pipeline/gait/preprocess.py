"""Preprocessing of a lab trial: gap filling, low-pass filtering, progression frame, turn cutting.

Every function takes a :class:`~pipeline.trial.Trial` and returns a *new* one (``trial.copy()``); the input is
never modified. Each appends human-readable lines to ``trial.log`` and JSON-serialisable facts to
``trial.meta``. Units are SI throughout: positions [m], times [s] (capture time, see :class:`Trial`), rates
and cut-offs [Hz], forces [N], moments [N·m].

The chain run by :func:`preprocess` is::

    remove_impossible_samples -> fill_gaps -> lowpass -> to_progression_frame -> cut_turns

(:func:`pipeline.io.plausibility.remove_impossible_samples` makes gaps of the samples no body or lab
produces, so that neither the spline fill nor the filter spreads them.)

Conventions
-----------
Filtering
    ``order`` is the order of the *zero-lag* filter. A Butterworth low-pass of order ``order // 2`` is
    designed (``scipy.signal.butter(..., output="sos")``) and run once forward and once backward
    (``scipy.signal.sosfiltfilt``), the usual biomechanics convention: ``order=4`` is a 2nd-order design run
    both ways. ``cutoff_hz`` is the -3 dB point of the zero-lag (two-pass) response: the single-pass design
    cut-off is raised by Winter's correction factor ``(√2 − 1)^(-1/(2n))`` (1.247 for n = 2).
Progression frame
    x along the walking direction, y to the left (``up × forward``), z up. The rotation is pure: the origin
    stays the lab origin, so for labs calibrated on the floor the floor stays at z = 0. The 2nd percentile of
    heel/toe marker heights is logged as the estimated floor height (markers sit 1-4 cm above the floor).
Treadmill
    When the pelvis travels 0.5 m or less over the trial, the forward direction is the way the feet point
    (mean horizontal toe-minus-heel direction), the trial is flagged ``meta["treadmill"] = True`` and
    :func:`cut_turns` keeps every frame.
Turns
    Heading and speed come from the pelvis centre low-passed at 0.5 Hz (about a stride), so the step-to-step
    sway does not count as turning; the price is that cut points are good to about ±0.5 s. Frames without
    pelvis data count as not walking. Labelled events that fall in a cut-away part are dropped.
"""
from __future__ import annotations

import logging
import warnings
from dataclasses import asdict, dataclass

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.signal import sosfiltfilt

from pipeline.errors import InputError, MissingLandmarkError
from pipeline.filters import butterworth, filtfilt_runs
from pipeline.io.landmarks import pelvis_centre, present
from pipeline.io.plausibility import remove_impossible_samples
from pipeline.runs import runs as _runs
from pipeline.trial import Trial

log = logging.getLogger(__name__)

FEET = ("LHEE", "RHEE", "LTOE", "RTOE")
TREADMILL_TRAVEL_M = 0.5   # pelvis travel [m] at or below which a trial counts as treadmill / in place
MIN_SPEED_M_S = 0.15       # pelvis speed [m/s] above which a frame counts as walking
HEADING_CUTOFF_HZ = 0.5    # low-pass [Hz] of the pelvis path before its velocity gives the heading
TURN_TOLERANCE_DEG = 30.0  # heading spread [deg] still counted as one straight walk


@dataclass
class PreprocessSettings:
    """Settings of :func:`preprocess`.

    Attributes
    ----------
    max_gap_s
        Interior marker gaps up to this duration [s] are filled with cubic splines.
    marker_cutoff_hz, plate_cutoff_hz
        Low-pass cut-offs [Hz] for markers and force-plate signals.
    filter_order
        Order of the zero-lag Butterworth filter (even; a design of half this order run forward and back).
    turn_tolerance_deg
        Largest heading off +x [deg] still counted as walking straight.
    min_straight_s
        Shortest acceptable straight walking part [s].
    min_speed_m_s
        Pelvis speed [m/s] above which a frame counts as walking (:func:`cut_turns`).
    """

    max_gap_s: float = 0.1
    marker_cutoff_hz: float = 6.0
    plate_cutoff_hz: float = 25.0
    filter_order: int = 4
    turn_tolerance_deg: float = 30.0
    min_straight_s: float = 1.0
    min_speed_m_s: float = MIN_SPEED_M_S


# -- helpers ------------------------------------------------------------------------------------------------

def _nanmean(x: np.ndarray, axis) -> np.ndarray:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return np.nanmean(x, axis=axis)


def _unit(v: np.ndarray) -> np.ndarray:
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def _feet_columns(trial: Trial) -> dict[str, int]:
    idx = present(trial)
    return {k: idx[k] for k in FEET if k in idx}


# -- gap filling --------------------------------------------------------------------------------------------

def fill_gaps(trial: Trial, max_gap_s: float = 0.1) -> Trial:
    """Fill short interior marker gaps with a cubic spline; leave long and edge gaps as NaN.

    A gap is a run of frames where a marker has any NaN coordinate. For each marker, a
    :class:`scipy.interpolate.CubicSpline` (not-a-knot) through all its valid samples is evaluated inside the
    gaps that have valid samples on both sides and last at most ``round(max_gap_s * point_rate)`` frames.

    Parameters
    ----------
    trial
        Any frame (the fill is frame-independent); markers [m].
    max_gap_s
        Longest gap [s] filled.

    Returns
    -------
    Trial
        A copy; ``meta["gaps"]`` lists every gap as ``{"marker", "start_s", "end_s", "n_frames", "filled"}``
        sorted by start time then marker, with ``start_s`` the capture time of the first missing sample and
        ``end_s = start_s + n_frames / point_rate`` (the gap is ``[start_s, end_s)``) [s].
    """
    out = trial.copy()
    rate = out.point_rate
    max_n = int(round(max_gap_s * rate))
    t = out.times
    T = out.n_frames
    missing = ~np.isfinite(out.markers).all(axis=2)  # [T, M]
    gaps = []
    n_filled = n_long = n_edge = 0
    filled_markers = set()
    for m in np.flatnonzero(missing.any(axis=0)):
        starts, ends = _runs(missing[:, m])
        fill = [(s, e) for s, e in zip(starts, ends) if s > 0 and e < T and e - s <= max_n]
        if fill:
            ok = ~missing[:, m]
            spline = CubicSpline(np.flatnonzero(ok), out.markers[ok, m, :], axis=0)
            idx = np.concatenate([np.arange(s, e) for s, e in fill])
            out.markers[idx, m, :] = spline(idx)
            filled_markers.add(out.marker_names[m])
        fill_set = set(fill)
        for s, e in zip(starts, ends):
            filled = (s, e) in fill_set
            if filled:
                n_filled += 1
            elif s == 0 or e == T:
                n_edge += 1
            else:
                n_long += 1
            gaps.append({"marker": out.marker_names[m], "start_s": float(t[s]), "end_s": float(t[s] + (e - s) / rate),
                         "n_frames": int(e - s), "filled": bool(filled)})
    gaps.sort(key=lambda g: (g["start_s"], g["marker"]))
    out.meta["gaps"] = gaps
    line = (f"fill_gaps: {n_filled} interior gaps <= {max_gap_s:g} s ({max_n} frames) filled by cubic spline "
            f"in {len(filled_markers)} markers; {n_long} longer interior gaps and {n_edge} gaps at the start/end "
            f"left as NaN")
    out.note(line)
    log.info("%s: %s", out.source or "trial", line)
    return out


# -- filtering ----------------------------------------------------------------------------------------------

def lowpass(trial: Trial, marker_cutoff_hz: float | None = 6.0, plate_cutoff_hz: float | None = 25.0,
            order: int = 4) -> Trial:
    """Zero-lag Butterworth low-pass of markers and force-plate signals.

    A Butterworth of order ``order // 2`` is run forward and backward (``sosfiltfilt``), giving a zero-phase
    filter of order ``order`` (module docstring). Each contiguous non-NaN segment of each marker is filtered
    on its own; segments not longer than ``sosfiltfilt``'s padding are left unfiltered and counted in the log.
    Plates: force [N] and moment [N·m] are filtered; the centre of pressure [m] on its valid segments.

    Parameters
    ----------
    marker_cutoff_hz, plate_cutoff_hz
        Cut-offs [Hz]; ``None`` leaves that signal unfiltered.
    order
        Zero-lag order, even and >= 2.

    Raises
    ------
    ValueError
        Odd or non-positive order; a cut-off <= 0 or at/above the Nyquist frequency of its rate.
    """
    if order < 2 or order % 2:
        raise ValueError(f"filter order is the zero-lag (forward+backward) order and must be even and >= 2, "
                         f"got {order}")
    out = trial.copy()
    parts = []
    meta = {"marker_cutoff_hz": marker_cutoff_hz, "plate_cutoff_hz": plate_cutoff_hz, "order": order,
            "design_order": order // 2, "passes": "forward-backward (sosfiltfilt)"}
    if marker_cutoff_hz is not None:
        sos, padlen = butterworth(marker_cutoff_hz, out.point_rate, order, "marker")
        out.markers, short = filtfilt_runs(out.markers, sos, padlen)
        meta["marker_short_segments"] = short
        parts.append(f"markers at {marker_cutoff_hz:g} Hz ({short} marker segments of <= {padlen} frames "
                     f"left unfiltered)")
    if plate_cutoff_hz is not None and out.plates:
        sos, padlen = butterworth(plate_cutoff_hz, out.analog_rate, order, "force-plate")
        short = 0
        for p in out.plates:
            fm, s1 = filtfilt_runs(np.stack([p.force, p.moment], axis=1), sos, padlen)
            p.force, p.moment = fm[:, 0], fm[:, 1]
            cop, s2 = filtfilt_runs(p.cop[:, None, :], sos, padlen)
            p.cop = cop[:, 0]
            short += s1 + s2
        meta["plate_short_segments"] = short
        parts.append(f"{len(out.plates)} plates (force, moment, CoP) at {plate_cutoff_hz:g} Hz "
                     f"({short} short segments left unfiltered)")
    out.meta["lowpass"] = meta
    line = (f"lowpass: Butterworth order {order // 2} run forward and backward ({order}th-order zero-lag): "
            + ("; ".join(parts) if parts else "nothing filtered"))
    out.note(line)
    log.info("%s: %s", out.source or "trial", line)
    return out


# -- axes and progression frame -----------------------------------------------------------------------------

def _plate_up(trial: Trial) -> tuple[np.ndarray | None, int]:
    """Mean plate normal oriented toward the markers, and how many plates gave it (None, 0 if none)."""
    finite = trial.markers[np.isfinite(trial.markers).all(axis=2)]
    body = np.median(finite, axis=0) if len(finite) else None
    normals = []
    for p in trial.plates:
        c = np.asarray(p.corners, float)
        if c.shape != (4, 3) or not np.isfinite(c).all():
            continue
        n = np.cross(c[1] - c[0], c[3] - c[0])
        if np.linalg.norm(n) < 1e-9:
            continue
        n = n / np.linalg.norm(n)
        if body is not None:
            if np.dot(body - c.mean(axis=0), n) < 0:
                n = -n
        else:
            n = p.normal
        normals.append(n)
    if not normals:
        return None, 0
    return _unit(np.sum(normals, axis=0)), len(normals)


def _horizontal(v: np.ndarray, up: np.ndarray) -> np.ndarray:
    return v - np.multiply.outer(v @ up, up)


def _longest_run(mask: np.ndarray) -> tuple[int, int]:
    """(start, exclusive end) of the longest run of True in a 1-D mask; (0, 0) when there is none."""
    starts, ends = _runs(mask)
    if len(starts) == 0:
        return 0, 0
    k = int(np.argmax(ends - starts))
    return int(starts[k]), int(ends[k])


def _smoothed_velocity(xy: np.ndarray, rate: float, cutoff_hz: float | None = HEADING_CUTOFF_HZ) -> np.ndarray:
    """Velocity [T, 2] [m/s] of the low-passed horizontal path ``xy`` [T, 2] [m] (zero-lag, order-2 design
    run both ways, per valid segment); NaN where the path is missing."""
    path = np.concatenate([xy[:, None, :], np.zeros((len(xy), 1, 1))], axis=2)
    if cutoff_hz is not None and cutoff_hz < rate / 2:
        sos, padlen = butterworth(cutoff_hz, rate, 2, "heading", correct=False)
        # a 0.5 Hz filter rings for about a second: pad (odd reflection) by that much, not scipy's default,
        # or a straight walk looks as if it slowed down at both ends
        padlen = max(padlen, int(rate / cutoff_hz))
        starts, ends = _runs(np.isfinite(path).all(axis=2)[:, 0])
        for s, e in zip(starts, ends):
            if e - s > 15:
                path[s:e] = sosfiltfilt(sos, path[s:e], axis=0, padlen=min(padlen, e - s - 1))
    path = path[:, 0, :2]
    return np.gradient(path, 1.0 / rate, axis=0) if len(path) > 1 else np.full((len(path), 2), np.nan)


def _straight_direction(vel: np.ndarray, min_speed: float, tolerance_deg: float):
    """Direction [2] of the longest straight walk: over candidate headings (1° steps), the longest run of
    frames moving faster than ``min_speed`` with a heading within ``tolerance_deg`` of the candidate; the
    direction is that run's median heading. None when the pelvis never moves fast enough."""
    with np.errstate(invalid="ignore"):
        moving = np.hypot(vel[:, 0], vel[:, 1]) > min_speed
    if not moving.any():
        return None, 0.0
    theta = np.arctan2(vel[:, 1], vel[:, 0])
    cand = np.radians(np.arange(0, 360, 1.0))
    diff = (np.where(moving, theta, 0.0)[None, :] - cand[:, None] + np.pi) % (2 * np.pi) - np.pi
    ok = moving[None, :] & (np.abs(diff) <= np.radians(tolerance_deg))
    idx = np.arange(ok.shape[1])
    run_len = idx - np.maximum.accumulate(np.where(ok, -1, idx), axis=1)  # length of the run ending at each frame
    k = int(np.argmax(run_len.max(axis=1)))
    i0, i1 = _longest_run(ok[k])
    heading = cand[k] + np.median(diff[k, i0:i1])  # the median ignores the start of a turn the run ends in
    return np.array([np.cos(heading), np.sin(heading)]), (i1 - i0)


def _horizontal_basis(up: np.ndarray) -> np.ndarray:
    """[2, 3] orthonormal basis of the plane orthogonal to ``up``."""
    a = np.eye(3)[int(np.argmin(np.abs(up)))]
    e1 = _unit(a - (a @ up) * up)
    return np.stack([e1, np.cross(up, e1)])


def _pelvis_direction(pelvis: np.ndarray, up: np.ndarray) -> tuple[np.ndarray, float, float]:
    """Principal horizontal direction of valid pelvis samples [n, 3], signed by the net displacement;
    with the travel (extent along it) and the net displacement along it [m]."""
    h = _horizontal(pelvis, up)
    centred = h - h.mean(axis=0)
    direction = _unit(_horizontal(np.linalg.svd(centred, full_matrices=False)[2][0], up))
    proj = centred @ direction
    net = float(proj[-1] - proj[0])
    if net < 0:
        direction, net = -direction, -net
    return direction, float(proj.max() - proj.min()), net


def body_centre(trial: Trial) -> tuple[np.ndarray, str]:
    """``[T, 3]`` point that moves with the subject [m], and what it is.

    The pelvis centre when the trial has pelvis landmarks; otherwise (cluster-only marker sets such as
    c3d.org's Eb015pi) the per-frame median of all markers seen, which is good enough for the walking
    direction and turn detection, and what makes such a file ingest at all.
    """
    try:
        return pelvis_centre(trial), "pelvis centre"
    except MissingLandmarkError:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            centre = np.nanmedian(trial.markers, axis=1)
        centre[np.isfinite(trial.markers).all(axis=2).sum(axis=1) < 3] = np.nan
        return centre, "median of all markers (no pelvis landmarks)"


def detect_axes(trial: Trial) -> dict:
    """Find the lab's up axis and the walking direction.

    up
        The mean force-plate normal (from the corners, oriented toward the markers) when plates with
        corners exist; else the signed lab axis along which the pelvis landmarks are farthest above the heel
        and toe landmarks (mean pelvis-minus-feet difference).
    forward
        When the pelvis centre travels more than 0.5 m along its principal horizontal direction: the median
        heading (direction of the 0.5 Hz low-passed horizontal pelvis velocity) over the pelvis's longest
        straight walk, i.e. the longest run of frames faster than 0.15 m/s with a heading within ±30° of one
        direction (searched in 1° steps). For a straight trial this is the principal direction signed by the
        net displacement; a trial that also turns keeps the direction of its main straight part. If the
        pelvis never exceeds 0.15 m/s: the principal direction signed by the net displacement. Otherwise
        (treadmill, walking in place) the mean horizontal toe-minus-heel direction (the way the feet point),
        and ``treadmill`` is True.

    Returns
    -------
    dict
        ``{"up": unit [3], "forward": unit horizontal [3], "treadmill": bool, "method": str,
        "travel_m": float}`` with vectors in the trial's current frame.

    Raises
    ------
    MissingLandmarkError
        No pelvis landmark (or no valid pelvis sample); no heel/toe landmark where one is needed.
    """
    src = trial.source or None
    up, n_plates = _plate_up(trial)
    pelvis, centre_kind = body_centre(trial)
    ok = np.isfinite(pelvis).all(axis=1)
    if ok.sum() < 2:
        raise MissingLandmarkError(src, f"the {centre_kind} has fewer than two valid samples; cannot find the "
                                        f"walking direction")
    feet = _feet_columns(trial)
    if up is not None:
        up_method = f"up from {n_plates} force-plate normal{'s' if n_plates > 1 else ''}"
    else:
        if not feet:
            raise MissingLandmarkError(src, "landmark LHEE not found (nor RHEE, LTOE, RTOE or an alias): no "
                                            "force plate corners and no heel/toe landmark to find the up axis")
        diff = _nanmean(pelvis[:, None, :] - trial.markers[:, list(feet.values()), :], axis=(0, 1))
        k = int(np.argmax(np.abs(diff)))
        up = np.zeros(3)
        up[k] = np.sign(diff[k])
        up_method = f"up from markers (pelvis {abs(diff[k]):.2f} m above heels/toes along lab axis {'xyz'[k]})"

    forward, travel, net = _pelvis_direction(pelvis[ok], up)
    if travel > TREADMILL_TRAVEL_M:
        treadmill = False
        basis = _horizontal_basis(up)
        vel = _smoothed_velocity(pelvis @ basis.T, trial.point_rate)
        straight, n = _straight_direction(vel, MIN_SPEED_M_S, TURN_TOLERANCE_DEG)
        if straight is not None:
            forward = _unit(straight @ basis)
            fwd_method = (f"forward = median pelvis heading over its longest straight walk "
                          f"({n / trial.point_rate:.2f} s; {travel:.2f} m travel in the trial)")
        else:
            fwd_method = f"forward from pelvis displacement ({travel:.2f} m travel, net {abs(net):.2f} m)"
    else:
        dirs = []
        for s in "LR":
            if s + "HEE" in feet and s + "TOE" in feet:
                dirs.append(trial.markers[:, feet[s + "TOE"], :] - trial.markers[:, feet[s + "HEE"], :])
        if not dirs:
            missing = next(n for n in ("LHEE", "LTOE", "RHEE", "RTOE") if n not in feet)
            raise MissingLandmarkError(src, f"landmark {missing} not found: the pelvis travels only {travel:.2f} m "
                                            f"(treadmill?), so the walking direction must come from the feet, "
                                            f"which needs a heel and a toe landmark on one side")
        d = np.concatenate(dirs)
        d = _nanmean(_horizontal(d[np.isfinite(d).all(axis=1)], up), axis=0)
        if not np.isfinite(d).all() or np.linalg.norm(d) < 1e-6:
            raise InputError(trial.source, "cannot find the walking direction: the pelvis barely moves and the "
                                           "feet have no consistent toe-minus-heel direction")
        forward = _unit(_horizontal(d, up))
        treadmill = True
        fwd_method = f"forward from the feet (toe minus heel): pelvis travels only {travel:.2f} m (treadmill)"
    return {"up": up, "forward": forward, "treadmill": treadmill,
            "method": f"{up_method}; {fwd_method}; body point: {centre_kind}", "travel_m": travel}


def _rotate_trial(trial: Trial, R: np.ndarray) -> None:
    """Apply ``p' = R p`` in place to markers and every plate's force, moment, CoP and corners."""
    trial.markers = trial.markers @ R.T
    for p in trial.plates:
        p.force = p.force @ R.T
        p.moment = p.moment @ R.T
        p.cop = p.cop @ R.T
        p.corners = np.asarray(p.corners, float) @ R.T


def to_progression_frame(trial: Trial, axes: dict | None = None) -> Trial:
    """Rotate the trial into the progression frame: x forward, y left (up × forward), z up.

    A pure rotation about the lab origin (no translation) of markers and plates (force, moment, CoP,
    corners; the plate origin, given in the plate's own frame, is unchanged).

    Parameters
    ----------
    axes
        The output of :func:`detect_axes` (computed when None), vectors in the trial's current frame.

    Returns
    -------
    Trial
        A copy with ``frame = "progression"``; ``meta["lab_to_progression"]`` the 3x3 rotation R (nested
        lists, ``p_progression = R @ p_lab``; composed with the previous one when the trial was already in the
        progression frame), ``meta["axes"]``, ``meta["treadmill"]`` and ``meta["floor_height_m"]`` (2nd
        percentile of heel/toe heights [m], None without heel/toe landmarks).
    """
    if axes is None:
        axes = detect_axes(trial)
    up = _unit(axes["up"])
    forward = _unit(_horizontal(np.asarray(axes["forward"], float), up))
    R = np.vstack([forward, np.cross(up, forward), up])
    out = trial.copy()
    _rotate_trial(out, R)
    previous = out.meta.get("lab_to_progression") if trial.frame == "progression" else None
    total = R @ np.asarray(previous, float) if previous is not None else R
    out.frame = "progression"
    out.meta["lab_to_progression"] = total.tolist()
    out.meta["axes"] = {"up": [float(v) for v in up], "forward": [float(v) for v in forward],
                        "treadmill": bool(axes.get("treadmill", False)), "method": str(axes.get("method", ""))}
    out.meta["treadmill"] = bool(axes.get("treadmill", False))
    rows = "; ".join("[" + ", ".join(f"{v:+.3f}" for v in r) + "]" for r in total)
    out.note(f"to_progression_frame: rotated {'again ' if previous is not None else ''}to x forward, y left, "
             f"z up ({axes.get('method', 'axes given')}); lab-to-progression rotation [{rows}]")
    feet = _feet_columns(out)
    if feet:
        z = out.markers[:, list(feet.values()), 2]
        floor = float(np.nanpercentile(z, 2)) if np.isfinite(z).any() else None
    else:
        floor = None
    out.meta["floor_height_m"] = floor
    if floor is None:
        out.note("to_progression_frame: no heel/toe samples, floor height not estimated")
    else:
        line = (f"to_progression_frame: estimated floor height {floor:+.3f} m (2nd percentile of heel/toe marker "
                f"heights; markers sit ~0.01-0.04 m above the floor)")
        if not -0.05 <= floor <= 0.10:
            line += "; the lab origin does not seem to be on the walking surface"
            log.warning("warning: %s: estimated floor height %+.3f m: the lab origin does not seem to be on the "
                        "walking surface", out.source or "trial", floor)
        out.note(line)
    log.info("%s: %s", out.source or "trial", out.log[-1])
    return out


# -- turn cutting -------------------------------------------------------------------------------------------

def _cut_report(trial: Trial, kept: tuple[float, float], before: float, after: float, reason: str) -> None:
    trial.meta["cut"] = {"kept_s": [float(kept[0]), float(kept[1])], "cut_before_s": float(before),
                         "cut_after_s": float(after), "reason": reason}
    trial.note(f"cut_turns: kept {kept[0]:.3f}-{kept[1]:.3f} s, cut {before:.3f} s before and {after:.3f} s "
               f"after: {reason}")
    log.info("%s: %s", trial.source or "trial", trial.log[-1])


def _causes(missing, slow, off, sl: slice, tol: float, speed: float) -> str:
    parts = []
    for mask, what in ((missing[sl], "no pelvis data"), (slow[sl], f"pelvis slower than {speed:g} m/s"),
                       (off[sl], f"heading beyond ±{tol:g}° of +x")):
        if mask.any():
            parts.append(f"{what} ({int(mask.sum())} frames)")
    return ", ".join(parts) or "nothing"


def cut_turns(trial: Trial, tolerance_deg: float = 30.0, min_straight_s: float = 1.0, *,
              min_speed: float = MIN_SPEED_M_S, heading_cutoff_hz: float = HEADING_CUTOFF_HZ) -> Trial:
    """Keep the longest straight walk along +x of a trial in the progression frame.

    The pelvis centre's horizontal path is low-passed (zero-lag 2nd-order-design Butterworth at
    ``heading_cutoff_hz`` [Hz], which averages out the step-to-step sway), differentiated, and each frame is
    kept when the pelvis speed exceeds ``min_speed`` [m/s] and the heading (direction of the horizontal
    velocity) is within ``tolerance_deg`` of +x. The longest contiguous run of such frames is kept: markers
    and the matching analog samples; ``start_time_s`` moves so that capture times stay right, and labelled
    events outside the kept window are dropped.

    A treadmill trial (``meta["treadmill"]``) or one whose pelvis never exceeds ``min_speed`` is kept whole.

    Returns
    -------
    Trial
        A copy; ``meta["cut"] = {"kept_s": [t0, t1] (capture times of the first and last kept frame),
        "cut_before_s", "cut_after_s" (durations [s]), "reason"}``.

    Raises
    ------
    ValueError
        The trial is not in the progression frame.
    InputError
        The straight part lasts less than ``min_straight_s`` [s].
    MissingLandmarkError
        No pelvis landmark.
    """
    if trial.frame != "progression":
        raise ValueError("cut_turns needs a trial in the progression frame (run to_progression_frame first)")
    out = trial.copy()
    rate = out.point_rate
    T = out.n_frames
    t = out.times
    whole = (t[0], t[-1]) if T else (out.start_time_s, out.start_time_s)
    if out.meta.get("treadmill"):
        _cut_report(out, whole, 0.0, 0.0, "treadmill trial (the pelvis barely moves): every frame kept")
        return out
    vel = _smoothed_velocity(body_centre(out)[0][:, :2], rate, heading_cutoff_hz)
    speed = np.hypot(vel[:, 0], vel[:, 1])
    heading = np.degrees(np.arctan2(vel[:, 1], vel[:, 0]))
    missing = ~np.isfinite(speed)
    with np.errstate(invalid="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        # a very slow walker (e.g. Parkinson's shuffling at 0.1-0.2 m/s) walks straight below the default:
        # the threshold is at most half the trial's median walking speed
        typical = np.nanmedian(speed[speed > 0.05]) if np.any(speed > 0.05) else np.nan
        if np.isfinite(typical) and min_speed > 0.5 * typical:
            out.note(f"cut_turns: walking speed threshold lowered from {min_speed:g} to {0.5 * typical:.3f} m/s "
                     f"(half the median pelvis speed {typical:.2f} m/s)")
            min_speed = 0.5 * float(typical)
        moving = speed > min_speed
        slow = ~missing & ~moving
        off = moving & (np.abs(heading) > tolerance_deg)
    if not moving.any():
        peak = float(np.nanmax(speed)) if (~missing).any() else float("nan")
        _cut_report(out, whole, 0.0, 0.0, f"the pelvis never exceeds {min_speed:g} m/s (peak {peak:.2f} m/s; "
                                          f"walking in place?): every frame kept")
        return out
    i0, i1 = _longest_run(moving & ~off)
    if i1 == i0:
        raise InputError(out.source or None, f"no straight walking along the progression direction: the pelvis "
                                             f"heading is never within ±{tolerance_deg:g}° of +x while moving")
    kept_s = (i1 - i0) / rate
    if kept_s < min_straight_s:
        raise InputError(out.source or None,
                         f"the longest straight walking part (pelvis faster than {min_speed:g} m/s, heading within "
                         f"±{tolerance_deg:g}° of +x) lasts {kept_s:.2f} s, shorter than the {min_straight_s:g} s "
                         f"required")
    reason = (f"kept the longest run with pelvis speed > {min_speed:g} m/s and heading within ±{tolerance_deg:g}° "
              f"of +x; before: {_causes(missing, slow, off, slice(0, i0), tolerance_deg, min_speed)}; after: "
              f"{_causes(missing, slow, off, slice(i1, T), tolerance_deg, min_speed)}")
    t0, t_end = t[i0], t[i0] + (i1 - i0) / rate
    out.markers = out.markers[i0:i1].copy()
    if out.plates:
        ratio = out.analog_rate / rate
        a0, a1 = int(round(i0 * ratio)), int(round(i1 * ratio))
        for p in out.plates:
            p.force, p.moment, p.cop = p.force[a0:a1].copy(), p.moment[a0:a1].copy(), p.cop[a0:a1].copy()
    out.start_time_s = float(t0)
    # events inside the recorded window but outside the kept one go; events the file places outside its own
    # data (some writers do) are not this function's business and stay.
    half = 0.5 / rate

    def inside(time_s, a, b):
        return a - half <= time_s < b - half

    t_rec_end = t[0] + T / rate
    kept_events = [e for e in out.events if inside(e.time_s, t0, t_end) or not inside(e.time_s, t[0], t_rec_end)]
    dropped = len(out.events) - len(kept_events)
    out.events = kept_events
    if dropped:
        reason += f"; {dropped} labelled events outside the kept window dropped"
    _cut_report(out, (t[i0], t[i1 - 1]), i0 / rate, (T - i1) / rate, reason)
    out.meta["cut"]["events_dropped"] = dropped
    return out


# -- whole chain --------------------------------------------------------------------------------------------

def preprocess(trial: Trial, settings: PreprocessSettings | None = None) -> Trial:
    """remove_impossible_samples -> fill_gaps -> lowpass -> to_progression_frame -> cut_turns, with ``settings``
    (defaults when None).

    Returns a new trial in the progression frame; ``meta["preprocess"]`` holds the settings used.
    """
    s = settings or PreprocessSettings()
    out = fill_gaps(remove_impossible_samples(trial), s.max_gap_s)
    out = lowpass(out, s.marker_cutoff_hz, s.plate_cutoff_hz, s.filter_order)
    out = to_progression_frame(out)
    out = cut_turns(out, s.turn_tolerance_deg, s.min_straight_s, min_speed=s.min_speed_m_s)
    out.meta["preprocess"] = asdict(s)
    return out
