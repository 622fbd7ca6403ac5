"""Vicon Nexus CSV exports to and from a :class:`pipeline.trial.Trial`.

A Nexus CSV export holds sections, each introduced by a title row and ended by a blank (or all-delimiter)
row:

``Devices``
    analog devices at the devices rate: force plates as three 3-column groups per plate,
    ``<name> #k - Force`` [N], ``<name> #k - Moment`` [N·mm or N·m], ``<name> #k - CoP`` [mm or m]; other
    devices (EMG…) are ignored, with a log line. One row per analog sample, numbered ``Frame`` (camera frame)
    and ``Sub Frame`` (0…n-1 within the frame).
``Trajectories``
    markers at the camera rate, one ``Subject:LABEL`` group of ``X, Y, Z`` columns per marker [mm]; groups of
    fewer than three columns not labelled X, Y, Z (Nexus' derived ``Magnitude( X )`` columns, model outputs
    mixed into the section) are ignored, with one log line.
``Events``
    ``Subject, Context, Name, Time (s), Description`` rows (``Left``/``Right``, ``Foot Strike``/``Foot Off``).
``Model Outputs``, ``Joints``, ``Segments``
    tolerated and skipped (one log line each).

Each data section is: title row, sample-rate row, sparse name row, component row (``Frame, Sub Frame, X, Y,
Z…``), units row, data rows. Empty cells are gaps (NaN). The delimiter is ``,`` or ``;`` (sniffed).

:func:`read_vicon_csv` gives a trial in SI units in the *lab* frame of the export (Nexus exports device and
marker outputs in its global frame), with every conversion recorded in ``trial.log``.
:func:`write_vicon_csv` writes the same layout back (markers [mm], forces [N], moments [N·mm], CoP [mm]).

Conventions the reader settles (see the function docstrings): the plates' vertical axis is detected from the
data, force and moment are negated when the export gives the force *on the plate* (vertical component
negative when loaded) so that ``ForcePlate.force`` is the reaction on the subject, and the moment is kept about
whatever point the export uses (a CSV carries no plate geometry with which to re-reference it).
"""
from __future__ import annotations

import csv
import io
import logging
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pipeline.errors import InputError, UnitError
from pipeline.io.artifacts import atomic_path, sha256_file
from pipeline.io.labels import parse_event_label, strip_prefix, unique_names
from pipeline.io.plausibility import check_length_unit, unit_warning
from pipeline.io.text_file import Notes, read_text
from pipeline.trial import Event, ForcePlate, Trial

logger = logging.getLogger(__name__)

_DATA_SECTIONS = ("Devices", "Trajectories")
_SKIPPED_SECTIONS = ("Model Outputs", "Joints", "Segments")
# per-frame bookkeeping columns a full Nexus export adds to a section ("Trajectory Count": markers seen)
_NOT_GROUPS = ("trajectory count",)
_TITLES = {t.lower(): t for t in (*_DATA_SECTIONS, "Events", *_SKIPPED_SECTIONS)}

# unit tables: normalised unit string -> factor to SI
_LENGTH_UNITS = {"mm": 1e-3, "millimetre": 1e-3, "millimeter": 1e-3, "millimetres": 1e-3, "millimeters": 1e-3,
                 "cm": 1e-2, "m": 1.0, "metre": 1.0, "meter": 1.0, "metres": 1.0, "meters": 1.0}
_FORCE_UNITS = {"n": 1.0, "newton": 1.0, "newtons": 1.0, "kn": 1e3}
_MOMENT_UNITS = {"n.mm": 1e-3, "mm.n": 1e-3, "nmm": 1e-3, "mmn": 1e-3,
                 "n.m": 1.0, "m.n": 1.0, "nm": 1.0, "mn": 1.0, "kn.m": 1e3}
_SI_NAME = {"length": "m", "force": "N", "moment": "N·m"}
_UNIT_TABLES = {"length": _LENGTH_UNITS, "force": _FORCE_UNITS, "moment": _MOMENT_UNITS}
_DEFAULT_UNIT = {"length": "mm", "force": "N", "moment": "N.mm"}  # what Nexus writes
_KNOWN_OTHER_UNITS = {"v", "mv", "uv", "µv", "deg", "rad", "mm/s", "m/s", "mm/s^2", "m/s^2", "deg/s", "w",
                      "w/kg", "n/kg", "nmm/kg", "n.mm/kg", "nm/kg", "n.m/kg", "hz", "s", "%", "g"}

_PLATE_GROUP = re.compile(
    r"^(?P<name>.*?#\s*(?P<num>\d+))\s*-\s*(?P<kind>force|moment|cop|centre of pressure|center of pressure)$",
    re.IGNORECASE)


@dataclass
class _Section:
    title: str
    rows: list[list[str]]      # the section's rows, title row included
    lines: list[int]           # 1-based file line of each row
    is_last: bool = False


@dataclass
class _Group:
    name: str
    cols: list[int]            # columns with a component label
    labels: list[str]          # their component labels
    units: list[str] = field(default_factory=list)


@dataclass
class _DataSection:
    title: str
    rate: float
    groups: list[_Group]
    data: list[list[str]]
    data_lines: list[int]
    frame_col: int
    subframe_col: int | None
    header_line: int


# ----------------------------------------------------------------------------------------------------------
# reading
# ----------------------------------------------------------------------------------------------------------

def read_vicon_csv(path, *, cop_threshold_n: float = 20.0, height_m: float | None = None) -> Trial:
    """Read a Vicon Nexus CSV export into a :class:`Trial` (SI units, lab frame of the export).

    Parameters
    ----------
    path
        The ``.csv`` file (``,`` or ``;`` delimited).
    cop_threshold_n
        CoP samples are set to NaN where the plate's vertical force magnitude is below this [N].
    height_m
        The subject's stature [m], against which the Trajectories length unit is checked
        (:func:`pipeline.io.plausibility.check_length_unit`; not checked when ``None``). A unit off by a power
        of ten is corrected for the markers, with a warning; the Devices section keeps its own units.

    Returns
    -------
    Trial
        ``markers`` [m] ``[T, M, 3]`` with NaN gaps; ``marker_names`` without subject prefixes, made unique;
        ``point_rate`` = Trajectories rate [Hz]; ``start_time_s = (first Frame - 1) / point_rate``;
        ``analog_rate`` = Devices rate [Hz] (0 without plates); one :class:`ForcePlate` per ``… #k`` plate,
        sorted by ``k``, with ``force`` [N] (reaction on the subject), ``moment`` [N·m] (about the point the
        export uses), ``cop`` [m], all in the lab frame and aligned so analog sample 0 is marker sample 0;
        ``corners`` NaN (no geometry in a CSV), ``origin`` zeros, ``type`` 0. ``events`` from an ``Events``
        section. ``trial.log`` records every conversion.

    Vertical axis of a plate: the force component whose absolute median over the loaded samples
    (``|F| > cop_threshold_n``) is largest (``z`` when the plate is never loaded). If that component's median
    is negative, the export gives the force applied *to the plate*; force and moment are then negated (the
    reaction on the subject, as :class:`ForcePlate` requires) and the log says so.

    Raises
    ------
    InputError
        Unreadable, empty, binary or non-Nexus file; no Trajectories section; a non-numeric cell (with its
        line and column); a header without data rows (truncated file). :class:`UnitError` (an
        :class:`InputError`) for an unknown or inappropriate unit.
    """
    path = Path(path)
    note = Notes(logger)
    text = read_text(path, "a Vicon Nexus CSV export")
    delim = _sniff_delimiter(text)
    if delim != ",":
        note(f"delimiter {delim!r}")
    rows, lines = _parse_rows(path, text, delim)
    sections = _split_sections(path, rows, lines, note)
    _check_last_line(path, text, rows, lines)
    titles = [s.title for s in sections]
    for t in set(titles):
        if t in ("Devices", "Trajectories", "Events") and titles.count(t) > 1:
            raise InputError(path, f"more than one {t} section")
    by_title = {s.title: s for s in sections}
    for s in sections:
        if s.title in _SKIPPED_SECTIONS:
            note(f"skipped the '{s.title}' section (lines {s.lines[0]}-{s.lines[-1]}): not used by the pipeline")
    if "Trajectories" not in by_title:
        found = ", ".join(titles) or "none"
        raise InputError(path, f"no Trajectories section (sections found: {found})")

    decimal_comma = delim == ";"
    traj = _data_section(path, by_title["Trajectories"], note, required=True)
    markers, names, first_frame, n_frames = _read_trajectories(path, traj, note, decimal_comma)
    if height_m:
        declared = next((u for g in traj.groups for u in g.units if u), _DEFAULT_UNIT["length"])
        k = check_length_unit(markers, height_m, declared, path)
        if k != 1.0:
            markers *= k
            line = f"Trajectories: {unit_warning(declared, k, height_m)}"
            logger.warning("warning: %s: %s", path, line)
            note(line)
    point_rate = traj.rate
    start_time_s = (first_frame - 1) / point_rate

    plates: list[ForcePlate] = []
    analog_rate = 0.0
    if "Devices" in by_title:
        dev = _data_section(path, by_title["Devices"], note, required=False)
        if dev is not None:
            plates = _read_devices(path, dev, note, decimal_comma, first_frame, n_frames, point_rate,
                                   cop_threshold_n)
            if plates:
                analog_rate = dev.rate
    events = _read_events(path, by_title["Events"], note) if "Events" in by_title else []

    note(f"read {len(names)} markers x {n_frames} frames at {point_rate:g} Hz, {len(plates)} force plates"
         + (f" at {analog_rate:g} Hz" if plates else "") + f", {len(events)} events")
    return Trial(markers=markers, marker_names=names, point_rate=point_rate, start_time_s=start_time_s,
                 analog_rate=analog_rate, plates=plates, events=events, source=str(path),
                 sha256=sha256_file(path), frame="lab", log=note.lines)


def _sniff_delimiter(text: str) -> str:
    """``,`` or ``;``: the character after ``Frame`` on a component row, else the more frequent one."""
    head = text[:200_000].splitlines()[:200]
    for line in head:
        m = re.match(r'^\s*"?frame"?\s*([,;])', line, re.IGNORECASE)
        if m:
            return m.group(1)
    for line in head:
        m = re.match(r'^\s*"?(devices|trajectories|events|model outputs|joints|segments)"?\s*([,;])', line,
                     re.IGNORECASE)
        if m:
            return m.group(2)
    sample = "\n".join(head[:30])
    return ";" if sample.count(";") > sample.count(",") else ","


def _parse_rows(path: Path, text: str, delim: str) -> tuple[list[list[str]], list[int]]:
    rows, lines = [], []
    reader = csv.reader(io.StringIO(text, newline=""), delimiter=delim)
    prev = 0
    try:
        for row in reader:
            rows.append(row)
            lines.append(prev + 1)
            prev = reader.line_num
    except csv.Error as e:
        raise InputError(path, f"line {prev + 1}: not valid CSV ({e})") from None
    return rows, lines


def _check_last_line(path: Path, text: str, rows: list[list[str]], lines: list[int]) -> None:
    """A file that stops inside a row (no line end after its last row) was cut short.

    Exports end every row with a line break and pad every row to the section's width, so a last row without
    its line break is a copy or download that did not complete: even with all its cells, its last number may
    be cut (``1538.590865`` → ``153``), and the sections after it are lost."""
    if text.endswith(("\n", "\r")) or not rows:
        return
    if len(rows) >= 2 and len(rows[-1]) < len(rows[-2]) and not _blank(rows[-2]):
        raise InputError(path, f"truncated file: line {lines[-1]} stops after {len(rows[-1])} of its "
                               f"{len(rows[-2])} cells")
    raise InputError(path, f"truncated file: it ends inside line {lines[-1]}, with no line break after it "
                           "(Nexus ends every row with one; if the file is complete, add a line break at its end)")


def _blank(row: list[str]) -> bool:
    return all(not c.strip() for c in row)


def _title_of(row: list[str]) -> str | None:
    if not row or any(c.strip() for c in row[1:]):
        return None
    return _TITLES.get(row[0].strip().lower())


def _split_sections(path: Path, rows, lines, note) -> list[_Section]:
    sections: list[_Section] = []
    current: _Section | None = None
    stray: list[int] = []
    for row, line in zip(rows, lines):
        title = _title_of(row)
        if title is not None:
            current = _Section(title, [row], [line])
            sections.append(current)
        elif _blank(row) and not (current is not None and current.title != "Events" and len(current.rows) == 4):
            current = None  # (a blank row right after the component row is an empty units row)
        elif current is not None:
            current.rows.append(row)
            current.lines.append(line)
        else:
            stray.append(line)
    if not sections:
        raise InputError(path, "not a Vicon Nexus CSV export (no Devices or Trajectories section title)")
    if stray:
        note(f"ignored {len(stray)} rows outside any section (first at line {stray[0]})")
    sections[-1].is_last = True
    return sections


def _cell(row: list[str], col: int) -> str:
    return row[col].strip() if col < len(row) else ""


def _data_section(path: Path, sec: _Section, note, *, required: bool) -> _DataSection | None:
    """Parse a data section's header rows (rate, names, components, units)."""
    t = sec.title
    if len(sec.rows) < 4:
        raise InputError(path, f"{t} section starting at line {sec.lines[0]} is truncated: its header rows are "
                               "incomplete")
    rate_txt = _cell(sec.rows[1], 0)
    try:
        rate = float(rate_txt)
    except ValueError:
        rate = float("nan")
    if not (math.isfinite(rate) and rate > 0):
        raise InputError(path, f"line {sec.lines[1]}: {t} sample rate {rate_txt!r} is not a positive number")
    names, comps = sec.rows[2], sec.rows[3]
    if _cell(comps, 0).lower() != "frame":
        raise InputError(path, f"line {sec.lines[3]}: expected a component row starting with 'Frame' in the "
                               f"{t} section")
    has_sub = _cell(comps, 1).lower().replace(" ", "") == "subframe"
    first_data_col = 2 if has_sub else 1
    header_end = 4
    units: list[str] | None = None
    if len(sec.rows) > 4 and not _cell(sec.rows[4], 0):
        units = sec.rows[4]
        header_end = 5
    elif len(sec.rows) > 4 or sec.is_last:
        note(f"{t}: no units row; assuming the Nexus defaults (mm, N, N.mm)")
    data, data_lines = sec.rows[header_end:], sec.lines[header_end:]
    if not data:
        where = f"{t} section (line {sec.lines[0]}) has its header rows but no data rows"
        if required or sec.is_last:
            raise InputError(path, where + (" (file truncated?)" if sec.is_last else ""))
        note(where + ": ignored")
        return None

    width = max(len(names), len(comps))
    starts = [c for c in range(first_data_col, width) if _cell(names, c)]
    groups = []
    for i, s in enumerate(starts):
        end = starts[i + 1] if i + 1 < len(starts) else width
        cols = [c for c in range(s, end) if _cell(comps, c)]
        if _cell(names, s).lower() in _NOT_GROUPS:
            note(f"{t}: column {s + 1} {_cell(names, s)!r} is not a marker: ignored")
            continue
        if not cols:
            raise InputError(path, f"line {sec.lines[3]}: {t} group {_cell(names, s)!r} (column {s + 1}) has no "
                                   "component labels (header truncated?)")
        groups.append(_Group(_cell(names, s), cols, [_cell(comps, c) for c in cols],
                             [(_cell(units, c) if units is not None else "") for c in cols]))
    return _DataSection(t, rate, groups, data, data_lines, 0, 1 if has_sub else None, sec.lines[3])


def _pick_xyz(path, sec: _DataSection, g: _Group, letters: tuple[str, str, str], note) -> list[int]:
    """Indices into ``g.cols`` of the x, y, z components (by label, else the first three columns)."""
    low = [lab.lower() for lab in g.labels]
    if all(lab in low for lab in letters):
        picked = [low.index(lab) for lab in letters]
        if len(g.cols) > 3:
            extra = [g.labels[i] for i in range(len(g.cols)) if i not in picked]
            note(f"{sec.title}: {g.name!r}: ignored extra components {', '.join(extra)}")
        return picked
    if len(g.cols) < 3:
        raise InputError(path, f"line {sec.header_line}: {sec.title} group {g.name!r} has {len(g.cols)} "
                               "component columns, 3 expected")
    note(f"{sec.title}: {g.name!r}: components {', '.join(g.labels[:3])} taken as x, y, z")
    return [0, 1, 2]


def _positions(sec: _DataSection, note) -> list[_Group]:
    """The Trajectories groups that are marker positions: a group of fewer than three columns and not
    labelled X, Y, Z is one of Nexus' derived outputs (a ``Magnitude( X )`` column, a model output mixed into
    the section), ignored with one note."""
    keep, derived = [], []
    for g in sec.groups:
        low = {lab.lower() for lab in g.labels}
        (derived if len(g.cols) < 3 and not {"x", "y", "z"} <= low else keep).append(g)
    if derived:
        names = [f"{g.name!r} ({', '.join(g.labels)})" for g in derived[:4]]
        note(f"Trajectories: ignored {len(derived)} derived column group(s) of fewer than 3 components, not marker "
             f"positions: {', '.join(names)}{' …' if len(derived) > 4 else ''}")
    return keep


def _unit_factor(path, sec: _DataSection, g: _Group, i: int, kind: str, note) -> tuple[float, str]:
    raw = g.units[i]
    col = g.cols[i]
    where = f"{sec.title} column {col + 1} ({g.name} {g.labels[i]})"
    if not raw:
        raw = _DEFAULT_UNIT[kind]
        note.once(("unit", sec.title, kind), f"{sec.title}: no {kind} unit given (first at column {col + 1}), "
                                             f"assumed {raw}")
    u = raw.strip().lower().replace("·", ".").replace("⋅", ".").replace("*", ".").replace(" ", "")
    table = _UNIT_TABLES[kind]
    if u in table:
        return table[u], raw
    for other, tab in _UNIT_TABLES.items():
        if u in tab and other != kind:
            raise UnitError(path, f"{where}: unit {raw!r} is a {other} unit, a {kind} unit was expected")
    if u in _KNOWN_OTHER_UNITS:
        raise UnitError(path, f"{where}: unit {raw!r} is not a {kind} unit")
    raise UnitError(path, f"{where}: unknown unit {raw!r}")


def _numbers(path, sec: _DataSection, cols: list[int], labels: list[str], decimal_comma: bool) -> np.ndarray:
    """``[rows, len(cols)]`` floats from the data rows; empty or missing cells are NaN."""
    flat = []
    for row in sec.data:
        n = len(row)
        for c in cols:
            v = row[c].strip() if c < n else ""
            flat.append(v or "nan")
    if decimal_comma:
        flat = [v.replace(",", ".") for v in flat]
    try:
        out = np.array(flat, dtype=float)
    except ValueError:
        for k, v in enumerate(flat):
            try:
                float(v)
            except ValueError:
                r, j = divmod(k, len(cols))
                raise InputError(path, f"line {sec.data_lines[r]}, column {cols[j] + 1} ({labels[j]}): "
                                       f"{sec.title} cell {v!r} is not a number") from None
        raise InputError(path, f"{sec.title} section has cells that are not numbers") from None
    return out.reshape(len(sec.data), len(cols))


def _frames(path, sec: _DataSection, decimal_comma: bool, *, with_sub: bool
            ) -> tuple[np.ndarray, np.ndarray | None]:
    """Frame (and Sub Frame) numbers of the data rows, checked whole and strictly increasing."""
    cols = [sec.frame_col] + ([sec.subframe_col] if with_sub and sec.subframe_col is not None else [])
    labs = ["Frame", "Sub Frame"][:len(cols)]
    vals = _numbers(path, sec, cols, labs, decimal_comma)
    for j, lab in enumerate(labs):
        v = vals[:, j]
        with np.errstate(invalid="ignore"):
            bad = ~np.isfinite(v) | (v != np.round(v)) | ((v < 0) if j else False)
        if bad.any():
            r = int(np.flatnonzero(bad)[0])
            cell = _cell(sec.data[r], cols[j])
            what = "is empty" if not cell else f"{cell!r} is not a whole number"
            raise InputError(path, f"line {sec.data_lines[r]}, column {cols[j] + 1}: {sec.title} {lab} {what}")
    frames = vals[:, 0].astype(np.int64)
    sub = vals[:, 1].astype(np.int64) if len(cols) > 1 else None
    key = frames if sub is None else frames * (int(sub.max(initial=0)) + 1) + sub
    # a Devices section without Sub Frame repeats each Frame number once per analog sample
    repeats_ok = with_sub and sec.subframe_col is None
    back = np.flatnonzero(np.diff(key) < 0 if repeats_ok else np.diff(key) <= 0)
    if back.size:
        r = int(back[0]) + 1
        at = f"Frame {frames[r]}" + ("" if sub is None else f", Sub Frame {sub[r]}")
        raise InputError(path, f"line {sec.data_lines[r]}: {sec.title} {at} does not follow the previous row's "
                               "(rows must be in increasing order; file damaged or truncated?)")
    return frames, sub


def _read_trajectories(path, sec: _DataSection, note, decimal_comma):
    groups = _positions(sec, note)
    if not groups:
        raise InputError(path, f"line {sec.header_line - 1}: the Trajectories section names no markers")
    frames, _ = _frames(path, sec, decimal_comma, with_sub=False)
    first, last = int(frames.min()), int(frames.max())
    n_frames = last - first + 1
    cols, labels, scales, raw_names = [], [], [], []
    converted: dict[str, float] = {}
    for g in groups:
        picked = _pick_xyz(path, sec, g, ("x", "y", "z"), note)
        raw_names.append(g.name)
        for i in picked:
            f, unit = _unit_factor(path, sec, g, i, "length", note)
            if f != 1.0:
                converted.setdefault(unit, f)
            cols.append(g.cols[i])
            labels.append(f"{g.name} {g.labels[i]}")
            scales.append(f)
    for unit in converted:
        note(f"Trajectories: {unit} → m")
    vals = _numbers(path, sec, cols, labels, decimal_comma) * np.asarray(scales, float)
    markers = np.full((n_frames, len(raw_names), 3), np.nan)
    idx = frames - first
    markers[idx] = vals.reshape(len(frames), len(raw_names), 3)
    if len(idx) < n_frames:
        note(f"Trajectories: {n_frames - len(idx)} frames between {first} and {last} missing from the export, "
             "filled with gaps")
    stripped = [strip_prefix(n) for n in raw_names]
    n_pref = sum(1 for a, b in zip(raw_names, stripped) if a != b)
    if n_pref:
        prefixes = sorted({a[: len(a) - len(b)].strip() for a, b in zip(raw_names, stripped) if a != b})
        note(f"Trajectories: stripped subject prefixes {', '.join(repr(p) for p in prefixes)} from {n_pref} "
             "marker labels")
    names, renames = unique_names(stripped)
    for line in renames:
        note(f"Trajectories: {line}")
    n_gaps = int(np.isnan(markers[..., 0]).sum())
    if n_gaps:
        note(f"Trajectories: {n_gaps} marker samples are gaps (NaN)")
    return markers, names, first, n_frames


def _analog_index(path, sec: _DataSection, frames, sub, first_frame, ratio, note) -> np.ndarray:
    if sub is None:  # number the rows within each frame in file order
        sub = np.zeros(len(frames), np.int64)
        count: dict[int, int] = {}
        for k, f in enumerate(frames.tolist()):
            sub[k] = count.get(f, 0)
            count[f] = sub[k] + 1
        note("Devices: no Sub Frame column; samples numbered within each frame in file order")
    spf = round(ratio)
    if spf >= 1 and abs(ratio - spf) < 1e-6:
        bad = sub >= spf
        if bad.any():
            r = int(np.flatnonzero(bad)[0])
            raise InputError(path, f"line {sec.data_lines[r]}: Devices Sub Frame {int(sub[r])} is out of range "
                                   f"for {spf} samples per frame ({sec.rate:g} Hz devices, "
                                   f"{sec.rate / ratio:g} Hz trajectories)")
        return (frames - first_frame) * spf + sub
    note(f"Devices: rate is not an integer multiple of the Trajectories rate (ratio {ratio:.6g}); "
         "samples placed at round((Frame - first) x ratio) + Sub Frame")
    return np.round((frames - first_frame) * ratio).astype(np.int64) + sub


def _read_devices(path, sec: _DataSection, note, decimal_comma, first_frame, n_frames, point_rate,
                  threshold) -> list[ForcePlate]:
    plate_groups: dict[tuple[int, str], dict[str, _Group]] = {}
    for g in sec.groups:
        m = _PLATE_GROUP.match(g.name)
        if not m:
            note(f"Devices: ignored {g.name!r} ({len(g.cols)} channels): not a force plate")
            continue
        kind = m.group("kind").lower()
        kind = "cop" if kind.startswith("c") and kind != "cop" else kind
        key = (int(m.group("num")), m.group("name").strip())
        if kind in plate_groups.setdefault(key, {}):
            raise InputError(path, f"line {sec.header_line}: Devices has two {m.group('kind')} groups for "
                                   f"{key[1]!r}")
        plate_groups[key][kind] = g
    if not plate_groups:
        note("Devices: no force plates in the export")
        return []

    ratio = sec.rate / point_rate
    frames, sub = _frames(path, sec, decimal_comma, with_sub=True)
    idx = _analog_index(path, sec, frames, sub, first_frame, ratio, note)
    n_analog = int(round(n_frames * ratio))
    inside = (idx >= 0) & (idx < n_analog)
    n_out = int((~inside).sum())
    n_filled = len(np.unique(idx[inside]))
    if n_out:
        note(f"Devices: {n_out} analog samples outside the Trajectories frames {first_frame}-"
             f"{first_frame + n_frames - 1} trimmed")
    if n_filled < n_analog:
        note(f"Devices: {n_analog - n_filled} of {n_analog} analog samples missing (the export has "
             f"{len(idx)} rows for {n_frames} frames x {ratio:g}); padded with NaN")

    plates = []
    for (num, name), kinds in sorted(plate_groups.items()):
        if "force" not in kinds:
            note(f"Devices: {name!r} has no Force group: ignored")
            continue
        arrays = {}
        for kind, unit_kind, letters in (("force", "force", ("fx", "fy", "fz")),
                                         ("moment", "moment", ("mx", "my", "mz")),
                                         ("cop", "length", ("cx", "cy", "cz"))):
            g = kinds.get(kind)
            if g is None:
                arrays[kind] = np.full((n_analog, 3), np.nan)
                continue
            picked = _pick_xyz(path, sec, g, letters, note)
            cols, labels, scales, conv = [], [], [], {}
            for i in picked:
                f, unit = _unit_factor(path, sec, g, i, unit_kind, note)
                if f != 1.0:
                    conv.setdefault(unit, f)
                cols.append(g.cols[i])
                labels.append(f"{g.name} {g.labels[i]}")
                scales.append(f)
            for unit in conv:
                note(f"Devices: {g.name}: {unit} → {_SI_NAME[unit_kind]}")
            vals = _numbers(path, sec, cols, labels, decimal_comma) * np.asarray(scales, float)
            out = np.full((n_analog, 3), np.nan)
            out[idx[inside]] = vals[inside]
            arrays[kind] = out
        force, moment, cop = arrays["force"], arrays["moment"], arrays["cop"]
        if "moment" not in kinds:
            note(f"Devices: {name!r} has no Moment group: moment left NaN")
        else:
            note(f"Devices: {name!r}: moment kept about the point the export uses (not re-referenced: the CSV "
                 "carries no plate geometry)")
        if "cop" not in kinds:
            note(f"Devices: {name!r} has no CoP group: CoP left NaN (the moment's reference point on the plate "
                 "is not known, so it cannot be computed)")

        with np.errstate(invalid="ignore"):
            loaded = np.linalg.norm(force, axis=1) > threshold
        axis_names = "xyz"
        if loaded.any():
            med = np.nanmedian(force[loaded], axis=0)
            v = int(np.nanargmax(np.abs(med)))
            note(f"Devices: {name!r}: vertical axis {axis_names[v]} (median F{axis_names[v]} {med[v]:.1f} N over "
                 f"{int(loaded.sum())} loaded samples)")
            if med[v] < 0:
                force, moment = -force, -moment
                note(f"Devices: {name!r}: vertical force negative when loaded (force on the plate): force and "
                     "moment negated to give the reaction on the subject")
        else:
            v = 2
            note(f"Devices: {name!r}: never loaded above {threshold:g} N; vertical axis assumed z")
        with np.errstate(invalid="ignore"):
            unloaded = ~(np.abs(force[:, v]) >= threshold)
        cop = cop.copy()
        cop[unloaded] = np.nan
        if unloaded.any() and "cop" in kinds:
            note(f"Devices: {name!r}: CoP set to NaN on {int(unloaded.sum())} samples with "
                 f"|F{axis_names[v]}| < {threshold:g} N")
        plates.append(ForcePlate(force=force, moment=moment, cop=cop, corners=np.full((4, 3), np.nan),
                                 origin=np.zeros(3), type=0, name=name))
    return plates


def _read_events(path, sec: _Section, note) -> list[Event]:
    rows, lines = sec.rows[1:], sec.lines[1:]
    if not rows:
        note("Events: empty section")
        return []
    header = [c.strip().lower() for c in rows[0]]

    def col(*keys):
        for i, h in enumerate(header):
            if any(h.startswith(k) for k in keys):
                return i
        return None

    c_ctx, c_name, c_time = col("context"), col("name"), col("time")
    if c_name is None or c_time is None:
        note(f"line {lines[0]}: Events header lacks Name or Time columns: section ignored")
        return []
    events = []
    for row, line in zip(rows[1:], lines[1:]):
        ctx = _cell(row, c_ctx) if c_ctx is not None else ""
        label = _cell(row, c_name)
        t_txt = _cell(row, c_time).replace(",", ".")
        parsed = parse_event_label(ctx, label)
        try:
            t = float(t_txt)
        except ValueError:
            t = float("nan")
        if parsed is None or not math.isfinite(t):
            note(f"line {line}: event {ctx!r} {label!r} at {t_txt!r} not a gait event: ignored")
            continue
        events.append(Event(t, *parsed))
    return events


# ----------------------------------------------------------------------------------------------------------
# writing
# ----------------------------------------------------------------------------------------------------------

def write_vicon_csv(trial: Trial, path, *, subject: str = "Subject") -> None:
    """Write ``trial`` as a Vicon Nexus CSV export (``,`` delimited), atomically and deterministically.

    Sections: ``Devices`` (if the trial has plates: per plate ``Force Plate #k - Force`` [N], ``- Moment``
    [N.mm], ``- CoP`` [mm]; a plate's own name is kept when it already ends in ``#k``), ``Trajectories``
    (``subject:NAME`` groups [mm]) and ``Events`` (if any; ``Left``/``Right``, ``Foot Strike``/``Foot Off``,
    time [s] with 6 decimals). Values are written in the trial's frame as they are, with 6 decimals (1e-6 mm,
    1e-6 N); NaN and non-finite values as empty cells. Frame numbers start at
    ``round(start_time_s * point_rate) + 1``.

    Raises
    ------
    ValueError
        ``analog_rate`` not an integer multiple of ``point_rate`` (with plates), plates of unequal length, or
        a marker name that cannot round-trip (empty, or containing ``:``).
    """
    if not (trial.point_rate > 0):
        raise ValueError(f"point_rate must be positive, got {trial.point_rate}")
    for n in trial.marker_names:
        if not n.strip() or ":" in n or n != n.strip():
            raise ValueError(f"marker name {n!r} cannot be written to a Nexus CSV (empty, padded or has ':')")
    if ":" in subject or subject != subject.strip():
        raise ValueError(f"subject {subject!r} must not contain ':' or surrounding spaces")
    first_frame = int(round(trial.start_time_s * trial.point_rate)) + 1
    blocks = []
    if trial.plates:
        blocks.append(_devices_block(trial, first_frame))
    blocks.append(_trajectories_block(trial, subject, first_frame))
    if trial.events:
        blocks.append(_events_block(trial, subject))
    text = "\n\n".join(blocks) + "\n"
    with atomic_path(path) as tmp:
        Path(tmp).write_bytes(text.encode("utf-8"))


def _q(s: str) -> str:
    """A CSV cell, quoted when it holds a delimiter, quote or line break."""
    return '"' + s.replace('"', '""') + '"' if any(ch in s for ch in ',;"\n\r') else s


def _fmt_rate(r: float) -> str:
    r = float(r)
    return str(int(r)) if r == int(r) else repr(r)


def _fmt_block(values: np.ndarray) -> list[str]:
    """Rows of ``%.6f`` cells, empty where not finite."""
    values = np.asarray(values, float)
    if values.size == 0:
        return [""] * values.shape[0]
    finite = np.isfinite(values)
    s = np.char.mod("%.6f", np.where(finite, values, 0.0))
    s = np.where(finite, s, "")
    return [",".join(r) for r in s.tolist()]


def _header_block(title: str, rate: float, groups: list[tuple[str, list[str], list[str]]],
                  first_cols: list[str]) -> list[str]:
    names, comps, units = ["", ""], list(first_cols), ["", ""]
    for gname, labels, gunits in groups:
        names += [_q(gname)] + [""] * (len(labels) - 1)
        comps += labels
        units += gunits
    width = len(comps)
    pad = "," * (width - 1)
    return [title + pad, _fmt_rate(rate) + pad, ",".join(names), ",".join(comps), ",".join(units)]


def _devices_block(trial: Trial, first_frame: int) -> str:
    ratio = trial.analog_rate / trial.point_rate
    spf = int(round(ratio))
    if spf < 1 or abs(ratio - spf) > 1e-9 * max(1.0, ratio):
        raise ValueError(f"analog_rate {trial.analog_rate} Hz is not an integer multiple of point_rate "
                         f"{trial.point_rate} Hz; a Nexus CSV cannot hold it")
    n = trial.n_analog
    if any(p.force.shape != (n, 3) or p.moment.shape != (n, 3) or p.cop.shape != (n, 3) for p in trial.plates):
        raise ValueError("all plates must have force, moment and cop arrays of shape [n_analog, 3]")
    groups, cols = [], []
    for k, p in enumerate(trial.plates, start=1):
        name = p.name.strip()
        m = re.search(r"#\s*(\d+)$", name)
        if not (m and int(m.group(1)) == k and not any(ch in name for ch in ',;"\n\r')):
            name = f"Force Plate #{k}"
        groups += [(f"{name} - Force", ["Fx", "Fy", "Fz"], ["N"] * 3),
                   (f"{name} - Moment", ["Mx", "My", "Mz"], ["N.mm"] * 3),
                   (f"{name} - CoP", ["Cx", "Cy", "Cz"], ["mm"] * 3)]
        cols += [p.force, p.moment * 1000.0, p.cop * 1000.0]
    lines = _header_block("Devices", trial.analog_rate, groups, ["Frame", "Sub Frame"])
    j = np.arange(n)
    prefix = [f"{f},{s}," for f, s in zip((first_frame + j // spf).tolist(), (j % spf).tolist())]
    body = _fmt_block(np.concatenate(cols, axis=1)) if n else []
    lines += [a + b for a, b in zip(prefix, body)]
    return "\n".join(lines)


def _trajectories_block(trial: Trial, subject: str, first_frame: int) -> str:
    groups = [(f"{subject}:{n}" if subject else n, ["X", "Y", "Z"], ["mm"] * 3) for n in trial.marker_names]
    lines = _header_block("Trajectories", trial.point_rate, groups, ["Frame", "Sub Frame"])
    T, M = trial.markers.shape[:2]
    body = _fmt_block(trial.markers.reshape(T, M * 3) * 1000.0)
    lines += [f"{first_frame + i},0," + b for i, b in enumerate(body)]
    return "\n".join(lines)


def _events_block(trial: Trial, subject: str) -> str:
    lines = ["Events", "Subject,Context,Name,Time (s),Description"]
    for e in sorted(trial.events):
        ctx = "Left" if e.side == "left" else "Right"
        name = "Foot Strike" if e.kind == "foot_strike" else "Foot Off"
        lines.append(f"{_q(subject)},{ctx},{name},{e.time_s:.6f},")
    return "\n".join(lines)
