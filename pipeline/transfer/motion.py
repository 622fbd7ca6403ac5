"""A robot walk as one motion clip for downstream tools (humanoid motion-tracking trainers, viewers): the
generated walk (``walk/1``: ``t``, ``q``) resampled at a chosen rate, with every link's pose and velocity from
forward kinematics. The file format (schema ``motion/1``) and a plain-numpy loader are in docs/formats.md.

Resampling interpolates the configuration on its Lie group (``pinocchio.interpolate``: the root's position
linearly, its orientation by slerp, the joints linearly); velocities are the configuration's central
differences (``pinocchio.difference``, one-sided at the ends) mapped to each link by Pinocchio's frame
velocity (world-aligned, at the link's origin).

Frames and units: world frame of DESIGN §3 (x forward, y left, z up, floor z = 0); metres, radians, seconds;
quaternions as noted per key (``root_quat_xyzw``, ``body_quat_xyzw``: x, y, z, w; ``body_quat_w``: w, x, y, z,
the order Isaac Lab-based trainers read).
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin

DEFAULT_RATE_HZ = 50.0


def resample_configurations(model: pin.Model, t: np.ndarray, q: np.ndarray, rate_hz: float
                            ) -> tuple[np.ndarray, np.ndarray]:
    """(times [s], configurations) of ``q`` (sampled at ``t``) every ``1 / rate_hz`` s from ``t[0]`` to
    ``t[-1]``, interpolated on the configuration's Lie group."""
    if not (np.isfinite(rate_hz) and rate_hz > 0):
        raise ValueError(f"the rate must be a positive number of frames per second, not {rate_hz}")
    t = np.asarray(t, float)
    n = int(np.floor((t[-1] - t[0]) * rate_hz + 1e-9)) + 1
    out_t = t[0] + np.arange(n) / rate_hz
    k = np.clip(np.searchsorted(t, out_t, side="right") - 1, 0, len(t) - 2)
    out = np.empty((n, model.nq))
    for i, (ki, ti) in enumerate(zip(k, out_t)):
        a = float(np.clip((ti - t[ki]) / (t[ki + 1] - t[ki]), 0.0, 1.0))
        # a frame within a nanosecond of a sample is that sample (the clock's rounding, not a motion)
        if abs(ti - t[ki]) <= 1e-9:
            a = 0.0
        elif abs(t[ki + 1] - ti) <= 1e-9:
            a = 1.0
        out[i] = q[ki] if a == 0.0 else q[ki + 1] if a == 1.0 else pin.interpolate(model, q[ki], q[ki + 1], a)
    return out_t, out


def configuration_velocities(model: pin.Model, q: np.ndarray, dt: float) -> np.ndarray:
    """Generalised velocities (nv per frame) of configurations ``q`` sampled every ``dt`` [s]: central
    differences on the Lie group, one-sided at the ends."""
    n = len(q)
    v = np.zeros((n, model.nv))
    if n < 2:
        return v
    for i in range(n):
        a, b = max(i - 1, 0), min(i + 1, n - 1)
        v[i] = pin.difference(model, q[a], q[b]) / ((b - a) * dt)
    return v


def motion_clip(model: pin.Model, t: np.ndarray, q: np.ndarray, rate_hz: float = DEFAULT_RATE_HZ) -> dict:
    """The arrays of a ``motion/1`` file (docs/formats.md) of the walk ``(t, q)`` at ``rate_hz``."""
    ts, qs = resample_configurations(model, t, q, rate_hz)
    vs = configuration_velocities(model, qs, 1.0 / rate_hz)
    joints = [j for j in range(2, model.njoints) if model.joints[j].nq == 1]   # 0 universe, 1 free flyer
    iq = np.array([model.joints[j].idx_q for j in joints], dtype=int)
    iv = np.array([model.joints[j].idx_v for j in joints], dtype=int)
    # the links; the first is the free flyer's (the root: its pose is q[:7])
    bodies = [f for f in range(model.nframes) if model.frames[f].type == pin.FrameType.BODY]
    data = model.createData()
    n, nb = len(ts), len(bodies)
    pos, quat = np.zeros((n, nb, 3)), np.zeros((n, nb, 4))
    lin, ang = np.zeros((n, nb, 3)), np.zeros((n, nb, 3))
    for i in range(n):
        pin.forwardKinematics(model, data, qs[i], vs[i])
        pin.updateFramePlacements(model, data)
        for b, f in enumerate(bodies):
            M = data.oMf[f]
            pos[i, b] = M.translation
            quat[i, b] = pin.Quaternion(M.rotation).coeffs()          # x, y, z, w
            vel = pin.getFrameVelocity(model, data, f, pin.LOCAL_WORLD_ALIGNED)
            lin[i, b], ang[i, b] = vel.linear, vel.angular
    root_quat = qs[:, 3:7].copy()
    root_quat /= np.linalg.norm(root_quat, axis=1, keepdims=True)
    return {
        "fps": np.float64(rate_hz),
        "root_body": np.str_(model.frames[bodies[0]].name),
        "root_pos": qs[:, :3], "root_quat_xyzw": root_quat,
        "root_lin_vel_w": lin[:, 0], "root_ang_vel_w": ang[:, 0],
        "joint_names": np.array([model.names[j] for j in joints]),
        "joint_pos": qs[:, iq], "joint_vel": vs[:, iv],
        "body_names": np.array([model.frames[f].name for f in bodies]),
        "body_pos_w": pos, "body_quat_xyzw": quat, "body_quat_w": quat[..., [3, 0, 1, 2]],
        "body_lin_vel_w": lin, "body_ang_vel_w": ang,
    }
