"""pipeline.report.sections: a long per-trial table folds on the page (issue 20) and prints whole in the PDF."""
from __future__ import annotations

from pipeline.report.pdf import print_html, render_pdf
from pipeline.report.sections import COLLAPSE_ROWS, Section, Table


def test_a_long_collapsed_table_folds_under_its_caption_and_a_short_one_does_not():
    long = Table(["Trial", "F1"], [[f"T{i:02d}", "1.00"] for i in range(COLLAPSE_ROWS + 5)], caption="Per trial",
                 collapsed=True)
    h = long.to_html()
    assert h.startswith(f"<details><summary>Per trial ({COLLAPSE_ROWS + 5} rows)</summary>") and "</details>" in h
    assert h.count("<tr>") == COLLAPSE_ROWS + 6                   # every row is there, folded
    short = Table(["Trial"], [["T1"]], caption="Per trial", collapsed=True)
    assert "<details>" not in short.to_html()
    assert "<details>" not in Table(["Trial"], long.rows, caption="Pooled").to_html()


def test_the_pdf_prints_every_row_of_a_collapsed_table():
    rows = [[f"T{i:02d}", "1.00"] for i in range(COLLAPSE_ROWS + 5)]
    sections = [Section("S", [Table(["Trial", "F1"], rows, caption="Per trial", collapsed=True)])]
    page = print_html(sections, title="t")
    assert "<details open>" in page and "<details>" not in page                 # unfolded for print
    assert all(f">T{i:02d}<" in page for i in range(COLLAPSE_ROWS + 5))
    assert render_pdf(sections, title="t").startswith(b"%PDF")


def test_figures_are_palette_pngs_of_the_same_look():
    """A figure is embedded as a 256-colour palette PNG (issue 20, the page's size): its pixels stay within a
    few levels of the full-colour drawing, at a fraction of the bytes."""
    import io

    import numpy as np
    from matplotlib.figure import Figure as MplFigure
    from PIL import Image

    from pipeline.report.html import PNG_COLOURS, figure_png
    from pipeline.report.sections import Figure

    def draw(fig=None):
        fig = fig or MplFigure(figsize=(6, 3))
        ax = fig.subplots()
        x = np.linspace(0, 10, 400)
        for k in range(6):
            ax.fill_between(x, np.sin(x + k) - 0.2, np.sin(x + k) + 0.2, alpha=0.2)
            ax.plot(x, np.sin(x + k), lw=1.2, label=f"curve {k}")
        ax.legend(fontsize=7)
        return fig
    block = Figure(draw, "six curves", size=(6.0, 3.0))
    png = figure_png(block)
    img = Image.open(io.BytesIO(png))
    assert img.mode == "P" and len(img.getcolors(1 << 16)) <= PNG_COLOURS
    raw = figure_png(block, colours=None)
    full = np.asarray(Image.open(io.BytesIO(raw)).convert("RGB"), int)
    quant = np.asarray(img.convert("RGB"), int)
    assert full.shape == quant.shape and np.abs(full - quant).mean() < 1.0
    assert len(png) < 0.7 * len(raw)


def test_figure_images_draw_once_and_match_a_fresh_drawing_at_any_size():
    """A report's figures are drawn once for the page and the print: at each resolution the bytes are those of a
    figure drawn afresh at it, whatever the figure's size in pixels (here not whole at either resolution)."""
    import numpy as np

    from pipeline.report.html import FigureImages, figure_png
    from pipeline.report.sections import Figure

    calls = []

    def draw(fig):
        calls.append(1)
        ax = fig.subplots()
        ax.plot(np.linspace(0, 1, 50), np.linspace(0, 1, 50) ** 2)
        return fig
    block = Figure(draw, "a curve", size=(6.37, 3.33))
    images = FigureImages((110, 150))
    got = {d: images.png(block, d) for d in (110, 150, 110)}
    assert len(calls) == 1                               # one drawing for both resolutions
    for d, png in got.items():
        assert png == figure_png(block, d)
