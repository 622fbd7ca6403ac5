"""Per-condition gait statistics and the normal vs robot-like comparison (thesis Tables 5-1 to 5-4).

For each parameter: both conditions' mean ± SD over strides, the difference of the means in % of condition
``a``, Welch's t-test p-value (unequal variances) and Hedges' g (bias-corrected standardised difference), with
the thesis' value beside it (Tables 5-3 and 5-4, :mod:`pipeline.thesis_reference`). Normal-gait parameters are
checked against the adult ranges of Tables 5-1/5-2.
"""
from __future__ import annotations

import math
import warnings

import numpy as np
from scipy import stats

from pipeline.gait.parameters import PARAMETERS
from pipeline.thesis_reference import TABLE_5_3, TABLE_5_4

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
        thesis = TABLE_5_3.get(name) or {k: (v, None) for k, v in TABLE_5_4.get(name, {}).items()}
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
