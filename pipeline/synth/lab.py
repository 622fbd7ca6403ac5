"""The synthetic Vicon lab: passes of a subject through a capture volume with two force plates.

Lab frame (Vicon's convention, as in the thesis): X lateral, Y along the walkway, Z up, origin on the floor
at the walkway centre. Passes alternate direction (+Y, then −Y), as a subject walks back and forth. Two
force plates (1.2 m × 0.6 m each, type 2, origin 40 mm below the surface) lie side by side along the walkway
with their seam on its centre line, so each foot loads its own plate.

Sampling: the subject is simulated at the analog rate (1000 Hz); markers are every tenth sample (100 Hz).
Capture starts at a random frame, so that event times are true capture times.
"""
from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np

from pipeline.synth.anthropometry import Body
from pipeline.synth.body import BodyTrack, body_track
from pipeline.synth.conditions import Condition
from pipeline.synth.feet import foot_track
from pipeline.synth.kinetics import FootLoads, cop_fraction, foot_loads, region_times, smooth_com
from pipeline.synth.schedule import Schedule, make_schedule
from pipeline.trial import Event, ForcePlate, Trial

log = logging.getLogger(__name__)

POINT_RATE = 100.0
ANALOG_RATE = 1000.0
MARKER_NOISE_M = 0.0005
FORCE_NOISE_N = 0.3
MOMENT_NOISE_NM = 0.03
VOLUME_HALF_LENGTH = 1.9       # the pelvis is captured while |Y| < this [m]
PLATE_LENGTH, PLATE_WIDTH = 1.2, 0.6
PLATE_ORIGIN = np.array([0.0, 0.0, 0.040])  # FORCE_PLATFORM:ORIGIN, sensor below the surface centre [m]
MARKER_ORDER = ["LASI", "RASI", "LPSI", "RPSI", "LTHI", "LKNE", "LTIB", "LANK", "LHEE", "LTOE",
                "RTHI", "RKNE", "RTIB", "RANK", "RHEE", "RTOE", "C7", "T10", "CLAV", "STRN", "LSHO", "RSHO"]


def plate_corners() -> list[np.ndarray]:
    """Corners [4, 3] in the lab frame of the two plates (X<0 and X>0 of the centre line).

    Corner order makes the plate's own z axis point down, as on an AMTI plate.
    """
    out = []
    for x0, x1 in ((-PLATE_WIDTH, 0.0), (0.0, PLATE_WIDTH)):
        y0, y1 = -PLATE_LENGTH / 2, PLATE_LENGTH / 2
        out.append(np.array([[x1, y1, 0.0], [x0, y1, 0.0], [x0, y0, 0.0], [x1, y0, 0.0]])[[3, 2, 1, 0]])
    return out


def lab_rotation(direction: int) -> np.ndarray:
    """Progression → lab rotation for a pass walking toward +Y (direction +1) or −Y (−1)."""
    if direction > 0:
        return np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    return np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])


@dataclass
class Pass:
    """One simulated pass: the lab-frame trial, the clean signals and the ground truth."""

    trial: Trial
    truth: dict
    clean_markers: np.ndarray          # [T, M, 3] lab frame, no noise, no gaps, at the point rate
    joint_centres: dict[str, np.ndarray] = field(default_factory=dict)  # lab frame, point rate
    track: BodyTrack | None = None
    loads: FootLoads | None = None
    schedule: Schedule | None = None
    t_analog: np.ndarray | None = None
    to_lab: np.ndarray | None = None
    offset: np.ndarray | None = None
    window: tuple[int, int] = (0, 0)  # capture window on the simulation grid (analog samples)


def _window(P_lab_y: np.ndarray, t: np.ndarray) -> tuple[int, int]:
    inside = np.abs(P_lab_y) < VOLUME_HALF_LENGTH
    idx = np.flatnonzero(inside)
    if idx.size == 0:
        raise ValueError("the pass never enters the capture volume")
    return int(idx[0]), int(idx[-1]) + 1


def simulate_pass(cond: Condition, body: Body, seed: int, direction: int = 1, *, first_frame: int | None = None,
                  gaps: bool = True, pass_z: dict[str, float] | None = None) -> Pass:
    """Simulate one pass of ``cond`` through the lab, walking toward ``direction`` (±1) along Y."""
    rng = np.random.default_rng(seed)
    n_strides = int(np.ceil((2 * VOLUME_HALF_LENGTH + 3.0) / cond.stride)) + 2
    x0 = -VOLUME_HALF_LENGTH - 1.8 - rng.uniform(0, cond.stride)  # steady walking well before the volume
    sched = make_schedule(cond, rng, n_strides, x0=x0, t0=0.0, pass_z=pass_z)
    dt = 1.0 / ANALOG_RATE
    t = np.arange(np.ceil(sched.strike[1] / dt), np.floor(sched.strike[-1] / dt)) * dt
    feet, swings = {}, {}
    for side in ("left", "right"):
        feet[side], swings[side] = foot_track(t, sched, side, cond, body)
    track = body_track(t, sched, feet, cond, body)
    com = smooth_com(t, track.com)
    loads = foot_loads(t, com, sched, cond, body)

    R = lab_rotation(direction)
    lateral_offset = rng.normal(0.0, 0.005)
    offset = np.array([lateral_offset * direction, 0.0, 0.0])
    to_lab = lambda p: p @ R.T + offset
    # the capture window, on whole marker frames
    P_lab = to_lab(track.pelvis_point)
    a, b = _window(P_lab[:, 1], t)
    step = int(round(ANALOG_RATE / POINT_RATE))
    a = int(np.ceil(a / step) * step)
    b = a + ((b - a) // step) * step
    if first_frame is None:
        first_frame = int(rng.integers(20, 400))
    t0 = t[a]
    start_time = (first_frame - 1) / POINT_RATE
    shift = start_time - t0  # simulation time → capture time

    # markers
    clean = np.stack([to_lab(track.markers[n][a:b:step]) for n in MARKER_ORDER], axis=1)
    markers = clean + rng.normal(0.0, MARKER_NOISE_M, clean.shape)
    gap_log = []
    if gaps:
        n = markers.shape[0]
        for _ in range(3):  # a few short gaps (≤ 0.08 s) that preprocessing fills
            k = int(rng.integers(0, len(MARKER_ORDER)))
            g0 = int(rng.integers(5, n - 15))
            glen = int(rng.integers(2, 9))
            markers[g0:g0 + glen, k] = np.nan
            gap_log.append({"marker": MARKER_ORDER[k], "start_frame": g0, "frames": glen})
        k = MARKER_ORDER.index("STRN")  # and one long one (0.3 s) that must stay a gap
        g0 = int(rng.integers(5, n - 40))
        markers[g0:g0 + 30, k] = np.nan
        gap_log.append({"marker": "STRN", "start_frame": g0, "frames": 30})

    # plates: each foot's load goes to the plate under its CoP
    corners = plate_corners()
    N = b - a
    pf = [np.zeros((N, 3)) for _ in corners]
    pm = [np.zeros((N, 3)) for _ in corners]
    for side in ("left", "right"):
        F = loads.force[side][a:b] @ R.T
        cop = to_lab(np.nan_to_num(loads.cop[side][a:b]))
        on = np.isfinite(loads.cop[side][a:b, 0]) & (np.linalg.norm(F, axis=1) > 0)
        tz = loads.free_moment[side][a:b]
        for k, c in enumerate(corners):
            lo, hi = c.min(0), c.max(0)
            inside = on & np.all((cop[:, :2] >= lo[:2]) & (cop[:, :2] <= hi[:2]), axis=1)
            centre = c.mean(0)
            pf[k][inside] += F[inside]
            pm[k][inside] += np.cross(cop[inside] - centre, F[inside]) + tz[inside, None] * np.array([0, 0, 1.0])
    plates = []
    for k, c in enumerate(corners):
        force = pf[k] + rng.normal(0.0, FORCE_NOISE_N, pf[k].shape)
        moment = pm[k] + rng.normal(0.0, MOMENT_NOISE_NM, pm[k].shape)
        with np.errstate(invalid="ignore", divide="ignore"):
            cop = c.mean(0) + np.cross([0, 0, 1.0], moment) / force[:, 2:3]
        cop[np.abs(force[:, 2]) < 20.0] = np.nan
        plates.append(ForcePlate(force=force, moment=moment, cop=cop, corners=c, origin=PLATE_ORIGIN.copy(),
                                 type=2, name=f"plate {k + 1}"))

    # events inside the capture window, in capture time
    t_lo, t_hi = t[a], t[b - 1]
    events = []
    for i, side in enumerate(sched.side):
        for kind, tt in (("foot_strike", sched.strike[i]), ("foot_off", sched.off[i])):
            if np.isfinite(tt) and t_lo <= tt <= t_hi:
                events.append(Event(round(float(tt + shift), 6), side, kind))
    trial = Trial(markers=markers, marker_names=list(MARKER_ORDER), point_rate=POINT_RATE, start_time_s=start_time,
                  analog_rate=ANALOG_RATE, plates=plates, events=events, subject_height_m=body.height,
                  subject_mass_kg=body.mass, frame="lab", log=["synthetic pass"])
    truth = _truth(cond, body, sched, track, loads, swings, t, a, b, shift, direction, plates, gap_log, seed,
                   first_frame, R, offset)
    jc = {}
    for side, L in (("left", "L"), ("right", "R")):
        jc[L + "HJC"] = to_lab(track.hip[side][a:b:step])
        jc[L + "KJC"] = to_lab(track.knee[side][a:b:step])
        jc[L + "AJC"] = to_lab(track.ankle[side][a:b:step])
    jc["COM"] = to_lab(com[a:b:step])
    return Pass(trial=trial, truth=truth, clean_markers=clean, joint_centres=jc, track=track, loads=loads,
                schedule=sched, t_analog=t, to_lab=R, offset=offset, window=(a, b))


def _truth(cond, body, sched, track, loads, swings, t, a, b, shift, direction, plates, gap_log, seed, first_frame,
           R, offset) -> dict:
    """Ground truth of a pass: events, per-stride parameters (right strike to right strike), CoP regions."""
    t_lo, t_hi = t[a], t[b - 1]
    in_win = lambda x: t_lo <= x <= t_hi
    standing = body.standing_hip_height()
    hip_mid = track.pelvis_point
    strides = []
    rs = [i for i, s in enumerate(sched.side) if s == "right"]
    clearance = {s: dict(v) for s, v in swings.items()}
    for i, j in zip(rs[:-1], rs[1:]):
        if not (in_win(sched.strike[i]) and in_win(sched.strike[j])):
            continue
        T = sched.strike[j] - sched.strike[i]
        m = (t >= sched.strike[i]) & (t < sched.strike[j])
        left = i + 1  # the left strike inside this stride
        stance = (sched.off[i] - sched.strike[i]) / T
        ds1 = (sched.off[i - 1] - sched.strike[i]) / T
        ds2 = (sched.off[i] - sched.strike[left]) / T
        strides.append({
            "side": "right", "start_s": round(sched.strike[i] + shift, 6), "end_s": round(sched.strike[j] + shift, 6),
            "cycle_time_s": T, "cadence_steps_min": 120.0 / T,
            "stride_length_m": float(sched.heel[j, 0] - sched.heel[i, 0]),
            "step_length_m": float(sched.heel[j, 0] - sched.heel[left, 0]),
            "step_width_m": float(abs(sched.heel[left, 1] - 0.5 * (sched.heel[i, 1] + sched.heel[j, 1]))),
            "speed_m_s": float((sched.heel[j, 0] - sched.heel[i, 0]) / T),
            "stance_pct": 100 * stance, "swing_pct": 100 * (1 - stance), "double_support_pct": 100 * (ds1 + ds2),
            "foot_clearance_m": clearance["right"].get(j, float("nan")),
            "hip_height_m": float(hip_mid[m, 2].mean()),
            "hip_height_pct_standing": float(100 * hip_mid[m, 2].mean() / standing),
        })
    stances = []
    for i, side in enumerate(sched.side):
        s, f = sched.strike[i], sched.off[i]
        if not (np.isfinite(f) and in_win(s) and in_win(f)):
            continue
        m = (t >= s) & (t <= f)
        u = cop_fraction((t[m] - s) / (f - s), cond, body)
        rear, mid, fore = region_times(u)
        heel_lab = sched.heel[i] @ R.T + offset
        stances.append({"side": side, "foot_strike_s": round(s + shift, 6), "foot_off_s": round(f + shift, 6),
                        "heel_lab_m": heel_lab.tolist(), "yaw_rad": float(sched.yaw[i]),
                        "rear_pct": 100 * rear, "mid_pct": 100 * mid, "fore_pct": 100 * fore})
    return {
        "schema": "synth-truth/1", "condition": cond.name, "seed": seed, "direction": "+Y" if direction > 0 else "-Y",
        "first_frame": first_frame, "point_rate_hz": POINT_RATE, "analog_rate_hz": ANALOG_RATE,
        "subject": {"height_m": body.height, "mass_kg": body.mass, "leg_length_m": body.leg,
                    "foot_length_m": body.foot_length, "standing_hip_height_m": standing,
                    "thigh_m": body.thigh, "shank_m": body.shank, "asis_breadth_m": body.asis_width,
                    "knee_width_m": body.knee_width, "ankle_width_m": body.ankle_width},
        "events": [{"side": e_side, "kind": kind, "time_s": round(float(tt + shift), 6)}
                   for i, e_side in enumerate(sched.side)
                   for kind, tt in (("foot_strike", sched.strike[i]), ("foot_off", sched.off[i]))
                   if np.isfinite(tt) and in_win(tt)],
        "strides": strides, "stances": stances,
        "plates": [{"corners_m": p.corners.tolist(), "origin_m": p.origin.tolist()} for p in plates],
        "gaps": gap_log,
        "lab_from_progression": R.tolist(), "lab_offset_m": offset.tolist(),
        "targets": {"cadence": cond.cadence, "stride_m": cond.stride, "clearance_m": cond.clearance,
                    "hip_height_fraction": cond.hip_height, "speed_m_s": cond.speed, "step_width_m": cond.step_width,
                    "stance": cond.stance, "cop_dwell": list(cond.cop_dwell)},
    }
