"""Unit strings found in lab files and their factors to SI."""
from __future__ import annotations

from pipeline.errors import UnitError

LENGTH = {"mm": 1e-3, "millimeter": 1e-3, "millimetre": 1e-3, "cm": 1e-2, "m": 1.0, "meter": 1.0, "metre": 1.0,
          "in": 0.0254, "inch": 0.0254}
FORCE = {"n": 1.0, "nt": 1.0, "newton": 1.0, "kn": 1e3, "lbf": 4.4482216152605}
MOMENT = {"n.mm": 1e-3, "nmm": 1e-3, "mm.n": 1e-3, "n*mm": 1e-3, "ntmm": 1e-3, "n.m": 1.0, "nm": 1.0, "m.n": 1.0,
          "n*m": 1.0, "ntm": 1.0, "knm": 1e3, "n.cm": 1e-2, "ncm": 1e-2}


def factor(unit: str, table: dict[str, float], what: str, path=None) -> float:
    """SI factor of ``unit`` in ``table``; UnitError naming ``path`` if the unit is unknown."""
    key = unit.strip().lower().replace(" ", "").replace("·", ".")
    if key not in table:
        raise UnitError(path, f"unknown {what} unit {unit!r} (known: {', '.join(sorted(set(table)))})")
    return table[key]
