"""OpenSim TRC marker files (with their forces from an OpenSim external-loads ``.mot``) to a :class:`Trial`.

A TRC file (OpenSim's, also written by OpenCap, Pose2Sim and many labs' exporters) is tab-separated text:

1. ``PathFileType  4  (X/Y/Z)  <name>``;
2. the header's keys: ``DataRate CameraRate NumFrames NumMarkers Units OrigDataRate …``;
3. their values;
4. ``Frame#  Time  <marker 1>  ⇥  ⇥  <marker 2> …`` (one name per three columns);
5. ``X1 Y1 Z1 X2 …``;
6. an optional blank line, then one row per frame: frame number, time [s], then X, Y, Z per marker in
   ``Units``. A gap is an empty cell or ``NaN``.

Lines end in LF or CRLF. The markers are in the file's own frame: OpenSim's ground has Y up, other writers Z;
the pipeline finds the up axis from the data (:func:`pipeline.gait.preprocess.detect_axes`), so the reader
rotates nothing. The forces (:mod:`pipeline.io.mot`) come from ``forces`` or, where it is not given, from the
one ``.mot`` beside the TRC whose name starts with the TRC's stem (``walk1_grf.mot`` for ``walk1.trc``).
"""
from __future__ import annotations

import logging
import math
from pathlib import Path

import numpy as np

from pipeline.errors import InputError
from pipeline.io.artifacts import sha256_file
from pipeline.io.labels import unique_names
from pipeline.io.mot import read_mot_plates
from pipeline.io.plausibility import check_length_unit, unit_warning
from pipeline.io.text_file import Notes, read_text
from pipeline.io.units import LENGTH, factor
from pipeline.trial import Trial

logger = logging.getLogger(__name__)
KIND = "an OpenSim TRC marker file"
RATE_TOLERANCE = 0.01   # the Time column may step up to 1 % off 1 / DataRate before the rate is taken from it


def read_trc(path, *, cop_threshold_n: float = 20.0, height_m: float | None = None,
             forces: str | Path | None = None) -> Trial:
    """Read an OpenSim TRC file into a :class:`Trial` (SI units, the file's frame).

    ``markers`` [m] ``[T, M, 3]`` with NaN gaps; ``point_rate`` the header's ``DataRate`` [Hz] (the Time
    column's where they disagree, printed); ``start_time_s`` the first row's time [s]. With ``height_m``
    [m], the length unit is checked against that stature and a unit off by a power of ten is corrected
    (printed). ``forces``: an OpenSim external-loads ``.mot`` (default: the one found beside the file, module
    docstring); its plates are aligned to the markers' time.

    Raises
    ------
    InputError
        Not a TRC file, a header that disagrees with its own names or rows (marker count, a row cut short,
        fewer rows than ``NumFrames``), a cell that is not a number (with its line), an unknown unit.
    """
    path = Path(path)
    note = Notes(logger)
    lines = read_text(path, KIND).splitlines()
    header = _header(path, lines)
    names = _marker_names(path, lines, int(header["NumMarkers"]))
    times, markers = _rows(path, lines, len(names), int(header["NumFrames"]))
    markers *= factor(header["Units"], LENGTH, "length", path)
    if height_m:
        k = check_length_unit(markers, height_m, header["Units"], path)
        if k != 1.0:
            markers *= k
            line = unit_warning(header["Units"], k, height_m)
            logger.warning("warning: %s: %s", path, line)
            note(line)
    rate = _rate(path, float(header["DataRate"]), times, note)
    plates, analog_rate = [], 0.0
    mot = Path(forces) if forces is not None else _forces_beside(path, note)
    if mot is not None:
        plates, analog_rate, lines_mot = read_mot_plates(mot, start_s=float(times[0]), n_frames=len(times),
                                                         point_rate=rate, cop_threshold_n=cop_threshold_n)
        for line in lines_mot:
            note(line)
    names, renames = unique_names(names)
    for line in renames:
        note(line)
    note(f"read {len(names)} markers x {len(times)} frames at {rate:g} Hz, {len(plates)} force plates"
         + (f" at {analog_rate:g} Hz from {mot.name}" if plates else ""))
    return Trial(markers=markers, marker_names=names, point_rate=rate,
                 start_time_s=float(times[0]), analog_rate=analog_rate, plates=plates, source=str(path),
                 sha256=sha256_file(path), frame="lab", log=note.lines)


def _header(path: Path, lines: list[str]) -> dict:
    """The header's keys and values (lines 2 and 3), checked for what the reader needs."""
    if not lines or not lines[0].strip().lower().startswith("pathfiletype") or len(lines) < 5:
        raise InputError(path, f"not {KIND} (the first line is not 'PathFileType …', or the header is cut)")
    keys = [k.strip() for k in lines[1].split("\t")]
    values = [v.strip() for v in lines[2].split("\t")]
    header = dict(zip(keys, values))
    for k in ("DataRate", "NumFrames", "NumMarkers", "Units"):
        if not header.get(k):
            raise InputError(path, f"the TRC header has no {k} (line 2 names: {', '.join(filter(None, keys))})")
    try:
        ok = float(header["DataRate"]) > 0 and int(header["NumFrames"]) > 0 and int(header["NumMarkers"]) > 0
    except ValueError:
        ok = False
    if not ok:
        raise InputError(path, f"the TRC header's DataRate, NumFrames and NumMarkers must be positive numbers "
                               f"(line 3: {lines[2].strip()!r})")
    return header


def _marker_names(path: Path, lines: list[str], n_markers: int) -> list[str]:
    """The names of line 4 (after ``Frame#`` and ``Time``); their count must be the header's ``NumMarkers``."""
    cells = lines[3].split("\t")
    if len(cells) < 2 or not cells[0].strip().lower().startswith("frame"):
        raise InputError(path, f"line 4 of the TRC header must start with 'Frame#' and 'Time' (found "
                               f"{lines[3][:40]!r})")
    names = [c.strip() for c in cells[2:] if c.strip()]
    if len(names) != n_markers:
        raise InputError(path, f"the header says NumMarkers {n_markers}, but line 4 names {len(names)} markers")
    return names


def _rows(path: Path, lines: list[str], n_markers: int, n_frames: int) -> tuple[np.ndarray, np.ndarray]:
    """Times [s] ``[T]`` and markers in the file's unit ``[T, M, 3]`` of the data rows (from line 6)."""
    width = 2 + 3 * n_markers
    times, rows = [], []
    for i in range(5, len(lines)):
        cells = lines[i].rstrip("\r\n").split("\t")
        if not "".join(cells).strip():
            continue
        if len(cells) > width and any(c.strip() for c in cells[width:]):
            raise InputError(path, f"line {i + 1}: {len(cells) - 2} values after Frame# and Time, more than the "
                                   f"{3 * n_markers} of {n_markers} markers")
        if len(cells) < width and i == len(lines) - 1:
            raise InputError(path, f"line {i + 1}: the last row stops after {len(cells)} of {width} columns: the "
                                   "file is cut inside a row")
        cells = cells[:width] + [""] * (width - len(cells))
        try:
            values = [float(c) if c.strip() else math.nan for c in cells[1:]]
        except ValueError:
            bad = next(c for c in cells[1:] if c.strip() and not _is_number(c))
            raise InputError(path, f"line {i + 1}: {bad.strip()!r} is not a number") from None
        times.append(values[0])
        rows.append(values[1:])
    if len(rows) < n_frames:
        raise InputError(path, f"the header says NumFrames {n_frames}, but the file has {len(rows)} rows: the "
                               "file is cut")
    t = np.asarray(times, float)
    if not (np.isfinite(t).all() and (np.diff(t) > 0).all()):
        raise InputError(path, "the Time column must be finite and increasing")
    return t, np.asarray(rows, float).reshape(len(rows), n_markers, 3)


def _is_number(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True


def _rate(path: Path, declared: float, times: np.ndarray, note) -> float:
    """The marker rate [Hz]: the header's, unless the Time column steps otherwise by more than
    :data:`RATE_TOLERANCE` (the Time column's then, printed)."""
    if len(times) < 2:
        return declared
    measured = (len(times) - 1) / float(times[-1] - times[0])   # over the whole column: its times are rounded
    if abs(measured - declared) <= RATE_TOLERANCE * declared:
        return declared
    line = (f"the header's DataRate is {declared:g} Hz, but the Time column steps at {measured:.6g} Hz: the "
            "Time column's rate is used")
    logger.warning("warning: %s: %s", path, line)
    note(line)
    return measured


def _forces_beside(path: Path, note) -> Path | None:
    """The one ``.mot`` beside ``path`` whose name starts with its stem, or None (noted where several)."""
    found = sorted(p for p in path.parent.glob(f"{path.stem}*") if p.suffix.lower() == ".mot" and p.is_file())
    if len(found) > 1:
        line = (f"several .mot files beside the TRC ({', '.join(p.name for p in found)}): no forces read; "
                "name one with --forces")
        logger.warning("warning: %s: %s", path, line)
        note(line)
        return None
    return found[0] if found else None


Y_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])  # z-up lab → OpenSim's ground (y up, z right)


def write_trc(trial: Trial, path, *, up: str = "z", newline: str = "\n") -> None:
    """Write ``trial``'s markers as an OpenSim TRC file (mm, tab-separated, gaps as empty cells), in its own
    frame (``up="z"``) or turned into OpenSim's ground (``up="y"``: x kept, y up, z to the right); ``newline``
    ``"\\n"`` or ``"\\r\\n"``. With plates, their forces go to the ``.mot`` beside it (:func:`write_mot`,
    ``<stem>_grf.mot``)."""
    path = Path(path)
    R = Y_UP if up == "y" else np.eye(3)
    m = trial.markers @ R.T * 1e3
    n, k = m.shape[:2]
    t = trial.start_time_s + np.arange(n) / trial.point_rate
    lines = [f"PathFileType\t4\t(X/Y/Z)\t{path.name}",
             "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames",
             f"{trial.point_rate:g}\t{trial.point_rate:g}\t{n}\t{k}\tmm\t{trial.point_rate:g}\t1\t{n}",
             "Frame#\tTime\t" + "\t".join(f"{name}\t\t" for name in trial.marker_names),
             "\t\t" + "\t".join(f"X{i}\tY{i}\tZ{i}" for i in range(1, k + 1)), ""]
    cell = lambda v: "" if not np.isfinite(v) else f"{v:.5f}"   # noqa: E731
    for f in range(n):
        lines.append(f"{f + 1}\t{t[f]:.6f}\t" + "\t".join(cell(v) for v in m[f].ravel()))
    path.write_text(newline.join(lines) + newline, newline="")
    if trial.plates:
        from pipeline.io.mot import write_mot

        write_mot(trial, path.with_name(f"{path.stem}_grf.mot"), rotation=R)
