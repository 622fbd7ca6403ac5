"""Render a list of sections to a PDF (matplotlib PdfPages, A4 portrait): a contents page, text and tables flowed
down the pages (tables as matplotlib tables, split across pages with the header repeated), and each figure on
a page of its own with its caption. No creation date or producer in the file: the same sections give the same
bytes."""
from __future__ import annotations

import io
import textwrap
from typing import Sequence

from matplotlib.backends.backend_pdf import PdfPages
from matplotlib.figure import Figure as MplFigure

from pipeline.report.figures import freeze_layout, render_style
from pipeline.report.sections import Figure, Html, Section, Table, Text

PAGE = (8.27, 11.69)          # A4 [in]
MARGIN = 0.6                  # [in]
WIDTH = PAGE[0] - 2 * MARGIN
BODY_PT, TABLE_PT = 9.0, 7.0


def char_in(pt: float, table: bool = False) -> float:
    """Average DejaVu Sans character width [in] at ``pt`` points: prose, or table cells (digits, capitals and
    underscores are wider)."""
    return (0.64 if table else 0.55) * pt / 72


def line_in(pt: float) -> float:
    """Line height [in] at ``pt`` points (line spacing 1.3)."""
    return 1.32 * pt / 72


def _wrap(text: str, width_in: float, pt: float) -> list[str]:
    return textwrap.wrap(text, max(10, int(width_in / char_in(pt)))) or [""]


class _Pages:
    """Flow layout of text and tables on A4 pages; figures get their own page."""

    def __init__(self, title: str):
        self.title = title
        self.pages: list[MplFigure] = []
        self.page: MplFigure | None = None
        self.y = 0.0  # [in] from the top

    def new(self) -> MplFigure:
        self.page = MplFigure(figsize=PAGE)
        self.pages.append(self.page)
        self.y = MARGIN
        return self.page

    def room(self) -> float:
        return PAGE[1] - MARGIN - 0.3 - self.y

    def need(self, h: float) -> None:
        if self.page is None or self.room() < h:
            self.new()

    def text(self, s: str, pt: float = BODY_PT, weight: str = "normal", colour: str = "black",
             after: float = 0.08) -> None:
        lines = _wrap(s, WIDTH, pt)
        lh = line_in(pt)
        i = 0
        while i < len(lines):
            self.need(lh * min(2, len(lines) - i))
            k = max(1, min(len(lines) - i, int(self.room() // lh)))
            self.page.text(MARGIN / PAGE[0], 1 - self.y / PAGE[1], "\n".join(lines[i:i + k]), va="top", ha="left",
                           fontsize=pt, fontweight=weight, color=colour, linespacing=1.3)
            self.y += k * lh
            i += k
        self.y += after

    def heading(self, s: str, pt: float = 15.0) -> None:
        self.need(0.9)
        self.page.text(MARGIN / PAGE[0], 1 - self.y / PAGE[1], s, va="top", ha="left", fontsize=pt,
                       fontweight="bold")
        self.y += pt / 72 * 1.6
        self.page.add_artist(_rule(self.page, self.y - 0.05))
        self.y += 0.1

    def table(self, t: Table) -> None:
        if not t.rows:
            t = Table(t.columns, [["(none)"] + [""] * (len(t.columns) - 1)], t.caption, t.align, t.notes)
        cw, pt = _column_chars(t, WIDTH)
        head = [_cell_lines(c, cw[i], keep=False) for i, c in enumerate(t.columns)]
        body = [[_cell_lines(str(v), cw[i]) for i, v in enumerate(r)] for r in t.rows]
        lh, pad = line_in(pt), 0.07
        h_head = max(len(c) for c in head) * lh + pad
        heights = [max(len(c) for c in r) * lh + pad for r in body] or []
        al = t.alignment()
        if t.caption:
            self.need(0.25 + h_head + (heights[0] if heights else 0))
            self.text(t.caption, pt=9.5, weight="bold", after=0.04)
        i, first = 0, True
        while first or i < len(body):
            first = False
            self.need(h_head + (heights[i] if i < len(heights) else 0) + 0.05)
            room = self.room() - h_head
            j, used = i, 0.0
            while j < len(body) and used + heights[j] <= room:
                used += heights[j]
                j += 1
            j = max(j, min(i + 1, len(body)))
            used = sum(heights[i:j])
            _draw_table(self.page, self.y, head, body[i:j], [h_head] + heights[i:j], cw, al, pt)
            self.y += h_head + used + 0.12
            i = j
        if t.notes:
            self.text(t.notes, pt=8.0, colour="0.35")

    def figure(self, b: Figure, number: int, section: str) -> None:
        page = MplFigure(figsize=PAGE, layout="constrained")
        page.get_layout_engine().set(w_pad=0.03, h_pad=0.03, hspace=0.0, wspace=0.0)
        self.pages.append(page)
        self.page, self.y = None, 0.0  # the next text starts a new page
        inner_h = PAGE[1] - 2 * MARGIN
        inner = page.subfigures(3, 3, width_ratios=[MARGIN, WIDTH, MARGIN], height_ratios=[MARGIN, inner_h, MARGIN],
                                wspace=0, hspace=0)[1, 1]
        ref = f" (mirrors thesis {b.ref})" if b.ref else ""
        head = _wrap(f"Figure {number}. {b.title or b.ref}{ref}", WIDTH, 12.0)
        cap = _wrap(b.caption, WIDTH, BODY_PT)
        head_h = 0.3 + len(head) * line_in(12.0) + 0.1
        cap_h = len(cap) * line_in(BODY_PT) + 0.3
        body_h = min(inner_h - head_h - cap_h - 0.4, WIDTH * b.size[1] / b.size[0])
        rest = max(0.01, inner_h - head_h - cap_h - body_h)
        top, body, bottom, _ = inner.subfigures(4, 1, height_ratios=[head_h, body_h, cap_h, rest], hspace=0)
        top.text(0.0, 1.0, section, va="top", ha="left", fontsize=8.5, color="0.4")
        top.text(0.0, 1.0 - 0.3 / head_h, "\n".join(head), va="top", ha="left", fontsize=12, fontweight="bold",
                 linespacing=1.3)
        b.draw(fig=body)
        freeze_layout(page)
        bottom.text(0.0, 1.0 - 0.15 / cap_h, "\n".join(cap), va="top", ha="left", fontsize=BODY_PT, linespacing=1.3)


def _rule(page: MplFigure, y_in: float):
    from matplotlib.lines import Line2D

    y = 1 - y_in / PAGE[1]
    return Line2D([MARGIN / PAGE[0], 1 - MARGIN / PAGE[0]], [y, y], transform=page.transFigure, color="0.75",
                  lw=1.0)


def _nobreak(s: str) -> str:
    """Keep "mean ± SD" and "a / b" together when wrapping a cell."""
    return s.replace(" ± ", "\u00a0±\u00a0").replace(" / ", "\u00a0/\u00a0")


def _column_chars(t: Table, width_in: float) -> tuple[list[int], float]:
    """Width of each column in characters and the font size [pt]: each column as wide as its longest cell
    (at most 40 characters), narrowed toward its longest unbreakable word until the table fits ``width_in``;
    the font shrinks (down to 5.5 pt) only when even the unbreakable words do not fit."""
    n = len(t.columns)
    minw, pref = [], []
    for i in range(n):
        cells = [_nobreak(str(r[i])) for r in t.rows] or [""]
        words = [w for c in cells + [t.columns[i]] for w in c.split()] or [""]
        lo = max(max(len(w) for w in words), 3) + 2
        minw.append(lo)
        pref.append(max(lo, min(max(len(c) for c in cells), 40) + 2))
    pt = TABLE_PT
    total = int(width_in / char_in(pt, True))
    if sum(minw) > total:
        pt = max(5.5, TABLE_PT * total / sum(minw))
        total = int(width_in / char_in(pt, True))
    w = list(pref)
    while sum(w) > total:
        slack = [w[i] - minw[i] for i in range(n)]
        if max(slack) <= 0:
            break
        k = max(range(n), key=lambda i: (w[i] if slack[i] > 0 else -1, -i))
        w[k] -= 1
    return w, pt


def _cell_lines(s: str, chars: int, keep: bool = True) -> list[str]:
    lines = textwrap.wrap(_nobreak(s) if keep else s, max(3, chars - 2), break_long_words=False,
                          break_on_hyphens=False)
    return [ln.replace("\u00a0", " ") for ln in lines] or [""]


def _draw_table(page: MplFigure, y_in: float, head, rows, heights, cw, align, pt) -> None:
    total_h = sum(heights)
    width = WIDTH * min(1.0, sum(cw) / (WIDTH / char_in(pt, True)))
    ax = page.add_axes([MARGIN / PAGE[0], 1 - (y_in + total_h) / PAGE[1], width / PAGE[0], total_h / PAGE[1]])
    ax.set_axis_off()
    text = [["\n".join(c) for c in r] for r in rows]
    tab = ax.table(cellText=text or None, colLabels=["\n".join(c) for c in head], colWidths=[w / sum(cw) for w in cw],
                   bbox=[0, 0, 1, 1], cellLoc="left")
    tab.auto_set_font_size(False)
    tab.set_fontsize(pt)
    for (r, c), cell in tab.get_celld().items():
        cell.set_height(heights[r] / total_h)
        cell.set_edgecolor("0.75")
        cell.set_linewidth(0.5)
        cell.PAD = 0.04
        a = align[c] if c < len(align) else "l"
        cell.get_text().set_horizontalalignment("right" if a == "r" and r > 0 else "left")
        cell._loc = "right" if a == "r" and r > 0 else "left"
        if r == 0:
            cell.set_facecolor("#e8ecf0")
            cell.get_text().set_fontweight("bold")
        elif r % 2 == 0:
            cell.set_facecolor("#f6f8fa")


def pdf_pages(sections: Sequence[Section], *, title: str = "Report", subtitle: str = "") -> list[MplFigure]:
    """The A4 page figures of ``sections`` (call inside :func:`render_style`): contents page, then each section
    (text, tables, one page per figure), page numbers in the footer."""
    lay = _Pages(title)
    lay.new()
    lay.text(title, pt=20.0, weight="bold")
    lay.y += 0.1
    if subtitle:
        lay.text(subtitle, colour="0.35")
    lay.y += 0.2
    lay.text("Contents", weight="bold")
    number = 0
    for s in sections:
        lay.text(s.title, after=0.02)
        for b in s.figures:
            number += 1
            lay.text(f"      Figure {number}: {b.label()}", pt=8.0, colour="0.3", after=0.0)
        lay.y += 0.06
    number = 0
    for s in sections:
        if lay.page is None or lay.room() < 4.0 or len(lay.pages) == 1:
            lay.new()  # a section starts a page unless the previous one left more than half a page
        else:
            lay.y += 0.35
        lay.heading(s.title)
        for b in s.blocks:
            if isinstance(b, Figure):
                number += 1
                lay.figure(b, number, s.title)
            elif isinstance(b, Table):
                lay.table(b)
            elif isinstance(b, (Text, Html)):
                note = getattr(b, "note", False)
                for p in b.paragraphs():
                    lay.text(p, pt=8.0 if note else BODY_PT, colour="0.35" if note else "black")
            else:
                raise TypeError(f"unknown block {type(b).__name__}")
    n = len(lay.pages)
    for k, page in enumerate(lay.pages, 1):
        page.text(0.5, 0.35 / PAGE[1], f"{title} — page {k} of {n}", ha="center", va="bottom", fontsize=7.5,
                  color="0.5")
    return lay.pages


def render_pdf(sections: Sequence[Section], *, title: str = "Report", subtitle: str = "") -> bytes:
    """The PDF bytes of ``sections`` (see :func:`pdf_pages`), without creation date, producer or creator."""
    with render_style():
        pages = pdf_pages(sections, title=title, subtitle=subtitle)
        buf = io.BytesIO()
        with PdfPages(buf, metadata={"Title": title, "CreationDate": None, "ModDate": None, "Producer": None,
                                     "Creator": None}) as pdf:
            for page in pages:
                pdf.savefig(page, facecolor="white")
    return buf.getvalue()
