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
