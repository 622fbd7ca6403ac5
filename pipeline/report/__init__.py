"""The gait report: sections (:mod:`.sections`) built by registered builders (:mod:`.gait`), drawn by pure plotting
functions (:mod:`.figures`) and rendered to one self-contained HTML page (:mod:`.html`) and a PDF (:mod:`.pdf`)."""
from pipeline.report.sections import (REGISTRY, Figure, Html, ReportContext, Section, Table, Text, build_sections,
                                      register)

__all__ = ["REGISTRY", "Figure", "Html", "ReportContext", "Section", "Table", "Text", "build_sections", "register"]
