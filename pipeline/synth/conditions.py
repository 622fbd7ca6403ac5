"""Walking conditions of the synthetic lab, with the thesis' measurements as defaults (Tables 5-3, 5-4).

Each value is a mean and a stride-to-stride standard deviation. The thesis reports its SDs over several
trials; the generator draws each stride from N(mean, SD) clipped at ±1.5 SD (seeded), so the trial-level
spread resembles the thesis' while no single stride is implausible.
"""
from __future__ import annotations

from dataclasses import dataclass, replace


@dataclass(frozen=True)
class Condition:
    """Gait parameters of one walking condition.

    cadence [steps/min], stride length [m], foot clearance (max heel-marker height in swing above its stance
    height) [m], hip height [fraction of standing hip height], step width (lateral distance between the heels)
    [m], stance [fraction of the cycle]; CoP dwell [fraction of stance in the rear, mid, fore foot thirds].
    """

    name: str
    cadence: float
    cadence_sd: float
    stride: float
    stride_sd: float
    clearance: float
    clearance_sd: float
    hip_height: float
    step_width: float
    step_width_sd: float
    stance: float
    cop_dwell: tuple[float, float, float]
    # foot kinematics
    strike_pitch_deg: float      # foot pitch at initial contact (toe up +)
    flat_foot_at: float          # fraction of stance when the sole becomes flat
    heel_rise_at: float          # fraction of stance when the heel leaves the floor
    off_pitch_deg: float         # foot pitch at foot off (toe down −)
    clearance_peak_at: float     # fraction of swing where the heel is highest
    toe_out_deg: float = 5.0     # foot progression angle
    # body sway amplitudes
    vertical_amp: float = 0.02   # hip height oscillation at step frequency [m]
    forward_amp: float = 0.015   # forward position oscillation at step frequency [m]
    lateral_amp: float = 0.025   # lateral sway at stride frequency [m]
    pelvis_yaw_deg: float = 5.0
    pelvis_roll_deg: float = 4.0
    trunk_roll_deg: float = 2.0
    vertical_lag: float = 0.0     # delay of the lowest hip point after foot strike [fraction of a step]
    swing_reach: float = 0.0      # forward overshoot of the swinging heel before it lands (retraction) [m]
    pelvis_lag: float = 0.017      # pelvis behind the mid-ankle point at foot strike [fraction of stride]
    cop_lateral: tuple[float, float] = (0.004, -0.008)  # CoP lateral offset from the foot axis, heel → toe [m]

    @property
    def speed(self) -> float:
        return self.stride * self.cadence / 120.0

    @property
    def cycle_time(self) -> float:
        return 120.0 / self.cadence

    @property
    def double_support(self) -> float:
        """Total double support [fraction of the cycle] of a symmetric gait: 2 (stance − ½)."""
        return 2.0 * (self.stance - 0.5)

    def with_(self, **kw) -> "Condition":
        return replace(self, **kw)


ROBOT_LIKE = Condition(
    name="robot-like", cadence=120.2, cadence_sd=7.8, stride=0.503, stride_sd=0.078, clearance=0.134,
    clearance_sd=0.047, hip_height=0.883, step_width=0.073, step_width_sd=0.024, stance=0.62,
    cop_dwell=(0.382, 0.544, 0.074), strike_pitch_deg=3.0, flat_foot_at=0.05, heel_rise_at=0.93,
    off_pitch_deg=-6.0, clearance_peak_at=0.45, toe_out_deg=3.0, vertical_amp=0.012, vertical_lag=0.1,
    forward_amp=0.006,
    lateral_amp=0.035, pelvis_yaw_deg=3.0, pelvis_roll_deg=3.0, trunk_roll_deg=3.0, cop_lateral=(0.002, -0.002))

NORMAL = Condition(
    name="normal", cadence=101.8, cadence_sd=9.2, stride=1.187, stride_sd=0.137, clearance=0.211,
    clearance_sd=0.069, hip_height=0.979, step_width=0.067, step_width_sd=0.020, stance=0.59,
    cop_dwell=(0.32, 0.24, 0.44), strike_pitch_deg=18.0, flat_foot_at=0.14, heel_rise_at=0.72,
    off_pitch_deg=-50.0, clearance_peak_at=0.22, toe_out_deg=6.0, vertical_amp=0.03, vertical_lag=0.12,
    forward_amp=0.018, lateral_amp=0.022, pelvis_yaw_deg=5.0, pelvis_roll_deg=4.0, trunk_roll_deg=1.5,
    pelvis_lag=-0.02)

CONDITIONS = {c.name: c for c in (ROBOT_LIKE, NORMAL)}
