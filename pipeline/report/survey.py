"""Report section of the survey (``stages.survey``): real captures retargeted onto each robot, one row per
trial and robot (issue 16's table).

Input (``ctx.paths["survey"]``): ``survey.json`` (schema ``survey/1``); the section appears only when it exists.
Columns: the fit's kept fractions of the scaled stride, clearance and cadence; the step width [m]; the least
multibody ZMP margin of the nominal and modulated replays [mm]; the PyBullet walk (distance ratio, or when it
fell); the walking speed against the speed needed [m/s]; the result. Files that gave no demonstration follow,
each with its reason.
"""
from __future__ import annotations

import json
import logging
from pathlib import Path

from pipeline.report.sections import Section, Table, Text, register

log = logging.getLogger(__name__)
SCHEMA = "survey/1"


def _pct(v) -> str:
    return "—" if v is None else f"{100 * v:.0f} %"


def _row(r: dict) -> list[str]:
    f = r.get("figures") or {}
    fr = f.get("fractions") or {}
    z = f.get("zmp_margin_min_m") or {}
    mm = lambda v: "—" if v is None else f"{1e3 * v:.1f}"
    if f.get("fell") is None:
        walk = "—"
    else:
        walk = f"fell at {f['fall_time_s']:.1f} s" if f["fell"] else f"{f.get('distance_ratio') or 0:.3f}"
    v, need = f.get("walking_speed_mps"), r.get("speed_needed_mps")
    speed = "—" if v is None else f"{v:.3f}" + ("" if need is None else f" (≥ {need:.3f})")
    ok = r["passed"] and r.get("speed_ok")
    result = "PASS" if ok else ("FAIL: " + (r.get("problem") or ", ".join(
        [c["name"] for c in r.get("checks", []) if not c["ok"]] + ([] if r.get("speed_ok") or not r["passed"]
                                                                   else ["speed"]))))
    return [Path(r["file"]).name, r["robot"], _pct(fr.get("stride")), _pct(fr.get("clearance")),
            _pct(fr.get("cadence")), "—" if f.get("step_width_m") is None else f"{f['step_width_m']:.3f}",
            mm(z.get("nominal")), mm(z.get("modulated")), walk, speed, result]


@register
def survey_sections(ctx):
    path = ctx.paths.get("survey")
    if not path or not Path(path).exists():
        return []
    doc = json.loads(Path(path).read_text())
    if doc.get("schema") != SCHEMA:
        log.warning("%s: schema %r, not %s: the survey is left out of the report", path, doc.get("schema"), SCHEMA)
        return []
    rows = doc.get("rows", [])
    usable = [r for r in rows if r["usable"]]
    unusable = sorted({(Path(r["file"]).name, r.get("problem") or "") for r in rows if not r["usable"]})
    blocks = [
        Text(f"Each capture alone is the demonstration (ingest → events → demo → scale with the fit → ik → dmp → "
             f"walk → replay → dynamics, `python -m stages.retarget`), subject {doc.get('height_m') or 'default'} m "
             f"and {doc.get('mass_kg') or 'default'} kg, scaling rule {doc.get('rule')}. A run passes when both "
             f"replays keep the multibody ZMP inside the support polygon on every sample, PyBullet walks the "
             f"nominal gait without a fall over ≥ 95 % of its planned distance, and the walking speed is at least "
             f"the robot's minimum, or {100 * doc.get('speed_share', 0.8):.0f} % of the scaled demonstration's "
             f"speed where that is lower. {doc['passed']} of {len(usable)} runs pass."),
        Table(["trial", "robot", "stride kept", "clearance kept", "cadence kept", "step width [m]",
               "ZMP margin nominal [mm]", "ZMP margin modulated [mm]", "PyBullet distance ratio", "speed [m/s]",
               "result"], [_row(r) for r in usable],
              caption="Real captures to robots: trial × robot (fractions of the scaled demonstration)"),
    ]
    if unusable:
        blocks.append(Table(["file", "why it gives no demonstration"], [list(u) for u in unusable],
                            caption="Files that are not a usable walking demonstration"))
    return [Section("Real captures to robots", blocks)]
