"""The report's "Data summary" section: the trials found, their strides and contacts, per trial and condition."""
from __future__ import annotations

from pipeline.report.gait.data import gait_data
from pipeline.report.gait.format import MISSING, _finite
from pipeline.report.sections import ReportContext, Section, Table, Text, register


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
              caption="Trials", align="lllrrrrlrl", collapsed=True),
        Table(["Condition", "Trials used", "Strides kept", "Strides dropped", "Plate contacts",
               "Contacts with CoP regions"], per, caption="Per condition (second exports left out)"),
        Text(notes, note=True),
    ])]
