"""Per-condition gait statistics and the normal vs robot-like comparison (thesis Tables 5-1 to 5-4).

For each parameter: both conditions' mean ± SD over strides, the difference of the means in % of condition
``a``, Welch's t-test p-value (unequal variances) and Hedges' g (bias-corrected standardised difference), with
the thesis' value beside it. Normal-gait parameters are checked against the adult ranges of Tables 5-1/5-2.
"""
from __future__ import annotations

import math
import warnings

import numpy as np
from scipy import stats

from pipeline.gait.parameters import PARAMETERS

# Table 5-3 (subject 1.85 m, 76 kg): mean, SD per condition; hip height there is the pelvis section height
THESIS_TABLE_5_3 = {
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
THESIS_TABLE_5_4 = {"rear_pct": {"normal": 32.0, "robot-like": 38.2}, "mid_pct": {"normal": 24.0, "robot-like": 54.4},
                    "fore_pct": {"normal": 44.0, "robot-like": 7.4}}
REGIONS = {"rear_pct": ("%", "CoP in rear foot"), "mid_pct": ("%", "CoP in mid foot"), "fore_pct": ("%", "CoP in fore foot")}
# Tables 5-1 (female) and 5-2 (male), ages 18-49 (Whittle 2007)
ADULT_RANGES = {
    "female": {"cadence_steps_min": (98, 138), "cycle_time_s": (0.87, 1.22), "stride_length_m": (1.06, 1.58),
               "speed_m_s": (0.94, 1.66)},
    "male": {"cadence_steps_min": (91, 135), "cycle_time_s": (0.89, 1.32), "stride_length_m": (1.25, 1.85),
             "speed_m_s": (1.10, 1.82)},
}


def _stats(x: list[float]) -> tuple[int, float, float]:
    x = np.asarray([v for v in x if np.isfinite(v)], float)
    if x.size == 0:
        return 0, float("nan"), float("nan")
    return int(x.size), float(x.mean()), float(x.std(ddof=1)) if x.size > 1 else 0.0


def hedges_g(a: np.ndarray, b: np.ndarray) -> float:
    """Bias-corrected standardised mean difference (b − a) / pooled SD."""
    na, nb = len(a), len(b)
    if na < 2 or nb < 2:
        return float("nan")
    sp = math.sqrt(((na - 1) * np.var(a, ddof=1) + (nb - 1) * np.var(b, ddof=1)) / (na + nb - 2))
    if sp == 0:
        return float("nan")
    return float((np.mean(b) - np.mean(a)) / sp * (1 - 3 / (4 * (na + nb) - 9)))


def compare(values: dict[str, dict[str, list[float]]], a: str = "normal", b: str = "robot-like",
            sex: str | None = None) -> list[dict]:
    """Rows of the comparison table.

    ``values[condition][parameter]`` lists per-stride (or per-contact, for the CoP regions) values.
    """
    rows = []
    names = list(PARAMETERS) + list(REGIONS)
    for name in names:
        unit, label = PARAMETERS.get(name) or REGIONS[name]
        xa = [v for v in values.get(a, {}).get(name, []) if np.isfinite(v)]
        xb = [v for v in values.get(b, {}).get(name, []) if np.isfinite(v)]
        na, ma, sa = _stats(xa)
        nb, mb, sb = _stats(xb)
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # near-constant synthetic values: p is still right
            p = float(stats.ttest_ind(xa, xb, equal_var=False).pvalue) if na > 1 and nb > 1 else float("nan")
        thesis = THESIS_TABLE_5_3.get(name) or {k: (v, None) for k, v in THESIS_TABLE_5_4.get(name, {}).items()}
        ta, tb = thesis.get(a, (None, None)), thesis.get(b, (None, None))
        flag = ""
        if a == "normal" and name in ADULT_RANGES["male"] and na:
            ranges = [ADULT_RANGES[sex]] if sex in ADULT_RANGES else list(ADULT_RANGES.values())
            lo, hi = min(r[name][0] for r in ranges), max(r[name][1] for r in ranges)
            if not lo <= ma <= hi:
                flag = f"normal gait outside the adult range {lo:g}-{hi:g} (Tables 5-1/5-2)"
        rows.append({
            "parameter": name, "label": label, "unit": unit,
            f"{a}_n": na, f"{a}_mean": ma, f"{a}_sd": sa, f"{b}_n": nb, f"{b}_mean": mb, f"{b}_sd": sb,
            "difference_pct": 100 * (mb - ma) / ma if na and nb and ma else float("nan"),
            "welch_p": p, "hedges_g": hedges_g(np.array(xa), np.array(xb)),
            f"thesis_{a}_mean": ta[0], f"thesis_{a}_sd": ta[1], f"thesis_{b}_mean": tb[0], f"thesis_{b}_sd": tb[1],
            "flag": flag,
        })
    return rows
