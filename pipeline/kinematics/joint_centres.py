"""Joint centres from skin markers (progression or lab frame, [m]).

Hip joint centres follow Harrington et al. (2007), "Prediction of the hip joint centre in adults, children,
and patients with cerebral palsy based on magnetic resonance imaging", J. Biomech. 40(3):595-602,
doi:10.1016/j.jbiomech.2006.02.003: in the pelvis frame (origin mid-ASIS, y toward LASI, x forward in the
ASIS-PSIS plane, z up), with PW the inter-ASIS distance and PD the mid-ASIS to mid-PSIS depth, both in mm,

    x = -0.24 PD - 9.9,   y = ±(0.28 PD + 0.16 PW + 7.9),   z = -0.16 PW - 0.04 PD - 7.1   [mm].
"""
from __future__ import annotations

import warnings

import numpy as np

from pipeline.errors import MissingLandmarkError
from pipeline.io.landmarks import resolve


def _seen(trial) -> np.ndarray:
    return np.isfinite(trial.markers).any(axis=(0, 2))


def pelvis_frame(trial) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Pelvis origin (mid-ASIS) [T, 3], rotation [T, 3, 3] (columns x, y, z), PW [T] and PD [T] in metres.

    The posterior point is the mid-PSIS, or the sacral marker when the PSIS markers are absent.
    """
    idx = resolve(trial.marker_names, trial.meta.get("landmarks", {}), _seen(trial))
    src = trial.source or None
    for need in ("LASI", "RASI"):
        if need not in idx:
            raise MissingLandmarkError(src, f"landmark {need} not found: the hip joint centre needs both ASIS markers")
    m = trial.markers
    lasi, rasi = m[:, idx["LASI"]], m[:, idx["RASI"]]
    if "LPSI" in idx and "RPSI" in idx:
        back = 0.5 * (m[:, idx["LPSI"]] + m[:, idx["RPSI"]])
    elif "SACR" in idx:
        back = m[:, idx["SACR"]]
    else:
        raise MissingLandmarkError(src, "landmark LPSI/RPSI (or SACR) not found: the hip joint centre needs a "
                                        "posterior pelvis marker")
    origin = 0.5 * (lasi + rasi)
    y = lasi - rasi
    pw = np.linalg.norm(y, axis=1)
    y = y / pw[:, None]
    d = origin - back
    x = d - np.sum(d * y, axis=1)[:, None] * y
    pd = np.linalg.norm(x, axis=1)
    x = x / pd[:, None]
    z = np.cross(x, y)
    return origin, np.stack([x, y, z], axis=-1), pw, pd


def hip_joint_centres(trial) -> dict[str, np.ndarray]:
    """``{"left": [T, 3], "right": [T, 3]}`` hip joint centres [m] by Harrington's regression.

    PW and PD are taken as their medians over the trial (the pelvis is rigid), so marker noise does not
    make the joint centres wobble.
    """
    origin, R, pw, pd = pelvis_frame(trial)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        PW, PD = 1e3 * np.nanmedian(pw), 1e3 * np.nanmedian(pd)
    out = {}
    for side, s in (("left", 1.0), ("right", -1.0)):
        local = 1e-3 * np.array([-0.24 * PD - 9.9, s * (0.28 * PD + 0.16 * PW + 7.9), -0.16 * PW - 0.04 * PD - 7.1])
        out[side] = origin + R @ local
    return out
