"""The gait sections of the report (thesis ch. 5): data summary, event accuracy, Tables 5-3 / 5-4 and the
curves of Figs. 5.5-5.18, built from the artifacts of the ingest, events, strides and compare stages.

Trials marked ``export_of`` (a second export of a pass) are listed in the data summary but left out of every
statistic and curve. Left strides and contacts are mirrored (sign of the side-to-side quantities flipped) so
that every stride reads as a right-foot stride, as in the thesis figures: pooling both sides unmirrored would
cancel the rotation, obliquity, lateral inclination, lateral force and medio-lateral CoP.
"""
from __future__ import annotations

import math
import re
import warnings
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path

import numpy as np

from pipeline.errors import InputError
from pipeline.gait.compare import REGIONS
from pipeline.io import layout
from pipeline.io.artifacts import read_json, read_npz, sha256_file
from pipeline.report import figures as F
from pipeline.report.sections import Figure, ReportContext, Section, Table, Text, register

STRIDE_CURVES = ("heel_forward_m", "heel_height_m", "hip_height_pct", "pelvic_rotation_deg", "pelvic_tilt_deg",
                 "pelvic_obliquity_deg", "trunk_lateral_deg")
CONTACT_CURVES = ("grf_vertical_bw", "grf_lateral_bw", "grf_foreaft_bw")
MIRRORED = {"pelvic_rotation_deg", "pelvic_obliquity_deg", "trunk_lateral_deg", "grf_lateral_bw"}
MISSING = "—"


# -- loading ------------------------------------------------------------------------------------------------

@dataclass
class TrialData:
    """One trial's artifacts; ``strides``/``events`` are None when the stage left none for it."""
    id: str
    trial: dict | None
    strides: dict | None = None
    curves: dict[str, np.ndarray] | None = None
    events: dict | None = None

    @property
    def condition(self) -> str:
        return (self.trial or self.strides or {}).get("condition", "") or ""

    @property
    def export_of(self) -> str | None:
        meta = (self.trial or {}).get("meta", {}) or {}
        return meta.get("export_of") or (self.strides or {}).get("export_of") or None


@dataclass
class GaitData:
    trials: list[TrialData]
    comparison: dict
    comparison_sha256: str = ""
    paths: dict[str, Path] = field(default_factory=dict)

    @property
    def a(self) -> str:
        return self.comparison["a"]

    @property
    def b(self) -> str:
        return self.comparison["b"]

    @property
    def conditions(self) -> list[str]:
        """The compared conditions first (a, b), then any other condition seen, sorted."""
        rest = sorted({t.condition for t in self.trials} - {self.a, self.b} - {""})
        return [self.a, self.b, *rest]

    def used(self, condition: str | None = None) -> list[TrialData]:
        """Trials counted in statistics (not second exports), with strides, of ``condition`` if given."""
        return [t for t in self.trials if not t.export_of and t.strides is not None
                and (condition is None or t.condition == condition)]


def load_gait_data(trials: Path, events: Path, strides: Path, comparison: Path) -> GaitData:
    """Read the gait artifacts; a missing or malformed required input is an :class:`InputError`."""
    trials, events, strides, comparison = map(Path, (trials, events, strides, comparison))
    comp = read_json(comparison, "comparison/1")
    for key in ("a", "b", "rows"):
        if key not in comp:
            raise InputError(comparison, f"no {key!r} entry (written by an older compare stage?)")
    if not strides.is_dir() or not layout.strides_artifacts(strides):
        raise InputError(strides, "no strides artifacts (run the strides stage first)")
    stems = sorted({p.stem for p in layout.trial_artifacts(trials)} | {p.stem for p in layout.strides_artifacts(strides)})
    out = []
    for stem in stems:
        tj = layout.companion(layout.trial_npz(trials, stem), ".json")
        t = read_json(tj, "trial/1") if tj.exists() else None
        sj = layout.strides_json(strides, stem)
        s = read_json(sj, "strides/1") if sj.exists() else None
        curves = read_npz(layout.companion(sj, ".npz"), "strides/1") if s is not None else None
        ej = layout.events_json(events, stem)
        e = read_json(ej, "events/1") if ej.exists() else None
        tid = (t or {}).get("meta", {}).get("trial_id") or (s or {}).get("trial") or stem
        out.append(TrialData(tid, t, s, curves, e))
    return GaitData(out, comp, sha256_file(comparison),
                    {"trials": trials, "events": events, "strides": strides, "comparison": comparison})


def gait_data(ctx: ReportContext) -> GaitData:
    p = ctx.paths
    return ctx.get("gait", lambda: load_gait_data(p["trials"], p["events"], p["strides"], p["comparison"]))


# -- pooling ------------------------------------------------------------------------------------------------

def _mirror(values: np.ndarray, sides: np.ndarray) -> np.ndarray:
    v = np.array(values, float, copy=True)
    left = np.asarray(sides).astype(str) == "left"
    v[left] = -v[left]
    return v


def pooled_curves(data: GaitData, condition: str, key: str) -> np.ndarray:
    """All [N, 101] rows of curve ``key`` in ``condition``'s used trials, left strides/contacts mirrored."""
    rows = []
    side_key = "contact_side" if key.startswith("grf_") or key.startswith("contact_") else "stride_side"
    for t in data.used(condition):
        c = t.curves or {}
        if key not in c or np.asarray(c[key]).size == 0:
            continue
        v = np.asarray(c[key], float)
        if key in MIRRORED and side_key in c:
            v = _mirror(v, c[side_key])
        rows.append(v.reshape(len(v), -1))
    return np.concatenate(rows) if rows else np.empty((0, 101))


def pooled_cop(data: GaitData, condition: str) -> np.ndarray:
    """[C, 101, 2] CoP in right-foot coordinates: along the foot, across it with + = medial [m]."""
    rows = []
    for t in data.used(condition):
        c = t.curves or {}
        if "contact_cop_foot_m" not in c or np.asarray(c["contact_cop_foot_m"]).size == 0:
            continue
        p = np.array(c["contact_cop_foot_m"], float, copy=True)
        p[..., 1] = _mirror(p[..., 1], c["contact_side"])  # right foot: left = medial; left foot: flip
        rows.append(p)
    return np.concatenate(rows) if rows else np.empty((0, 101, 2))


def stance_events(data: GaitData, condition: str) -> dict[str, float]:
    """Mean opposite foot off / strike [% of stance] and foot off [% of cycle] over the kept strides."""
    off, strike, fo = [], [], []
    for t in data.used(condition):
        for s in t.strides.get("strides", []):
            try:
                t0, t_off = float(s["start_s"]), float(s["off_s"])
                stance = t_off - t0
                if stance > 0:
                    off.append(100 * (float(s["opposite_off_s"]) - t0) / stance)
                    strike.append(100 * (float(s["opposite_strike_s"]) - t0) / stance)
                    fo.append(100 * stance / (float(s["end_s"]) - t0))
            except (KeyError, TypeError, ValueError, ZeroDivisionError):
                continue
    m = lambda x: float(np.mean(x)) if x else float("nan")  # noqa: E731
    return {"opposite_off": m(off), "opposite_strike": m(strike), "foot_off_cycle": m(fo)}


def foot_length(data: GaitData, condition: str) -> float:
    v = [float(t.strides["foot_length_m"]) for t in data.used(condition)
         if isinstance(t.strides.get("foot_length_m"), (int, float))]
    return float(np.mean(v)) if v else float("nan")


# -- formatting ---------------------------------------------------------------------------------------------

def _finite(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


DECIMALS = {"m": 3, "s": 3, "m/s": 2, "steps/min": 1, "%": 1, "% cycle": 1, "deg": 1, "ms": 1}


def fmt(v, unit: str = "", decimals: int | None = None) -> str:
    if not _finite(v):
        return MISSING
    d = decimals if decimals is not None else DECIMALS.get(unit)
    if d is None:
        d = max(0, 2 - int(math.floor(math.log10(abs(v))))) if v else 0
    out = f"{v:.{d}f}"
    if out.startswith("-") and float(out) == 0:
        out = out[1:]  # no "−0.0"
    return out.replace("-", "−")


def mean_sd(mean, sd, unit: str = "", n=None) -> str:
    if not _finite(mean):
        return MISSING
    s = fmt(mean, unit)
    if _finite(sd):
        s += f" ± {fmt(sd, unit)}"
    if _finite(n):
        s += f" (n={int(n)})"
    return s


def fmt_p(p) -> str:
    if not _finite(p):
        return MISSING
    return "< 0.001" if p < 0.001 else f"{p:.3f}"


def fmt_g(g) -> str:
    if not _finite(g):
        return MISSING
    return (f"{g:.2f}" if abs(g) < 10 else f"{g:.1f}" if abs(g) < 1e4 else f"{g:.2e}").replace("-", "−")


def fmt_pct(v) -> str:
    return MISSING if not _finite(v) else f"{v:+.1f}".replace("-", "−")


# -- sections -----------------------------------------------------------------------------------------------

def _dropped(s: dict | None) -> str:
    if s is None:
        return MISSING
    counts = s.get("counts", {}) or {}
    n = counts.get("dropped", len(s.get("dropped", [])))
    reasons = counts.get("reasons") or {}
    if not reasons:
        for d in s.get("dropped", []):
            reasons[d.get("reason", "?")] = reasons.get(d.get("reason", "?"), 0) + 1
    return f"{n}" + (" (" + ", ".join(f"{k} ×{v}" for k, v in sorted(reasons.items())) + ")" if reasons else "")


@register
def data_summary(ctx: ReportContext) -> list[Section]:
    d = gait_data(ctx)
    rows = []
    for t in d.trials:
        tr, s = t.trial or {}, t.strides
        rate = MISSING
        if _finite(tr.get("point_rate_hz")):
            rate = f"{tr['point_rate_hz']:g}"
            if _finite(tr.get("analog_rate_hz")):
                rate += f" / {tr['analog_rate_hz']:g}"
        plates = tr.get("plates")
        rows.append([t.id, t.condition or MISSING, str(tr.get("source") or MISSING),
                     str(tr.get("n_frames", MISSING)), rate, str(len(plates)) if plates is not None else MISSING,
                     str((s or {}).get("counts", {}).get("kept", len((s or {}).get("strides", []))))
                     if s is not None else MISSING,
                     _dropped(s), str(len(s.get("contacts", []))) if s is not None else MISSING,
                     t.export_of or ""])
    per = []
    for cond in d.conditions:
        ts = d.used(cond)
        if not ts and cond not in (d.a, d.b):
            continue
        kept = sum(len(t.strides.get("strides", [])) for t in ts)
        dropped = sum(len(t.strides.get("dropped", [])) for t in ts)
        contacts = sum(len(t.strides.get("contacts", [])) for t in ts)
        with_regions = sum(1 for t in ts for c in t.strides.get("contacts", []) if c.get("regions"))
        per.append([cond, str(len(ts)), str(kept), str(dropped), str(contacts), str(with_regions)])
    exports = [t.id for t in d.trials if t.export_of]
    no_strides = [t.id for t in d.trials if t.strides is None]
    text = (f"{len(d.trials)} trials were found. The comparison is {d.a} (condition a) against {d.b} "
            f"(condition b). Strides run from one foot strike to the next strike of the same foot; both feet's "
            f"strides are pooled.")
    if exports:
        text += (f" {len(exports)} trial(s) are a second export of another pass ({', '.join(exports)}): they are "
                 f"listed here but left out of every statistic and curve, so no stride counts twice.")
    if no_strides:
        text += f" No strides artifact for: {', '.join(no_strides)}."
    notes = (f"Inputs: trials {d.paths['trials']}, events {d.paths['events']}, strides {d.paths['strides']}, "
             f"comparison {d.paths['comparison']} (sha256 {d.comparison_sha256[:12]}…).")
    return [Section("Data summary", [
        Text(text),
        Table(["Trial", "Condition", "Source file", "Frames", "Rate [Hz] (markers / plates)", "Plates",
               "Strides kept", "Strides dropped (why)", "Plate contacts", "Export of"], rows,
              caption="Trials", align="lllrrrrlrl"),
        Table(["Condition", "Trials used", "Strides kept", "Strides dropped", "Plate contacts",
               "Contacts with CoP regions"], per, caption="Per condition (second exports left out)"),
        Text(notes, note=True),
    ])]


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
                             for tid, kind, f in recs], caption="Per trial", align="ll" + "r" * len(cols)))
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


def _thesis(r: dict, cond: str, unit: str) -> str:
    return mean_sd(r.get(f"thesis_{cond}_mean"), r.get(f"thesis_{cond}_sd"), unit)


@register
def comparison_tables(ctx: ReportContext) -> list[Section]:
    d = gait_data(ctx)
    a, b = d.a, d.b
    rows3, rows4 = [], []
    for r in d.comparison["rows"]:
        unit = r.get("unit", "") or ""
        common = [mean_sd(r.get(f"{a}_mean"), r.get(f"{a}_sd"), unit, r.get(f"{a}_n")),
                  mean_sd(r.get(f"{b}_mean"), r.get(f"{b}_sd"), unit, r.get(f"{b}_n")),
                  fmt_pct(r.get("difference_pct")), fmt_p(r.get("welch_p")), fmt_g(r.get("hedges_g")),
                  _thesis(r, a, unit), _thesis(r, b, unit)]
        label = r.get("label") or r.get("parameter", "?")
        if r.get("parameter") in REGIONS:
            rows4.append([label, *common])
        else:
            rows3.append([label, unit, *common, r.get("flag") or ""])
    head = [f"{a} mean ± SD (n)", f"{b} mean ± SD (n)", "Difference [%]", "Welch p", "Hedges g",
            f"Thesis {a}", f"Thesis {b}"]
    blocks = [
        Text(f"Per-stride gait parameters, {a} against {b} walking (Table 5-3 analogue). Mean ± standard deviation "
             f"over strides, with the number of strides n; difference of the means in % of {a}; Welch's t-test "
             f"p-value (unequal variances); Hedges' g (difference of the means in pooled standard deviations, "
             f"bias-corrected); the thesis' values for the same quantity. A flag notes a normal-gait value outside "
             f"the adult ranges of the thesis' Tables 5-1/5-2."),
        Table(["Parameter", "Unit", *head, "Flag"], rows3, caption="Spatio-temporal parameters (Table 5-3 analogue)",
              align="ll" + "r" * 7 + "l",
              notes="Hedges' g grows very large when the strides barely vary within a condition. The thesis gives "
                    "double support and stance from a single cycle (no SD) and hip height as the pelvis section "
                    "height."),
        Text("Share of each plate contact's stance during which the centre of pressure (CoP) lies in the rear, mid "
             "and fore third of the foot (Table 5-4 analogue); mean ± SD over the contacts seen whole by one plate."),
        Table(["Foot region", *head], rows4, caption="CoP foot regions [% of stance] (Table 5-4 analogue)",
              align="l" + "r" * 7),
    ]
    return [Section("Gait parameters (Tables 5-3 and 5-4)", blocks)]


KINEMATICS = [
    # key, title, thesis figure, y label, stacked, full range, mean line, caption
    ("heel_forward_m", "Heel position along the walking direction, relative to the pelvis", "Fig. 5.5",
     "heel ahead of the pelvis [m]", True, True, False,
     "How far the heel is ahead of (+) or behind (−) the pelvis along the walking direction over one gait cycle, "
     "with each stride's average position removed. Normal walking on top, robot-like below. In the thesis the "
     "robot-like heel travels about half as far, matching its shorter strides."),
    ("heel_height_m", "Heel height", "Fig. 5.6", "heel marker height [m]", True, True, False,
     "Height of the heel marker above the floor over one gait cycle. Normal walking on top, robot-like below. The "
     "swing peak above the stance height is the foot clearance of Table 5-3 (thesis: 21.1 cm normal, "
     "13.4 cm robot-like)."),
    ("hip_height_pct", "Hip height in % of the standing hip height", "Fig. 5.7", "hip height [% of standing]",
     True, True, True,
     "Height of the midpoint between the two hip joint centres, in % of its height when standing, over one gait "
     "cycle; the dashed line is each condition's average (thesis: 97.9 % normal, 88.3 % robot-like, with "
     "bent knees lowering the robot-like pelvis)."),
    ("pelvic_rotation_deg", "Pelvic rotation", "Fig. 5.8", "pelvic rotation [deg] (+ = turned to the left)",
     False, False, False,
     "Rotation of the pelvis about the vertical axis over one gait cycle, both conditions overlaid (mean and "
     "± 1 SD). The thesis finds the robot-like rotation about 2.5 times smaller than the normal one."),
    ("pelvic_tilt_deg", "Pelvic tilt", "Fig. 5.9", "pelvic tilt [deg] (+ = anterior)", False, False, False,
     "Forward (anterior, +) and backward tilt of the pelvis over one gait cycle, both conditions overlaid (mean "
     "and ± 1 SD). The thesis sees a similar range in both modes, with a pause in the robot-like tilt early in "
     "each stance."),
    ("trunk_lateral_deg", "Lateral trunk inclination", "Fig. 5.10", "trunk inclination [deg] (+ = to the left)",
     True, True, False,
     "Sideways lean of the trunk (pelvis centre to shoulder midpoint) over one gait cycle. Normal walking on "
     "top, robot-like below."),
]
_MIRROR_NOTE = (" Left strides are mirrored so that every stride reads as a right-foot stride (0 % = right foot "
                "strike).")


@register
def kinematics(ctx: ReportContext) -> list[Section]:
    d = gait_data(ctx)
    conds = [d.a, d.b]
    foot_off = {c: stance_events(d, c)["foot_off_cycle"] for c in conds}
    blocks: list = [Text(
        "Curves over one gait cycle, time-normalised to 0-100 % from a foot strike to the next strike of the same "
        "foot and pooled over the strides of every trial of a condition.")]
    for key, title, ref, ylabel, stacked, rng, mline, caption in KINEMATICS:
        groups = {c: pooled_curves(d, c, key) for c in conds}
        size = (8.0, 6.0) if stacked else (8.0, 4.6)
        note = (" Line: mean over strides; dark band: ± 1 SD"
                + ("; light band: full range over all strides" if rng else "") + "; dotted line: mean foot off.")
        if key in MIRRORED:
            note = _MIRROR_NOTE + note
        blocks.append(Figure(partial(F.cycle_curves, groups, ylabel=ylabel, stacked=stacked, show_range=rng,
                                     mean_line=mline, foot_off_pct=foot_off, size=size),
                             caption=caption + note, ref=ref, size=size, title=title))
    return [Section("Kinematics over the gait cycle", blocks)]


@register
def ground_reaction(ctx: ReportContext) -> list[Section]:
    d = gait_data(ctx)
    conds = [d.a, d.b]
    ev = {c: stance_events(d, c) for c in conds}
    ev_txt = "; ".join(f"{c}: opposite foot off at {fmt(ev[c]['opposite_off'], decimals=1)} %, opposite foot "
                       f"strike at {fmt(ev[c]['opposite_strike'], decimals=1)} % of the stance" for c in conds)
    blocks: list = [Text(
        "Ground reaction forces of the plate contacts (stances that one force plate saw whole), divided by body "
        "weight and time-normalised over the stance from foot strike (0 %) to foot off (100 %). The event "
        f"instants are the means over the kept strides ({ev_txt}). Heel rise, marked in the thesis figures, is "
        "not detected by the pipeline.")]
    vert = {c: pooled_curves(d, c, "grf_vertical_bw") for c in conds}
    blocks.append(Figure(partial(F.stance_overlay, vert, ylabel="vertical GRF [body weight]", events=ev,
                                 size=(8.0, 4.8)),
                         title="Vertical ground reaction force", ref="Fig. 5.13", size=(8.0, 4.8),
                         caption="Vertical force under the stance foot in body weights, both conditions overlaid "
                                 "(mean and ± 1 SD over contacts). Dashed line: mean instant the other foot leaves "
                                 "the ground (end of the first double support); dotted line: mean instant it lands "
                                 "(start of the second double support). In the thesis the robot-like force peaks "
                                 "higher at landing and unloads in two steps."))
    for c, ref in zip(conds, ("Fig. 5.14", "Fig. 5.15")):
        panels = [("lateral GRF [body weight]\n(+ = medial)", pooled_curves(d, c, "grf_lateral_bw")),
                  ("fore-aft GRF [body weight]\n(+ = forward)", pooled_curves(d, c, "grf_foreaft_bw"))]
        blocks.append(Figure(partial(F.stance_panels, panels, condition=c, colour_=F.colour(c, conds),
                                     events=ev[c], size=(8.0, 6.0)),
                             title=f"Lateral and fore-aft ground reaction forces, {c}", ref=ref, size=(8.0, 6.0),
                             caption=f"{c.capitalize()} walking: sideways force (top, + = toward the body's midline) "
                                     f"and forward force (bottom, − = braking, + = propulsion) under the stance "
                                     f"foot, in body weights, over the stance. Left-foot contacts are mirrored so that "
                                     f"+ is medial for every contact. Black dashed lines: initial contact, opposite "
                                     f"foot off, opposite foot strike, foot off. Line: mean; dark band: ± 1 SD; "
                                     f"light band: full range over contacts."))
    return [Section("Ground reaction forces", blocks)]


@register
def centre_of_pressure(ctx: ReportContext) -> list[Section]:
    d = gait_data(ctx)
    conds = [d.a, d.b]
    cop = {c: pooled_cop(d, c) for c in conds}
    length = {c: foot_length(d, c) for c in conds}
    along, across, ds = {}, {}, {}
    for c in conds:
        L = length[c] if np.isfinite(length[c]) and length[c] > 0 else float("nan")
        along[c] = 100 * cop[c][..., 0] / L if cop[c].size else np.empty((0, 101))
        across[c] = 1000 * cop[c][..., 1] if cop[c].size else np.empty((0, 101))
        e = stance_events(d, c)
        ds[c] = (e["opposite_off"], e["opposite_strike"])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        lens = ", ".join(f"{c} {fmt(1000 * length[c], decimals=0)} mm" for c in conds)
    blocks: list = [Text(
        "Centre of pressure (CoP) of the plate contacts in foot coordinates: along the line from the heel marker to "
        "the toe marker of the flat foot, and across it (left-foot contacts mirrored onto a right foot, + = medial). "
        f"Foot length from the subject's anthropometry ({lens}).")]
    blocks.append(Figure(partial(F.cop_over_stance, along, across, ds, size=(8.5, 6.0)),
                         title="CoP over the stance with the double-support phases", ref="Fig. 5.17", size=(8.5, 6.0),
                         caption="Where the CoP is along the foot (top, % of foot length from the heel marker; dashed "
                                 "lines: the thirds of Table 5-4) and across it (bottom, mm) during the stance, mean "
                                 "and ± 1 SD over contacts; one column per condition. Grey: the two double-support "
                                 "phases (foot strike to opposite foot off, opposite foot strike to foot off), from "
                                 "the mean event instants of the kept strides. In the thesis the robot-like CoP "
                                 "stays put for most of the single support."))
    blocks.append(Figure(partial(F.cop_on_foot, cop, length, size=(8.0, 6.0)),
                         title="CoP paths over the foot outline", ref="Fig. 5.18", size=(8.0, 6.0),
                         caption="CoP path of every plate contact (thin lines) and their mean (thick line) drawn on a "
                                 "foot of the subject's foot length, seen from above with the toes up (width drawn "
                                 "at 36 % of the length, for orientation only), divided into rear, mid and fore "
                                 "thirds. Black dots: the mean path every 10 % of the stance; close dots mean the "
                                 "CoP lingers there."))
    return [Section("Centre of pressure", blocks)]
