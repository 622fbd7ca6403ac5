"""Per-condition gait statistics and the normal vs robot-like comparison (thesis Tables 5-1 to 5-4).

For each parameter: both conditions' mean ± SD over strides, the difference of the means in % of condition
``a``, Welch's t-test p-value (unequal variances) and Hedges' g (bias-corrected standardised difference), with
the thesis' value beside it (Tables 5-3 and 5-4, :mod:`pipeline.thesis_reference`). Normal-gait parameters are
checked against the adult ranges of Tables 5-1/5-2.

Welch's test takes every stride as an independent sample, which holds for one subject's strides compared with
themselves, not across subjects: strides of one person are alike. With several subjects, :func:`mixed_effect`
compares the conditions with the subject as a random intercept (a linear mixed model, statsmodels' MixedLM,
REML): the condition's effect (b − a, in the parameter's unit), its 95 % CI and p, beside Welch's figures.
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


MIN_SUBJECTS = 3   # a random intercept needs several subjects to estimate the between-subject variance


def mixed_effect(xa, sa, xb, sb) -> dict:
    """Condition b − a with the subject as a random intercept: ``y = β0 + β1·[b] + u_subject + ε`` (MixedLM,
    REML). ``xa``/``xb``: the conditions' values, ``sa``/``sb``: each value's subject. Returns ``estimate`` (β1,
    the parameter's unit), ``ci_low``/``ci_high`` (95 %), ``p``, ``subjects`` and a ``note`` (why the model
    does not apply, or a fit warning); NaN figures where it does not apply."""
    import pandas as pd

    out = {"estimate": float("nan"), "ci_low": float("nan"), "ci_high": float("nan"), "p": float("nan")}
    y = np.concatenate([np.asarray(xa, float), np.asarray(xb, float)])
    subj = np.concatenate([np.asarray(sa, str), np.asarray(sb, str)])
    cond = np.concatenate([np.zeros(len(xa)), np.ones(len(xb))])
    keep = np.isfinite(y)
    y, subj, cond = y[keep], subj[keep], cond[keep]
    n_subj = len(set(subj.tolist()))
    out["subjects"] = n_subj
    if n_subj < MIN_SUBJECTS or not (cond == 0).any() or not (cond == 1).any():
        out["note"] = (f"the mixed model does not apply: {n_subj} subject{'s' if n_subj != 1 else ''} "
                       f"(it needs {MIN_SUBJECTS} or more, and both conditions)")
        return out
    if np.ptp(y) == 0:
        out["note"] = "the mixed model does not apply: every value is the same"
        return out
    import statsmodels.api as sm

    exog = np.column_stack([np.ones_like(y), cond])
    # statsmodels' convergence warnings are judged here from the fit itself (its "may be on the boundary"
    # comes with sensible variances too), so they are silenced and the note says what holds
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        try:
            res = sm.MixedLM(y, exog, groups=subj).fit(reml=True)
        except (np.linalg.LinAlgError, ValueError) as e:
            out["note"] = f"the mixed model did not fit ({type(e).__name__}: {e})"
            return out
        ci = np.asarray(res.conf_int(0.05))[1]
        out.update(estimate=float(res.fe_params[1]), ci_low=float(ci[0]), ci_high=float(ci[1]),
                   p=float(res.pvalues[1]))
    notes = []
    if not res.converged:
        notes.append("the mixed model's fit did not converge")
    if float(np.asarray(res.cov_re).ravel()[0]) <= 1e-8 * float(res.scale):
        notes.append("the between-subject variance is estimated at zero")
    out["note"] = "; ".join(notes)
    return out


def compare(values: dict[str, dict[str, list[float]]], a: str = "normal", b: str = "robot-like",
            sex: str | None = None, subjects: dict[str, dict[str, list[str]]] | None = None) -> list[dict]:
    """Rows of the comparison table.

    ``values[condition][parameter]`` lists per-stride (or per-contact, for the CoP regions) values;
    ``subjects[condition][parameter]``, the subject of each of those values (default one subject for all).
    """
    rows = []
    names = list(PARAMETERS) + list(REGIONS)
    for name in names:
        unit, label = PARAMETERS.get(name) or REGIONS[name]
        va, vb = values.get(a, {}).get(name, []), values.get(b, {}).get(name, [])
        sa = (subjects or {}).get(a, {}).get(name) or [""] * len(va)
        sb = (subjects or {}).get(b, {}).get(name) or [""] * len(vb)
        mixed = mixed_effect(va, sa, vb, sb)
        xa = [v for v in va if np.isfinite(v)]
        xb = [v for v in vb if np.isfinite(v)]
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
            "mixed_estimate": mixed["estimate"], "mixed_ci_low": mixed["ci_low"], "mixed_ci_high": mixed["ci_high"],
            "mixed_p": mixed["p"], "mixed_subjects": mixed["subjects"], "mixed_note": mixed["note"],
            f"thesis_{a}_mean": ta[0], f"thesis_{a}_sd": ta[1], f"thesis_{b}_mean": tb[0], f"thesis_{b}_sd": tb[1],
            "flag": flag,
        })
    return rows
