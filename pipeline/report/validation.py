"""Report sections of the robot checks (DESIGN §8, thesis ch. 6.4 and Table 6-1): the kinematic replay of the
generated walks, the dynamic check in PyBullet, and the range of gaits one demonstration gives.

Inputs (``ctx.paths``): ``robots`` (processed/robots/, every robot folder in it, in name order) and/or
``robot_dir`` (one robot folder, processed/robots/<robot>/). In a robot folder:

- ``replay.json`` (schema ``replay/2``), ``replay_<gait>.npz`` (``t``, ``zmp``, ``cop``, ``zmp_margin``,
  ``support``), the snapshots ``replay_<gait>.png`` and the animation ``replay_<gait>.gif`` it names, the mesh
  renders ``replay_<gait>_robot.png``/``.gif`` and the 3D viewer ``replay_<gait>_viewer.html`` (linked, relative to
  ``ctx.paths["report"]``, the report's folder);
- ``dynamics.json`` (schema ``dynamics/2``; the mesh renders ``robot_png``/``robot_gif`` it names) and
  ``dynamics.npz`` (``t``, ``root``, ``root_plan``, ``cop``, ``cop_ref``, ``fz_bw``, ``support``);
- ``sweep.csv`` (the Table 6-1 analogue, one row per sweep, the thesis' values beside ours) and, optionally,
  ``sweep.json`` for the robot's leg length the per-leg values use.

Each part appears only when its files exist (a file of another schema version is skipped with a warning).
Units in the tables: lengths in mm (errors, margins) or m (distances), angles in degrees, as the column says.
World frame x forward, y left, z up.
"""
from __future__ import annotations

import base64
import csv
import html
import logging
import math
import os
from pathlib import Path
from urllib.parse import quote

import numpy as np
from matplotlib.figure import Figure as MplFigure

from pipeline.io.layout import RobotFolder
from pipeline.thesis_reference import ASTI_HEIGHT_M, ASTI_LEG_M, ASTI_LEG_RATIO
from pipeline.validate.sweep import format_fixed, leg_ratio
from pipeline.runs import double_support_spans
from pipeline.report.sections import Figure, Html, Section, Table, Text, register

log = logging.getLogger(__name__)

SHADE = "0.88"
GIF_EMBED_MAX_BYTES = 4_000_000  # larger animations are named, not embedded in the page

# acceptance criteria (DESIGN §8 / the validation issue)
FOOT_ERR_MAX_M = 1e-3
PENETRATION_MAX_M = 1e-3
DISTANCE_TOL = 0.10        # simulated distance within 10 % of the plan's
SLIP_MAX_M = 0.01          # per stance
TASK_UNITS = {"step_length": "m", "foot_clearance": "m", "hip_height": "m", "lateral_offset": "m",
              "cadence": "steps/min"}


# ----------------------------------------------------------------------------------------------- helpers
def _fig(fig, size):
    return fig if fig is not None else MplFigure(figsize=size)


def _finite(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _num(v, fmt: str = ".3g", scale: float = 1.0) -> str:
    """``v × scale`` formatted, or an em dash for a missing / non-finite value."""
    if v is None or isinstance(v, bool):
        return "—"
    try:
        x = float(v) * scale
    except (TypeError, ValueError):
        return str(v)
    return format(x, fmt) if math.isfinite(x) else "—"


def _mark(ok: bool | None) -> str:
    return "—" if ok is None else ("pass" if ok else "FAIL")


def _shade(ax, spans):
    for a, b in spans:
        ax.axvspan(a, b, color=SHADE, lw=0, zorder=0)


def robot_dirs(ctx) -> list[Path]:
    """The robot folders the report covers: every folder in ``ctx.paths["robots"]`` (name order), then
    ``ctx.paths["robot_dir"]`` if it is another one."""
    out: list[Path] = []
    root = ctx.paths.get("robots")
    if root is not None and Path(root).is_dir():
        out.extend(sorted(p for p in Path(root).iterdir() if p.is_dir()))
    one = ctx.paths.get("robot_dir")
    if one is not None and Path(one).is_dir():
        seen = {p.resolve() for p in out}
        if Path(one).resolve() not in seen:
            out.append(Path(one))
    return out


def _image_figure(path: Path, caption: str, title: str, ref: str = "") -> Figure:
    """A PNG file shown as a report figure (axes off, aspect kept)."""
    from matplotlib.image import imread

    img = imread(str(path))
    h, w = img.shape[:2]
    size = (8.0, max(1.2, 8.0 * h / w))

    def draw(fig=None):
        fig = _fig(fig, size)
        ax = fig.subplots()
        ax.imshow(img, interpolation="antialiased")
        ax.set_axis_off()
        return fig
    return Figure(draw, caption, ref=ref, title=title, size=size)


def _gif_block(path: Path, caption: str) -> Html:
    """The animation embedded in the page (base64 GIF; named only if larger than GIF_EMBED_MAX_BYTES), and
    its file name in the PDF."""
    data = path.read_bytes()
    text = f"{caption} File: {path.name}."
    if len(data) > GIF_EMBED_MAX_BYTES:
        return Html(f'<p class="note">{html.escape(text)} (not embedded: {len(data) / 1e6:.1f} MB)</p>', text)
    b64 = base64.b64encode(data).decode("ascii")
    return Html(f'<figure>\n<img src="data:image/gif;base64,{b64}" alt="{html.escape(caption)}">\n'
                f"<figcaption>{html.escape(caption)} <span class=\"ref\">({html.escape(path.name)})</span>"
                f"</figcaption>\n</figure>", text)


# ----------------------------------------------------------------------------------------------- replay
def _pair(g: dict, count: str, margin: str, fmt: str) -> str:
    """"violations (margin)" of one limit kind."""
    return f"{_num(g.get(count), '.0f')} ({_num(g.get(margin), fmt)})"


def replay_checks(g: dict) -> dict[str, bool | None]:
    """Acceptance criteria of one gait of replay.json: criterion → pass (None if not measured)."""
    fe, pen = g.get("foot_pos_err_m"), g.get("penetration_m")
    pv, vv = g.get("position_limit_violations"), g.get("velocity_limit_violations")
    out = g.get("zmp_outside_frames")
    return {"foot error ≤ 1 mm": (fe <= FOOT_ERR_MAX_M) if _finite(fe) else None,
            "no limit violation": (pv == 0 and vv == 0) if pv is not None and vv is not None else None,
            "ZMP inside on every sample": (out == 0) if out is not None else None,
            "penetration ≤ 1 mm": (pen <= PENETRATION_MAX_M) if _finite(pen) else None}


def draw_replay_zmp(series: dict, gait: str):
    """ZMP x, y of the multibody model against the reference CoP, and its margin to the support polygon."""
    t = np.asarray(series["t"], dtype=float)
    zmp, cop = np.asarray(series["zmp"], float), np.asarray(series["cop"], float)
    margin = np.asarray(series["zmp_margin"], float)
    spans = double_support_spans(t, series["support"])

    def draw(fig=None):
        fig = _fig(fig, (8.0, 6.5))
        axes = fig.subplots(3, 1, sharex=True)
        for i, (ax, name) in enumerate(zip(axes, ("x (forward)", "y (left)"))):
            _shade(ax, spans)
            ax.plot(t, zmp[:, i], color="tab:green", lw=1.2, label="ZMP (multibody)")
            ax.plot(t, cop[:, i], "--", color="k", lw=1.0, label="reference CoP", zorder=3)
            ax.set_ylabel(f"{name} [m]", fontsize=8)
            ax.grid(alpha=0.3)
        axes[0].legend(fontsize=8, loc="upper left")
        ax = axes[2]
        _shade(ax, spans)
        ax.axhline(0.0, color="tab:red", lw=0.8)
        ax.plot(t, 1e3 * margin, color="tab:purple", lw=1.2)
        ax.set_ylabel("ZMP margin [mm]\n(+ inside)", fontsize=8)
        ax.grid(alpha=0.3)
        ax.set_xlabel(f"time [s]  ({gait} gait; grey: double support)")
        return fig
    return draw


def replay_section(folder: Path, report_dir: Path | None = None) -> list[Section]:
    """The replay of every gait in ``folder``; links to files (the 3D viewer) are relative to ``report_dir``."""
    doc = RobotFolder(folder).replay.read_optional()
    if doc is None or not isinstance(doc.get("gaits"), dict) or not doc["gaits"]:
        return []
    robot = doc.get("robot") or folder.name
    # the nominal gait first, then the others as the file lists them (write_json sorts keys)
    gaits = {k: doc["gaits"][k] for k in sorted(doc["gaits"], key=lambda k: k != "nominal")
             if isinstance(doc["gaits"][k], dict)}
    if not gaits:
        return []
    rows, acc, task_keys = [], [], []
    for name, g in gaits.items():
        rows.append([name, _num(g.get("n_frames"), ".0f"),
                     _num(g.get("foot_pos_err_m"), ".3f", 1e3), _num(g.get("foot_ori_err_deg"), ".3f"),
                     _num(g.get("slip_m"), ".3f", 1e3), _num(g.get("penetration_m"), ".2f", 1e3),
                     _pair(g, "position_limit_violations", "position_limit_margin_rad", ".3f"),
                     _pair(g, "velocity_limit_violations", "velocity_limit_margin_rad_s", ".2f"),
                     _num(g.get("zmp_margin_min_m"), ".1f", 1e3), _num(g.get("zmp_outside_frames"), ".0f"),
                     _num(g.get("swing_clearance_min_m"), ".1f", 1e3)])
        checks = replay_checks(g)
        known = [v for v in checks.values() if v is not None]
        acc.append([name, *(_mark(v) for v in checks.values()),
                    _mark(all(known) if known else None)])
        for k in (g.get("task") or {}):
            if k not in task_keys:
                task_keys.append(k)
    crit = list(replay_checks({}).keys())
    blocks = [
        Text("Each generated walk (the gait DMP rollout through the LIPM CoG and the whole-body IK, "
             "pipeline.transfer.generate) replayed by forward kinematics of the full model "
             "(pipeline.validate.replay): foot error against the plan, stance-foot slip, ground penetration of the "
             "sole corners, joint limits, and the ZMP of the multibody model against the support polygon of the "
             "feet on the floor."),
        Table(["gait", "frames", "foot error [mm]", "foot orientation [°]", "slip [mm]", "penetration [mm]",
               "position limit violations (margin [rad])", "velocity limit violations (margin [rad/s])",
               "ZMP margin min [mm]", "ZMP outside [frames]", "swing clearance min [mm]"], rows,
              caption="Kinematic replay (worst over each walk)",
              notes="Margins: smallest distance to a limit (negative = violation); ZMP margin: signed distance to "
                    "the support polygon, positive inside."),
        Table(["gait", *crit, "all"], acc, caption="Acceptance criteria"),
    ]
    if task_keys:
        trow = []
        for k in task_keys:
            unit = TASK_UNITS.get(k, "")
            trow.append([f"{k.replace('_', ' ')}" + (f" [{unit}]" if unit else ""),
                         *(_num((g.get("task") or {}).get(k), ".4g") for g in gaits.values())])
        blocks.append(Table(["task parameter", *gaits.keys()], trow, caption="Task parameters of the walks"))
    for name, g in gaits.items():
        series = RobotFolder(folder).replay_series(name).read_optional(("t", "zmp", "cop", "zmp_margin", "support"))
        if series is not None:
            blocks.append(Figure(draw_replay_zmp(series, name), f"The ZMP of the full multibody model (x, y) "
                                 f"against the reference CoP of the {name} walk, and its margin to the support "
                                 f"polygon (zero line red: below it, the ZMP is outside).",
                                 title=f"Multibody ZMP, {name} gait", size=(8.0, 6.5)))
        png = folder / str(g["png"]) if g.get("png") else RobotFolder(folder).replay_png(name).path
        if png.is_file():
            try:
                blocks.append(_image_figure(png, f"Stick-figure snapshots of the {name} walk (left leg blue, right "
                                            f"leg red, feet as their support rectangles).", ref="Figs. 6.7/6.9",
                                            title=f"Snapshots, {name} gait"))
            except (OSError, ValueError, SyntaxError) as exc:
                log.warning("report: %s skipped (%s)", png, exc)
        gif = folder / str(g["gif"]) if g.get("gif") else RobotFolder(folder).replay_gif(name).path
        if gif.is_file():
            blocks.append(_gif_block(gif, f"Animation of the {name} walk."))
        blocks.extend(_mesh_blocks(folder, g, f"{robot} with its own meshes at four instants of the {name} walk: "
                                   f"support polygon green, multibody ZMP red.", f"The robot, {name} gait",
                                   f"{robot} walking the {name} gait (its URDF meshes; support polygon green, "
                                   f"multibody ZMP red)."))
        viewer = folder / str(g["viewer"]) if g.get("viewer") else None
        if viewer is not None and viewer.is_file():
            blocks.append(_link_block(viewer, report_dir, f"Interactive 3D viewer of the {name} walk (drag to turn, "
                                      f"scroll to zoom; Open Controls → Animations to pause or scrub; opens "
                                      f"offline in a browser)"))
    return [Section(f"Kinematic replay: {robot}", blocks)]


def _mesh_blocks(folder: Path, doc: dict, png_caption: str, png_title: str, gif_caption: str) -> list:
    """The robot drawn with its URDF meshes (pipeline.validate.render): the snapshots ``doc["robot_png"]`` as a
    figure and the animation ``doc["robot_gif"]``, each where named and present."""
    out = []
    png, gif = (folder / str(doc[k]) if doc.get(k) else None for k in ("robot_png", "robot_gif"))
    if png is not None and png.is_file():
        try:
            out.append(_image_figure(png, png_caption, title=png_title))
        except (OSError, ValueError, SyntaxError) as exc:
            log.warning("report: %s skipped (%s)", png, exc)
    if gif is not None and gif.is_file():
        out.append(_gif_block(gif, gif_caption))
    return out


def _link_block(path: Path, report_dir: Path | None, caption: str) -> Html:
    """A link to a file beside the report's artifacts, relative to the report's folder (so that the report and
    the processed/ tree move together), or a file: URI where the report's folder is not known."""
    if report_dir is not None:
        href = Path(os.path.relpath(Path(path).resolve(), Path(report_dir).resolve())).as_posix()
    else:
        href = Path(path).resolve().as_uri()
    return Html(f'<p><a href="{html.escape(quote(href, safe="/:.-_~"))}">{html.escape(caption)}</a> '
                f'<span class="ref">({html.escape(Path(path).name)})</span></p>',
                f"{caption}: {Path(path).name}.")


# ----------------------------------------------------------------------------------------------- dynamics
def dynamics_checks(d: dict) -> dict[str, bool | None]:
    """Pass marks of dynamics.json: walked without falling, distance within 10 % of the plan, slip ≤ 1 cm."""
    ratio, slip = d.get("distance_ratio"), d.get("slip_max_m")
    return {"walked without falling": (not d["fell"]) if isinstance(d.get("fell"), bool) else None,
            "distance within 10 % of the plan": (abs(ratio - 1.0) <= DISTANCE_TOL) if _finite(ratio) else None,
            "slip ≤ 1 cm per step": (slip <= SLIP_MAX_M) if _finite(slip) else None}


def dynamics_verdict(d: dict) -> str:
    """One line: the overall result and each criterion with its measured value."""
    c = dynamics_checks(d)
    parts = []
    if d.get("fell"):
        reason = f" ({d['fall_reason']})" if d.get("fall_reason") else ""
        parts.append(f"fell at {_num(d.get('fall_time_s'), '.2f')} s{reason} [FAIL]")
    elif d.get("fell") is False:
        parts.append("walked without falling [pass]")
    parts.append(f"distance {_num(d.get('distance_m'), '.3f')} m of {_num(d.get('plan_distance_m'), '.3f')} m "
                 f"planned ({_num(d.get('distance_ratio'), '.1%') if _finite(d.get('distance_ratio')) else '—'}) "
                 f"[{_mark(c['distance within 10 % of the plan'])}]")
    parts.append(f"largest slip {_num(d.get('slip_max_m'), '.1f', 1e3)} mm "
                 f"[{_mark(c['slip ≤ 1 cm per step'])}]")
    known = [v for v in c.values() if v is not None]
    overall = "PASS" if known and all(known) else ("FAIL" if known else "not measured")
    return f"Result: {overall}: " + "; ".join(parts) + "."


def _smooth(x: np.ndarray, k: int) -> np.ndarray:
    """Centred moving average over ``k`` samples, normalised at the ends (no drop to zero)."""
    if k <= 1:
        return x
    box = np.ones(k)
    return np.convolve(x, box, mode="same") / np.convolve(np.ones_like(x), box, mode="same")


def draw_dynamics(series: dict, fall_time: float | None):
    """Forward speed of the root against the plan's, CoP x, y against the reference, normal forces."""
    t = np.asarray(series["t"], dtype=float)
    spans = double_support_spans(t, series["support"]) if "support" in series else []
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.01
    k = max(int(round(0.1 / dt)), 1)

    def speed(root):
        root = np.asarray(root, float)
        return _smooth(np.gradient(root[:, 0], t), k) if len(t) > 1 else np.zeros(len(t))

    def draw(fig=None):
        fig = _fig(fig, (8.0, 8.0))
        axes = fig.subplots(4, 1, sharex=True)
        for ax in axes:
            _shade(ax, spans)
            if fall_time is not None:
                ax.axvline(fall_time, color="tab:red", lw=1.0, ls=":")
            ax.grid(alpha=0.3)
        axes[0].plot(t, speed(series["root_plan"]), "--", color="k", lw=1.0, label="plan")
        axes[0].plot(t, speed(series["root"]), color="tab:blue", lw=1.2, label="simulated (root)")
        axes[0].set_ylabel("forward speed [m/s]", fontsize=8)
        axes[0].legend(fontsize=8, loc="upper left")
        cop = np.asarray(series["cop"], float)
        ref = np.asarray(series["cop_ref"], float) if "cop_ref" in series else None
        for i, name in enumerate("xy"):
            ax = axes[1 + i]
            if ref is not None:
                ax.plot(t, ref[:, i], "--", color="k", lw=1.0, label="reference CoP")
            ax.plot(t, cop[:, i], color="tab:orange", lw=0.9, label="CoP of the contact forces")
            ax.set_ylabel(f"CoP {name} [m]", fontsize=8)
        axes[1].legend(fontsize=8, loc="upper left")
        fz = np.asarray(series["fz_bw"], float)
        axes[3].plot(t, fz[:, 0], color="tab:blue", lw=1.0, label="left")
        axes[3].plot(t, fz[:, 1], color="tab:red", lw=1.0, label="right")
        axes[3].set_ylabel("normal force [body weight]", fontsize=8)
        axes[3].legend(fontsize=8, loc="upper left")
        axes[3].set_xlabel("time [s]  (grey: planned double support" + ("; red dotted: fall)" if fall_time
                                                                         is not None else ")"))
        return fig
    return draw


def dynamics_section(folder: Path) -> list[Section]:
    d = RobotFolder(folder).dynamics.read_optional()
    if d is None:
        return []
    robot = d.get("robot") or folder.name
    fell = d.get("fell")
    rows = [["fell", "yes" if fell else ("no" if fell is False else "—")]]
    if fell:
        rows += [["fall time [s]", _num(d.get("fall_time_s"), ".3f")],
                 ["fall reason", str(d.get("fall_reason") or "—")]]
    rows += [
        ["duration of the walk [s]", _num(d.get("duration_s"), ".2f")],
        ["steps / strides planned", f"{_num(d.get('steps_planned'), '.0f')} / "
                                    f"{_num(d.get('strides_planned'), '.0f')}"],
        ["distance (simulated / plan) [m]", f"{_num(d.get('distance_m'), '.3f')} / "
                                           f"{_num(d.get('plan_distance_m'), '.3f')}"],
        ["distance ratio", _num(d.get("distance_ratio"), ".3f")],
        ["mean speed (simulated / plan) [m/s]", f"{_num(d.get('mean_speed_mps'), '.3f')} / "
                                               f"{_num(d.get('plan_speed_mps'), '.3f')}"],
        ["root error at the end [m]", _num(d.get("root_err_final_m"), ".3f")],
        ["trunk tilt (max) [°]", _num(d.get("tilt_max_deg"), ".1f")],
        ["CoP error RMS (raw / 10 Hz low-pass) [mm]", f"{_num(d.get('cop_rms_m'), '.1f', 1e3)} / "
                                                     f"{_num(d.get('cop_rms_filtered_m'), '.1f', 1e3)}"],
        ["slip (max) [mm]", _num(d.get("slip_max_m"), ".1f", 1e3)],
        ["slip yaw (max) [°]", _num(d.get("slip_yaw_max_deg"), ".2f")],
        ["tracking error RMS (all / legs) [rad]", f"{_num(d.get('tracking_rms_rad'), '.4f')} / "
                                                 f"{_num(d.get('tracking_leg_rms_rad'), '.4f')}"],
        ["effort saturation [% of joint samples]", _num(d.get("saturation_fraction"), ".2f", 100.0)],
    ]
    bal = d.get("balance") if isinstance(d.get("balance"), dict) else None
    if bal:
        rows += [["with the balance layer: fell", "yes" if bal.get("fell") else "no"],
                 ["with the balance layer: distance ratio", _num(bal.get("distance_ratio"), ".3f")],
                 ["with the balance layer: CoP error RMS (raw / 10 Hz low-pass) [mm]",
                  f"{_num(bal.get('cop_rms_m'), '.1f', 1e3)} / {_num(bal.get('cop_rms_filtered_m'), '.1f', 1e3)}"],
                 ["with the balance layer: trunk tilt (max) [°]", _num(bal.get("tilt_max_deg"), ".1f")]]
    settings = d.get("settings") or {}
    srows = []
    for k, v in settings.items():
        if isinstance(v, (list, tuple)):
            v = ", ".join(_num(x, ".4g") if _finite(x) else str(x) for x in v) or "—"
        elif isinstance(v, bool) or v is None:
            v = {True: "yes", False: "no", None: "—"}[v]
        elif _finite(v):
            v = _num(v, ".4g")
        srows.append([k.replace("_", " "), str(v)])
    blocks = [
        Text("The generated walk replayed open loop in PyBullet (pipeline.validate.pybullet_check): joint "
             "position servos with the URDF's effort limits, no postural feedback, as in the thesis' "
             "experiments. A fall is a result, not an error."),
        Text(dynamics_verdict(d)),
        Table(["", "value"], rows, caption="Dynamic check", align="lr"),
        Table(["setting", "value"], srows, caption="Simulation settings", align="ll"),
    ]
    slips = sorted((s for s in (d.get("slip") or []) if isinstance(s, dict)),   # in time order, not by side
                   key=lambda s: (s.get("start_s") if _finite(s.get("start_s")) else math.inf, str(s.get("side"))))
    if slips:
        blocks.append(Table(["side", "start [s]", "end [s]", "slip [mm]", "yaw [°]", "≤ 1 cm"],
                            [[str(s.get("side", "")), _num(s.get("start_s"), ".2f"), _num(s.get("end_s"), ".2f"),
                              _num(s.get("slip_m"), ".1f", 1e3), _num(s.get("yaw_deg"), ".2f"),
                              _mark(s["slip_m"] <= SLIP_MAX_M if _finite(s.get("slip_m")) else None)] for s in slips],
                            caption="Slip of the stance feet (one row per stance)"))
    series = RobotFolder(folder).dynamics_series.read_optional(("t", "root", "root_plan", "cop", "fz_bw"))
    if series is not None:
        ft = d.get("fall_time_s") if fell and _finite(d.get("fall_time_s")) else None
        blocks.append(Figure(draw_dynamics(series, ft), "Forward speed of the root (finite differences, 0.1 s "
                             "moving average) against the plan's; the CoP of the foot contact forces (where the "
                             "feet carry ≥ 20 % of the weight) against the reference; the normal force under each "
                             "foot in body weights.", title="PyBullet run", size=(8.0, 8.0)))
    gait = d.get("gait") or "nominal"
    blocks.extend(_mesh_blocks(folder, d, f"{robot} in PyBullet, with its own meshes at four instants of the "
                               f"{gait} walk (as simulated): planned support polygon green, CoP of the contact "
                               f"forces red.", f"The simulated robot, {gait} gait",
                               f"{robot} walking the {gait} gait in PyBullet (its URDF meshes, the simulated "
                               f"pose; planned support polygon green, measured CoP red)."))
    return [Section(f"Dynamic check (PyBullet): {robot}", blocks)]


# ----------------------------------------------------------------------------------------------- sweep
def _read_sweep(path: Path) -> list[dict] | None:
    try:
        with path.open(encoding="utf-8", newline="") as fh:
            rows = list(csv.DictReader(fh))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        log.warning("report: %s skipped (%s)", path, exc)
        return None
    return rows


def _cell(row: dict, key: str, fmt: str) -> str:
    v = (row.get(key) or "").strip()
    if not v:
        return "—"
    try:
        return _num(float(v), fmt)
    except ValueError:
        return v


def _balance_rows(meta: dict, names: set) -> list[list[str]]:
    """The rows of sweep.json bisected with the balance layer too: row, varied, the open loop's and the layer's
    largest value (— without one; ≥ where the upper bound walked), their speeds, the layer's trials."""
    out = []
    for r in meta.get("rows") or []:
        b = r.get("balance") if isinstance(r, dict) else None
        if not isinstance(b, dict) or r.get("row") not in names:
            continue
        best = lambda d: "—" if not _finite(d.get("max")) else (  # noqa: E731
            ("" if d.get("bounded", True) else "≥ ") + _num(float(d["max"]), ".4g"))
        speed = lambda d: _num(float(d["speed_mps"]), ".3f") if _finite(d.get("speed_mps")) else "—"  # noqa: E731
        out.append([str(r.get("row")), str(r.get("varied") or ""), best(r), best(b), speed(r), speed(b),
                    str(len(b.get("trials") or []))])
    return out


def sweep_section(folder: Path) -> list[Section]:
    path = RobotFolder(folder).sweep_csv.path
    if not path.is_file():
        return []
    rows = _read_sweep(path)
    if not rows:
        return []
    meta = RobotFolder(folder).sweep.read_optional()   # optional: the robot's leg length, Asti's fixed values
    leg = meta.get("leg_length_m") if meta is not None else None
    on_asti = {r.get("row"): format_fixed(r["fixed_thesis"]) for r in (meta or {}).get("rows") or []
               if isinstance(r, dict) and isinstance(r.get("fixed_thesis"), dict) and r["fixed_thesis"]
               and all(_finite(v) for v in r["fixed_thesis"].values())}
    lead = lambda r: [r.get("row") or "", r.get("fixed") or "", r.get("varied") or ""]  # noqa: E731
    absolute = [[*lead(r)[:2], on_asti.get(r.get("row"), "—"), lead(r)[2],
                 _cell(r, "max_step_length_m", ".3f"), _cell(r, "thesis_step_length_m", ".3f"),
                 _cell(r, "max_speed_mps", ".3f"), _cell(r, "thesis_speed_mps", ".3f"),
                 _cell(r, "max_cadence_steps_min", ".1f"), _cell(r, "thesis_cadence_steps_min", ".1f"),
                 _cell(r, "evaluations", ".0f")] for r in rows]
    per_leg = [[*lead(r), _cell(r, "step_length_per_leg", ".3f"), _cell(r, "thesis_step_length_per_leg", ".3f"),
                _cell(r, "speed_per_leg_1_s", ".3f"), _cell(r, "thesis_speed_per_leg_1_s", ".3f")] for r in rows]
    asti_leg = ASTI_LEG_RATIO * ASTI_HEIGHT_M
    ours = f"Ours are divided by the robot's leg length, {leg:.3f} m. " if _finite(leg) else ""
    factor = f", with k = {leg:.3f} / {ASTI_LEG_M:.3f} m = {leg_ratio(leg):.3f}" if _finite(leg) else ""
    scaling = ("The fixed values are Asti's (thesis Table 6-1) scaled to the robot by equal Froude number: "
               f"lengths × k (leg of the robot / leg of Asti), cadence × 1/√k{factor}.")
    balanced = _balance_rows(meta, {r.get("row") for r in rows}) if meta is not None else []
    extra = [] if not balanced else [
        Table(["row", "varied", "open loop", "with the balance layer", "speed open loop [m/s]",
               "speed with the layer [m/s]", "evaluations with the layer"], balanced,
              caption="The same rows with the balance layer on, beside the open loop (one run: stages.sweep "
                      "--balance; the layer's settings in sweep.json)")]
    return [Section(f"Range of the single demonstration (Table 6-1): {folder.name}", [
        Text("How far one demonstration stretches (thesis Table 6-1): each row varies task parameters of the gait "
             "DMPs with the others fixed and gives the largest gait the robot reached; the thesis' values for Asti "
             "beside ours, absolute and divided by the leg length, so that robots of different size compare."),
        Text(scaling),
        Table(["row", "fixed (scaled)", "fixed on Asti", "varied", "step length [m]", "Asti [m]", "speed [m/s]",
               "Asti [m/s]", "cadence [steps/min]", "Asti [steps/min]", "evaluations"], absolute,
              caption="Largest gait reached (ours beside the thesis' Table 6-1)"),
        *extra,
        Table(["row", "fixed", "varied", "step length / leg", "Asti", "speed / leg [1/s]", "Asti [1/s]"], per_leg,
              caption="Per leg length"),
        Text(f"{ours}Asti's leg length is an estimate, {ASTI_LEG_RATIO} × its {ASTI_HEIGHT_M} m height = "
             f"{asti_leg:.3f} m (Winter's anthropometry), since the thesis does not give it; the thesis' per-leg "
             f"values use it. Empty cells (—): the row has no such value.", note=True),
    ])]


# ----------------------------------------------------------------------------------------------- builder
@register
def validation_sections(ctx) -> list[Section]:
    """Per robot folder, in order: the kinematic replay, the PyBullet check, the range sweep."""
    out: list[Section] = []
    for folder in robot_dirs(ctx):
        out.extend(replay_section(folder, ctx.paths.get("report")))
        out.extend(dynamics_section(folder))
        out.extend(sweep_section(folder))
    return out
