"""The subject's stature and mass, from what a capture carries: a C3D's ``PROCESSING`` group (Vicon Nexus:
``Height`` [mm], ``Bodymass`` [kg]) or ``SUBJECT`` / ``SUBJECTS`` group (``HEIGHT`` [m or mm], ``WEIGHT`` [kg]),
or a Vicon subject file (``.mp``: ``$Height = 1760``, ``$Bodymass = 74``) alone in the capture's folder; else a
stature estimated from the markers (the leg's ASIS-to-ankle span, an anthropometric share of the stature).

Each figure comes with its source, in the user's words, so that the trial, ``summary.json`` and the report say
where it came from. Metres, kilograms.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pipeline.io.landmarks import present

STATURE_RANGE_M = (0.5, 2.5)
MASS_RANGE_KG = (10.0, 300.0)
#: ASIS-to-lateral-malleolus span / stature (the ASIS at ~0.56 of the stature, the malleolus at ~0.04:
#: Drillis & Contini's segment proportions); the span is taken at the leg's longest in the walk
LEG_SPAN_PER_STATURE = 0.52
DEFAULT_HEIGHT_M, DEFAULT_MASS_KG = 1.75, 75.0


@dataclass(frozen=True)
class Figure:
    """One anthropometric figure and where it came from (``"C3D PROCESSING:Height"``, ``"--height"``, …)."""

    value: float
    source: str


def _first(params, group: str, name: str):
    try:
        v = np.ravel(params[group][name]["value"])
        return float(v[0]) if v.size else None
    except (KeyError, TypeError, ValueError):
        return None


def _plausible(v, lo_hi) -> bool:
    return v is not None and np.isfinite(v) and lo_hi[0] <= v <= lo_hi[1]


def from_c3d_parameters(params) -> dict[str, Figure]:
    """``{"height_m", "mass_kg"}`` (those present and plausible) from a C3D's parameters (ezc3d's dict)."""
    out: dict[str, Figure] = {}
    h = _first(params, "PROCESSING", "Height")
    if h is not None and _plausible(h / 1000.0, STATURE_RANGE_M):
        out["height_m"] = Figure(h / 1000.0, "C3D PROCESSING:Height")
    m = _first(params, "PROCESSING", "Bodymass")
    if _plausible(m, MASS_RANGE_KG):
        out["mass_kg"] = Figure(m, "C3D PROCESSING:Bodymass")
    for group in ("SUBJECT", "SUBJECTS"):
        h = _first(params, group, "HEIGHT")
        if "height_m" not in out and h is not None:
            h_m = h / 1000.0 if h > 10 else h                  # a stature over 10 is in millimetres
            if _plausible(h_m, STATURE_RANGE_M):
                out["height_m"] = Figure(h_m, f"C3D {group}:HEIGHT")
        m = _first(params, group, "WEIGHT")
        if "mass_kg" not in out and _plausible(m, MASS_RANGE_KG):
            out["mass_kg"] = Figure(m, f"C3D {group}:WEIGHT")
    return out


def from_vicon_mp(capture: Path) -> dict[str, Figure]:
    """``{"height_m", "mass_kg"}`` from the one Vicon subject file (``*.mp``) in ``capture``'s folder (none, or
    several, give nothing)."""
    found = sorted(Path(capture).parent.glob("*.mp"))
    if len(found) != 1:
        return {}
    values = {}
    try:
        for line in found[0].read_text(encoding="utf-8", errors="replace").splitlines():
            key, eq, val = line.strip().lstrip("$").partition("=")
            if eq:
                try:
                    values[key.strip().lower()] = float(val.strip().split()[0])
                except (ValueError, IndexError):
                    continue
    except OSError:
        return {}
    out: dict[str, Figure] = {}
    h = values.get("height")
    if h is not None and _plausible(h / 1000.0, STATURE_RANGE_M):
        out["height_m"] = Figure(h / 1000.0, f"{found[0].name} Height")
    if _plausible(values.get("bodymass"), MASS_RANGE_KG):
        out["mass_kg"] = Figure(values["bodymass"], f"{found[0].name} Bodymass")
    return out


def _file_figures(trial) -> dict[str, Figure]:
    """What a reader found in the file itself (``trial.meta["anthropometry_file"]``: ``[value, source]``)."""
    return {k: Figure(float(v), str(src)) for k, (v, src) in (trial.meta.get("anthropometry_file") or {}).items()}


def subject_figures(trial, path: Path, height_m: float | None, mass_kg: float | None,
                    standing=None) -> dict[str, Figure]:
    """The subject's ``height_m`` and ``mass_kg`` with their sources, first found of: the user's (``--height``,
    ``--mass``), the capture's own (a C3D's, read into ``trial.meta["anthropometry_file"]`` by
    :func:`pipeline.io.c3d.read_c3d`, then a Vicon ``.mp`` beside it; a ``standing`` static trial's own), for
    the stature an estimate from the markers (:func:`stature_from_markers`: the static trial's where given, the
    walk's), and the defaults (:data:`DEFAULT_HEIGHT_M`, :data:`DEFAULT_MASS_KG`)."""
    own = _file_figures(trial)
    if standing is not None:
        own = {**{k: Figure(f.value, f"the static trial's {f.source}") for k, f in _file_figures(standing).items()},
               **own}
    own = {**from_vicon_mp(path), **own}
    in_static = stature_from_markers(standing) if standing is not None else None
    estimate = (Figure(in_static.value, in_static.source + " in the static trial") if in_static
                else stature_from_markers(trial))
    h = Figure(float(height_m), "--height") if height_m is not None else own.get("height_m") \
        or estimate or Figure(DEFAULT_HEIGHT_M, "default (not in the file; --height sets it)")
    m = Figure(float(mass_kg), "--mass") if mass_kg is not None else own.get("mass_kg") \
        or Figure(DEFAULT_MASS_KG, "default (not in the file; --mass sets it)")
    return {"height_m": h, "mass_kg": m}


def stature_from_markers(trial) -> Figure | None:
    """The stature estimated from the legs [m]: the 95th percentile over the walk of each side's ASIS-to-ankle
    marker span, their mean, / :data:`LEG_SPAN_PER_STATURE`; None without those markers."""
    idx = present(trial)
    spans = []
    for s in ("L", "R"):
        if s + "ASI" in idx and s + "ANK" in idx:
            d = np.linalg.norm(trial.markers[:, idx[s + "ASI"]] - trial.markers[:, idx[s + "ANK"]], axis=1)
            if np.isfinite(d).sum() >= 10:
                spans.append(float(np.nanpercentile(d, 95)))
    if not spans:
        return None
    h = float(np.mean(spans)) / LEG_SPAN_PER_STATURE
    return Figure(h, "estimated from the legs' ASIS-to-ankle span") if _plausible(h, STATURE_RANGE_M) else None
