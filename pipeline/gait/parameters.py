"""Spatio-temporal gait parameters per stride and the curves of thesis ch. 5.3 (progression frame, SI).

Definitions (thesis ch. 5.1 and Table 5-3):

- cycle time T_c [s] = time between two strikes of the same foot; cadence C = 120 / T_c [steps/min] (eq. 5.1);
- stride length [m] = forward distance between the heel at the two strikes; step length [m] = forward distance
  from the opposite heel (at its strike inside the stride) to the own heel at the closing strike; on a
  treadmill both are belt speed × time;
- step width [m] = lateral distance of the opposite footprint from the line through the two own footprints;
- forward velocity V_f = stride length / T_c [m/s] (eq. 5.2);
- foot clearance [m] = maximum heel-marker height in swing above its stance height (median height over stance);
- hip height [m] = mean height of the hip joint centres (Harrington) over the stride, and its % of the
  standing hip height (from the manifest's ``leg_length_m``, else 0.530 × stature, Drillis & Contini);
- stance, swing and double support [% of T_c].

The heel is the heel marker, else its stand-in, the ankle or the toe (:func:`pipeline.gait.feet.heel_point`).
"""
from __future__ import annotations

import warnings

import numpy as np

from pipeline.gait.feet import heel_point
from pipeline.gait.strides import Stride, normalise
from pipeline.io.landmarks import resolve
from pipeline.kinematics.joint_centres import hip_joint_centres, pelvis_frame

STANDING_HIP_FRACTION = 0.530  # hip (greater trochanter) height / stature, Drillis & Contini

PARAMETERS = {  # name: (unit, label)
    "cadence_steps_min": ("steps/min", "Cadence"),
    "cycle_time_s": ("s", "Time of cycle"),
    "stride_length_m": ("m", "Stride length"),
    "step_length_m": ("m", "Step length"),
    "step_width_m": ("m", "Step width"),
    "speed_m_s": ("m/s", "Forward velocity"),
    "foot_clearance_m": ("m", "Foot clearance"),
    "hip_height_m": ("m", "Hip height (hip joint centres)"),
    "hip_height_pct_standing": ("%", "Hip height (% of standing)"),
    "stance_pct": ("% cycle", "Stance phase"),
    "swing_pct": ("% cycle", "Swing phase"),
    "double_support_pct": ("% cycle", "Double support"),
}


def standing_hip_height(trial) -> float:
    """Standing hip joint centre height [m]: the manifest's leg length, else 0.530 × stature."""
    extra = trial.meta.get("subject_extra", {}) or {}
    if extra.get("leg_length_m"):
        return float(extra["leg_length_m"])
    return STANDING_HIP_FRACTION * float(trial.subject_height_m)


def _at(trial, x: np.ndarray, t: float) -> np.ndarray:
    """Value of a marker trajectory [T, 3] at capture time ``t`` (linear interpolation)."""
    return np.array([np.interp(t, trial.times, x[:, k]) for k in range(3)])




def belt_speed(trial, strides: list[Stride]) -> float:
    """Treadmill belt speed [m/s]: median backward heel speed over the middle half of each stance."""
    speeds = []
    for s in strides:
        heel = heel_point(trial, s.side)[:, 0]
        a, b = s.start_s + 0.25 * (s.off_s - s.start_s), s.start_s + 0.75 * (s.off_s - s.start_s)
        m = (trial.times >= a) & (trial.times <= b)
        if m.sum() >= 3:
            speeds.append(-np.nanmedian(np.gradient(heel[m], 1.0 / trial.point_rate)))
    return float(np.nanmedian(speeds)) if speeds else float("nan")


def stride_parameters(trial, stride: Stride, *, hjc: dict | None = None, standing_hip: float | None = None,
                      treadmill_speed: float | None = None) -> dict:
    """Parameters of one stride (see the module docstring), keyed as :data:`PARAMETERS`."""
    T = stride.duration_s
    own, opp = heel_point(trial, stride.side), heel_point(trial, "left" if stride.side == "right" else "right")
    h0, h1 = _at(trial, own, stride.start_s), _at(trial, own, stride.end_s)
    ho = _at(trial, opp, stride.opposite_strike_s)
    if treadmill_speed is not None:
        stride_len = treadmill_speed * T
        step_len = treadmill_speed * (stride.end_s - stride.opposite_strike_s)
    else:
        stride_len, step_len = h1[0] - h0[0], h1[0] - ho[0]
    line = h1[:2] - h0[:2]
    rel = ho[:2] - h0[:2]
    width = abs(line[0] * rel[1] - line[1] * rel[0]) / np.linalg.norm(line) if np.linalg.norm(line) > 1e-3 \
        else abs(ho[1] - 0.5 * (h0[1] + h1[1]))
    t = trial.times
    stance = (t >= stride.start_s) & (t <= stride.off_s)
    swing = (t > stride.off_s) & (t < stride.end_s)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        clearance = np.nanmax(own[swing, 2]) - np.nanmedian(own[stance, 2]) if swing.any() else np.nan
        if hjc is None:
            hjc = hip_joint_centres(trial)
        inside = (t >= stride.start_s) & (t < stride.end_s)
        hip = float(np.nanmean(0.5 * (hjc["left"][inside, 2] + hjc["right"][inside, 2])))
    standing = standing_hip if standing_hip is not None else standing_hip_height(trial)
    ds = (stride.opposite_off_s - stride.start_s) + (stride.off_s - stride.opposite_strike_s)
    return {
        "cadence_steps_min": 120.0 / T, "cycle_time_s": T, "stride_length_m": float(stride_len),
        "step_length_m": float(step_len), "step_width_m": float(width), "speed_m_s": float(stride_len / T),
        "foot_clearance_m": float(clearance), "hip_height_m": hip,
        "hip_height_pct_standing": float(100 * hip / standing) if standing else float("nan"),
        "stance_pct": 100 * (stride.off_s - stride.start_s) / T,
        "swing_pct": 100 * (stride.end_s - stride.off_s) / T,
        "double_support_pct": 100 * ds / T,
    }


def _angles_deg(trial) -> dict[str, np.ndarray]:
    """Pelvic rotation, tilt, obliquity and lateral trunk inclination [deg] over the trial."""
    _, R, _, _ = pelvis_frame(trial)
    x, y = R[:, :, 0], R[:, :, 1]
    out = {"pelvic_rotation_deg": np.degrees(np.arctan2(x[:, 1], x[:, 0])),
           "pelvic_tilt_deg": np.degrees(np.arctan2(-x[:, 2], np.hypot(x[:, 0], x[:, 1]))),  # anterior +
           "pelvic_obliquity_deg": np.degrees(np.arctan2(y[:, 2], np.hypot(y[:, 0], y[:, 1])))}  # left up +
    idx = resolve(trial.marker_names, trial.meta.get("landmarks", {}))
    names = {n.upper(): i for i, n in enumerate(trial.marker_names)}
    if "LSHO" in names and "RSHO" in names:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            pelvis = np.nanmean(trial.markers[:, [idx[n] for n in ("LASI", "RASI", "LPSI", "RPSI", "SACR")
                                                  if n in idx], :], axis=1)
        shoulders = 0.5 * (trial.markers[:, names["LSHO"]] + trial.markers[:, names["RSHO"]])
        v = shoulders - pelvis
        out["trunk_lateral_deg"] = np.degrees(np.arctan2(v[:, 1], v[:, 2]))  # leaning left +
    return out


def stride_curves(trial, stride: Stride, *, hjc: dict | None = None, standing_hip: float | None = None) -> dict:
    """Time-normalised curves [101] of one stride (Figs. 5.5-5.10), progression frame."""
    t = trial.times
    heel = heel_point(trial, stride.side)
    hjc = hjc or hip_joint_centres(trial)
    mid = 0.5 * (hjc["left"] + hjc["right"])
    standing = standing_hip if standing_hip is not None else standing_hip_height(trial)
    heel_rel = normalise(t, heel[:, 0] - mid[:, 0], stride)
    out = {"heel_forward_m": heel_rel - np.nanmean(heel_rel),                  # Fig. 5.5, centred on zero
           "heel_height_m": normalise(t, heel[:, 2], stride),                  # Fig. 5.6
           "hip_height_pct": normalise(t, 100 * mid[:, 2] / standing, stride)}  # Fig. 5.7
    try:
        for k, v in _angles_deg(trial).items():                                # Figs. 5.8-5.10
            out[k] = normalise(t, v, stride)
    except Exception:  # pelvis angles need ASIS and PSIS/sacrum; the parameters do not
        pass
    return out
