"""The report's figure sections: kinematics over the gait cycle (thesis Figs. 5.5-5.10), ground reaction forces
(Figs. 5.13-5.15) and the centre of pressure (Figs. 5.17-5.18)."""
from __future__ import annotations

import warnings
from functools import partial

import numpy as np

from pipeline.report import figures as F
from pipeline.report.gait.data import MIRRORED, foot_length, gait_data, pooled_cop, pooled_curves, stance_events
from pipeline.report.gait.format import fmt
from pipeline.report.sections import Figure, ReportContext, Section, Text, register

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
