"""pipeline.io.units: lab files' unit strings to SI factors, checked against the units' definitions."""
from __future__ import annotations

import pytest

from pipeline.errors import UnitError
from pipeline.io.units import FORCE, LENGTH, MOMENT, factor


def test_the_factors_are_the_units_definitions():
    assert LENGTH["in"] == pytest.approx(25.4 * LENGTH["mm"], rel=1e-15)              # the inch is 25.4 mm
    assert FORCE["lbf"] == pytest.approx(0.45359237 * 9.80665, rel=1e-12)             # pound × standard g
    assert FORCE["kn"] == 1e3 * FORCE["n"]
    for unit, (force, length) in {"n.mm": ("n", "mm"), "n.m": ("n", "m"), "knm": ("kn", "m"),
                                  "n.cm": ("n", "cm")}.items():
        assert MOMENT[unit] == pytest.approx(FORCE[force] * LENGTH[length], rel=1e-15)
    # every spelling of one unit has one factor
    assert {MOMENT[k] for k in ("n.mm", "nmm", "mm.n", "n*mm", "ntmm")} == {1e-3}
    assert {LENGTH[k] for k in ("m", "meter", "metre")} == {1.0}


def test_spelling_is_forgiven_but_not_an_unknown_unit():
    assert factor(" MM ", LENGTH, "length") == 1e-3
    assert factor("N m", MOMENT, "moment") == 1.0                        # spaces dropped: "nm"
    assert factor("N·mm", MOMENT, "moment") == 1e-3                      # the middle dot is a dot
    with pytest.raises(UnitError, match=r"unknown length unit 'furlong' \(known: .*mm") as e:
        factor("furlong", LENGTH, "length", path="raw/x.c3d")
    assert e.value.path == "raw/x.c3d"
