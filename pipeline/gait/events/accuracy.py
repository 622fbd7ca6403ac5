"""Accuracy of detected gait events against labelled ones: the matching rule of gaitkit, also that of the
project's external scorer (F1 at 25 and 50 ms, mean absolute and signed errors [ms])."""
from __future__ import annotations

import numpy as np

from pipeline.trial import EVENT_KINDS, SIDES

TOLERANCES_S = (0.025, 0.05)  # gaitkit's F1 tolerances
SPAN_MARGIN_S = 0.3           # detections this far outside the labelled span do not count


def _as_tuple(e) -> tuple[str, str, float]:
    if isinstance(e, dict):
        return e["side"], e["kind"], float(e["time_s"])
    if isinstance(e, (tuple, list)):
        return str(e[0]), str(e[1]), float(e[2])
    return e.side, e.kind, float(e.time_s)


def _dedupe(events: list[tuple[str, str, float]], within_s: float = 1e-3) -> list[tuple[str, str, float]]:
    """Drop repeated labels (same side and kind within ``within_s``): some files label one event twice under
    two names (Fukuchi's ``RHS`` and ``RON``)."""
    out: list[tuple[str, str, float]] = []
    for side, kind, t in sorted(events, key=lambda e: (e[0], e[1], e[2])):
        if out and out[-1][0] == side and out[-1][1] == kind and t - out[-1][2] < within_s:
            continue
        out.append((side, kind, t))
    return sorted(out, key=lambda e: e[2])


def _prf(tp: int, fp: int, fn: int) -> dict:
    p = tp / (tp + fp) if tp + fp else 0.0
    r = tp / (tp + fn) if tp + fn else 0.0
    return {"tp": tp, "fp": fp, "fn": fn, "precision": round(p, 4), "recall": round(r, 4),
            "f1": round(2 * p * r / (p + r), 4) if p + r else 0.0}


def _match(truth: list[float], found: list[float], tol: float) -> tuple[list[float], int, int, int]:
    """Each truth time, in order, takes the nearest unused detection within ``tol``; (signed errors, tp, fp,
    fn)."""
    used: set[int] = set()
    errors = []
    for t in truth:
        cand = [(abs(f - t), i) for i, f in enumerate(found) if i not in used]
        if cand and min(cand)[0] <= tol:
            d, i = min(cand)
            used.add(i)
            errors.append(found[i] - t)
    tp = len(errors)
    return errors, tp, len(found) - tp, len(truth) - tp


def accuracy(labelled, detected, tolerances_s=TOLERANCES_S, margin_s: float = SPAN_MARGIN_S) -> dict:
    """Score ``detected`` events against ``labelled`` ones (pure function).

    Both are sequences of events with ``side``, ``kind`` and ``time_s`` [s] (objects, dicts or tuples
    ``(side, kind, time_s)``), on the same time base. Rule (gaitkit's, and the project's external scorer's):
    per side and kind, each labelled event in time order is matched to the nearest still-unused detection
    within the tolerance; unmatched labels are false negatives, unmatched detections false positives. Only
    detections inside the labelled span (first to last label of any kind, ± ``margin_s``) count. Repeated
    labels (same side and kind within 1 ms) count once.

    Returns
    -------
    dict
        ``{"n_labelled", "span_s": [t0, t1], "tolerances_ms": [...], "foot_strike": {...}, "foot_off": {...},
        "all": {...}}``; per kind ``n`` (labels), ``mae_ms`` and ``bias_ms`` (mean absolute and mean signed
        error [ms] of the matches at the largest tolerance; None without matches), ``max_ms``, and per
        tolerance ``"at25"``, ``"at50"``: ``tp``, ``fp``, ``fn``, ``precision``, ``recall``, ``f1``.
        Empty labels give ``{"n_labelled": 0}``.
    """
    truth = _dedupe([_as_tuple(e) for e in labelled])
    if not truth:
        return {"n_labelled": 0}
    found = [_as_tuple(e) for e in detected]
    span = (min(t for *_, t in truth) - margin_s, max(t for *_, t in truth) + margin_s)
    found = [e for e in found if span[0] <= e[2] <= span[1]]
    tols = sorted(tolerances_s)
    out: dict = {"n_labelled": len(truth), "span_s": [round(span[0], 6), round(span[1], 6)],
                 "tolerances_ms": [round(1000 * t, 3) for t in tols]}
    pooled = {tol: [0, 0, 0] for tol in tols}
    pooled_err: list[float] = []
    for kind in EVENT_KINDS:
        res: dict = {"n": sum(1 for _, k, _ in truth if k == kind)}
        errors: list[float] = []
        for tol in tols:
            tp = fp = fn = 0
            for side in SIDES:
                T = sorted(t for s, k, t in truth if s == side and k == kind)
                F = sorted(t for s, k, t in found if s == side and k == kind)
                err, a, b, c = _match(T, F, tol)
                tp, fp, fn = tp + a, fp + b, fn + c
                if tol == tols[-1]:
                    errors += err
            res[f"at{round(1000 * tol)}"] = _prf(tp, fp, fn)
            for j, v in enumerate((tp, fp, fn)):
                pooled[tol][j] += v
        res.update(_errors(errors))
        pooled_err += errors
        out[kind] = res
    out["all"] = {"n": len(truth), **{f"at{round(1000 * tol)}": _prf(*pooled[tol]) for tol in tols},
                  **_errors(pooled_err)}
    return out


def _errors(errors: list[float]) -> dict:
    if not errors:
        return {"mae_ms": None, "bias_ms": None, "max_ms": None}
    e = 1000 * np.asarray(errors)
    return {"mae_ms": round(float(np.abs(e).mean()), 2), "bias_ms": round(float(e.mean()), 2),
            "max_ms": round(float(np.abs(e).max()), 2)}
