"""The report's "Event detection accuracy" section: the events artifacts' checks against the labelled events,
read defensively, per trial and pooled over trials."""
from __future__ import annotations

import re

import numpy as np

from pipeline.report.gait.data import gait_data
from pipeline.report.gait.format import MISSING, _finite, fmt
from pipeline.report.sections import ReportContext, Section, Table, Text, register

SCALAR_ORDER = ["n", "mae_ms", "bias_ms", "max_ms"]
STAT_ORDER = ["precision", "recall", "f1"]
COUNTS = ("tp", "fp", "fn")


def _numeric_fields(d: dict, prefix: str = "") -> dict[str, float]:
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_numeric_fields(v, f"{prefix}{k}."))
        elif _finite(v):
            out[f"{prefix}{k}"] = float(v)
    return out


def _is_count(key: str) -> bool:
    base = key.rsplit(".", 1)[-1]
    return base == "n" or base.startswith("n_") or base in COUNTS or _split(key)[1] in COUNTS


def accuracy_records(events: list[tuple[str, dict]]) -> list[tuple[str, str, dict[str, float]]]:
    """(trial, kind, numeric fields) for every kind of every trial's ``accuracy`` entry, read defensively.

    A kind is a dict entry of ``accuracy`` (``foot_strike``, ``foot_off``, ``all``, …); nested dicts are
    flattened as ``a.b`` (``at25.f1``). Numbers at the top level form a kind "all" only when there are no
    kinds (they are otherwise metadata such as ``n_labelled``). A record of zero counts only (no labels) is
    left out; ``None``, lists and text are ignored.
    """
    out = []
    for tid, acc in events:
        if not isinstance(acc, dict):
            continue
        kinds = {str(k): _numeric_fields(v) for k, v in acc.items() if isinstance(v, dict)}
        if not kinds:
            kinds = {"all": {k: float(v) for k, v in acc.items() if _finite(v)}}
        for kind in sorted(kinds, key=_kind_order):
            f = kinds[kind]
            if f and not all(_is_count(k) and v == 0 for k, v in f.items()):
                out.append((tid, kind, f))
    return out


def _kind_order(kind: str) -> tuple[int, str]:
    """Foot strikes, foot offs, other kinds, then the trial's pooled "all"."""
    return {"foot_strike": 0, "foot_off": 1, "all": 3}.get(kind, 2), kind


def _split(key: str) -> tuple[str, str]:
    """(tolerance in ms or other group, statistic): ``at25.f1`` → ("25", "f1"), ``f1_25`` → ("25", "f1"),
    ``mae_ms`` → ("", "mae_ms")."""
    if "." in key:
        group, stat = key.rsplit(".", 1)
        m = re.fullmatch(r"at_?(\d+)(?:_?ms)?", group)
        return (m.group(1) if m else group), stat
    m = re.fullmatch(r"(precision|recall|f1|tp|fp|fn)_(\d+)(?:_?ms)?", key)
    return (m.group(2), m.group(1)) if m else ("", key)


def _stat_label(stat: str) -> str:
    if stat.endswith("_ms"):
        name = stat[:-3].replace("_", " ")
        return ("MAE" if name == "mae" else name) + " [ms]"
    return {"f1": "F1"}.get(stat, stat.replace("_", " "))


def _acc_label(key: str) -> str:
    group, stat = _split(key)
    if not group:
        return _stat_label(stat)
    return f"{_stat_label(stat)} @{group} ms" if group.isdigit() else f"{group.replace('.', ' ')} {_stat_label(stat)}"


def _acc_fmt(key: str, v: float) -> str:
    if _is_count(key):
        return str(int(round(v)))
    if key.endswith("_ms"):
        return fmt(v, decimals=1)
    return fmt(v, decimals=3 if abs(v) <= 1 else 1)


def accuracy_columns(records) -> list[tuple[str, list[str]]]:
    """Table columns (label, the fields shown in it): scalars (n, MAE, bias, max, others), then per tolerance
    precision, recall, F1 and one "TP/FP/FN" column when the three counts exist, then anything else."""
    present = {k for _, _, f in records for k in f}
    groups: dict[str, list[str]] = {}
    for k in present:
        groups.setdefault(_split(k)[0], []).append(k)
    cols = []
    scalars = groups.pop("", [])
    for k in [k for k in SCALAR_ORDER if k in scalars] + sorted(set(scalars) - set(SCALAR_ORDER)):
        cols.append((_acc_label(k), [k]))
    for g in sorted(groups, key=lambda g: (not g.isdigit(), int(g) if g.isdigit() else 0, g)):
        keys = groups[g]
        by_stat = {_split(k)[1]: k for k in keys}
        done = set()
        for st in STAT_ORDER:
            if st in by_stat:
                cols.append((_acc_label(by_stat[st]), [by_stat[st]]))
                done.add(by_stat[st])
        if all(c in by_stat for c in COUNTS):
            cols.append((f"TP/FP/FN @{g} ms" if g.isdigit() else f"{g} TP/FP/FN", [by_stat[c] for c in COUNTS]))
            done |= {by_stat[c] for c in COUNTS}
        for k in sorted(set(keys) - done):
            cols.append((_acc_label(k), [k]))
    return cols


def _acc_cell(f: dict, keys: list[str]) -> str:
    if len(keys) == 1:
        return _acc_fmt(keys[0], f[keys[0]]) if keys[0] in f else MISSING
    return "/".join(_acc_fmt(k, f[k]) if k in f else "?" for k in keys)


def pooled_accuracy(records) -> list[tuple[str, dict[str, float]]]:
    """Per kind over trials: counts summed (precision, recall and F1 recomputed from the summed TP/FP/FN where
    the trials give them), maxima as the maximum, the rest averaged weighted by the trials' ``n`` (plain
    average without n)."""
    kinds: dict[str, list[dict]] = {}
    for _, kind, f in records:
        kinds.setdefault(kind, []).append(f)
    out = []
    for kind, fs in kinds.items():
        pooled = {}
        for k in sorted({k for f in fs for k in f}):
            vals = [(f[k], f.get("n", 1.0)) for f in fs if k in f]
            stat = _split(k)[1]
            if _is_count(k):
                pooled[k] = sum(v for v, _ in vals)
            elif stat.startswith("max"):
                pooled[k] = max(v for v, _ in vals)
            else:
                w = sum(n for _, n in vals)
                pooled[k] = sum(v * n for v, n in vals) / w if w > 0 else float(np.mean([v for v, _ in vals]))
        groups: dict[str, dict[str, str]] = {}
        for k in pooled:
            g, st = _split(k)
            groups.setdefault(g, {})[st] = k
        for g, by in groups.items():
            if all(c in by for c in COUNTS) and all(all(by[c] in f for c in COUNTS) for f in fs):
                tp, fp, fn = (pooled[by[c]] for c in COUNTS)
                p = tp / (tp + fp) if tp + fp else 0.0
                r = tp / (tp + fn) if tp + fn else 0.0
                for st, v in (("precision", p), ("recall", r), ("f1", 2 * p * r / (p + r) if p + r else 0.0)):
                    if st in by:
                        pooled[by[st]] = v
        out.append((kind, pooled))
    return out


@register
def event_accuracy(ctx: ReportContext) -> list[Section]:
    d = gait_data(ctx)
    events = [(t.id, (t.events or {}).get("accuracy")) for t in d.trials if t.events is not None]
    recs = accuracy_records(events)
    exports = {t.id for t in d.trials if t.export_of}
    pooled_recs = [r for r in recs if r[0] not in exports]
    methods: dict[str, list[str]] = {}
    for t in d.trials:
        if t.events is not None:
            methods.setdefault(str(t.events.get("method", "?")), []).append(t.id)
    how = ", ".join(f"{m!r} for {len(ids)} trial(s)" for m, ids in sorted(methods.items())) or "none"
    blocks: list = []
    if not recs:
        if set(methods) == {"labels"}:
            why = (f"The events of all {len(methods['labels'])} trials were taken from the events labelled in the "
                   f"files (events method 'labels'): there is nothing to check them against.")
        else:
            why = f"None of the events artifacts holds a check against labelled events (events methods: {how})."
        blocks.append(Text(
            f"{why} When the events stage detects events in trials whose files carry labels, this section lists, "
            f"per trial and pooled, the mean absolute timing error and the F1 score of the detections within "
            f"25 ms and 50 ms of a label, for foot strikes and foot offs."))
    else:
        cols = accuracy_columns(recs)
        blocks.append(Text(
            f"Detected gait events checked against the events labelled in the files (events methods: {how}). "
            f"n: labelled events; MAE, bias, max: mean absolute, mean signed and largest timing error of the "
            f"matched detections; precision, recall and F1 @t ms: a detection counts as correct within t ms of a "
            f"label of the same foot and kind (TP/FP/FN: true positives, false positives, false negatives)."))
        blocks.append(Table(["Trial", "Kind"] + [c for c, _ in cols],
                            [[tid, kind.replace("_", " ")] + [_acc_cell(f, keys) for _, keys in cols]
                             for tid, kind, f in recs], caption="Per trial", align="ll" + "r" * len(cols),
                            collapsed=True))
        blocks.append(Table(["Kind"] + [c for c, _ in cols],
                            [[kind.replace("_", " ")] + [_acc_cell(f, keys) for _, keys in cols]
                             for kind, f in pooled_accuracy(pooled_recs)],
                            caption="Pooled over trials", align="l" + "r" * len(cols),
                            notes="Pooled: counts summed and precision, recall and F1 recomputed from the summed "
                                  "counts; errors averaged over the trials weighted by their number of labelled "
                                  "events n; max: the largest of the trials."
                                  + (f" Second exports ({', '.join(sorted(exports & {r[0] for r in recs}))}) are "
                                     f"listed per trial but left out of the pooled figures."
                                     if exports & {r[0] for r in recs} else "")))
    return [Section("Event detection accuracy", blocks)]
