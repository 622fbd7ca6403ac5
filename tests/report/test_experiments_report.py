"""Report section of the ch. 7 experiments (pipeline.report.experiments), from small synthetic experiment/1
files in a temporary robot folder."""
from __future__ import annotations

import logging

import pytest
from matplotlib.figure import Figure as MplFigure

from pipeline.io.artifacts import write_json
from pipeline.control.experiments import EXPERIMENTS
from pipeline.report.experiments import NAMES, experiment_sections, flatten, fmt
from pipeline.report.html import render_html
from pipeline.report.pdf import render_pdf
from pipeline.report.sections import BUILDER_MODULES, ReportContext, Table, Text, build_sections

GAINS = [{"direction": d, "after_foot_off_s": t, "without_n": 80.0, "with_n": 120.0, "gain_n": 40.0,
          "early_contacts_with_reset": 1} for d in ("forward", "backward") for t in (0.0, 0.05, 0.1)]
# one backward instant the reset does not raise: no contact came early there
GAINS[-1].update(with_n=80.0, gain_n=0.0, early_contacts_with_reset=0)
FIGURES = {
    "step_up": ({"max_height_m": {"none": 0.004, "rhythmic": 0.021, "discrete": 0.0625}, "ordered": True,
                 "footprint_m": [0.09, 0.05], "footprint_foot_ratio": 0.6},
                {"max_height_m": {"none": 0.005, "rhythmic": 0.025, "discrete": 0.05}, "footprint_m": [0.11, 0.06],
                 "footprint_foot_ratio": [0.5, 0.375]}),
    "step_over": ({"max_height_m": None, "bounded": True, "trials": [{"height_m": 0.01, "ok": False}]},
                  {"max_height_m": 0.05}),
    "turn": ({"passed": True, "touched": 0, "cog_lateral_at_obstacle_m": 0.31}, {"passed": True}),
    "push": ({"mass_kg": 35.0, "table": [], "gains": GAINS, "instants_raised": 5, "instants": 6,
              "instants_raised_by_direction": {"forward": 3, "backward": 2},
              "instants_without_early_contact_by_direction": {"forward": 0, "backward": 1},
              "delay_sweep": [{"delay_s": 0.0, "max_force_n": 120.0}, {"delay_s": 0.05, "max_force_n": 100.0}],
              "fig_7_21": {"force_n": 140.0, "fell_with_reset": False}},
             {"asti_mass_kg": 73.0, "fig_7_21_force_n": 500.0, "fig_7_21_force_n_per_kg": 500.0 / 73.0,
              "phase_difference_peak_deg": 205.0, "shape": "phase resetting raises the tolerated force"}),
}


def write_experiment(folder, name, figures, thesis, png=True, schema="experiment/1"):
    folder.mkdir(parents=True, exist_ok=True)
    write_json(folder / f"{name}.json", {"schema": schema, "robot": "g1", "name": name, "short": True,
                                         "inputs": {}, "outcome": "ok", "figures": figures, "thesis": thesis,
                                         "boxes": [], "series": {}, "png": f"{name}.png", "wall_s": 12.5})
    if png:
        fig = MplFigure(figsize=(4, 1))
        fig.subplots().plot([0, 1], [0, 1])
        fig.savefig(folder / f"{name}.png", format="png", dpi=50)


@pytest.fixture
def robot(tmp_path):
    folder = tmp_path / "robots" / "g1"
    for name, (figures, thesis) in FIGURES.items():
        write_experiment(folder / "experiments", name, figures, thesis, png=name != "turn")
    write_experiment(folder / "experiments", "stairs", {}, {}, schema="experiment/0")   # another schema
    return folder


def _sections(paths):
    return build_sections(ReportContext(paths), registry=[experiment_sections])


def _table(section, caption) -> Table:
    return next(b for b in section.blocks if isinstance(b, Table) and b.caption.startswith(caption))


def test_module_is_registered_last():
    assert BUILDER_MODULES[-1] == "pipeline.report.experiments"


def test_section_summary_and_comparison(robot, caplog):
    with caplog.at_level(logging.WARNING):
        (sec,) = _sections({"robot_dir": robot})
    assert sec.title == "Adaptive locomotion experiments (thesis ch. 7): g1"
    assert "stairs.json skipped" in caplog.text and "experiment/0" in caplog.text
    summary = _table(sec, "Experiments of ch. 7")
    assert len(summary.rows) == len(FIGURES)               # one row per valid JSON, stairs skipped
    assert [r[0] for r in summary.rows] == [EXPERIMENTS[n].title for n in NAMES if n in FIGURES]   # in NAMES order
    assert summary.rows[0][1:] == ["ok", "largest block, discrete", "6.2 cm", "5.0 cm"]
    assert summary.rows[-1][3:] == ["4.00 N/kg", "6.85 N/kg"]
    step_up = dict((r[0], r[1:]) for r in _table(sec, "Stepping up").rows)
    assert step_up["max_height_m.discrete"] == ["5.0 cm", "6.2 cm"]
    assert step_up["max_height_m.none"] == ["0.5 cm", "0.4 cm"]
    assert step_up["footprint_m"] == ["11.0, 6.0 cm", "9.0, 5.0 cm"]
    assert step_up["ordered"] == ["—", "yes"]
    step_over = dict((r[0], r[1:]) for r in _table(sec, "Stepping over").rows)
    assert step_over["max_height_m"] == ["5.0 cm", "none"] and "trials" not in step_over
    push = dict((r[0], r[1:]) for r in _table(sec, "Pushes during walking: ours").rows)
    assert push["fig_7_21_force_n"] == ["500 N", "140 N"] and push["fig_7_21_force_n_per_kg"] == ["6.85 N/kg",
                                                                                              "4.00 N/kg"]
    assert push["phase_difference_peak_deg"] == ["205.0°", "—"] and push["mass_kg"] == ["—", "35.0 kg"]
    assert "fig_7_21.force_n" not in push and "table" not in push and "gains" not in push
    # figures: the PNGs that exist (turn has none)
    assert [f.title for f in sec.figures] == ["Stepping up on a block", "Stepping over an obstacle",
                                              "Pushes during walking"]
    assert all(isinstance(f.draw(), MplFigure) for f in sec.figures)
    intro = next(b for b in sec.blocks if isinstance(b, Text)).text
    assert "eq. 7.1" in intro and "no postural feedback" in intro and "Short version" in intro
    assert "data:image/png;base64," in render_html([sec], title="T")
    assert render_pdf([sec], title="T").startswith(b"%PDF")


def test_push_gains_and_fig_7_21(robot):
    (sec,) = _sections({"robot_dir": robot})
    gains = _table(sec, "Largest push survived")
    assert len(gains.rows) == len(GAINS)
    assert gains.rows[1] == ["forward", "50", "80", "120", "40", "3.43", "1.14", "1"]
    assert gains.rows[-1][-1] == "0"
    assert "at 5 of 6 instants (forward 3 of 3, backward 2 of 3;" in gains.notes
    assert "No contact came sooner than expected after the push at forward 0 of 3, backward 1 of 3" in gains.notes
    # the thesis' criterion stated, and judged on the forward pushes
    assert "The thesis' criterion (7.5.2, 7.6): the reset raises the tolerated forward push at most instants; " \
           "met here (3 of 3 forward)." in gains.notes
    assert _table(sec, "Delay of the phase reset").rows == [["0", "120"], ["50", "100"]]
    text = "\n".join(b.text for b in sec.blocks if isinstance(b, Text))
    assert "140 N (4.00 N/kg)" in text and "500 N on Asti's 73.0 kg (6.85 N/kg)" in text


def test_absent_or_other_schema_gives_no_section(robot, tmp_path):
    assert _sections({"robot_dir": tmp_path / "robots" / "nowhere"}) == []
    bare = tmp_path / "robots" / "bare"
    bare.mkdir()
    assert _sections({"robot_dir": bare}) == []               # no experiments folder
    old = tmp_path / "old" / "g1"
    write_experiment(old / "experiments", "step_up", *FIGURES["step_up"], schema="experiment/0")
    assert _sections({"robot_dir": old}) == []
    assert len(_sections({"robots": tmp_path / "robots"})) == 1   # only g1 has experiments


def test_flatten_and_format():
    assert flatten({"a": {"b_m": 0.05, "c": {}}, "d": 1}) == {"a.b_m": 0.05, "a.c": {}, "d": 1}
    assert fmt("max_height_m.none", 0.005) == "0.5 cm" and fmt("x_n", 499.6) == "500 N"
    assert fmt("x", None) == "none" and fmt("x", float("nan")) == "—" and fmt("x", 0.12345) == "0.123"


def test_the_robot_renders_beside_the_figure_when_named(robot):
    """An experiment whose JSON names its mesh renders shows them after its figure: the snapshots as a figure
    captioned with the run they draw, the animation embedded; one without them shows none."""
    from PIL import Image

    from pipeline.io.artifacts import read_json
    from pipeline.report.sections import Html

    d = robot / "experiments"
    doc = read_json(d / "step_up.json")
    write_json(d / "step_up.json", {**doc, "robot_png": "step_up_robot.png", "robot_gif": "step_up_robot.gif",
                                    "robot_caption": "the discrete strategy over its largest block walked"})
    Image.new("RGB", (48, 36), (200, 200, 200)).save(d / "step_up_robot.png")
    frames = [Image.new("RGB", (20, 10), (40 * k, 0, 0)) for k in range(3)]
    frames[0].save(d / "step_up_robot.gif", save_all=True, append_images=frames[1:], duration=100)
    (sec,) = _sections({"robot_dir": robot})
    titles = [f.title for f in sec.figures]
    assert titles == ["Stepping up on a block", "Stepping up on a block, the simulated robot",
                      "Stepping over an obstacle", "Pushes during walking"]
    assert "largest block walked" in sec.figures[1].caption
    (gif,) = [b for b in sec.blocks if isinstance(b, Html)]
    assert "data:image/gif;base64," in gif.html and "step_up_robot.gif" in gif.text
    assert sec.blocks.index(gif) < sec.blocks.index(_table(sec, "Stepping over"))   # with its own experiment


def test_push_with_the_balance_layer_has_its_own_table(tmp_path):
    """A push run with the balance layer (figures.balance) shows it per instant beside the open loop without reset,
    with the count and the layer's active gains; the comparison table does not list its figures; a push run open
    loop only has no such table."""
    figures, thesis = FIGURES["push"]
    layered = [{"direction": "forward", "after_foot_off_s": 0.05, "open_loop_n": 70.0, "layer_n": 105.0,
                "layer_and_reset_n": 140.0, "gain_n": 70.0, "early_contacts_with_reset": 2},
               {"direction": "backward", "after_foot_off_s": 0.05, "open_loop_n": 70.0, "layer_n": 70.0,
                "layer_and_reset_n": 63.0, "gain_n": -7.0, "early_contacts_with_reset": 0}]
    balance = {"settings": {"foot_force_gain": 0.1, "ankle_roll_gain": 0.0, "foot_force_deadband": 0.15},
               "gains": layered, "instants": 2, "instants_raised": 1,
               "instants_raised_by_direction": {"forward": 1, "backward": 0}, "instants_raised_by_layer_alone": 1}
    folder = tmp_path / "robots" / "g1"
    write_experiment(folder / "experiments", "push", {**figures, "balance": balance}, thesis)
    (sec,) = _sections({"robot_dir": folder})
    table = _table(sec, "Largest push survived with the balance layer")
    assert table.rows == [["forward", "50", "70", "105", "140", "70", "2.00"],
                          ["backward", "50", "70", "70", "63", "-7", "-0.20"]]
    assert "at 1 of 2 instants (forward 1 of 1, backward 0 of 1); by the layer alone at 1." in table.notes
    assert "foot_force_gain 0.1." in table.notes and "ankle_roll_gain" not in table.notes
    comparison = _table(sec, "Pushes during walking: ours vs thesis")
    assert not any(r[0].startswith("balance") for r in comparison.rows)
    write_experiment(folder / "experiments", "push", figures, thesis)
    (sec,) = _sections({"robot_dir": folder})
    assert not any(isinstance(b, Table) and "balance layer" in b.caption for b in sec.blocks)


def test_step_up_and_stairs_with_the_balance_layer(tmp_path):
    """Step-up's heights and the stairs' outcomes with the balance layer (figures.balance) beside the open loop;
    none of that without it."""
    folder = tmp_path / "robots" / "g1"
    settings = {"foot_force_gain": 0.1, "ankle_roll_gain": 0.0}
    figures, thesis = FIGURES["step_up"]
    write_experiment(folder / "experiments", "step_up", {**figures, "balance": {
        "settings": settings, "max_height_m": {"none": 0.008, "rhythmic": None, "discrete": 0.07}}}, thesis)
    stairs = {"with_reset": {"completed": True, "seeds_completed": 6}, "without_reset": {"completed": False,
              "seeds_completed": 2}, "seeds": 8,
              "balance": {"settings": settings, "with_reset": {"completed": True, "seeds_completed": 8},
                          "without_reset": {"completed": True, "seeds_completed": 5}}}
    write_experiment(folder / "experiments", "stairs", stairs, {"with_reset": {"completed": True}})
    (sec,) = _sections({"robot_dir": folder})
    heights = _table(sec, "Largest block walked over with the balance layer")
    assert heights.rows == [["none", "0.4", "0.8"], ["rhythmic", "2.1", "none"], ["discrete", "6.2", "7.0"]]
    assert heights.notes == "The layer's gains: foot_force_gain 0.1."
    assert _table(sec, "Stairs with the balance layer").rows == [["with reset", "yes", "yes", "6 of 8", "8 of 8"],
                                                               ["without reset", "no", "yes", "2 of 8", "5 of 8"]]
    comparison = _table(sec, "Stairs up and down: ours vs thesis")
    assert not any(r[0].startswith("balance") for r in comparison.rows)
    write_experiment(folder / "experiments", "step_up", figures, thesis)
    write_experiment(folder / "experiments", "stairs", {k: v for k, v in stairs.items() if k != "balance"},
                     {"with_reset": {"completed": True}})
    (sec,) = _sections({"robot_dir": folder})
    assert not any(isinstance(b, Table) and "balance layer" in b.caption for b in sec.blocks)


def test_push_criterion_and_the_early_contact_note():
    """Judged on the forward instants (more than half raised), stated either way; no note on early contacts
    where every instant had one."""
    from pipeline.report.experiments import _push_blocks, _push_criterion

    gains = [{"direction": d, "after_foot_off_s": t} for d in ("forward", "backward") for t in (0.0, 0.05, 0.1, 0.15)]
    assert "met here (3 of 4 forward)" in _push_criterion({"forward": 3, "backward": 0}, gains)
    assert "not met here (2 of 4 forward)" in _push_criterion({"forward": 2, "backward": 4}, gains)
    assert _push_criterion(None, gains) == "" and _push_criterion({"forward": 1}, []) == ""
    doc = {"figures": {"gains": gains, "instants": 8, "instants_raised": 2,
                       "instants_raised_by_direction": {"forward": 2, "backward": 0},
                       "instants_without_early_contact_by_direction": {"forward": 0, "backward": 0}}}
    notes = _push_blocks(doc)[0].notes
    assert "No contact came sooner" not in notes and "not met here (2 of 4 forward)" in notes

