"""Anatomical landmarks the pipeline needs, and the names labs give them.

The pipeline asks for landmarks by a canonical name: pelvis ``LASI``, ``RASI``, ``LPSI``, ``RPSI``, ``SACR``;
per side ``THI``, ``KNE``, ``TIB``, ``ANK``, ``HEE``, ``TOE`` prefixed ``L``/``R`` (Plug-in Gait spelling).
:data:`ALIASES` lists, for each, the labels of the common marker sets: Plug-in Gait (``LHEE``), dotted
IOR/Fukuchi and OpenSim style (``L.Heel``, ``R.Toe.Tip``, ``V.Sacral``), Davis and BTS (``l heel``, ``r knee 1``,
``r mall``), ISB-style (``L_FCC``), IOR (``RLE``, ``RLM``, ``RCA``, ``RSMH``), OpenCap's ``_study`` markers
(``r_knee_study``, ``L.ASIS_study``), cluster sets (``LCAL``, ``LMT2``)…
A manifest entry may override any of them per trial (``landmarks = {LHEE = "L_HEEL"}``), and so may the
commands' ``--landmarks LHEE=L_HEEL`` and ``--landmarks-file`` (:func:`parse_landmark_options`).
"""
from __future__ import annotations

import difflib
import tomllib
from pathlib import Path

import numpy as np

from pipeline.errors import InputError, MissingLandmarkError

PELVIS = ("LASI", "RASI", "LPSI", "RPSI", "SACR")
PER_SIDE = ("THI", "KNE", "TIB", "ANK", "HEE", "TOE")

# per-side aliases, written with "{s}" for the side letter (L/R) and "{side}" for the word (left/right)
_SIDE_ALIASES = {
    "THI": ["{s}THI", "{s}.Thigh", "{s}_THI", "{s}TH1", "{s}.GTR", "{s}_FTC", "{side} thigh"],
    "KNE": ["{s}KNE", "{s}.Knee", "{s}_KNE", "{s}_FLE", "{s}LFC", "{s}.Knee.Lateral", "{s}.Knee.Lat", "{s}KNEE", "{side} knee",
            "{s}KJC"],
    "TIB": ["{s}TIB", "{s}.Shank", "{s}_TIB", "{s}.TT", "{s}TB1", "{s}SHA", "{s}SK1", "{side} tibia",
            "{side} shank"],
    "ANK": ["{s}ANK", "{s}.Ankle", "{s}_ANK", "{s}_FAL", "{s}LMAL", "{s}.Ankle.Lateral", "{s}.Ankle.Lat", "{s}ANKLE",
            "{side} ankle", "{s}AJC"],
    "HEE": ["{s}HEE", "{s}.Heel", "{s}_HEE", "{s}_FCC", "{s}CAL", "{s}HEEL", "{s}_HEEL", "{side} heel"],
    "TOE": ["{s}TOE", "{s}.MT2", "{s}MT2", "{s}_FM2", "{s}.MT1", "{s}_FM1", "{s}MT1", "{s}.Toe", "{s}_TOE",
            "{s}FT1", "{s}.Toe.Tip", "{side} toe", "{side} metatarsal"],
}
_PELVIS_ALIASES = {
    "LASI": ["LASI", "L.ASIS", "L_ASIS", "L_IAS", "LASIS", "left asis"],
    "RASI": ["RASI", "R.ASIS", "R_ASIS", "R_IAS", "RASIS", "right asis"],
    "LPSI": ["LPSI", "L.PSIS", "L_PSIS", "L_IPS", "LPSIS", "left psis"],
    "RPSI": ["RPSI", "R.PSIS", "R_PSIS", "R_IPS", "RPSIS", "right psis"],
    "SACR": ["SACR", "SACRUM", "VSAC", "S1", "SAC", "V_Mid_PSIS", "V.Sacral", "sacrum"],
}


# Davis-style lower-case words; its toe marker sits on the metatarsal heads ("l met")
# (BTS' Davis protocol: "r knee 1" the lateral epicondyle, "r bar 1" / "r bar 2" the thigh and shank wands,
# "r mall" the lateral malleolus)
_DAVIS = {"THI": ["thigh", "bar 1"], "KNE": ["knee", "knee 1"], "TIB": ["tibia", "bar 2"], "ANK": ["ankle", "mall"],
          "HEE": ["heel"], "TOE": ["toe", "met"]}
# OpenCap's (and Pose2Sim's) "_study" markers: lower-case side letter and underscore on the legs, a dot on the pelvis
# IOR (Leardini et al.'s foot and leg protocol): lateral epicondyle, lateral malleolus, calcaneus, second
# metatarsal head
_IOR = {"THI": [], "KNE": ["{s}LE"], "TIB": [], "ANK": ["{s}LM"], "HEE": ["{s}CA"], "TOE": ["{s}SMH", "{s}SM"]}
_OPENCAP = {"THI": [], "KNE": ["{s}_knee_study"], "TIB": [], "ANK": ["{s}_ankle_study"], "HEE": ["{s}_calc_study"],
            "TOE": ["{s}_toe_study"]}


def _build_aliases() -> dict[str, list[str]]:
    out = {k: list(v) for k, v in _PELVIS_ALIASES.items()}
    for s, side in (("L", "left"), ("R", "right")):
        for part, names in _SIDE_ALIASES.items():
            # Davis-style "l heel" / "r knee" after the lab's own spellings
            out[s + part] = ([n.format(s=s, side=side) for n in names] + [f"{s.lower()} {w}" for w in _DAVIS[part]]
                             + [n.format(s=s) for n in _OPENCAP[part] + _IOR[part]])
        for p in ("ASI", "PSI"):
            out[s + p] += [f"{s.lower()} {'asis' if p == 'ASI' else 'psis'}", f"{s}.{p}S_study"]
    return out


ALIASES: dict[str, list[str]] = _build_aliases()
CANONICAL = tuple(ALIASES)


def _norm(name: str) -> str:
    return name.strip().lower()


def resolve(marker_names: list[str], overrides: dict[str, str] | None = None,
            has_data: np.ndarray | None = None) -> dict[str, int]:
    """Map each canonical landmark found in ``marker_names`` to its column index.

    Matching is case-insensitive; the first alias present wins; ``overrides`` (canonical → lab label) come
    first. A duplicated label (``RANK`` and ``RANK~2``) resolves to its first occurrence. With ``has_data``
    (one bool per marker), a marker that is never seen loses to a later alias that is.
    """
    by_norm: dict[str, int] = {}
    for i, n in enumerate(marker_names):
        by_norm.setdefault(_norm(n), i)
    found: dict[str, int] = {}
    overrides = overrides or {}
    for canon, aliases in ALIASES.items():
        candidates = [by_norm[_norm(a)] for a in ([overrides[canon]] if canon in overrides else []) + aliases
                      if _norm(a) in by_norm]
        if candidates:
            # an alias whose marker has data beats an earlier one that is empty in this file
            live = [i for i in candidates if has_data is None or has_data[i]]
            found[canon] = (live or candidates)[0]
    return found


def _seen(trial) -> np.ndarray:
    """Per marker: is it ever seen (any finite sample)?"""
    return np.isfinite(trial.markers).any(axis=(0, 2)) if trial.markers.size else np.zeros(0, bool)


def present(trial) -> dict[str, int]:
    """:func:`resolve` on ``trial``'s markers with its own overrides (``meta["landmarks"]``), a marker with data
    beating an empty one."""
    return resolve(trial.marker_names, trial.meta.get("landmarks", {}), _seen(trial))


def has_data(trial, name: str) -> bool:
    """Whether canonical landmark ``name`` is in ``trial`` with at least one sample."""
    idx = present(trial)
    return name in idx and bool(np.isfinite(trial.markers[:, idx[name], :]).any())


def landmark(trial, name: str, overrides: dict[str, str] | None = None) -> np.ndarray:
    """``[T, 3]`` trajectory of canonical landmark ``name`` in ``trial``; MissingLandmarkError if absent."""
    if overrides is None:
        overrides = trial.meta.get("landmarks", {})
    idx = resolve(trial.marker_names, overrides, _seen(trial))
    if name not in idx:
        tried = ", ".join(([overrides[name]] if name in overrides else []) + ALIASES.get(name, [name]))
        raise MissingLandmarkError(trial.source or None, f"landmark {name} not found (looked for: {tried}); "
                                                         + missing_hint(trial.marker_names, name))
    return trial.markers[:, idx[name], :]


def closest_labels(marker_names: list[str], name: str, n: int = 3) -> list[str]:
    """The file's labels nearest to canonical landmark ``name`` and its aliases (difflib's ratio), best first."""
    labels = {_norm(m): m for m in marker_names}
    score = {}
    for alias in ALIASES.get(name, [name]):
        for hit in difflib.get_close_matches(_norm(alias), list(labels), n=n, cutoff=0.5):
            r = difflib.SequenceMatcher(None, _norm(alias), hit).ratio()
            score[hit] = max(score.get(hit, 0.0), r)
    return [labels[k] for k in sorted(score, key=lambda k: -score[k])[:n]]


def missing_hint(marker_names: list[str], name: str) -> str:
    """What to do about a missing landmark: the file's closest labels, the options that name it, the static
    trial."""
    near = closest_labels(marker_names, name)
    where = f"the file's closest labels: {', '.join(repr(x) for x in near)}; " if near else ""
    return (f"{where}name the file's label with --landmarks {name}=LABEL (or --landmarks-file, or the manifest's "
            f"landmarks table); where the walk's clusters stand in for it, give the static trial that has it "
            f"(--static FILE)")


def parse_landmark_options(pairs: list[str] | None, file: str | None = None) -> dict[str, str]:
    """The user's landmark names: ``NAME=LABEL`` pairs (``--landmarks``) over a TOML file of them
    (``--landmarks-file``: ``LKNE = "r knee 1"`` lines, at the top or in a ``[landmarks]`` table). Each NAME
    must be a canonical landmark (:data:`CANONICAL`). Raises InputError naming the option."""
    out: dict[str, str] = {}
    if file:
        try:
            doc = tomllib.loads(Path(file).read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as e:
            raise InputError(Path(file), f"not a landmarks TOML file ({e}); give --landmarks-file lines such as "
                                         f"LKNE = \"r knee 1\"") from None
        table = doc.get("landmarks", doc)
        for k, v in table.items():
            if not isinstance(v, str):
                raise InputError(Path(file), f"landmark {k} must name a label (a string), not {v!r}")
            out[k] = v
    for pair in pairs or []:
        name, eq, label = pair.partition("=")
        if not eq or not name.strip() or not label.strip():
            raise InputError("--landmarks", f"{pair!r} is not NAME=LABEL (e.g. LKNE=\"r knee 1\")")
        out[name.strip()] = label.strip()
    bad = sorted(k for k in out if k not in CANONICAL)
    if bad:
        raise InputError(Path(file) if file and not pairs else "--landmarks",
                         f"{', '.join(bad)}: not a landmark the pipeline uses (one of {', '.join(CANONICAL)})")
    return out


def pelvis_centre(trial) -> np.ndarray:
    """``[T, 3]`` mean of the available pelvis landmarks per frame (ASIS and PSIS/sacrum) [m]."""
    idx = present(trial)
    cols = [idx[n] for n in PELVIS if n in idx]
    if not cols:
        raise MissingLandmarkError(trial.source or None,
                                   "no pelvis landmark found (need LASI/RASI/LPSI/RPSI/SACR or an alias)")
    with np.errstate(invalid="ignore"):
        import warnings
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            return np.nanmean(trial.markers[:, cols, :], axis=1)
