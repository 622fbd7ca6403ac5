"""Render a list of sections to a PDF: the HTML page of :mod:`pipeline.report.html`, laid out for A4 by a real
engine (WeasyPrint: Pango's text layout, CSS paged media), so the PDF is the same document as the page.

For print the folded parts open (the per-trial tables under ``<details>``: every row is printed), the contents
(a navigation aid on screen) give way to the PDF's outline of the section headings, wide tables shrink their
type and wrap their cells instead of scrolling, and figures are drawn at :data:`PRINT_DPI`. No creation date
and no producer in the file, and the embedded font subsets carry a fixed date (their TrueType ``head.modified``,
which fontTools sets to the time of writing unless ``SOURCE_DATE_EPOCH`` gives one): the same sections give the
same bytes, whenever they are rendered.
"""
from __future__ import annotations

import os
from contextlib import contextmanager
from typing import Sequence

from pipeline.report.html import FigureImages, render_html
from pipeline.report.sections import Section

PRINT_DPI = 150
PRINT_CSS = """
@page { size: A4; margin: 16mm 14mm 18mm; @bottom-right { content: counter(page) " / " counter(pages);
        font-size: 9px; color: #666; } }
html { font-size: 11px; }
main { max-width: none; padding: 0; }
nav { display: none; }
.table-wrap { overflow: visible; }
table { font-size: 8.5px; max-width: 100%; }
th, td { padding: 2px 4px; overflow-wrap: break-word; }
td.r, th.r { white-space: normal; }
figure { break-inside: avoid; padding: 6px; }
figure img { max-width: 100%; }
h2 { break-after: avoid; }
details > summary { display: none; }
"""


def print_html(sections: Sequence[Section], *, title: str, subtitle: str = "",
               images: FigureImages | None = None) -> str:
    """The page of :func:`pipeline.report.html.render_html` made for print (module docstring); ``images``: the
    figures' PNGs shared with the screen page's rendering."""
    page = render_html(sections, title=title, subtitle=subtitle, dpi=PRINT_DPI, images=images)
    return page.replace("<details>", "<details open>").replace("</style>", PRINT_CSS + "</style>", 1)


# the font subsets' date when the caller's environment sets none (the reproducible-builds convention, which
# fontTools follows)
FONT_DATE_EPOCH = "0"


@contextmanager
def _fixed_font_date():
    """``SOURCE_DATE_EPOCH`` set to :data:`FONT_DATE_EPOCH` while WeasyPrint subsets the fonts, unless the caller
    set one; the environment as it was afterwards."""
    if "SOURCE_DATE_EPOCH" in os.environ:
        yield
        return
    os.environ["SOURCE_DATE_EPOCH"] = FONT_DATE_EPOCH
    try:
        yield
    finally:
        os.environ.pop("SOURCE_DATE_EPOCH", None)


def render_pdf(sections: Sequence[Section], *, title: str = "Report", subtitle: str = "",
               images: FigureImages | None = None) -> bytes:
    """The PDF of ``sections`` (module docstring); ``images`` as :func:`print_html`'s."""
    import logging

    import weasyprint

    # WeasyPrint logs every CSS property it does not support (the screen-only ones) as a warning
    logging.getLogger("weasyprint").setLevel(logging.ERROR)
    logging.getLogger("fontTools").setLevel(logging.ERROR)
    page = weasyprint.HTML(string=print_html(sections, title=title, subtitle=subtitle, images=images))
    with _fixed_font_date():
        return page.write_pdf()
