"""Render a list of sections to one self-contained HTML page: inline CSS, figures as base64 PNG ``<img>`` tags,
no script, no external reference. The same sections give the same bytes."""
from __future__ import annotations

import base64
import html
import io
from typing import Sequence

from matplotlib.figure import Figure as MplFigure

from pipeline.report.figures import freeze_layout, render_style
from pipeline.report.sections import Figure, Html, Section, Table, Text

CSS = """
:root { --ink: #1f2328; --muted: #59636e; --line: #d1d9e0; --band: #f6f8fa; --accent: #1f6feb; }
* { box-sizing: border-box; }
body { margin: 0; color: var(--ink); background: #fff; font: 15px/1.55 system-ui, -apple-system, "Segoe UI",
       Roboto, "DejaVu Sans", Arial, sans-serif; }
main { max-width: 1100px; margin: 0 auto; padding: 28px 28px 60px; }
header h1 { margin: 0 0 4px; font-size: 28px; }
header .subtitle { margin: 0; color: var(--muted); }
nav { margin: 22px 0 8px; padding: 12px 18px; background: var(--band); border: 1px solid var(--line);
      border-radius: 6px; }
nav summary { cursor: pointer; font-weight: 600; font-size: 15px; }
nav ol { margin-top: 6px; }
nav ol { margin: 0; padding-left: 22px; }
nav ol ol { list-style: none; padding-left: 14px; font-size: 13.5px; color: var(--muted); }
a { color: var(--accent); text-decoration: none; }
a:hover { text-decoration: underline; }
section { margin-top: 34px; }
h2 { font-size: 21px; margin: 0 0 10px; padding-bottom: 5px; border-bottom: 2px solid var(--line); }
p { margin: 8px 0; max-width: 75em; }
p.note { color: var(--muted); font-size: 13px; }
.table-wrap { overflow-x: auto; max-width: 100%; margin: 14px 0; }
details { margin: 14px 0; }
details > summary { cursor: pointer; font-weight: 600; font-size: 14px; }
table { border-collapse: collapse; font-size: 13px; font-variant-numeric: tabular-nums; }
caption { text-align: left; font-weight: 600; padding: 4px 0 6px; font-size: 14px; }
th, td { border: 1px solid var(--line); padding: 4px 9px; vertical-align: top; }
th { background: #eef1f4; font-weight: 600; text-align: left; }
tbody tr:nth-child(even) td { background: var(--band); }
td.r, th.r { text-align: right; white-space: nowrap; }
figure { margin: 22px 0; padding: 12px; border: 1px solid var(--line); border-radius: 6px; }
figure img { display: block; width: 100%; max-width: 960px; height: auto; margin: 0 auto; }
figcaption { margin-top: 8px; font-size: 13.5px; color: var(--ink); }
figcaption .ref { color: var(--muted); }
@media print { main { max-width: none; padding: 0; } figure, table { break-inside: avoid; } nav { display: none; } }
"""

DPI = 110
PNG_COLOURS = 256   # a line plot holds few colours: a 256-colour palette PNG looks the same at ~40 % of the bytes


def _drawn(block: Figure) -> MplFigure:
    """The figure block drawn on a fresh canvas, its layout frozen (:func:`freeze_layout`)."""
    with render_style():
        fig = MplFigure(figsize=block.size, layout="constrained")
        block.draw(fig=fig)
        freeze_layout(fig)
    return fig


def _png(fig: MplFigure, dpi: int, colours: int | None) -> bytes:
    """``fig`` at ``dpi`` as PNG bytes without a timestamp or software tag: a palette PNG of ``colours`` (median
    cut, no dither), or full colour with ``colours=None``."""
    from PIL import Image

    # for a palette PNG, the full-colour one is only an intermediate: uncompressed (the palette PNG compresses)
    buf = io.BytesIO()
    with render_style():
        fig.savefig(buf, format="png", dpi=dpi, metadata={"Software": None}, facecolor="white",
                    pil_kwargs=None if colours is None else {"compress_level": 0})
    if colours is None:
        return buf.getvalue()
    img = Image.open(io.BytesIO(buf.getvalue())).convert("RGB")
    out = io.BytesIO()
    img.quantize(colors=colours, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE).save(
        out, format="PNG", optimize=True)
    return out.getvalue()


def figure_png(block: Figure, dpi: int = DPI, colours: int | None = PNG_COLOURS) -> bytes:
    """The figure block drawn on a fresh canvas, as PNG bytes (:func:`_png`)."""
    return _png(_drawn(block), dpi, colours)


class FigureImages:
    """The PNGs of a report's figure blocks at the resolutions ``dpis`` (the page's and the print's), each figure
    drawn and laid out once and saved at every resolution the first time one is asked for: drawing is most of a
    report's time, and the page and the PDF show the same figures. ``png(block, dpi)`` gives the bytes of
    :func:`figure_png` for a resolution in ``dpis``, and draws afresh for any other."""

    def __init__(self, dpis: Sequence[int] = (DPI,)):
        self.dpis = tuple(dpis)
        self._png: dict[tuple[int, int], bytes] = {}
        self._blocks: dict[int, Figure] = {}     # held, so that no other block takes a cached one's id

    def png(self, block: Figure, dpi: int) -> bytes:
        if dpi not in self.dpis:
            return figure_png(block, dpi)
        key = id(block)
        if (key, dpi) not in self._png:
            import matplotlib.pyplot as plt

            fig = _drawn(block)
            for d in self.dpis:
                self._png[key, d] = _png(fig, d, PNG_COLOURS)
            plt.close(fig)
            self._blocks[key] = block
        return self._png[key, dpi]


def _figure_html(block: Figure, number: int, dpi: int, images: FigureImages | None) -> str:
    png = figure_png(block, dpi) if images is None else images.png(block, dpi)
    b64 = base64.b64encode(png).decode("ascii")
    w, h = (int(round(v * dpi)) for v in block.size)
    ref = f' <span class="ref">(mirrors thesis {html.escape(block.ref)})</span>' if block.ref else ""
    title = html.escape(block.title or block.ref or "Figure")
    return (f'<figure id="figure-{number}">\n<img src="data:image/png;base64,{b64}" width="{w}" height="{h}" '
            f'alt="{title}">\n<figcaption><strong>Figure {number}. {title}.</strong>{ref} '
            f'{html.escape(block.caption)}</figcaption>\n</figure>')


def render_html(sections: Sequence[Section], *, title: str = "Report", subtitle: str = "", dpi: int = DPI,
                images: FigureImages | None = None) -> str:
    """One HTML document holding every section; figures numbered in order across sections (their PNGs from
    ``images`` when given: a page and its print share one drawing of each figure)."""
    out = ["<!DOCTYPE html>", '<html lang="en">', "<head>", '<meta charset="utf-8">',
           '<meta name="viewport" content="width=device-width, initial-scale=1">',
           f"<title>{html.escape(title)}</title>", f"<style>{CSS}</style>", "</head>", "<body>", "<main>",
           f"<header><h1>{html.escape(title)}</h1>"
           + (f'<p class="subtitle">{html.escape(subtitle)}</p>' if subtitle else "") + "</header>"]
    # the contents fold under one line, so that the first section (the verdict) is on the first screen
    n_fig = sum(len(s.figures) for s in sections)
    toc, number = [f"<nav><details><summary>Contents: {len(sections)} sections, {n_fig} figures</summary><ol>"], 0
    for s in sections:
        sub = []
        for b in s.figures:
            number += 1
            sub.append(f'<li><a href="#figure-{number}">Figure {number}</a>: {html.escape(b.label())}</li>')
        toc.append(f'<li><a href="#{s.id}">{html.escape(s.title)}</a>'
                   + (f"<ol>{''.join(sub)}</ol>" if sub else "") + "</li>")
    toc.append("</ol></details></nav>")
    out.extend(toc)
    number = 0
    for s in sections:
        out.append(f'<section id="{s.id}">\n<h2>{html.escape(s.title)}</h2>')
        for b in s.blocks:
            if isinstance(b, Figure):
                number += 1
                out.append(_figure_html(b, number, dpi, images))
            elif isinstance(b, (Text, Html, Table)):
                out.append(b.to_html())
            else:
                raise TypeError(f"unknown block {type(b).__name__}")
        out.append("</section>")
    out.extend(["</main>", "</body>", "</html>", ""])
    return "\n".join(out)
