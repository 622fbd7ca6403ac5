"""Report sections of the human-to-robot transfer (thesis ch. 6): the single demonstration (Figs. 6.5, 6.6),
the scaled plan with its CoP and LIPM CoG, and the whole-body IK errors.

Inputs (``ctx.paths``): ``demo`` (processed/demo.npz), and the robot folders of ``robots`` (processed/robots/:
every robot built) and/or ``robot_dir`` (one, processed/robots/<robot>/), as :mod:`pipeline.report.validation`:
plan.npz, plan.json, feet.npz, ik.json, dmp.json per robot. Each part appears only when its files exist; one
set of sections per robot, in name order.
"""
from __future__ import annotations


import numpy as np
from matplotlib.figure import Figure as MplFigure

from pipeline.io.artifacts import read_json, read_npz
from pipeline.io.layout import RobotFolder, companion
from pipeline.runs import double_support_spans
from pipeline.report.sections import Figure, Section, Table, Text, register

SHADE = "0.88"


def _fig(fig, size):
    return fig if fig is not None else MplFigure(figsize=size)


def draw_demo_cop(demo: dict, meta: dict):
    def draw(fig=None):
        fig = _fig(fig, (6.0, 5.5))
        ax = fig.subplots()
        cop, sole = demo["cop"], demo["sole"]
        right = np.roll(sole[:-1], 50, axis=0) * [1, -1, 1]
        ax.plot(1e2 * cop[:, 1], 1e2 * cop[:, 0], color="tab:orange", lw=2, label="CoP (demonstration)")
        ax.plot(1e2 * cop[0, 1], 1e2 * cop[0, 0], "*", color="tab:green", ms=12, label="start (left foot strike)")
        ax.plot(1e2 * cop[-2, 1], 1e2 * cop[-2, 0], "x", color="tab:red", ms=10, mew=2, label="end")
        ax.plot(1e2 * sole[:, 1], 1e2 * sole[:, 0], color="tab:blue", lw=1, alpha=0.6, label="left sole point")
        ax.plot(1e2 * right[:, 1], 1e2 * right[:, 0], color="tab:purple", lw=1, alpha=0.6, label="right sole point")
        ax.set_xlabel("lateral, + left of the pelvis [cm]")
        ax.set_ylabel("forward of the pelvis [cm]")
        ax.invert_xaxis()
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="best")
        return fig
    return draw


def draw_feet(feet: dict, t_cycle: float | None):
    def draw(fig=None):
        fig = _fig(fig, (8.0, 6.0))
        axes = fig.subplots(3, 1, sharex=True)
        t = feet["t"]
        sup = feet["support"]
        for ax, k, lab in zip(axes, range(3), ("x (forward)", "y (left)", "z (up)")):
            for a, b in double_support_spans(t, sup):
                ax.axvspan(a, b, color=SHADE, lw=0, zorder=0)
            ax.plot(t, feet["left"][:, k], color="tab:blue", label="left sole")
            ax.plot(t, feet["right"][:, k], color="tab:red", label="right sole")
            ax.set_ylabel(f"{lab} [m]")
            ax.grid(alpha=0.3)
        axes[0].legend(fontsize=8, loc="upper right")
        axes[-1].set_xlabel("time [s]  (grey: double support)")
        return fig
    return draw


def draw_plan(plan: dict):
    def draw(fig=None):
        fig = _fig(fig, (8.0, 6.5))
        ax1, ax2 = fig.subplots(2, 1)
        for foot, c in (("left", "tab:blue"), ("right", "tab:red")):
            on = plan[foot][:, 2] <= 1e-9
            ax1.plot(plan[foot][on, 0], plan[foot][on, 1], "s", ms=3, color=c, alpha=0.3, label=f"{foot} foot on the floor")
        ax1.plot(plan["cop"][:, 0], plan["cop"][:, 1], color="tab:orange", lw=1.5, label="desired CoP")
        ax1.plot(plan["cog_xy"][:, 0], plan["cog_xy"][:, 1], color="k", lw=1.2, label="CoG (LIPM)")
        ax1.set_xlabel("x [m]")
        ax1.set_ylabel("y [m]")
        ax1.grid(alpha=0.3)
        ax1.legend(fontsize=7, ncol=2, loc="upper left")
        t = plan["t"]
        ax2.plot(t, plan["cop"][:, 1], color="tab:orange", label="desired CoP y")
        ax2.plot(t, plan["zmp"][:, 1], "--", color="tab:green", label="ZMP of the LIPM CoG (eq. 6.2)")
        ax2.plot(t, plan["cog_xy"][:, 1], color="k", label="CoG y")
        ax2.set_xlabel("time [s]")
        ax2.set_ylabel("lateral [m]")
        ax2.grid(alpha=0.3)
        ax2.legend(fontsize=7, loc="upper right")
        return fig
    return draw


def draw_dmp(feet: dict, dmp: dict):
    """Demonstrated feet and CoP (feet.npz) against the DMP reference rollout, aligned on a left strike."""
    ref = dmp["reference"]
    t0 = float(dmp["source"]["strides_used_start_s"][0])

    def draw(fig=None):
        fig = _fig(fig, (8.0, 7.0))
        axes = fig.subplots(4, 1, sharex=True)
        dt, n = float(ref["dt_s"]), int(ref["steps"])
        tr = t0 + dt * np.arange(n + 1)
        t = feet["t"]
        m = (t >= tr[0]) & (t <= tr[-1])
        sup = feet["support"][m]
        spans = double_support_spans(t[m], sup)
        left, cop = np.asarray(ref["left_foot"]), np.asarray(ref["cop"])
        panels = [("left foot x [m]", feet["left"][m, 0], left[:, 0]), ("left foot z [m]", feet["left"][m, 2], left[:, 2]),
                  ("CoP x [m]", feet["cop"][m, 0], cop[:, 0]), ("CoP y [m]", feet["cop"][m, 1], cop[:, 1])]
        for ax, (lab, demo, dmp_y) in zip(axes, panels):
            for a, b in spans:
                ax.axvspan(a, b, color=SHADE, lw=0, zorder=0)
            ax.plot(t[m], demo, color="0.3", lw=2.5, alpha=0.6, label="single demonstration")
            ax.plot(tr, dmp_y, color="tab:orange", lw=1.2, label="rhythmic DMP")
            ax.set_ylabel(lab, fontsize=8)
            ax.grid(alpha=0.3)
        axes[0].legend(fontsize=8, loc="upper right")
        axes[-1].set_xlabel("time [s]  (grey: double support)")
        return fig
    return draw


def _fit_blocks(fit: dict | None) -> list:
    """The fit of the scaled demonstration to the robot (plan.json ``fit``): one row per task parameter with the
    demonstrated, scaled and kept values and what bound it."""
    if not fit:
        return []
    fmt = lambda a, v: f"{v:.1f}" if a["unit"] == "steps/min" else f"{v:.3f}"
    rows = [[f"{a['parameter']} [{a['unit']}]", fmt(a, a["demonstrated"]), fmt(a, a["scaled"]), fmt(a, a["kept"]),
             f"{100 * a['fraction']:.0f} %", a["binding"] or "—"] for a in fit.get("adaptations", [])]
    return [Table(["parameter", "demonstrated", "scaled (ch. 6.1.1)", "kept", "kept / scaled", "bound by"], rows,
                  caption=f"Fit of the demonstration to the robot ({fit.get('tests', 0)} tests of the transfer: IK, "
                          f"joint limits, multibody ZMP of the plan and of the DMP walks"
                          + (", the nominal walk in PyBullet" if fit.get("simulation") else "") + ")",
                  notes=" ".join([*fit.get("notes", []), *_simulation_note(fit.get("simulation"))]))]


def _simulation_note(sim: dict | None) -> list[str]:
    """One sentence on the fit's PyBullet walk (plan.json ``fit.simulation``), if it ran."""
    if not sim:
        return []
    if sim.get("fell"):
        return [f"The fit's PyBullet walk fell at {sim.get('fall_time_s') or 0:.2f} s ({sim.get('fall_reason')})."]
    return [f"The fit's PyBullet walk did not fall (distance ratio {sim.get('distance_ratio') or 0:.3f})."]


@register
def transfer_sections(ctx):
    out = []
    demo_path = ctx.paths.get("demo")
    if demo_path and demo_path.exists():
        demo = read_npz(demo_path, "demo/1")
        meta = read_json(companion(demo_path, ".json"), "demo/1")
        ds = [(0.0, meta["opposite_off"]), (meta["opposite_strike"], meta["off"])]
        rows = [["condition", meta["condition"]], ["strides averaged", str(meta["n_strides"])],
                ["trials", ", ".join(meta["trials"])], ["cycle time", f"{meta['cycle_time_s']:.3f} s"],
                ["stride length", f"{meta['stride_length_m']:.3f} m"], ["step width", f"{meta['step_width_m']:.3f} m"],
                ["double support", f"0-{100 * ds[0][1]:.1f} % and {100 * ds[1][0]:.1f}-{100 * ds[1][1]:.1f} %"],
                ["CoP from", meta["cop_source"]]]
        out.append(Section("Single demonstration (thesis ch. 6.4)", [
            Text("One averaged stride of the chosen condition, from the left foot strike, relative to the mid hip "
                 "joint centre (progression frame). The right leg is the left half a cycle later, mirrored "
                 "laterally (thesis 7.2.2). Each signal is made exactly periodic."),
            Table(["", "value"], rows, caption="The demonstration"),
            Figure(draw_demo_cop(demo, meta), "The CoP of the demonstration relative to the pelvis over one stride "
                   "(the thesis plots it in Asti's frame: forward up, lateral across).", ref="Fig. 6.5",
                   title="CoP of the single demonstration", size=(6.0, 5.5)),
        ]))
    from pipeline.report.validation import robot_dirs

    for rd in robot_dirs(ctx):
        out.extend(_robot_sections(RobotFolder(rd)))
    return out


def _robot_sections(rf: RobotFolder) -> list[Section]:
    """One robot's plan, IK and DMP sections (none where its plan is not built)."""
    out: list[Section] = []
    if rf.plan.exists():
        plan = rf.plan.read_npz()
        pj = rf.plan_meta.read_json()
        rows = [["robot", pj["robot"]], ["scaling rule", pj["rule"]],
                ["scale (vertical / lateral / time)", f"{pj['scale']['vertical']:.3f} / {pj['scale']['lateral']:.3f} / "
                                                      f"{pj['scale']['time']:.3f}"],
                ["strides", str(pj["strides"])], ["stride length", f"{pj['stride_length_m']:.3f} m"],
                ["step width", f"{pj['step_width_m']:.3f} m"], ["cycle time", f"{pj['cycle_time_s']:.3f} s"],
                ["foot clearance", f"{pj['foot_clearance_m']:.3f} m"
                 + (f" (capped at {pj['foot_clearance_cap_m']} m)" if pj.get("foot_clearance_cap_m") else "")],
                ["max |ZMP − CoP| (LIPM)", f"{1e3 * pj['zmp_error_max_m']:.2g} mm"]]
        blocks = [Text("The demonstration scaled to the robot (ch. 6.1.1: lengths by the height ratio, lateral by the "
                       "hip-width ratio, cadence kept) and laid out as a walk from standing to standing; the CoG "
                       "follows from the desired CoP through the linear inverted pendulum (eq. 6.2)."),
                  Table(["", "value"], rows, caption="Walking plan"),
                  *_fit_blocks(pj.get("fit")),
                  Figure(draw_plan(plan), "Footholds, the desired CoP and the LIPM CoG on the floor (top); the "
                         "lateral CoP, the ZMP the CoG implies and the CoG over time (bottom).",
                         title="Plan, CoP and CoG", size=(8.0, 6.5))]
        if rf.ik.exists():
            ik = rf.ik.read_json()
            rows = [["frames", str(ik["frames"])], ["foot position error (max)", f"{1e3 * ik['foot_pos_err_m']:.4f} mm"],
                    ["foot orientation error (max)", f"{ik['foot_ori_err_deg']:.4f}°"],
                    ["CoG horizontal error (max)", f"{1e3 * ik['cog_err_m']:.4f} mm"],
                    ["stance foot drift (max)", f"{1e3 * ik['stance_drift_m']:.4f} mm"],
                    ["trunk tilt (max)", f"{ik['trunk_err_deg']:.2g}°"],
                    ["time scale (velocity limits)", f"{ik['time_scale']:.3f}"
                     + (f" ({ik['limiting_joint']})" if ik["time_scale"] > 1 else "")]]
            blocks.append(Table(["", "value"], rows, caption="Whole-body IK (CoG-Jacobian, eqs. 6.6-6.31)",
                                notes=" ".join(ik.get("notes", []))))
        if rf.feet.exists():
            feet = rf.feet.read_npz()
            blocks.append(Figure(draw_feet(feet, pj.get("cycle_time_s")), "The robot's soles relative to its "
                                 "pelvis by forward kinematics of the IK result, double support shaded; these are "
                                 "what the DMPs learn.", ref="Fig. 6.6", title="Feet relative to the pelvis",
                                 size=(8.0, 6.0)))
        out.append(Section(f"Transfer to the robot: {pj['robot']}", blocks))
        if rf.dmp.exists() and rf.feet.exists():
            dmp = rf.dmp.read_json()
            feet = rf.feet.read_npz()
            rms = dmp.get("fit_rms_m", {})
            nominal = dmp["mapping"]["nominal"]
            rows = [[k, f"{1e3 * v:.3f} mm"] for k, v in sorted(rms.items())]
            task = [[k, f"{v:.4g}"] for k, v in sorted(nominal.items())]
            out.append(Section(f"Dynamic movement primitives: {pj['robot']} (thesis ch. 4.2, 7.2)", [
                Text("Rhythmic DMPs of the feet and of the CoP relative to the pelvis, learned from one steady stride "
                     "of the robot's demonstration; the right foot is the left half a cycle later, mirrored; the "
                     "legs' phases are coupled (eq. 7.1). File: dmp.json / dmp.npz (docs/dmp_format.md)."),
                Table(["signal", "fit RMS"], rows, caption="Fit of the rhythmic primitives"),
                Table(["task parameter", "nominal value"], task, caption="Task parameters of the learned gait "
                      "(m, steps/min); GaitDMP.modulate changes them online"),
                Figure(draw_dmp(feet, dmp), "The demonstration the DMPs learned and their reference rollout, over "
                       "four cycles from a left foot strike.", ref="Figs. 6.8, 7.2", title="Demonstration and DMP",
                       size=(8.0, 7.0)),
            ]))
    return out
