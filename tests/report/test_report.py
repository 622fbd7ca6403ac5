"""Stage `report`: one self-contained HTML page and a PDF from the gait artifacts of a few default trials.

The inputs are made in-process by the ingest, strides and compare stages on three passes of the default data
plus a second export of one of them (events from the files' labels, as until the events stage exists).
"""
from __future__ import annotations

import base64
import html as html_lib
import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure as MplFigure

from conftest import ROOT
from pipeline.io.artifacts import load_trial, write_json
from pipeline.report import figures as F
from pipeline.report.gait import accuracy_records, event_accuracy, load_gait_data, pooled_accuracy
from pipeline.report.sections import (REGISTRY, Figure, Html, ReportContext, Section, Table, Text,
                                      build_sections, register)
from stages import compare, ingest, strides
from stages.report import cli

RAW = ROOT / "raw"
FILES = ["S01_normal_01.c3d", "S01_normal_03.c3d", "S01_normal_03.csv", "S01_robot_01.c3d"]
TITLES = ["Verdict", "Data summary", "Event detection accuracy", "Gait parameters (Tables 5-3 and 5-4)",
          "Kinematics over the gait cycle", "Ground reaction forces", "Centre of pressure",
          "Statistics across subjects"]
THESIS_FIGURES = ["5.5", "5.6", "5.7", "5.8", "5.9", "5.10", "5.13", "5.14", "5.15", "5.17", "5.18"]
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def label_events(trials: Path, out: Path) -> None:
    """Events artifacts from the files' labelled events (stand-in for the events stage)."""
    for f in sorted(trials.glob("*.npz")):
        t = load_trial(f)
        write_json(out / f"{f.stem}.json", {
            "schema": "events/1", "trial": t.meta.get("trial_id"), "method": "labels",
            "events": [{"side": e.side, "kind": e.kind, "time_s": e.time_s, "frame": 0, "source": "label"}
                       for e in t.events], "labelled": [], "accuracy": {}})


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    root = tmp_path_factory.mktemp("report")
    raw = root / "raw"
    raw.mkdir()
    for name in FILES:
        shutil.copy(RAW / name, raw / name)
    entries = []
    for name in FILES:
        stem = Path(name).stem
        tid = stem + ("_csv" if name.endswith(".csv") else "")
        cond = "normal" if "normal" in stem else "robot-like"
        extra = f'export_of = "{stem}"\n' if name.endswith(".csv") else ""
        entries.append(f'[[trials]]\nid = "{tid}"\nfile = "{name}"\nsubject = "S01"\ncondition = "{cond}"\n{extra}')
    (raw / "trials.toml").write_text('[subjects.S01]\nheight_m = 1.85\nmass_kg = 76.0\nleg_length_m = 0.9805\n'
                                     'foot_length_m = 0.2812\n\n' + "\n".join(entries))
    p = {k: root / "processed" / k for k in ("trials", "events", "strides")}
    p["comparison"] = root / "processed" / "comparison.json"
    assert ingest.cli(["-q", "--manifest", str(raw / "trials.toml"), "--out", str(p["trials"])]) == 0
    label_events(p["trials"], p["events"])
    assert strides.cli(["-q", "--trials", str(p["trials"]), "--events-dir", str(p["events"]),
                        "--out", str(p["strides"])]) == 0
    assert compare.cli(["-q", "--strides", str(p["strides"]), "-o", str(root / "processed" / "comparison.csv")]) == 0
    return root, p


def _args(p: dict, out: Path, **override) -> list[str]:
    q = {**p, **override}
    return ["-q", "--trials", str(q["trials"]), "--events", str(q["events"]), "--strides", str(q["strides"]),
            "--comparison", str(q["comparison"]), "--out", str(out),
            # the gait sections only: no transfer artifacts (the project's own processed/ may hold some)
            "--demo", str(out / "no-demo.npz"), "--robots-out", str(out / "no-robots")]


@pytest.fixture(scope="module")
def reports(inputs):
    """The gait sections' report (its bytes from the same inputs: the robot sections' test builds it twice)."""
    root, p = inputs
    out = root / "reports1"
    assert cli(_args(p, out)) == 0
    return [out]


def test_html_is_self_contained_with_every_section_and_figure(reports):
    html = (reports[0] / "gait_report.html").read_text(encoding="utf-8")
    assert html.startswith("<!DOCTYPE html>")
    for title in TITLES:
        assert f">{title}</h2>" in html, title
    assert html.index(">Verdict</h2>") < html.index(">Data summary</h2>")   # the verdict comes first
    for ref in THESIS_FIGURES:
        assert f"thesis Fig. {ref})" in html, ref
    imgs = re.findall(r'<img src="data:image/png;base64,([A-Za-z0-9+/=]+)"', html)
    assert len(imgs) == len(THESIS_FIGURES) + 1 == html.count("<img ")   # + the group-level curves
    for b64 in imgs:
        png = base64.b64decode(b64, validate=True)
        assert png.startswith(PNG_MAGIC) and len(png) > 10_000
    links = re.findall(r'\b(?:src|href)\s*=\s*"([^"]*)"', html)
    assert links and not [u for u in links if "http" in u or u.startswith("//")]
    assert "<script" not in html and "<link" not in html and "@import" not in html
    # the second export is listed but left out of the statistics
    assert "S01_normal_03_csv" in html and "<td class=\"l\">S01_normal_03</td></tr>" in html


# measures the page once loaded: the elements past the viewport's right edge (a table scrolling in its own box
# does not count), the page's own scroll width, and where the verdict panel sits
PROBE = """<script>
window.addEventListener('load', function () {
  var vw = window.innerWidth, vh = window.innerHeight, wide = [];
  document.body.querySelectorAll('*').forEach(function (el) {
    if (el.closest('.table-wrap') && !el.classList.contains('table-wrap')) { return; }
    var r = el.getBoundingClientRect();
    if (r.width > 0 && r.right > vw + 1) { wide.push(el.tagName + ':' + Math.round(r.right)); }
  });
  var v = document.getElementById('verdict');
  var pre = document.createElement('pre');
  pre.id = 'probe';
  pre.textContent = JSON.stringify({vw: vw, vh: vh, scroll: document.scrollingElement.scrollWidth,
                                    wide: wide.slice(0, 20), verdict_top: v ? v.getBoundingClientRect().top : null});
  document.body.appendChild(pre);
});
</script>"""


@pytest.mark.parametrize("width", [1280, 800])
def test_html_fits_the_screen_in_chromium_with_the_verdict_first(reports, tmp_path, width):
    """Headless Chromium at 1280 and 800 px: a screenshot, no element wider than the viewport, and the verdict
    panel on the first screen (issue 20)."""
    chromium = Path("/usr/bin/chromium")
    if not chromium.exists():
        pytest.skip("/usr/bin/chromium is not installed")
    page = (reports[0] / "gait_report.html").resolve()
    flags = [str(chromium), "--headless", "--no-sandbox", "--disable-gpu", f"--window-size={width},900"]
    shot = tmp_path / "shot.png"
    subprocess.run([*flags, f"--screenshot={shot}", page.as_uri()], check=True, capture_output=True, timeout=60)
    assert shot.read_bytes().startswith(PNG_MAGIC)
    probed = tmp_path / "probed.html"
    probed.write_text(page.read_text(encoding="utf-8").replace("</body>", PROBE + "</body>"), encoding="utf-8")
    dom = subprocess.run([*flags, "--virtual-time-budget=5000", "--dump-dom", probed.as_uri()], check=True,
                         capture_output=True, text=True, timeout=60).stdout
    m = json.loads(html_lib.unescape(re.search(r'<pre id="probe">(.*?)</pre>', dom, re.S).group(1)))
    assert m["vw"] == width and m["wide"] == [] and m["scroll"] <= width
    assert m["verdict_top"] is not None and 0 <= m["verdict_top"] < 0.8 * m["vh"]


def pdf_objects(pdf: bytes) -> bytes:
    """The file's bytes with every Flate stream decompressed (its object streams hold the page tree)."""
    import zlib

    out = [pdf]
    for m in re.finditer(rb"stream\r?\n", pdf):
        try:
            out.append(zlib.decompressobj().decompress(pdf[m.end():m.end() + 50_000_000]))
        except zlib.error:
            continue
    return b"\n".join(out)


def test_pdf_is_the_page_laid_out(reports):
    """The PDF is the HTML page laid out for A4 by WeasyPrint (issue 20): every figure is in it, the folded
    per-trial tables are printed open, and it holds no creation date."""
    pdf = (reports[0] / "gait_report.pdf").read_bytes()
    assert pdf.startswith(b"%PDF")
    objs = pdf_objects(pdf)
    pages = len(re.findall(rb"/Type\s*/Page(?![a-zA-Z])", objs))
    assert pages >= len(THESIS_FIGURES) // 2 + 2
    assert len(re.findall(rb"/Subtype\s*/Image", objs)) >= len(THESIS_FIGURES)
    assert b"CreationDate" not in objs and b"ModDate" not in objs


def test_missing_comparison_is_one_line_and_writes_nothing(inputs, capsys):
    root, p = inputs
    out = root / "reports_missing"
    missing = root / "processed" / "nope.json"
    assert cli(_args(p, out, comparison=missing)) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"error: {missing}: file not found"]
    assert not out.exists() or not any(out.iterdir())


def test_bad_strides_folder_is_one_line(inputs, capsys, tmp_path):
    root, p = inputs
    assert cli(_args(p, tmp_path / "out", strides=tmp_path / "empty")) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and "strides" in err[0]
    assert not (tmp_path / "out").exists()


def test_export_left_out_of_pooled_curves(inputs):
    _, p = inputs
    d = load_gait_data(p["trials"], p["events"], p["strides"], p["comparison"])
    assert [t.id for t in d.trials if t.export_of] == ["S01_normal_03_csv"]
    used = {t.id for t in d.used("normal")}
    assert used == {"S01_normal_01", "S01_normal_03"}
    n_strides = sum(len(t.strides["strides"]) for t in d.used("normal"))
    row = next(r for r in d.comparison["rows"] if r["parameter"] == "cadence_steps_min")
    assert row["normal_n"] == n_strides
    from pipeline.report.gait import pooled_curves, pooled_cop
    assert pooled_curves(d, "normal", "heel_height_m").shape == (n_strides, 101)
    assert pooled_cop(d, "robot-like").shape[1:] == (101, 2)


def _acc(n, mae, tp, fp, fn):
    """An accuracy entry in the events stage's shape: per kind n, errors and per tolerance the counts."""
    p, r = tp / (tp + fp), tp / (tp + fn)
    tol = {"tp": tp, "fp": fp, "fn": fn, "precision": p, "recall": r, "f1": 2 * p * r / (p + r) if p + r else 0.0}
    return {"n": n, "mae_ms": mae, "bias_ms": -1.0, "max_ms": 2 * mae, "at25": tol, "at50": dict(tol)}


def test_accuracy_is_read_defensively(inputs, tmp_path):
    _, p = inputs
    ev = tmp_path / "events"
    shutil.copytree(p["events"], ev)

    def put(stem, accuracy):
        f = ev / f"{stem}.json"
        doc = json.loads(f.read_text())
        doc["method"], doc["accuracy"] = "kinematic", accuracy
        f.write_text(json.dumps(doc))

    put("S01_normal_01", {"n_labelled": 6, "span_s": [1.0, 2.0], "tolerances_ms": [25.0, 50.0],
                          "foot_strike": _acc(4, 8.0, 4, 0, 0), "foot_off": {**_acc(2, 20.0, 1, 1, 1), "note": "x"}})
    put("S01_robot_01", {"foot_strike": _acc(12, 12.0, 6, 2, 6), "weird": [1, 2], "mae_ms": 3})
    put("S01_normal_03_csv", {"foot_strike": _acc(100, 99.0, 0, 100, 100)})  # a second export: not pooled
    put("S01_normal_03", {"n_labelled": 0})                                     # no labels: no row
    (sec,) = event_accuracy(ReportContext({**p, "events": ev}))
    per, pooled = [b for b in sec.blocks if isinstance(b, Table)]
    for c in ("n", "MAE [ms]", "bias [ms]", "F1 @25 ms", "F1 @50 ms", "TP/FP/FN @25 ms", "precision @50 ms"):
        assert c in per.columns, c
    assert [r[:2] for r in per.rows] == [["S01_normal_01", "foot strike"], ["S01_normal_01", "foot off"],
                                         ["S01_normal_03_csv", "foot strike"], ["S01_robot_01", "foot strike"]]
    cols = pooled.columns
    strike = next(r for r in pooled.rows if r[0] == "foot strike")
    assert strike[cols.index("n")] == "16"
    assert strike[cols.index("MAE [ms]")] == "11.0"                 # (4·8 + 12·12) / 16
    assert strike[cols.index("TP/FP/FN @25 ms")] == "10/2/6"
    assert strike[cols.index("F1 @25 ms")] == f"{2 * 10 / (2 * 10 + 2 + 6):.3f}"  # from the summed counts
    assert "S01_normal_03_csv" in pooled.notes
    # odd shapes: None, top-level numbers only, booleans, nested groups that are not tolerances
    recs = accuracy_records([("t", {"mae_ms": 3, "n": 2}), ("u", None), ("v", {"foot_off": {"n": True}}),
                             ("w", {"foot_off": {"left": {"mae_ms": 5.0}}})])
    assert [(t, k, sorted(f)) for t, k, f in recs] == [("t", "all", ["mae_ms", "n"]),
                                                       ("w", "foot_off", ["left.mae_ms"])]
    assert dict(pooled_accuracy(recs))["all"] == {"mae_ms": 3.0, "n": 2.0}


def test_plotting_functions_are_pure():
    rng = np.random.default_rng(0)
    groups = {"normal": rng.normal(size=(5, 101)), "robot-like": rng.normal(size=(3, 101))}
    fig = F.cycle_curves(groups, ylabel="x [m]", foot_off_pct={"normal": 60.0})
    assert isinstance(fig, MplFigure) and len(fig.axes) == 2
    fig = F.cycle_curves({"normal": np.empty((0, 101)), "robot-like": groups["robot-like"]}, ylabel="x",
                         stacked=False)
    assert len(fig.axes) == 1
    cop = {"normal": np.stack([np.linspace(0, 0.25, 101), np.zeros(101)], -1)[None]}
    assert len(F.cop_on_foot(cop, {"normal": 0.28}).axes) == 1
    assert F.colour("normal") == "tab:blue" and F.colour("robot-like") == "tab:orange"


def test_a_registered_section_appears_in_both_renderings():
    from pipeline.report.html import render_html
    from pipeline.report.pdf import render_pdf

    def extra(ctx):
        draw = lambda fig: F.cycle_curves({"normal": np.zeros((2, 101))}, ylabel="y [m]", fig=fig)  # noqa: E731
        return [Section("Robot check", [Text("A later section."), Table(["a", "b"], [["1", "2"]]),
                                        Html("<p><em>joint limits</em> respected</p>", "joint limits respected"),
                                        Table(["empty"], []),
                                        Figure(draw, "caption", ref="Fig. 6.7", size=(6, 3), title="Plot")])]

    sections = build_sections(ReportContext({}), registry=[extra])
    html = render_html(sections, title="T")
    assert ">Robot check</h2>" in html and html.count("<img ") == 1 and "<em>joint limits</em>" in html
    assert render_pdf(sections, title="T").startswith(b"%PDF")
    n = len(REGISTRY)
    register(extra)
    register(extra)
    assert len(REGISTRY) == n + 1 and REGISTRY[-1] is extra
    REGISTRY.remove(extra)


def test_same_inputs_same_bytes_with_the_robot_sections(inputs, default_feet):
    """Same inputs, same bytes: the report with the gait sections and the robot's (the transfer of the default
    data to G1, as `make all` builds it), built twice."""
    root, p = inputs
    built = default_feet[0].parents[2]          # …/robots/g1/feet.npz → the folder with demo.npz and robots/
    outs = [root / "robot_reports1", root / "robot_reports2"]
    for o in outs:
        args = _args(p, o)
        args[args.index("--demo") + 1] = str(built / "demo.npz")
        args[args.index("--robots-out") + 1] = str(built / "robots")
        assert cli(args) == 0
    html = (outs[0] / "gait_report.html").read_text(encoding="utf-8")
    assert "Transfer to the robot: g1</h2>" in html
    for name in ("gait_report.html", "gait_report.pdf"):
        assert (outs[0] / name).read_bytes() == (outs[1] / name).read_bytes(), name


def test_the_pdf_does_not_carry_the_time_it_was_written(monkeypatch):
    """Same sections, same PDF bytes a day apart: the embedded font subsets carry no time of writing (fontTools
    stamps each subset's TrueType head with the clock unless SOURCE_DATE_EPOCH says otherwise)."""
    import time

    from pipeline.report.pdf import render_pdf

    monkeypatch.delenv("SOURCE_DATE_EPOCH", raising=False)
    sections = [Section("Fonts", [Text("Text, so that a font is subset and embedded."), Table(["a"], [["1"]])])]
    day = 1_700_000_000.0   # a fixed instant: the test never reads the clock
    monkeypatch.setattr(time, "time", lambda: day)
    first = render_pdf(sections, title="T")
    monkeypatch.setattr(time, "time", lambda: day + 86400.0)
    assert render_pdf(sections, title="T") == first
    assert "SOURCE_DATE_EPOCH" not in os.environ   # the caller's environment as it was
