"""Pelvis, legs and trunk of the synthetic subject over a time grid (progression frame, [m], [rad]).

The pelvis reference point ``P`` is the midpoint of the hip joint centres. Forward, it passes through knots
midway between the ankles at each foot strike, with a speed oscillation at step frequency (slowest at mid
single support); vertically it oscillates about the condition's hip height (lowest in double support) and is
lowered smoothly wherever a leg could not reach its ankle; laterally it sways toward the stance foot. The
pelvis rotates (yaw) with the swing leg, drops on the swing side (roll) and keeps an anterior tilt. Knees come
from the two-link leg with constant thigh and shank lengths, bending forward in the plane of the foot heading.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.ndimage import gaussian_filter1d

from pipeline.synth.anthropometry import Body
from pipeline.synth.conditions import Condition
from pipeline.synth.feet import FootTrack, rot_x, rot_y, rot_z
from pipeline.synth.schedule import Schedule

REACH = 0.9995  # a leg extends to at most this fraction of thigh + shank (knee flexion ≥ ~3.6°)
CAP_SMOOTHING_S = 0.08  # the hip is lowered over ±this where a leg runs short: gentle on the vertical GRF


def step_phase(t: np.ndarray, strike: np.ndarray) -> np.ndarray:
    """Continuous phase φ [rad], π at every foot strike: φ(strike[i]) = π i, C² between strikes.

    A C² phase keeps the sway terms (sin φ, sin 2φ) free of velocity jumps when step durations differ,
    which would otherwise show up as impulses in the ground reaction force.
    """
    knots = np.pi * np.arange(len(strike))
    spline = CubicSpline(strike, knots, bc_type="natural", extrapolate=True)
    phi = spline(t)
    if np.any(spline(t, 1) <= 0):
        from scipy.interpolate import PchipInterpolator
        phi = PchipInterpolator(strike, knots, extrapolate=True)(t)
    return phi


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def knee_position(hip: np.ndarray, ankle: np.ndarray, forward: np.ndarray, thigh: float, shank: float) -> np.ndarray:
    """Knee joint centre [T, 3] of a two-link leg, bending toward ``forward`` (law of cosines)."""
    d = ankle - hip
    D = np.linalg.norm(d, axis=1)
    if np.any(D > thigh + shank + 1e-9):
        raise ValueError("leg over-extended: the ankle is out of reach of the hip")
    a = d / D[:, None]
    n = _unit(forward - np.sum(forward * a, axis=1)[:, None] * a)
    along = (thigh**2 - shank**2 + D**2) / (2 * D)
    h = np.sqrt(np.maximum(thigh**2 - along**2, 0.0))
    return hip + along[:, None] * a + h[:, None] * n


@dataclass
class BodyTrack:
    """Joint centres [T, 3], segment rotations [T, 3, 3] and markers of the whole body over the grid."""

    pelvis_point: np.ndarray      # P, mid hip joint centres
    pelvis_rotation: np.ndarray
    trunk_rotation: np.ndarray
    hip: dict[str, np.ndarray]
    knee: dict[str, np.ndarray]
    ankle: dict[str, np.ndarray]
    feet: dict[str, FootTrack]
    markers: dict[str, np.ndarray]
    com: np.ndarray
    angles: dict[str, np.ndarray]  # sagittal hip/knee/ankle angles [rad] per side: "left_knee", …


def _pelvis_point(t, sched: Schedule, feet: dict[str, FootTrack], cond: Condition, body: Body):
    ankle_local = body.foot_points_local()["AJC"]
    ankles = {s: feet[s].point(ankle_local) for s in feet}
    # forward knots: at each strike, midway between the two ankles (interpolated onto the strike instants)
    ks = sched.strike[(sched.strike >= t[0]) & (sched.strike <= t[-1])]
    kx = np.array([0.5 * (np.interp(k, t, ankles["left"][:, 0]) + np.interp(k, t, ankles["right"][:, 0])) for k in ks])
    kx -= cond.pelvis_lag * cond.stride  # the pelvis trails the mid-foot point slightly at heel strike
    phi = step_phase(t, sched.strike)
    x = CubicSpline(ks, kx, bc_type="natural", extrapolate=True)(t) + cond.forward_amp * np.sin(2 * phi)
    y = cond.lateral_amp * np.sin(phi)
    h = cond.hip_height * body.standing_hip_height()
    z = h - cond.vertical_amp * np.cos(2 * phi - 2 * np.pi * cond.vertical_lag)
    return np.column_stack([x, y, z]), phi, ankles


def _pelvis_rotation(phi: np.ndarray, cond: Condition, body: Body) -> np.ndarray:
    yaw = -np.deg2rad(cond.pelvis_yaw_deg) * np.cos(phi)
    roll = np.deg2rad(cond.pelvis_roll_deg) * np.sin(phi)
    pitch = body.anterior_tilt + np.deg2rad(1.0) * np.sin(2 * phi)
    return rot_z(yaw) @ rot_x(roll) @ rot_y(pitch)


def _cap_height(P, R, ankles, body: Body, dt: float) -> np.ndarray:
    """Lower P's height smoothly wherever a hip could not reach its ankle (returns the new z)."""
    z = P[:, 2].copy()
    zmax = np.full_like(z, np.inf)
    for side, sign in (("left", 1), ("right", -1)):
        off = R @ (body.hip_centre_local(sign) - 0.5 * (body.hip_centre_local(1) + body.hip_centre_local(-1)))
        hip_xy = P[:, :2] + off[:, :2]
        dh = np.linalg.norm(ankles[side][:, :2] - hip_xy, axis=1)
        reach = np.sqrt(np.maximum((REACH * body.leg) ** 2 - dh**2, 0.0))
        zmax = np.minimum(zmax, ankles[side][:, 2] + reach - off[:, 2])
    excess = np.maximum(z - zmax + 1e-4, 0.0)
    if excess.max() > 0:
        smooth = gaussian_filter1d(excess, sigma=CAP_SMOOTHING_S / dt, mode="nearest")
        ok = excess > 0
        smooth *= max(1.0, float(np.max(excess[ok] / np.maximum(smooth[ok], 1e-12))))
        z = z - smooth
    return z


def _frame_from(z_axis: np.ndarray, forward: np.ndarray) -> np.ndarray:
    z = _unit(z_axis)
    x = _unit(forward - np.sum(forward * z, axis=1)[:, None] * z)
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=-1)


def body_track(t: np.ndarray, sched: Schedule, feet: dict[str, FootTrack], cond: Condition, body: Body) -> BodyTrack:
    """Everything above the feet, and all markers, over the grid ``t``."""
    dt = t[1] - t[0]
    P, phi, ankles = _pelvis_point(t, sched, feet, cond, body)
    R = _pelvis_rotation(phi, cond, body)
    P[:, 2] = _cap_height(P, R, ankles, body, dt)
    mid_local = 0.5 * (body.hip_centre_local(1) + body.hip_centre_local(-1))
    origin = P - R @ mid_local
    markers = {n: origin + R @ p for n, p in body.pelvis_markers_local().items()}
    hips, knees = {}, {}
    angles = {}
    pelvis_fwd = R[:, :, 0]
    fl = body.foot_points_local()
    for side, sign, L in (("left", 1, "L"), ("right", -1, "R")):
        hip = origin + R @ body.hip_centre_local(sign)
        Rf = feet[side].rotation()
        fwd = _unit(_unit(Rf[:, :, 0] * [1, 1, 0]) + _unit(pelvis_fwd * [1, 1, 0]))
        knee = knee_position(hip, ankles[side], fwd, body.thigh, body.shank)
        hips[side], knees[side] = hip, knee
        Rt = _frame_from(hip - knee, fwd)
        Rs = _frame_from(knee - ankles[side], fwd)
        r = body.marker_radius
        markers[L + "THI"] = knee + Rt @ np.array([0.0, sign * 0.075, 0.55 * body.thigh])
        markers[L + "KNE"] = knee + Rt @ np.array([0.0, sign * (body.knee_width / 2 + r), 0.0])
        markers[L + "TIB"] = ankles[side] + Rs @ np.array([0.0, sign * 0.06, 0.45 * body.shank])
        markers[L + "ANK"] = ankles[side] + Rs @ np.array([0.0, sign * (body.ankle_width / 2 + r), 0.0])
        markers[L + "HEE"] = feet[side].point(fl["HEE"])
        markers[L + "TOE"] = feet[side].point(fl["TOE"])
        # sagittal angles, clinical sign: hip flexion +, knee flexion +, ankle dorsiflexion +
        xs, zs = R[:, :, 0], R[:, :, 2]
        thigh_dir, shank_dir = _unit(knee - hip), _unit(ankles[side] - knee)
        angles[f"{side}_hip"] = np.arctan2(np.sum(thigh_dir * xs, 1), -np.sum(thigh_dir * zs, 1))
        angles[f"{side}_knee"] = np.pi - np.arccos(np.clip(np.sum(-thigh_dir * shank_dir, 1), -1, 1))
        angles[f"{side}_ankle"] = np.pi / 2 - np.arccos(np.clip(np.sum(-shank_dir * Rf[:, :, 0], 1), -1, 1))
    trunk_roll = -np.deg2rad(cond.trunk_roll_deg) * np.sin(phi)
    yaw_p = -np.deg2rad(cond.pelvis_yaw_deg) * np.cos(phi)
    Rtr = rot_z(0.4 * yaw_p) @ rot_x(trunk_roll) @ rot_y(np.full_like(phi, np.deg2rad(3.0)))
    for n, p in body.trunk_markers_local().items():
        markers[n] = P + Rtr @ p
    # whole-body centre of mass (Winter's segment fractions)
    m = body.MASS
    com = m["hat"] * (P + Rtr @ body.hat_com_local())
    for side in ("left", "right"):
        com = com + m["thigh"] * (hips[side] + body.COM_FRACTION["thigh"] * (knees[side] - hips[side]))
        com = com + m["shank"] * (knees[side] + body.COM_FRACTION["shank"] * (ankles[side] - knees[side]))
        com = com + m["foot"] * 0.5 * (ankles[side] + feet[side].point(fl["BALL"]))
    return BodyTrack(pelvis_point=P, pelvis_rotation=R, trunk_rotation=Rtr, hip=hips, knee=knees, ankle=ankles,
                     feet=feet, markers=markers, com=com, angles=angles)
