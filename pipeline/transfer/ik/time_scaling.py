"""Time scaling (thesis ch. 4.4.2): slow a solved trajectory uniformly to meet the URDF joint velocity limits.

After solving, the leg joint speeds are the frame-to-frame differences ``|q_k+1 - q_k| / Δt``. If one exceeds the
URDF's ``velocityLimit`` (times ``1 - velocity_margin``), the whole trajectory is slowed *uniformly*: time is
stretched by the constant factor ``s`` that brings the largest ratio to 1 (the thesis' "scaled in time by an
appropriate constant", which keeps the path and slows every joint alike). :attr:`IKResult.time_scale` is ``s``
and :attr:`IKResult.notes` says so. Note: the slowed CoG no longer satisfies the LIPM at the new timing (the ZMP
moves toward the CoG as the accelerations drop by ``s²``); a caller that needs dynamic consistency re-plans
the CoG with the stretched timing.
"""
from __future__ import annotations

import numpy as np


def time_scale(legs: np.ndarray, dt: float, t: np.ndarray, vel_limit: np.ndarray, joint_names: list, *,
               enabled: bool, velocity_margin: float) -> tuple[float, float, str, list]:
    """The uniform time-stretch of a solution (module docstring).

    ``legs``: the leg joint positions [rad], ``[N, 12]``, at the plan's step ``dt`` [s] and times ``t`` [s];
    ``vel_limit``: their URDF velocity limits [rad/s] (inf where none); ``enabled``: apply the stretch (else only
    report an excess). Returns ``(s, velocity_ratio, limiting_joint, notes)``: the factor s ≥ 1, the largest
    speed / limit of the unscaled solution, the joint where it occurs, and the note for the report (if any).
    """
    n = legs.shape[0]
    notes = []
    if n > 1:
        speed = np.abs(np.diff(legs, axis=0)) / dt  # [N-1, 12] frame-to-frame joint speeds [rad/s]
        ratio = speed / ((1.0 - velocity_margin) * vel_limit)
        kk, jj = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
        vr, joint = float(ratio[kk, jj]), joint_names[jj]
    else:
        vr, joint, kk, jj = 0.0, "", 0, 0
    scale = 1.0
    if enabled and vr > 1.0:
        scale = vr * (1.0 + 1e-9)  # the largest ratio becomes 1 - 1e-9, not 1 + rounding
        lim = vel_limit[jj]
        notes.append(f"joint velocity limit: {joint} would reach {speed[kk, jj]:.2f} rad/s (URDF limit "
                     f"{lim:.2f} rad/s) at t = {t[kk]:.2f} s; the trajectory is slowed uniformly in time by a "
                     f"factor {scale:.3f} (thesis ch. 4.4.2) — re-plan the CoG for the new timing if the LIPM "
                     f"must hold exactly")
    elif vr > 1.0:
        notes.append(f"joint velocity limit exceeded: {joint} at {vr:.2f} × its URDF limit (time scaling off)")
    return scale, vr, joint, notes
