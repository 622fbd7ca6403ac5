"""The report's building blocks: a :class:`Section` is a title and a list of blocks (:class:`Text`,
:class:`Html`, :class:`Table`, :class:`Figure`); every block renders both to HTML and to PDF, so the renderers
(:mod:`pipeline.report.html`, :mod:`pipeline.report.pdf`) take any list of sections.

Sections come from *builders* kept in :data:`REGISTRY`. A builder is a function ``builder(ctx) -> list[Section]``:
it reads what it needs through the :class:`ReportContext` (input paths by name and a cache shared by builders)
and returns ``[]`` when its inputs are absent, so optional parts of the report simply do not appear.

To add a section:

1. write a builder in a module (or a subpackage) of this package and decorate it with :func:`register`::

       from pipeline.report.sections import Figure, Section, Table, Text, register

       @register
       def robot_tracking(ctx):
           if "robots" not in ctx.paths or not ctx.paths["robots"].is_dir():
               return []
           ...
           return [Section("Robot tracking", [Text("..."), Table([...], rows), Figure(draw, "caption")])]

2. append the module's name to :data:`BUILDER_MODULES` (its place in that list is the sections' place in the
   report; within a module, registration order; a subpackage's builders take its place, in the order its
   ``__init__`` imports them);
3. if it reads new inputs, give the stage (``stages/report.py``) an option and put the path in ``ctx.paths``.
"""
from __future__ import annotations

import html
import importlib
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence, Union

# modules whose import registers their builders, in report order
BUILDER_MODULES: list[str] = ["pipeline.report.verdict", "pipeline.report.gait", "pipeline.report.transfer", "pipeline.report.validation",
                               "pipeline.report.survey", "pipeline.report.experiments"]


COLLAPSE_ROWS = 12   # a collapsed table longer than this is folded on the page


@dataclass
class Text:
    """Plain-text paragraphs (blank-line separated); ``note`` is drawn smaller and greyer."""
    text: str
    note: bool = False

    def paragraphs(self) -> list[str]:
        return [" ".join(p.split()) for p in re.split(r"\n\s*\n", self.text.strip()) if p.strip()]

    def to_html(self) -> str:
        cls = ' class="note"' if self.note else ""
        return "\n".join(f"<p{cls}>{html.escape(p)}</p>" for p in self.paragraphs())


@dataclass
class Html:
    """A trusted HTML fragment for the page (it must stay self-contained: no script, no external reference) and
    the plain text that stands for it in the PDF."""
    html: str
    text: str = ""

    def to_html(self) -> str:
        return self.html

    def paragraphs(self) -> list[str]:
        return Text(self.text).paragraphs() if self.text else []


@dataclass
class Table:
    """A table of strings. ``align`` per column: "l" or "r" (default: numbers right, text left). ``collapsed``:
    on the page, a long table (more than :data:`COLLAPSE_ROWS` rows) is folded under its caption (``<details>``),
    for per-trial tables whose pooled rows follow; the PDF prints every row."""
    columns: list[str]
    rows: list[list[str]]
    caption: str = ""
    align: str | None = None
    notes: str = ""
    collapsed: bool = False

    def alignment(self) -> str:
        if self.align:
            return self.align
        num = re.compile(r"^[\s<>≈±+−\-–—0-9.,%eE()n=]*$")
        return "".join("r" if all(num.match(str(r[i]) or "") for r in self.rows) and self.rows else "l"
                       for i in range(len(self.columns)))

    def to_html(self) -> str:
        al = self.alignment()
        fold = self.collapsed and len(self.rows) > COLLAPSE_ROWS
        out = [f"<details><summary>{html.escape(self.caption or 'Table')} ({len(self.rows)} rows)</summary>"] \
            if fold else []
        out.append("<div class=\"table-wrap\"><table>")
        if self.caption:
            out.append(f"<caption>{html.escape(self.caption)}</caption>")
        out.append("<thead><tr>" + "".join(f'<th class="{a}">{html.escape(c)}</th>'
                                           for c, a in zip(self.columns, al)) + "</tr></thead><tbody>")
        for r in self.rows:
            out.append("<tr>" + "".join(f'<td class="{a}">{html.escape(str(v))}</td>' for v, a in zip(r, al))
                       + "</tr>")
        out.append("</tbody></table></div>")
        if fold:
            out.append("</details>")
        if self.notes:
            out.append(f'<p class="note">{html.escape(" ".join(self.notes.split()))}</p>')
        return "\n".join(out)


@dataclass
class Figure:
    """A figure drawn by ``draw(fig)`` into a matplotlib Figure or SubFigure of ``size`` inches (w, h).

    ``draw`` is called once per rendering (HTML, PDF), each time on a fresh canvas; with ``fig=None`` it must
    make its own :class:`matplotlib.figure.Figure` (the plotting functions in :mod:`pipeline.report.figures`
    all work both ways). ``ref`` names the thesis figure it mirrors ("Fig. 5.5").
    """
    draw: Callable[..., Any]
    caption: str
    ref: str = ""
    size: tuple[float, float] = (8.0, 5.5)
    title: str = ""

    def label(self) -> str:
        return f"{self.title} ({self.ref} analogue)" if self.ref and self.title else (self.title or self.ref)


Block = Union[Text, Html, Table, Figure]


def _slug(s: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", s.lower()).strip("-") or "section"


@dataclass
class Section:
    title: str
    blocks: list[Block] = field(default_factory=list)
    id: str = ""

    def __post_init__(self):
        self.id = self.id or _slug(self.title)

    @property
    def figures(self) -> list[Figure]:
        return [b for b in self.blocks if isinstance(b, Figure)]


@dataclass
class ReportContext:
    """What builders share: input ``paths`` by name ("trials", "events", "strides", "comparison", …) and a cache
    of loaded data (``ctx.get("gait", loader)`` loads once)."""
    paths: dict[str, Path]
    cache: dict[str, Any] = field(default_factory=dict)

    def get(self, key: str, loader: Callable[[], Any]) -> Any:
        if key not in self.cache:
            self.cache[key] = loader()
        return self.cache[key]


SectionBuilder = Callable[[ReportContext], Sequence[Section]]
REGISTRY: list[SectionBuilder] = []


def register(builder: SectionBuilder) -> SectionBuilder:
    """Append ``builder`` to :data:`REGISTRY` (once); usable as a decorator."""
    if builder not in REGISTRY:
        REGISTRY.append(builder)
    return builder


def _rank(module: str) -> int:
    """The place of a builder defined in ``module``: that of its :data:`BUILDER_MODULES` entry, the module itself
    or a package holding it (``pipeline.report.gait`` for ``pipeline.report.gait.summary``); last if none."""
    for i, m in enumerate(BUILDER_MODULES):
        if module == m or module.startswith(m + "."):
            return i
    return len(BUILDER_MODULES)


def build_sections(ctx: ReportContext, registry: Sequence[SectionBuilder] | None = None) -> list[Section]:
    """Every registered builder's sections: builders of the :data:`BUILDER_MODULES` in that order (within a
    module, in registration order), then any other registered builder; or the given ``registry``'s."""
    if registry is None:
        for m in BUILDER_MODULES:
            importlib.import_module(m)
        registry = sorted(REGISTRY, key=lambda b: _rank(getattr(b, "__module__", "")))
    out: list[Section] = []
    for b in registry:
        out.extend(b(ctx))
    return out
