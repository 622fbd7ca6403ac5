"""Ground reaction forces from an OpenSim external-loads ``.mot`` file, as force plates of a trial.

The file is a header (``name=value`` lines) up to ``endheader``, a row of column names and rows of numbers
(tab or space separated), the first column ``time`` [s]. Each force is three groups of columns sharing a
prefix: ``<p>force_vx|vy|vz`` [N], its point of application ``<p>force_px|py|pz`` [m] and, where present,
the free torque ``<p>torque_x|y|z`` [N·m] (``ground_force_v*`` and ``1_ground_force_v*`` in OpenSim's
tutorials; ``l_``/``r_`` prefixes from other writers). One prefix is one :class:`~pipeline.trial.ForcePlate`
(a per-foot channel works as a plate that one foot loads), in the ground frame of the markers.
"""
from __future__ import annotations

import logging
import math
import re
from pathlib import Path

import numpy as np

from pipeline.errors import InputError
from pipeline.io.text_file import read_text
from pipeline.trial import ForcePlate

logger = logging.getLogger(__name__)
KIND = "an OpenSim .mot file"
_FORCE = re.compile(r"^(?P<base>.*)force_v(?P<axis>[xyz])$", re.IGNORECASE)
POINT_MM_ABOVE_M = 20.0   # a point of application whose median distance is beyond this [m] is in mm


def read_mot_plates(path, *, start_s: float, n_frames: int, point_rate: float,
                    cop_threshold_n: float = 20.0) -> tuple[list[ForcePlate], float, list[str]]:
    """The forces of ``path`` as plates aligned to markers of ``n_frames`` frames at ``point_rate`` [Hz] from
    ``start_s`` [s]: resampled linearly onto the analog grid (the file's own rate, from its first and last
    time), zero force and NaN CoP where the file does not cover the markers. Force [N] is the reaction on the
    subject (negated where the file gives the load on the floor, noted), ``cop`` the point of application [m]
    (NaN below ``cop_threshold_n`` of vertical force), ``moment`` the torque plus ``cop`` × force about the
    ground origin [N·m]; ``corners`` NaN (a .mot has no plate geometry). Returns the plates, the analog rate
    [Hz] and the log lines."""
    path = Path(path)
    names, data = _table(path)
    t = data[:, 0]
    rate = (len(t) - 1) / float(t[-1] - t[0])
    ratio = round(rate / point_rate)
    if ratio >= 1 and abs(ratio * point_rate - rate) <= 0.01 * rate:
        rate = ratio * point_rate          # the file's times are rounded: the nearest multiple of the markers'
    grid = start_s + np.arange(int(round(n_frames * rate / point_rate))) / rate
    covered = (grid >= t[0] - 0.5 / rate) & (grid <= t[-1] + 0.5 / rate)
    notes = [f"forces from {path.name}: {len(t)} rows at {rate:g} Hz, resampled onto the markers' time"]
    within = grid <= start_s + (n_frames - 1) / point_rate   # the markers' own span (the grid runs one frame on)
    if not covered[within].all():
        notes.append(f"forces: {int((~covered[within]).sum())} of {int(within.sum())} samples outside the .mot's "
                     f"{t[0]:.3f}-{t[-1]:.3f} s: zero force there")
    column = {n.lower(): i for i, n in enumerate(names)}
    plates = []
    for base in _bases(names):
        plate = _plate(path, base, column, data, grid, covered, cop_threshold_n, notes)
        if plate is not None:
            plates.append(plate)
    if not plates:
        raise InputError(path, f"no force in the .mot (columns named like 'ground_force_vx', '_px' expected; "
                               f"found {', '.join(names[1:6])}…)")
    return plates, rate, notes


def _table(path: Path) -> tuple[list[str], np.ndarray]:
    """The column names and the ``[N, C]`` numbers after ``endheader``; InputError for a malformed file."""
    lines = read_text(path, KIND).splitlines()
    end = next((i for i, ln in enumerate(lines) if ln.strip().lower() == "endheader"), None)
    if end is None or end + 1 >= len(lines):
        raise InputError(path, f"not {KIND} (no 'endheader' line followed by column names)")
    names = lines[end + 1].split()
    if not names or names[0].lower() != "time":
        raise InputError(path, f"the first column after 'endheader' must be 'time' (found {lines[end + 1][:30]!r})")
    rows = []
    for i in range(end + 2, len(lines)):
        cells = lines[i].split()
        if not cells:
            continue
        if len(cells) != len(names):
            raise InputError(path, f"line {i + 1}: {len(cells)} values, {len(names)} columns named"
                                   + (": the file is cut inside a row" if i == len(lines) - 1 else ""))
        try:
            rows.append([float(c) for c in cells])
        except ValueError:
            raise InputError(path, f"line {i + 1}: a value is not a number ({lines[i].strip()[:40]!r})") from None
    declared = _declared_rows(lines[:end])
    if declared is not None and len(rows) < declared:
        raise InputError(path, f"the header says nRows={declared}, but the file has {len(rows)}: the file is cut")
    data = np.asarray(rows, float)
    if len(data) < 2 or not (np.diff(data[:, 0]) > 0).all():
        raise InputError(path, "the time column must hold at least two increasing times")
    return names, data


def _declared_rows(header: list[str]) -> int | None:
    for ln in header:
        key, _, value = ln.partition("=")
        if key.strip().lower() == "nrows":
            try:
                return int(value)
            except ValueError:
                return None
    return None


def _bases(names: list[str]) -> list[str]:
    """The prefixes with all three force components, in the file's order."""
    found: dict[str, set] = {}
    for n in names:
        m = _FORCE.match(n)
        if m:
            found.setdefault(m["base"], set()).add(m["axis"].lower())
    return [b for b, axes in found.items() if axes == {"x", "y", "z"}]


def _columns(column: dict, data: np.ndarray, names: list[str]) -> np.ndarray | None:
    idx = [column.get(n.lower()) for n in names]
    return None if any(i is None for i in idx) else data[:, idx]


def _plate(path, base, column, data, grid, covered, threshold, notes) -> ForcePlate | None:
    """One force's plate (:func:`read_mot_plates`), or None where its point of application is missing."""
    force = _columns(column, data, [f"{base}force_v{a}" for a in "xyz"])
    point = _columns(column, data, [f"{base}force_p{a}" for a in "xyz"])
    if point is None:
        notes.append(f"forces: {base}force_v* has no point of application ({base}force_p*): not read")
        return None
    torque = _columns(column, data, [f"{base}torque_{a}" for a in "xyz"])
    torque = np.zeros_like(force) if torque is None else torque
    t = data[:, 0]
    on = lambda a: np.where(covered[:, None], np.stack([np.interp(grid, t, a[:, k]) for k in range(3)], 1), 0.0)  # noqa: E731
    force, point, torque = on(force), on(point), on(torque)
    loaded = np.linalg.norm(force, axis=1) > threshold
    vertical = int(np.argmax(np.abs(np.median(force[loaded], axis=0)))) if loaded.any() else 1
    name = base.rstrip("_") or "force"
    if loaded.any() and np.median(force[loaded, vertical]) < 0:
        force, torque = -force, -torque
        notes.append(f"forces: {name}: the load on the floor (vertical {'xyz'[vertical]} negative): negated")
    if loaded.any() and float(np.median(np.linalg.norm(point[loaded], axis=1))) > POINT_MM_ABOVE_M:
        point = point * 1e-3
        line = f"{name}: the point of application is in mm, not OpenSim's m: rescaled ×0.001"
        logger.warning("warning: %s: %s", path, line)
        notes.append(f"forces: {line}")
    cop = point.copy()
    cop[~(np.abs(force[:, vertical]) >= threshold)] = math.nan
    return ForcePlate(force=force, moment=torque + np.cross(point, force), cop=cop,
                      corners=np.full((4, 3), np.nan), origin=np.zeros(3), type=0, name=name)


def write_mot(trial, path, *, rotation=None) -> None:
    """Write ``trial``'s plates as an OpenSim external-loads ``.mot`` (``<i>_ground_force_v*`` [N], ``_p*``
    [m], ``<i>_ground_torque_*`` [N·m], the first plate unprefixed), turned by ``rotation`` (3 × 3, default
    none). The point of application is the plate's CoP (zero where it has none), the torque the moment left
    about it."""
    R = np.eye(3) if rotation is None else np.asarray(rotation, float)
    n = len(trial.plates[0].force)
    t = trial.start_time_s + np.arange(n) / trial.analog_rate
    names, cols = ["time"], [t]
    for i, p in enumerate(trial.plates):
        pre = "" if i == 0 else f"{i}_"
        cop = np.nan_to_num(p.cop)
        torque = p.moment - np.cross(cop, p.force)
        for what, a in (("force_v", p.force), ("force_p", cop), ("torque_", torque)):
            names += [f"{pre}ground_{what}{x}" for x in "xyz"]
            cols += list((a @ R.T).T)
    data = np.column_stack(cols)
    head = [Path(path).name, "version=1", f"nRows={n}", f"nColumns={len(names)}", "inDegrees=yes", "endheader",
            "\t".join(names)]
    body = ["\t".join(f"{v:.8g}" for v in row) for row in data]
    Path(path).write_text("\n".join(head + body) + "\n")
