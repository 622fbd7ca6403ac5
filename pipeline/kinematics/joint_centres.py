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
from pipeline.io.landmarks import missing_hint, present


def pelvis_frame(trial) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Pelvis origin (mid-ASIS) [T, 3], rotation [T, 3, 3] (columns x, y, z), PW [T] and PD [T] in metres.

    The posterior point is the mid-PSIS, or the sacral marker in the frames where a PSIS marker is missing
    (either is enough: a lab may place one, the other, or both and lose one).
    """
    idx = present(trial)
    src = trial.source or None
    for need in ("LASI", "RASI"):
        if need not in idx:
            raise MissingLandmarkError(src, f"landmark {need} not found: the hip joint centre needs both ASIS "
                                            f"markers; {missing_hint(trial.marker_names, need)}")
    m = trial.markers
    lasi, rasi = m[:, idx["LASI"]], m[:, idx["RASI"]]
    nan = np.full((len(m), 3), np.nan)
    psis = 0.5 * (m[:, idx["LPSI"]] + m[:, idx["RPSI"]]) if "LPSI" in idx and "RPSI" in idx else nan
    sacr = m[:, idx["SACR"]] if "SACR" in idx else nan
    back = np.where(np.isfinite(psis).all(axis=1)[:, None], psis, sacr)
    if "SACR" not in idx and not ("LPSI" in idx and "RPSI" in idx):
        raise MissingLandmarkError(src, "landmark LPSI/RPSI (or SACR) not found: the hip joint centre needs a "
                                        f"posterior pelvis marker; {missing_hint(trial.marker_names, 'SACR')}")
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


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def leg_joint_centres(trial, *, knee_width_m: float | None = None, ankle_width_m: float | None = None,
                      marker_radius_m: float = 0.007) -> dict[str, np.ndarray]:
    """Hip, knee and ankle joint centres, heel and toe points, per side: ``{"LHJC": [T, 3], …}`` [m].

    Knee and ankle centres lie medial to the lateral KNE / ANK markers by half the joint width plus the marker
    radius, along the normal of the leg plane (hip, knee, ankle centres), found by a few fixed-point passes
    starting from the plane through the markers. Widths come from the arguments, else the manifest
    (``knee_width_m``, ``ankle_width_m``), else anthropometry (0.056 and 0.040 × stature).
    Heel and toe points are the HEE and TOE markers (a heel the file lacks placed on the ankle and toe markers:
    :func:`pipeline.gait.feet.foot_landmark`).
    """
    extra = trial.meta.get("subject_extra", {}) or {}
    h = float(trial.subject_height_m) if np.isfinite(trial.subject_height_m) else 1.75
    kw = knee_width_m or extra.get("knee_width_m") or 0.056 * h
    aw = ankle_width_m or extra.get("ankle_width_m") or 0.040 * h
    from pipeline.gait.feet import foot_landmark
    from pipeline.io.landmarks import landmark

    hjc = hip_joint_centres(trial)
    out = {}
    for side, s in (("left", "L"), ("right", "R")):
        kne, ank = landmark(trial, s + "KNE"), foot_landmark(trial, side, "ANK")
        hip = hjc[side]
        lateral_sign = 1.0 if side == "left" else -1.0
        kjc, ajc = kne, ank
        for _ in range(4):
            n = _unit(np.cross(kjc - hip, ajc - kjc))  # normal of the leg plane
            # orient it laterally: for the left leg toward +y of the pelvis (left), for the right toward −y
            pelvis_left = _unit(hjc["left"] - hjc["right"])
            n *= np.sign(np.sum(n * pelvis_left, axis=1, keepdims=True)) * lateral_sign
            kjc = kne - (kw / 2 + marker_radius_m) * n
            ajc = ank - (aw / 2 + marker_radius_m) * n
        out[s + "HJC"], out[s + "KJC"], out[s + "AJC"] = hip, kjc, ajc
        out[s + "HEE"], out[s + "TOE"] = foot_landmark(trial, side, "HEE"), foot_landmark(trial, side, "TOE")
    return out
