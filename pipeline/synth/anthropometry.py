"""Segment lengths, marker offsets and mass distribution of the synthetic subject, from standard anthropometry.

Lengths follow Drillis & Contini's proportions of stature (Winter, *Biomechanics and Motor Control of Human
Movement*, Fig. 4.1); masses and centre-of-mass locations follow Winter's Table 4.1; the hip joint centre
follows Harrington et al. (2007) from the pelvis width and depth. All lengths [m], masses [kg].
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Body:
    """Rigid-segment model of the subject.

    Local frames: pelvis (origin mid-ASIS, x forward, y left, z up, before anterior tilt); foot (origin at
    the heel's sole point, x along the foot, z up from the sole).
    """

    height: float = 1.85
    mass: float = 76.0

    @property
    def thigh(self) -> float:  # hip joint centre → knee joint centre
        return 0.245 * self.height

    @property
    def shank(self) -> float:  # knee joint centre → ankle joint centre
        return 0.246 * self.height

    @property
    def leg(self) -> float:
        return self.thigh + self.shank

    @property
    def foot_length(self) -> float:  # heel back → toe tip
        return 0.152 * self.height

    @property
    def foot_width(self) -> float:
        return 0.055 * self.height

    @property
    def ankle_height(self) -> float:  # ankle joint centre above the sole
        return 0.039 * self.height

    @property
    def ankle_x(self) -> float:  # ankle joint centre forward of the heel back
        return 0.19 * self.foot_length

    @property
    def ball_x(self) -> float:  # metatarsal heads (the hinge of heel rise) forward of the heel back
        return 0.73 * self.foot_length

    @property
    def asis_width(self) -> float:
        return 0.135 * self.height

    @property
    def pelvis_depth(self) -> float:  # mid-ASIS to mid-PSIS
        return 0.089 * self.height

    @property
    def knee_width(self) -> float:
        return 0.056 * self.height

    @property
    def ankle_width(self) -> float:
        return 0.040 * self.height

    @property
    def marker_radius(self) -> float:
        return 0.007

    @property
    def anterior_tilt(self) -> float:  # [rad] pelvis pitch, ASIS below PSIS
        return np.deg2rad(10.0)

    def hip_centre_local(self, side: int) -> np.ndarray:
        """Hip joint centre in the pelvis frame (Harrington 2007), ``side`` +1 left, -1 right [m]."""
        pw, pd = self.asis_width, self.pelvis_depth
        return np.array([-0.24 * pd - 0.0099, side * (0.28 * pd + 0.16 * pw + 0.0079), -0.16 * pw - 0.04 * pd - 0.0071])

    def pelvis_markers_local(self) -> dict[str, np.ndarray]:
        hw, d = self.asis_width / 2, self.pelvis_depth
        return {"LASI": np.array([0.0, hw, 0.0]), "RASI": np.array([0.0, -hw, 0.0]),
                "LPSI": np.array([-d, 0.045, 0.0]), "RPSI": np.array([-d, -0.045, 0.0])}

    def foot_points_local(self) -> dict[str, np.ndarray]:
        """Foot points in the foot frame: joint centre, heel/ball/toe on the sole, HEE and TOE markers."""
        r = self.marker_radius
        return {"AJC": np.array([self.ankle_x, 0.0, self.ankle_height]),
                "HEEL": np.zeros(3), "BALL": np.array([self.ball_x, 0.0, 0.0]),
                "TIP": np.array([self.foot_length, 0.0, 0.0]),
                "HEE": np.array([0.0, 0.0, 0.035]), "TOE": np.array([self.ball_x, 0.0, 0.025 + r])}

    def trunk_markers_local(self) -> dict[str, np.ndarray]:
        """Trunk markers in the trunk frame (origin mid hip joint centres, z up along the trunk) [m]."""
        s = self.height / 1.85
        return {"C7": s * np.array([-0.09, 0.0, 0.62]), "T10": s * np.array([-0.13, 0.0, 0.36]),
                "CLAV": s * np.array([0.08, 0.0, 0.56]), "STRN": s * np.array([0.11, 0.0, 0.42]),
                "LSHO": s * np.array([-0.03, 0.19, 0.58]), "RSHO": s * np.array([-0.03, -0.19, 0.58])}

    # Winter's Table 4.1: mass fraction, and CoM position as a fraction of the segment from its proximal end
    MASS = {"foot": 0.0145, "shank": 0.0465, "thigh": 0.100, "hat": 0.678}
    COM_FRACTION = {"shank": 0.433, "thigh": 0.433}

    def hat_com_local(self) -> np.ndarray:
        """Head-arms-trunk centre of mass in the trunk frame [m]."""
        return np.array([0.0, 0.0, 0.34 * self.height / 1.85])

    def standing_hip_height(self, stance_width: float = 0.10) -> float:
        """Hip joint centre height [m] standing with straight legs, ankles ``stance_width`` apart."""
        hip_half = self.hip_centre_local(1)[1]
        lateral = hip_half - stance_width / 2
        return float(np.sqrt(self.leg ** 2 - lateral ** 2) + self.ankle_height)
