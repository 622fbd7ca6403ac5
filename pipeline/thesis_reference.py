"""The thesis' reference values, in one place (../shared/seed/thesis.txt): the figures our measurements are put
beside. Nothing here is a setting of the pipeline; a module that compares with the thesis imports its value from
here.

- **Asti**, the thesis' robot (ch. 6.1, App. A: "1.28 m tall, 73 Kg of mass"; foot 7.3.2: "16 cm × 22 cm"):
  :data:`ASTI_HEIGHT_M`, :data:`ASTI_MASS_KG`, :data:`ASTI_FOOT_M`; its leg length is not given, so
  :data:`ASTI_LEG_M` = :data:`ASTI_LEG_RATIO` × height, the leg-to-stature ratio of Winter's anthropometry (an
  estimate).
- **Table 5-3** (subject 1.85 m, 76 kg): per gait parameter and condition, (mean, SD) (:data:`TABLE_5_3`); hip
  height there is the pelvis section height. **Table 5-4**: % of stance with the CoP in each third of the foot
  (:data:`TABLE_5_4`).
- **Table 6-1**: the range of the single demonstration on Asti (:data:`TABLE_6_1`; cadence in steps/min, the
  table's "steps/m" is a typo; lengths [m], speeds [m/s]).
- **Chapter 7**, the adaptive-locomotion experiments on Asti: the figures each experiment reports beside its own
  (``CH7_*``).

SI units (lengths [m], masses [kg], forces [N]), except where a name says otherwise (``_pct``, ``_deg``, cadence
in steps/min).
"""
from __future__ import annotations

# -- Asti --------------------------------------------------------------------------------------------------------
ASTI_HEIGHT_M = 1.28
ASTI_MASS_KG = 73.0
ASTI_FOOT_M = (0.22, 0.16)        # Asti's foot, length × width (thesis 7.3.2: "16 cm × 22 cm")
ASTI_LEG_RATIO = 0.53             # Winter's anthropometry: leg length (greater trochanter to floor) / height
ASTI_LEG_M = ASTI_LEG_RATIO * ASTI_HEIGHT_M   # an estimate: the thesis does not give Asti's leg length

# -- chapter 5: the human gait ------------------------------------------------------------------------------------
# Table 5-3 (subject 1.85 m, 76 kg): mean, SD per condition; hip height there is the pelvis section height
TABLE_5_3 = {
    "cadence_steps_min": {"normal": (101.8, 9.2), "robot-like": (120.2, 7.8)},
    "cycle_time_s": {"normal": (1.2, 0.1), "robot-like": (1.00, 0.06)},
    "stride_length_m": {"normal": (1.187, 0.137), "robot-like": (0.503, 0.078)},
    "foot_clearance_m": {"normal": (0.211, 0.069), "robot-like": (0.134, 0.047)},
    "hip_height_m": {"normal": (1.055, 0.009), "robot-like": (0.957, 0.005)},
    "hip_height_pct_standing": {"normal": (97.9, 0.8), "robot-like": (88.3, 0.5)},
    "speed_m_s": {"normal": (1.0, 0.2), "robot-like": (0.50, 0.09)},
    "step_width_m": {"normal": (0.0668, 0.020), "robot-like": (0.0729, 0.024)},
    "double_support_pct": {"normal": (20.9, None), "robot-like": (20.4, None)},
    "stance_pct": {"normal": (58.6, None), "robot-like": (62.1, None)},
}
# Table 5-4: % of stance with the CoP in each third of the foot
TABLE_5_4 = {"rear_pct": {"normal": 32.0, "robot-like": 38.2}, "mid_pct": {"normal": 24.0, "robot-like": 54.4},
             "fore_pct": {"normal": 44.0, "robot-like": 7.4}}

# -- chapter 6: the range of the single demonstration --------------------------------------------------------------
# Table 6-1 (cadence in steps/min — the table's "steps/m" is a typo — lengths in m, speeds in m/s): each row fixes
# some task parameters and raises one ("varied"); "thesis" holds Asti's maxima
TABLE_6_1 = [
    {"row": "1", "fixed": {"cadence": 58.0, "foot_clearance": 0.035}, "varied": "step_length",
     "thesis": {"step_length": 0.2068, "speed": 0.200}},
    {"row": "2", "fixed": {"cadence": 58.0, "foot_clearance": 0.07}, "varied": "step_length",
     "thesis": {"step_length": 0.2109, "speed": 0.204}},
    {"row": "3", "fixed": {"step_length": 0.05, "foot_clearance": 0.035}, "varied": "cadence",
     "thesis": {"speed": 0.065, "cadence": 78.5}},
    {"row": "4", "fixed": {"step_length": 0.05, "lateral_sway": 0.7}, "varied": "cadence",
     "thesis": {"speed": 0.081, "cadence": 97.08}},
    # not the thesis' rows: rows 1-2 again at the robot's own (demonstrated) cadence, beside the same thesis
    # figures: measured on the default robot, 58 steps/min (scaled) falls even at the smallest step length — the
    # open-loop single support of ~1 s lets the pendulum's error grow e^(ωt) ≈ 30×
    {"row": "1*", "fixed": {"foot_clearance": 0.035}, "varied": "step_length",
     "thesis": {"step_length": 0.2068, "speed": 0.200}},
    {"row": "2*", "fixed": {"foot_clearance": 0.07}, "varied": "step_length",
     "thesis": {"step_length": 0.2109, "speed": 0.204}},
]

# -- chapter 7: the adaptive-locomotion experiments on Asti ----------------------------------------------------------
#: 7.3.1-7.3.2: the largest block walked over per strategy ("from 2.5 cm up to 5 cm"; 0.5 cm without modulation)
CH7_STEP_UP_MAX_HEIGHT_M = {"none": 0.005, "rhythmic": 0.025, "discrete": 0.05}
CH7_STEP_UP_FOOTPRINT_M = (0.11, 0.06)   # 7.3.2: the smallest block, "down to 11 cm × 6 cm"
CH7_STAIR_RISE_M = 0.02                  # 7.5.1: each step of the stairs, "each one with 2 cm high"
CH7_STEP_OVER_MAX_HEIGHT_M = 0.05        # 7.4.1: the highest obstacle stepped over
CH7_NARROW_PATH_SHIFT_M = 0.2            # 7.4.2: two 10 cm side-steps
CH7_PUSH_FORCE_N = 500.0                 # 7.5.2, Fig. 7.21: the push survived with phase resetting
CH7_PHASE_DIFFERENCE_PEAK_DEG = 205.0    # Fig. 7.21: the peak of the legs' phase difference after it
