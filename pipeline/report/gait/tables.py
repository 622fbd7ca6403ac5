"""The report's "Gait parameters" section: the comparison's Tables 5-3 and 5-4 analogues, with the thesis' values."""
from __future__ import annotations

from pipeline.gait.compare import REGIONS
from pipeline.report.gait.data import gait_data
from pipeline.report.gait.format import fmt_g, fmt_p, fmt_pct, mean_sd
from pipeline.report.sections import ReportContext, Section, Table, Text, register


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
