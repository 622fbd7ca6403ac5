"""Report sections of the robot checks (pipeline.report.validation): kinematic replay, PyBullet check and the
Table 6-1 range sweep, from small synthetic artifacts in a temporary robots folder."""
from __future__ import annotations

import base64
import csv
import json
import re

import numpy as np
import pytest
from matplotlib.figure import Figure as MplFigure
from PIL import Image

from pipeline.io.artifacts import write_json, write_npz
from pipeline.report.html import render_html
from pipeline.report.pdf import render_pdf
from pipeline.report.sections import BUILDER_MODULES, Html, ReportContext, Table, Text, build_sections
from pipeline.report.validation import validation_sections

TASK = {"step_length": 0.2, "foot_clearance": 0.03, "hip_height": 0.62, "lateral_offset": 0.1, "cadence": 96.0}


def _gait(**over) -> dict:
    g = {"foot_pos_err_m": 0.00042, "foot_ori_err_deg": 0.013, "slip_m": 1.2e-5, "penetration_m": 0.0,
         "position_limit_violations": 0, "velocity_limit_violations": 0, "position_limit_margin_rad": 0.052,
         "velocity_limit_margin_rad_s": 3.4, "zmp_margin_min_m": 0.0123, "zmp_outside_frames": 0,
         "swing_clearance_min_m": 0.0231, "n_frames": 50, "forward_progress_m": 1.2, "feet_crossed_frames": 0,
         "feet_lateral_gap_min_m": 0.09, "task": dict(TASK)}
    g.update(over)
    return g


def _series(n=50, dt=0.02):
    t = np.arange(n) * dt
    support = np.array(["double" if (k // 10) % 2 == 0 else ("left" if (k // 20) % 2 else "right")
                        for k in range(n)])
    return t, support


def write_replay(folder, gaits=("nominal", "modulated"), images=True):
    t, support = _series()
    doc = {"schema": "replay/2", "robot": folder.name, "gaits": {}}
    for i, g in enumerate(gaits):
        over = {} if i == 0 else {"foot_pos_err_m": 0.0021, "zmp_outside_frames": 3, "zmp_margin_min_m": -0.0045,
                                  "velocity_limit_violations": 2, "velocity_limit_margin_rad_s": -0.5}
        doc["gaits"][g] = {**_gait(**over), "png": f"replay_{g}.png", "gif": f"replay_{g}.gif"}
        cop = np.column_stack([0.3 * t, 0.05 * np.sin(3 * t)])
        write_npz(folder / f"replay_{g}.npz", "replay-series/1",
                  {"t": t, "zmp": cop + 0.002, "cop": cop, "zmp_margin": 0.01 - 0.001 * t, "support": support})
        if images:
            fig = MplFigure(figsize=(4, 1))
            fig.subplots().plot([0, 1], [0, 1])
            fig.savefig(folder / f"replay_{g}.png", format="png", dpi=50)
            frames = [Image.new("RGB", (20, 10), (40 * k, 0, 0)) for k in range(3)]
            frames[0].save(folder / f"replay_{g}.gif", save_all=True, append_images=frames[1:], duration=100)
    write_json(folder / "replay.json", doc)


def write_dynamics(folder, fell=False):
    n = 120
    t = np.arange(n) * 0.01
    root_plan = np.column_stack([0.3 * t, np.zeros(n), np.full(n, 0.7)])
    cop = np.column_stack([0.3 * t, 0.04 * np.sin(4 * t)])
    cop[::7] = np.nan
    _, support = _series(n, 0.01)
    slip2 = 0.0123 if fell else 0.0093   # the largest stance slip: > 1 cm for the fallen robot
    write_npz(folder / "dynamics.npz", "dynamics-series/1",
              {"t": t, "root": root_plan * [0.9, 1, 1], "root_plan": root_plan, "cop": cop,
               "cop_ref": np.column_stack([0.3 * t, 0.04 * np.sin(4 * t)]),
               "fz_bw": np.column_stack([0.5 + 0.4 * np.sin(t), 0.5 - 0.4 * np.sin(t)]), "support": support})
    doc = {"schema": "dynamics/2", "robot": folder.name, "fell": fell,
           "fall_time_s": 0.873 if fell else None, "fall_reason": "trunk tilt" if fell else None,
           "duration_s": 1.19, "distance_m": 0.334 if not fell else 0.1, "plan_distance_m": 0.357,
           "distance_ratio": (0.334 if not fell else 0.1) / 0.357, "mean_speed_mps": 0.27, "plan_speed_mps": 0.3,
           "root_err_final_m": 0.036, "tilt_max_deg": 3.2 if not fell else 60.0, "cop_rms_m": 0.0213,
           "cop_rms_filtered_m": 0.0087, "slip_max_m": slip2, "slip_yaw_max_deg": 0.8, "tracking_rms_rad": 0.0123,
           "tracking_leg_rms_rad": 0.0151, "saturation_fraction": 0.0143, "realtime_factor": 1.8,
           "steps_planned": 6, "strides_planned": 3,
           "settings": {"dt": 0.001, "solver_iterations": 100, "kp": 0.1, "kd": 1.0, "friction": 1.0,
                        "spinning_friction": 0.0, "box_soles": True, "sole_size_m": [0.17, 0.05],
                        "tiny_mass_links": ["imu_in_torso", "d435_link"]},
           "slip": [{"side": "left", "start_s": 0.0, "end_s": 0.4, "slip_m": 0.0042, "yaw_deg": 0.8},
                    {"side": "left", "start_s": 0.6, "end_s": 0.9, "slip_m": slip2, "yaw_deg": 1.5},
                    {"side": "right", "start_s": 0.3, "end_s": 0.7, "slip_m": 0.0011, "yaw_deg": 0.1}]}
    write_json(folder / "dynamics.json", doc)


SWEEP_COLUMNS = ["row", "fixed", "varied", "max_step_length_m", "max_speed_mps", "max_cadence_steps_min",
                 "step_length_per_leg", "speed_per_leg_1_s", "thesis_step_length_m", "thesis_speed_mps",
                 "thesis_cadence_steps_min", "thesis_step_length_per_leg", "thesis_speed_per_leg_1_s", "evaluations"]


def write_sweep(folder):
    rows = [{"row": "1", "fixed": "cadence", "varied": "step length", "max_step_length_m": "0.3125",
             "max_speed_mps": "0.5", "max_cadence_steps_min": "", "step_length_per_leg": "0.5432",
             "speed_per_leg_1_s": "0.869", "thesis_step_length_m": "0.18", "thesis_speed_mps": "0.21",
             "thesis_cadence_steps_min": "", "thesis_step_length_per_leg": "0.2653",
             "thesis_speed_per_leg_1_s": "0.3096", "evaluations": "9"},
            {"row": "2", "fixed": "step length", "varied": "cadence", "max_step_length_m": "",
             "max_speed_mps": "0.41", "max_cadence_steps_min": "123.4", "step_length_per_leg": "",
             "speed_per_leg_1_s": "0.713", "thesis_step_length_m": "", "thesis_speed_mps": "0.25",
             "thesis_cadence_steps_min": "110", "thesis_step_length_per_leg": "", "thesis_speed_per_leg_1_s": "0.37",
             "evaluations": "7"}]
    with (folder / "sweep.csv").open("w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, SWEEP_COLUMNS)
        w.writeheader()
        w.writerows(rows)


@pytest.fixture
def robots(tmp_path):
    root = tmp_path / "robots"
    for name in ("g1", "talos", "bare"):
        (root / name).mkdir(parents=True)
    write_replay(root / "g1")
    write_dynamics(root / "g1")
    write_sweep(root / "g1")
    write_dynamics(root / "talos", fell=True)
    (root / "bare" / "plan.json").write_text("{}")   # a robot folder with none of the check artifacts
    return root


def _sections(paths):
    return build_sections(ReportContext(paths), registry=[validation_sections])


def _table(section, caption) -> Table:
    return next(b for b in section.blocks if isinstance(b, Table) and b.caption.startswith(caption))


def _text(section) -> str:
    return "\n".join(b.text for b in section.blocks if isinstance(b, Text))


def test_module_is_registered_after_transfer():
    assert BUILDER_MODULES.index("pipeline.report.validation") == BUILDER_MODULES.index("pipeline.report.transfer") + 1


def test_sections_per_robot_in_order(robots):
    titles = [s.title for s in _sections({"robots": robots})]
    assert titles == ["Kinematic replay: g1", "Dynamic check (PyBullet): g1",
                      "Range of the single demonstration (Table 6-1): g1", "Dynamic check (PyBullet): talos"]
    # one robot folder (the report stage's robot_dir) works alone and is not repeated when also under robots
    assert [s.title for s in _sections({"robot_dir": robots / "talos"})] == ["Dynamic check (PyBullet): talos"]
    assert len(_sections({"robots": robots, "robot_dir": robots / "g1"})) == 4


def test_absent_or_other_schema_gives_no_section(robots, tmp_path):
    assert _sections({"robot_dir": robots / "bare"}) == []
    assert _sections({"robots": tmp_path / "nowhere", "robot_dir": tmp_path / "nowhere" / "g1"}) == []
    old = tmp_path / "old" / "g1"
    old.mkdir(parents=True)
    write_json(old / "dynamics.json", {"schema": "dynamics/1", "fell": False})
    write_json(old / "replay.json", {"schema": "replay/1", "gaits": {}})
    assert _sections({"robot_dir": old}) == []


def test_replay_table_numbers_and_pass_marks(robots):
    (rep, *_) = _sections({"robot_dir": robots / "g1"})
    t = _table(rep, "Kinematic replay")
    assert [r[0] for r in t.rows] == ["nominal", "modulated"]
    col = {c: i for i, c in enumerate(t.columns)}
    nom, mod = t.rows
    assert nom[col["frames"]] == "50"
    assert nom[col["foot error [mm]"]] == "0.420"
    assert nom[col["foot orientation [°]"]] == "0.013"
    assert nom[col["slip [mm]"]] == "0.012"
    assert nom[col["ZMP margin min [mm]"]] == "12.3"
    assert nom[col["swing clearance min [mm]"]] == "23.1"
    assert nom[col["position limit violations (margin [rad])"]] == "0 (0.052)"
    assert mod[col["velocity limit violations (margin [rad/s])"]] == "2 (-0.50)"
    assert mod[col["ZMP margin min [mm]"]] == "-4.5" and mod[col["ZMP outside [frames]"]] == "3"
    acc = _table(rep, "Acceptance criteria")
    assert acc.columns == ["gait", "foot error ≤ 1 mm", "no limit violation", "ZMP inside on every sample",
                           "penetration ≤ 1 mm", "all"]
    assert acc.rows == [["nominal", "pass", "pass", "pass", "pass", "pass"],
                        ["modulated", "FAIL", "FAIL", "FAIL", "pass", "FAIL"]]
    task = _table(rep, "Task parameters")
    assert ["cadence [steps/min]", "96", "96"] in task.rows and ["step length [m]", "0.2", "0.2"] in task.rows
    figs = rep.figures
    assert [f.title for f in figs] == ["Multibody ZMP, nominal gait", "Snapshots, nominal gait",
                                       "Multibody ZMP, modulated gait", "Snapshots, modulated gait"]
    assert figs[1].ref == "Figs. 6.7/6.9"
    gifs = [b for b in rep.blocks if isinstance(b, Html)]
    assert len(gifs) == 2 and "data:image/gif;base64," in gifs[0].html and "replay_nominal.gif" in gifs[0].text
    for f in figs:   # every figure draws on its own canvas
        assert isinstance(f.draw(), MplFigure)


def test_replay_without_images_or_series(robots, tmp_path):
    folder = tmp_path / "r" / "icub"
    folder.mkdir(parents=True)
    write_replay(folder, gaits=("nominal",), images=False)
    (folder / "replay_nominal.npz").unlink()
    (rep,) = _sections({"robot_dir": folder})
    assert rep.figures == [] and not any(isinstance(b, Html) for b in rep.blocks)
    assert _table(rep, "Acceptance criteria").rows == [["nominal", "pass", "pass", "pass", "pass", "pass"]]


def test_dynamics_section(robots):
    (dyn,) = [s for s in _sections({"robot_dir": robots / "g1"}) if s.title.startswith("Dynamic")]
    text = _text(dyn)
    assert "Result: PASS" in text and "walked without falling [pass]" in text
    assert "distance 0.334 m of 0.357 m planned (93.6%) [pass]" in text and "largest slip 9.3 mm [pass]" in text
    m = dict((r[0], r[1]) for r in _table(dyn, "Dynamic check").rows)
    assert m["fell"] == "no" and "fall time [s]" not in m
    assert m["slip (max) [mm]"] == "9.3"
    assert m["CoP error RMS (raw / 10 Hz low-pass) [mm]"] == "21.3 / 8.7"
    assert m["steps / strides planned"] == "6 / 3"
    assert m["effort saturation [% of joint samples]"] == "1.43"
    assert "real-time factor" not in m          # a wall-clock figure: in the log, not in the report
    s = dict((r[0], r[1]) for r in _table(dyn, "Simulation settings").rows)
    assert s["dt"] == "0.001" and s["box soles"] == "yes" and s["sole size m"] == "0.17, 0.05"
    assert s["spinning friction"] == "0" and s["tiny mass links"] == "imu_in_torso, d435_link"
    slip = _table(dyn, "Slip")
    assert slip.rows == [["left", "0.00", "0.40", "4.2", "0.80", "pass"],     # in time order
                         ["right", "0.30", "0.70", "1.1", "0.10", "pass"],
                         ["left", "0.60", "0.90", "9.3", "1.50", "pass"]]
    (fig,) = dyn.figures
    assert len(fig.draw().axes) == 4


def test_fallen_robot_shows_fell_and_time(robots):
    (dyn,) = _sections({"robot_dir": robots / "talos"})
    text = _text(dyn)
    assert "Result: FAIL" in text and "fell at 0.87 s (trunk tilt) [FAIL]" in text
    assert "(28.0%) [FAIL]" in text and "largest slip 12.3 mm [FAIL]" in text
    assert _table(dyn, "Slip").rows[-1][-1] == "FAIL"
    m = dict((r[0], r[1]) for r in _table(dyn, "Dynamic check").rows)
    assert m["fell"] == "yes" and m["fall time [s]"] == "0.873" and m["fall reason"] == "trunk tilt"
    html = render_html([dyn], title="T")
    assert "fell at 0.87 s" in html


def test_sweep_table_beside_the_thesis(robots):
    (sw,) = [s for s in _sections({"robot_dir": robots / "g1"}) if s.title.startswith("Range")]
    a = _table(sw, "Largest gait")
    assert a.columns[:3] == ["row", "fixed (scaled)", "fixed on Asti"]
    assert a.columns[4:10] == ["step length [m]", "Asti [m]", "speed [m/s]", "Asti [m/s]", "cadence [steps/min]",
                               "Asti [steps/min]"]
    # without sweep.json the thesis' own fixed values are not known
    assert a.rows[0] == ["1", "cadence", "—", "step length", "0.312", "0.180", "0.500", "0.210", "—", "—", "9"]
    assert a.rows[1][8:11] == ["123.4", "110.0", "7"]
    p = _table(sw, "Per leg length")
    assert p.rows[0][3:] == ["0.543", "0.265", "0.869", "0.310"] and p.rows[1][3:5] == ["—", "—"]
    text = _text(sw)
    assert "0.53 × its 1.28 m height = 0.678 m" in text and "Winter" in text and "does not give it" in text
    assert "robot's leg length" not in text
    assert "scaled to the robot by equal Froude number: lengths × k" in text and "cadence × 1/√k" in text
    write_json(robots / "g1" / "sweep.json", {"schema": "sweep/1", "leg_length_m": 0.6892, "rows": [
        {"row": "1", "fixed_thesis": {"cadence": 58.0}}, {"row": "2", "fixed_thesis": {"step_length": 0.18}}]})
    (sw,) = [s for s in _sections({"robot_dir": robots / "g1"}) if s.title.startswith("Range")]
    assert "divided by the robot's leg length, 0.689 m" in _text(sw)
    # the scaling used, with this robot's factor: 0.6892 / (0.53 × 1.28) = 1.016
    assert "with k = 0.689 / 0.678 m = 1.016." in _text(sw)
    assert [r[2] for r in _table(sw, "Largest gait").rows] == ["cadence=58", "step_length=0.18"]
    assert not [t for t in sw.blocks if getattr(t, "caption", "").startswith("The same rows with the balance")]
    # stages.sweep --balance: the rows bisected with the balance layer too, beside the open loop
    write_json(robots / "g1" / "sweep.json", {"schema": "sweep/1", "leg_length_m": 0.6892, "rows": [
        {"row": "1", "varied": "step_length", "max": 0.3125, "bounded": True, "speed_mps": 0.5,
         "balance": {"max": 0.35, "bounded": False, "speed_mps": 0.56, "trials": [{}] * 8, "settings": {}}},
        {"row": "2", "varied": "cadence", "max": 123.4, "bounded": True, "speed_mps": 0.41,
         "balance": {"max": None, "bounded": True, "trials": [{}] * 2, "settings": {}}}]})
    (sw,) = [s for s in _sections({"robot_dir": robots / "g1"}) if s.title.startswith("Range")]
    b = _table(sw, "The same rows with the balance layer")
    assert b.rows == [["1", "step_length", "0.3125", "≥ 0.35", "0.500", "0.560", "8"],
                      ["2", "cadence", "123.4", "—", "0.410", "—", "2"]]


def test_sections_render_to_html_and_pdf(robots):
    sections = _sections({"robot_dir": robots / "g1"})
    html = render_html(sections, title="T")
    n_fig = sum(len(s.figures) for s in sections)
    pngs = re.findall(r'<img src="data:image/png;base64,([A-Za-z0-9+/=]+)"', html)
    assert len(pngs) == n_fig == 5
    gifs = re.findall(r'<img src="data:image/gif;base64,([A-Za-z0-9+/=]+)"', html)
    assert len(gifs) == 2 and base64.b64decode(gifs[0]).startswith(b"GIF8")
    assert ">Kinematic replay: g1</h2>" in html and "(mirrors thesis Figs. 6.7/6.9)" in html
    pdf = render_pdf(sections, title="T")
    assert pdf.startswith(b"%PDF")
    assert render_html(sections, title="T") == html   # deterministic


def test_fit_table_shows_each_adaptation_and_its_binding():
    """plan.json's fit becomes a table: demonstrated, scaled and kept values, their ratio and the constraint."""
    from pipeline.report.transfer import _fit_blocks

    fit = {"tests": 25, "notes": ["stride and clearance × 0.865 for the DMP walks (2 rounds)"], "adaptations": [
        {"parameter": "stride", "unit": "m", "demonstrated": 1.341, "scaled": 1.012, "kept": 0.309, "fraction": 0.305,
         "binding": "left_knee_joint at its lower limit at 38 % of the cycle"},
        {"parameter": "cadence", "unit": "steps/min", "demonstrated": 110.5, "scaled": 110.5, "kept": 110.5,
         "fraction": 1.0, "binding": None}]}
    (table,) = _fit_blocks(fit)
    stride, cadence = table.rows
    assert stride == ["stride [m]", "1.341", "1.012", "0.309", "30 %",
                      "left_knee_joint at its lower limit at 38 % of the cycle"]
    assert cadence == ["cadence [steps/min]", "110.5", "110.5", "110.5", "100 %", "—"]
    assert "25 tests" in table.caption and "2 rounds" in table.notes and "PyBullet" not in table.caption
    fit["simulation"] = {"fell": False, "fall_time_s": None, "fall_reason": None, "distance_ratio": 0.9934}
    (table,) = _fit_blocks(fit)
    assert "PyBullet" in table.caption and "did not fall (distance ratio 0.993)" in table.notes
    assert _fit_blocks(None) == []


def test_the_viewer_is_linked_relative_to_the_report(tmp_path):
    """The replay's 3D viewer page (issue 20) is a link, relative to the report's folder, not embedded."""
    folder = tmp_path / "processed" / "robots" / "g1"
    folder.mkdir(parents=True)
    write_replay(folder, gaits=("nominal",), images=False)
    doc = json.loads((folder / "replay.json").read_text())
    doc["gaits"]["nominal"]["viewer"] = "replay_nominal_viewer.html"
    write_json(folder / "replay.json", doc)
    (folder / "replay_nominal_viewer.html").write_text("<!DOCTYPE html>")
    (rep,) = _sections({"robot_dir": folder, "report": tmp_path / "reports"})
    (link,) = [b for b in rep.blocks if isinstance(b, Html)]
    assert 'href="../processed/robots/g1/replay_nominal_viewer.html"' in link.html
    assert "replay_nominal_viewer.html" in link.text               # the PDF names the file
    (folder / "replay_nominal_viewer.html").unlink()                # a viewer named but absent: no link
    (rep,) = _sections({"robot_dir": folder, "report": tmp_path / "reports"})
    assert not any(isinstance(b, Html) for b in rep.blocks)


def test_dynamics_block_shows_the_simulated_robot(robots):
    """The mesh renders of the PyBullet run that dynamics.json names (issue 20): snapshots as a figure, the
    animation embedded."""
    folder = robots / "g1"
    doc = json.loads((folder / "dynamics.json").read_text())
    write_json(folder / "dynamics.json", {**doc, "gait": "nominal", "robot_png": "dynamics_nominal_robot.png",
                                          "robot_gif": "dynamics_nominal_robot.gif"})
    Image.new("RGB", (48, 36), (200, 200, 200)).save(folder / "dynamics_nominal_robot.png")
    frames = [Image.new("RGB", (20, 10), (40 * k, 0, 0)) for k in range(3)]
    frames[0].save(folder / "dynamics_nominal_robot.gif", save_all=True, append_images=frames[1:], duration=100)
    (dyn,) = [s for s in _sections({"robot_dir": folder}) if s.title.startswith("Dynamic")]
    assert [f.title for f in dyn.figures] == ["PyBullet run", "The simulated robot, nominal gait"]
    (gif,) = [b for b in dyn.blocks if isinstance(b, Html)]
    assert "data:image/gif;base64," in gif.html and "dynamics_nominal_robot.gif" in gif.text
