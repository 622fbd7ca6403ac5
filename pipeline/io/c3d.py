"""C3D files to and from :class:`pipeline.Trial`, through ezc3d.

Reading (:func:`read_c3d`):

- points: labels without ``Subject:`` prefixes, duplicates suffixed ``~2``; model outputs listed in
  ``POINT:ANGLES/FORCES/MOMENTS/POWERS/SCALARS/REACTIONS`` are not markers and are dropped; a residual < 0
  (and an exact ``(0, 0, 0)``, how older systems write a gap) is a gap (NaN); ``POINT:UNITS`` converted to m,
  then checked against the subject's stature (:func:`pipeline.io.plausibility.check_length_unit`): a unit off
  by a power of ten (``"m"`` on millimetres, a 2-character parameter truncated to one, is a known writer bug)
  is corrected, for the markers and the plates alike, with a warning.
- force plates: each declared platform is extracted by ezc3d on its own, so that one platform declared but not
  wired (channel index -1 or 0) is skipped with a log line instead of failing the file. Forces are ezc3d's
  global-frame forces, turned if needed so that the vertical component is positive under load (the reaction on
  the subject); moments are about the plate surface centre; the CoP is ezc3d's, masked where the force along
  the plate normal is below ``cop_threshold_n`` [N].
- events: ``EVENT:CONTEXTS/LABELS/TIMES`` in capture time [s] (minutes × 60 + seconds).

Writing (:func:`write_c3d`) turns each plate back into type-2 analog channels (Fx..Mz in the plate frame,
N and N·mm) so that any C3D reader, ezc3d included, recovers the same forces and CoP.
"""
from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from pipeline.errors import InputError
from pipeline.io.anthropometry import from_c3d_parameters
from pipeline.io.artifacts import atomic_path, sha256_file
from pipeline.io.labels import parse_event_label, strip_prefix, unique_names
from pipeline.io.plausibility import check_length_unit, unit_warning
from pipeline.io.units import FORCE, LENGTH, factor
from pipeline.trial import Event, ForcePlate, Trial

log = logging.getLogger(__name__)

_NON_MARKER_GROUPS = ("ANGLES", "FORCES", "MOMENTS", "POWERS", "SCALARS", "REACTIONS")
_MIN_BYTES = 512 * 2  # a C3D has at least a header block and a parameter block


def _param(params, group: str, name: str, default=None):
    try:
        return params[group][name]["value"]
    except KeyError:
        return default


PROBE_TIMEOUT_S = 120.0


def _probe_child(path: str) -> None:
    import faulthandler
    import os

    import ezc3d

    faulthandler.disable()          # a crash here is the answer, not news: nothing on the user's terminal
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    os.dup2(devnull, 2)
    try:
        ezc3d.c3d(path)
    except Exception:  # an error ezc3d reports: the parent reads the file again and words it
        pass


def _probe(path: Path) -> None:
    """Read ``path`` once with ezc3d in a forked child first: a damaged parameter section can crash ezc3d
    inside its constructor (SIGSEGV: one flipped bit in a parameter's dimension count is enough), which would
    kill the stage, and ``make all`` with it, without a word. A child that dies by a signal, or does not finish
    in :data:`PROBE_TIMEOUT_S`, becomes one :class:`InputError`. Where fork is not available the file is read
    directly."""
    import multiprocessing as mp

    if "fork" not in mp.get_all_start_methods():
        return
    child = mp.get_context("fork").Process(target=_probe_child, args=(str(path),), daemon=True)
    child.start()
    child.join(PROBE_TIMEOUT_S)
    if child.is_alive():
        child.kill()
        child.join()
        raise InputError(path, f"unreadable C3D (the reader did not finish in {PROBE_TIMEOUT_S:.0f} s)")
    if child.exitcode is not None and child.exitcode < 0:
        import signal

        try:
            name = signal.Signals(-child.exitcode).name
        except ValueError:
            name = f"signal {-child.exitcode}"
        raise InputError(path, f"unreadable C3D (the C3D reader crashed on it, {name}: a damaged header or "
                               f"parameter section)")


_OTHER_FORMATS = {b"\x89PNG": "a PNG image", b"%PDF": "a PDF document", b"PK\x03\x04": "a ZIP archive",
                  b"\xff\xd8\xff": "a JPEG image", b"GIF8": "a GIF image", b"\x1f\x8b": "a gzip archive"}
_PROCESSORS = {84: "<", 85: "dec", 86: ">"}  # the parameter section's processor byte: Intel, DEC, MIPS


def _float(raw: bytes, order: str) -> float:
    """A 4-byte C3D float in the file's processor format (DEC: PDP-11 word order, exponent bias 2 higher)."""
    import struct

    if order == "dec":
        return struct.unpack("<f", raw[2:4] + raw[0:2])[0] / 4.0
    return struct.unpack(order + "f", raw)[0]


def _check_header(path: Path, size: int) -> None:
    """Refuse, in words, what is not a C3D file or whose header ezc3d would misread (a negative or NaN frame
    rate makes it allocate a negative size and report ``vector::_M_default_append``).

    C3D header (512 bytes, 16-bit words): byte 1 the parameter section's first block (1-based, 512 bytes
    each), byte 2 the signature 0x50; words 11-12 the point frame rate, a float in the processor format that
    byte 4 of the parameter section gives.
    """
    with open(path, "rb") as f:
        head = f.read(512)
        kind = next((what for magic, what in _OTHER_FORMATS.items() if head.startswith(magic)), None)
        if kind:
            raise InputError(path, f"not a C3D file ({kind})")
        if head[1:2] != b"\x50":  # byte 2 of every C3D header is 0x50
            raise InputError(path, "not a C3D file (no C3D signature in its header)")
        block = head[0]
        if block < 2 or block * 512 > size:
            raise InputError(path, f"not a readable C3D file (its header puts the parameters at block {block}, "
                                   f"{'inside the header' if block < 2 else 'beyond the end of the file'})")
        f.seek((block - 1) * 512 + 3)
        proc = f.read(1)
    order = _PROCESSORS.get(proc[0] if proc else -1)
    if order is None:
        raise InputError(path, f"not a readable C3D file (unknown processor type {proc[0] if proc else None} in "
                               "its parameter section; 84, 85 or 86 expected)")
    rate = _float(head[20:24], order)
    if not (np.isfinite(rate) and rate > 0):
        raise InputError(path, f"POINT:RATE is {rate:g} in the file's header: not a frame rate (damaged header?)")
    with open(path, "rb") as f:
        f.seek((block - 1) * 512)
        section = f.read(512 * 255)
    for (group, name), value in _rates(section, order).items():
        if not (np.isfinite(value) and (value > 0 or (group == "ANALOG" and value == 0))):  # 0: no analogs
            raise InputError(path, f"{group}:{name} is {value:g} in the parameter section: not a rate (damaged "
                                   "parameter section?)")


def _rates(section: bytes, order: str) -> dict[tuple[str, str], float]:
    """``POINT:RATE`` and ``ANALOG:RATE`` of a parameter section, where it holds them as floats: the two
    numbers ezc3d sizes its arrays by, so a negative or NaN one must be worded before it reads the file.

    Parameter records (C3D format, from byte 4): name length (int8, negative when locked), group id (int8,
    negative for a group), the name, a 16-bit offset to the next record (0 ends the list); a parameter then has
    its type (int8, 4 = float), number of dimensions, dimensions and data. A malformed list gives ``{}``: ezc3d,
    run in the crash-guarded probe, judges it then.
    """
    import struct

    e = "<" if order == "dec" else order
    groups: dict[int, str] = {}
    params: dict[tuple[int, str], bytes] = {}
    try:
        i = 4
        while i + 2 < len(section):
            n, gid = abs(struct.unpack("b", section[i:i + 1])[0]), struct.unpack("b", section[i + 1:i + 2])[0]
            if n == 0:
                break
            name = section[i + 2:i + 2 + n].decode("ascii", "replace").strip().upper()
            j = i + 2 + n
            step = struct.unpack(e + "h", section[j:j + 2])[0]
            if gid < 0:
                groups[-gid] = name
            elif section[j + 2:j + 3] == b"\x04" and section[j + 3] == 0:   # a float scalar
                params[(gid, name)] = section[j + 4:j + 8]
            if step <= 0:
                break
            i = j + step
    except (struct.error, IndexError):
        return {}
    out = {}
    for (gid, name), raw in params.items():
        key = (groups.get(gid, ""), name)
        if key in (("POINT", "RATE"), ("ANALOG", "RATE")) and len(raw) == 4:
            out[key] = _float(raw, order)
    return out


def _open(path: Path):
    import ezc3d

    if not path.exists():
        raise InputError(path, "file not found")
    if path.is_dir():
        raise InputError(path, "is a folder, not a C3D file")
    size = path.stat().st_size
    if size == 0:
        raise InputError(path, "empty file")
    if size < _MIN_BYTES:
        raise InputError(path, f"truncated C3D file ({size} bytes, shorter than its header)")
    _check_header(path, size)
    _probe(path)
    try:
        c = ezc3d.c3d(str(path))
    except Exception as e:  # ezc3d raises RuntimeError/IOError with C++ messages
        raise InputError(path, f"unreadable C3D ({str(e).splitlines()[0] if str(e) else type(e).__name__})") from None
    return c


def _declared_frames(path: Path) -> int | None:
    """Frame count announced by the C3D header (words 4-5), read before ezc3d adapts it to the data present.

    ezc3d reads a file cut short without complaint and shrinks its header to what it found, so the original
    announcement is taken from the first header words: first and last frame, 16-bit, in the byte order that
    the parameter section's processor byte gives (84 Intel, 85 DEC: little-endian; 86 MIPS: big-endian).
    """
    import struct

    with open(path, "rb") as f:
        head = f.read(512)
        f.seek((head[0] - 1) * 512 + 3)
        proc = f.read(1)
    order = ">" if proc == b"\x56" else "<"
    first, last = struct.unpack(order + "HH", head[6:10])
    if last == 65535 or last < first:  # long trials keep the count elsewhere; don't second-guess them
        return None
    return last - first + 1


def _check_complete(c, path: Path) -> None:
    """Refuse a file whose data section is cut short."""
    declared = _declared_frames(path)
    have = int(c["data"]["points"].shape[2]) if c["data"]["points"].ndim == 3 else 0
    if have == 0:
        have = int(np.asarray(c["data"]["analogs"]).shape[-1] // max(1, round(
            c["header"]["analogs"]["frame_rate"] / max(c["header"]["points"]["frame_rate"], 1))))
    if declared is not None and have < declared:
        raise InputError(path, f"truncated C3D file: {have} of the {declared} frames it declares")


def _point_scale(c, points_raw: np.ndarray, path: Path, notes: list[str], height_m: float | None) -> float:
    """The factor from the file's point values to metres: ``POINT:UNITS``, corrected where the data show that
    unit to be off by a power of ten for a subject of stature ``height_m`` [m] (unchecked when ``None``)."""
    units = _param(c["parameters"], "POINT", "UNITS", ["mm"])
    unit = (str(units[0]) if units else "mm").strip() or "mm"
    f = factor(unit, LENGTH, "POINT", path)
    k = check_length_unit(points_raw * f, height_m, unit, path) if height_m else 1.0
    if k != 1.0:
        line = unit_warning(unit, k, height_m)
        log.warning("warning: %s: %s", path, line)
        notes.append(line)
        return f * k
    notes.append(f"POINT:UNITS {unit!r} → m (×{f:g})")
    return f


def _non_marker_labels(params) -> set[str]:
    out: set[str] = set()
    for g in _NON_MARKER_GROUPS:
        for lab in _param(params, "POINT", g, []) or []:
            out.add(lab.strip())
    return out


def _read_events(params) -> tuple[list[Event], list[str]]:
    labels = _param(params, "EVENT", "LABELS", []) or []
    if not labels:
        return [], []
    contexts = list(_param(params, "EVENT", "CONTEXTS", []) or [])
    contexts += [""] * (len(labels) - len(contexts))
    times = np.asarray(_param(params, "EVENT", "TIMES", np.zeros((2, 0))), float)
    if not (times.ndim == 2 and times.shape[0] == 2):
        # stored flat: (minutes, seconds) pairs one after the other (the parameter's Fortran order)
        times = times.ravel().reshape((2, -1), order="F") if times.size == 2 * len(labels) else times.reshape(1, -1)
    t = times[0] * 60.0 + times[1] if times.shape[0] == 2 else times[0]
    events, notes, unknown = [], [], []
    for ctx, lab, tt in zip(contexts, labels, t):
        se = parse_event_label(ctx, lab)
        if se is None:
            unknown.append(f"{ctx} {lab}".strip())
        else:
            events.append(Event(float(tt), *se))
    if unknown:
        notes.append(f"{len(unknown)} events not gait events, ignored: {sorted(set(unknown))}")
    kept = dedupe_events(events)
    if len(kept) < len(events):
        notes.append(f"{len(events) - len(kept)} events duplicate another of the same side and kind within 1 ms "
                     f"(e.g. RHS and RON): kept once")
    return kept, notes


def dedupe_events(events: list[Event], tol_s: float = 1e-3) -> list[Event]:
    """Events sorted by time, each (side, kind) kept once within ``tol_s``."""
    out: list[Event] = []
    for e in sorted(events):
        if not any(o.side == e.side and o.kind == e.kind and abs(o.time_s - e.time_s) <= tol_s for o in out[-4:]):
            out.append(e)
    return out


def _ezc3d_plate(c, i: int):
    from ezc3d import ezc3d as swig

    pf = swig.ForcePlatform(i, c.c3d_swig)
    arr = lambda vecs: np.array([v.to_array()[:, 0] for v in vecs], dtype=float).reshape(-1, 3)
    return {
        "type": int(pf.type()), "force": arr(pf.forces()), "moment": arr(pf.moments()),
        "cop": arr(pf.CoP()), "corners": arr(pf.corners()), "origin": np.asarray(pf.origin().to_array()[:, 0]),
        "force_unit": pf.forceUnit(), "moment_unit": pf.momentUnit(),
    }


def _read_plates(c, path: Path, length_scale: float, cop_threshold_n: float, notes: list[str],
                 body_centre: np.ndarray | None) -> list[ForcePlate]:
    params = c["parameters"]
    used = int(np.ravel(_param(params, "FORCE_PLATFORM", "USED", [0]))[0]) if "FORCE_PLATFORM" in params else 0
    if used == 0 or c["data"]["analogs"].size == 0:
        return []
    channels = np.asarray(_param(params, "FORCE_PLATFORM", "CHANNEL", np.zeros((0, 0))), int)
    plates = []
    for i in range(used):
        ch = channels[:, i] if channels.ndim == 2 and channels.shape[1] > i else np.zeros(0, int)
        n_ch = 8 if int(np.ravel(_param(params, "FORCE_PLATFORM", "TYPE", [2]))[i]) == 3 else 6
        if ch.size < n_ch or np.any(ch[:n_ch] <= 0):
            notes.append(f"plate {i + 1}: declared but not wired (FORCE_PLATFORM:CHANNEL {ch[:n_ch].tolist()}), skipped")
            continue
        try:
            d = _ezc3d_plate(c, i)
        except Exception as e:
            notes.append(f"plate {i + 1}: skipped, ezc3d cannot extract it ({str(e).splitlines()[0]})")
            continue
        fscale = 1.0 if d["force_unit"].strip().lower() in ("n", "nt", "") else None
        if fscale is None:
            fscale = factor(d["force_unit"], FORCE, "FORCE_PLATFORM", path)
        # ezc3d adds the origin offset (position units) to the moment channels, so its moments are in
        # force × position units whatever ANALOG:UNITS claims (c3d.org's sample says "Nm" for N·mm data).
        mscale = fscale * length_scale
        force = d["force"] * fscale
        moment = d["moment"] * mscale
        corners = d["corners"] * length_scale
        cop = d["cop"] * length_scale
        plate = ForcePlate(force=force, moment=moment, cop=cop, corners=corners, origin=d["origin"] * length_scale,
                           type=d["type"], name=f"plate {i + 1}")
        # The reaction on the subject points from the floor towards the subject (where the markers are); the
        # normal from the corners has no reliable sign, so orient it with the markers.
        n = np.cross(corners[1] - corners[0], corners[3] - corners[0])
        n /= np.linalg.norm(n)
        if body_centre is not None and np.dot(body_centre - corners.mean(axis=0), n) < 0:
            n = -n
        vertical = force @ n
        peak = np.max(np.abs(vertical)) if vertical.size else 0.0
        big = np.abs(vertical) > 0.5 * peak
        if peak > 2 * cop_threshold_n and np.median(vertical[big]) < 0:
            plate.force, plate.moment = -force, -moment
            vertical = -vertical
            notes.append(f"plate {i + 1}: forces stored as the action on the plate; negated to the reaction")
        base = _unloaded_samples(vertical, _zero_frames(params, c["header"], len(force)))
        if base is not None:
            base_f, base_m = plate.force[base].mean(axis=0), plate.moment[base].mean(axis=0)
            if np.linalg.norm(base_f) > 1.0:
                # an unloaded plate that reads a steady non-zero force carries an amplifier offset: remove it
                # and recompute the CoP of the corrected wrench on the plate surface
                plate.force = plate.force - base_f
                plate.moment = plate.moment - base_m
                vertical = plate.force @ n
                plate.cop = _cop_on_surface(plate.force, plate.moment, plate.centre, n)
                notes.append(f"plate {i + 1}: offset {np.round(base_f, 1).tolist()} N of the unloaded plate removed "
                             f"({'FORCE_PLATFORM:ZERO frames' if isinstance(base, slice) else 'quietest fifth of the trial'}); "
                             f"CoP recomputed")
        with np.errstate(invalid="ignore"):
            plate.cop[~(np.abs(vertical) >= cop_threshold_n)] = np.nan
        plates.append(plate)
    if plates:
        notes.append(f"{len(plates)} force plates: N, N·mm → N·m; CoP masked where |F_normal| < {cop_threshold_n:g} N")
    return plates


def _zero_frames(params, header, n_analog: int) -> slice | None:
    """Analog samples of the FORCE_PLATFORM:ZERO frame range (1-based, inclusive), or None when unset."""
    z = np.ravel(_param(params, "FORCE_PLATFORM", "ZERO", [0, 0])).astype(int)
    if z.size < 2 or z[1] <= 0 or z[1] < max(z[0], 1):
        return None
    n_frames = header["points"]["last_frame"] - header["points"]["first_frame"] + 1
    per = n_analog // max(n_frames, 1)
    a, b = (max(z[0], 1) - 1) * per, min(z[1] * per, n_analog)
    return slice(a, b) if b > a else None


def _unloaded_samples(vertical: np.ndarray, zero: slice | None, steady_n: float = 3.0,
                      max_offset_n: float = 100.0):
    """Samples where the plate is unloaded, to measure its offset; None when no such stretch is certain.

    FORCE_PLATFORM:ZERO's frames when given and steady; otherwise the quietest fifth of the trial when it is
    steady (SD < ``steady_n`` [N]) and small (< ``max_offset_n``): a subject standing there would not be either.
    """
    if zero is not None:
        v = vertical[zero]
        if v.size and np.std(v) < steady_n and abs(np.mean(v)) < max_offset_n:
            return zero
    if vertical.size < 10:
        return None
    low = np.abs(vertical) <= np.percentile(np.abs(vertical), 20)
    v = vertical[low]
    if np.std(v) < steady_n and abs(np.mean(v)) < max_offset_n:
        return low
    return None


def _cop_on_surface(force: np.ndarray, moment: np.ndarray, centre: np.ndarray, n: np.ndarray) -> np.ndarray:
    """CoP [m] of a wrench (force [N], moment about ``centre`` [N·m]) on the plane through ``centre`` ⟂ ``n``.

    From ``M = r × F + T n`` with ``r ⟂ n``: ``r = (n × M) / (F · n)``.
    """
    with np.errstate(invalid="ignore", divide="ignore"):
        return centre + np.cross(n, moment) / (force @ n)[:, None]


def read_c3d(path: str | Path, *, cop_threshold_n: float = 20.0, height_m: float | None = None,
             stature_from_file: bool = False) -> Trial:
    """Read a C3D file into a :class:`Trial` in the file's lab frame, SI units.

    Parameters
    ----------
    path
        The ``.c3d`` file.
    cop_threshold_n
        Force along the plate normal [N] below which the CoP is masked (NaN).
    height_m
        The subject's stature [m], against which ``POINT:UNITS`` is checked (not checked when ``None``).

    Raises
    ------
    InputError
        Unreadable, empty, truncated or non-C3D file; unknown point unit, or one no power of ten corrects.
    """
    path = Path(path)
    c = _open(path)
    _check_complete(c, path)
    params = c["parameters"]
    notes: list[str] = []

    labels_raw = list(_param(params, "POINT", "LABELS", []) or [])
    for extra in ("LABELS2", "LABELS3", "LABELS4"):
        labels_raw += list(_param(params, "POINT", extra, []) or [])
    pts = np.asarray(c["data"]["points"], float)  # [4, M, T]
    n_points = pts.shape[1]
    labels_raw = (labels_raw + [f"UNLABELLED{i}" for i in range(len(labels_raw), n_points)])[:n_points]
    residuals = np.asarray(c["data"]["meta_points"]["residuals"], float).reshape(-1, n_points, pts.shape[2])[0] \
        if n_points else np.zeros((0, pts.shape[2]))
    own = from_c3d_parameters(params)       # the subject's stature and mass, where the file carries them
    if stature_from_file and "height_m" in own:
        height_m = own["height_m"].value
    skip = _non_marker_labels(params)
    keep = [i for i, lab in enumerate(labels_raw) if lab.strip() not in skip]
    if len(keep) < n_points:
        notes.append(f"{n_points - len(keep)} model outputs (angles, forces, moments, powers) are not markers: dropped")
    xyz = np.transpose(pts[:3][:, keep, :], (2, 1, 0)).copy()  # [T, M, 3]
    gap = (residuals[keep].T < 0) | np.all(xyz == 0.0, axis=2)
    xyz[gap] = np.nan
    scale = _point_scale(c, xyz, path, notes, height_m)
    xyz *= scale
    names, renames = unique_names([strip_prefix(labels_raw[i]) for i in keep])
    notes += renames
    if any(":" in labels_raw[i] for i in keep):
        notes.append("'Subject:' prefixes removed from marker labels")

    rate = float(c["header"]["points"]["frame_rate"])
    if not rate > 0:
        raise InputError(path, "POINT:RATE is zero or missing")
    first = int(c["header"]["points"]["first_frame"])  # ezc3d: 0-based, i.e. the C3D first frame minus 1
    start_time = first / rate
    with np.errstate(invalid="ignore"):
        body = np.nanmedian(xyz.reshape(-1, 3), axis=0) if np.isfinite(xyz).any() else None
    plates = _read_plates(c, path, scale, cop_threshold_n, notes, body)
    analog_rate = float(c["header"]["analogs"]["frame_rate"]) if plates else 0.0
    events, ev_notes = _read_events(params)
    notes += ev_notes
    if xyz.shape[0] == 0:
        raise InputError(path, "no frames in the file")
    trial = Trial(markers=xyz, marker_names=names, point_rate=rate, start_time_s=start_time,
                  analog_rate=analog_rate, plates=plates, events=events, source=str(path),
                  sha256=sha256_file(path), frame="lab", log=notes)
    trial.meta["anthropometry_file"] = {k: [f.value, f.source] for k, f in own.items()}
    trial.meta["first_frame"] = first + 1
    trial.meta["n_points_in_file"] = n_points
    trial.meta["n_event_labels"] = len(_param(params, "EVENT", "LABELS", []) or [])
    trial.meta["n_plates_declared"] = int(np.ravel(_param(params, "FORCE_PLATFORM", "USED", [0]))[0]) \
        if "FORCE_PLATFORM" in params else 0
    return trial


# -- writing ------------------------------------------------------------------------------------------------

def plate_frame(corners: np.ndarray) -> np.ndarray:
    """Rotation plate→trial frame implied by the corner order (the convention ezc3d and Vicon use)."""
    x = corners[0] - corners[1]
    y = corners[0] - corners[3]
    z = np.cross(x, y)
    y = np.cross(z, x)
    return np.column_stack([x / np.linalg.norm(x), y / np.linalg.norm(y), z / np.linalg.norm(z)])


def plate_channels(plate: ForcePlate) -> np.ndarray:
    """``[N, 6]`` type-2 channels (Fx, Fy, Fz [N], Mx, My, Mz [N·mm]) in the plate frame, about the sensor origin.

    Inverse of the type-2 computation: ``F = R f``, ``M_centre = R (m + f × o)`` with ``o`` the plate origin
    (its z made negative, the sensor lying below the surface).
    """
    R = plate_frame(plate.corners)
    o = np.array(plate.origin, float)
    if o[2] > 0:
        o = -o
    f = plate.force @ R  # rows: R^T F
    m_centre = plate.moment @ R
    m = m_centre - np.cross(f, o)
    return np.hstack([f, m * 1e3])


def _add_int_parameter(c, group: str, name: str, value: np.ndarray) -> None:
    """Add an INT parameter (ezc3d's ``add_parameter`` stores integer lists as floats, which readers refuse)."""
    from ezc3d import ezc3d as swig

    c["parameters"].create_group_if_needed(group)
    c["parameters"][group][name] = {"type": swig.INT, "description": "", "is_locked": False,
                                    "value": np.asarray(value, dtype=int)}


def write_c3d(trial: Trial, path: str | Path, *, subject_prefix: str = "") -> None:
    """Write a trial (lab frame, SI) as a C3D with POINT (mm), ANALOG, FORCE_PLATFORM (type 2) and EVENT groups.

    Gaps (NaN) are written with residual -1. The write is atomic.
    """
    import ezc3d

    c = ezc3d.c3d()
    T, M, _ = trial.markers.shape
    pts = np.ones((4, M, T))
    xyz = np.transpose(trial.markers, (2, 1, 0)) * 1e3
    gap = np.isnan(xyz).any(axis=0)
    pts[:3] = np.nan_to_num(xyz, nan=0.0)
    pts[3] = 1.0
    c["parameters"]["POINT"]["RATE"]["value"] = [float(trial.point_rate)]
    c["parameters"]["POINT"]["LABELS"]["value"] = [subject_prefix + n for n in trial.marker_names]
    c["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    c["data"]["points"] = pts
    resid = np.zeros((1, M, T))
    resid[0][gap] = -1.0
    c["data"]["meta_points"]["residuals"] = resid
    c["data"]["meta_points"]["camera_masks"] = np.zeros((7, M, T), dtype=bool)

    if trial.plates:
        ratio = trial.analog_rate / trial.point_rate
        if abs(ratio - round(ratio)) > 1e-9:
            raise ValueError("analog rate must be an integer multiple of the point rate")
        chans = np.hstack([plate_channels(p) for p in trial.plates]).T  # [6P, N]
        c["parameters"]["ANALOG"]["RATE"]["value"] = [float(trial.analog_rate)]
        labels, units = [], []
        for k in range(len(trial.plates)):
            labels += [f"F{k + 1}{a}" for a in "XYZ"] + [f"M{k + 1}{a}" for a in "XYZ"]
            units += ["N"] * 3 + ["Nmm"] * 3
        c["parameters"]["ANALOG"]["LABELS"]["value"] = labels
        c["parameters"]["ANALOG"]["UNITS"]["value"] = units
        c["data"]["analogs"] = chans[np.newaxis]
        P = len(trial.plates)
        _add_int_parameter(c, "FORCE_PLATFORM", "USED", np.array([P]))
        _add_int_parameter(c, "FORCE_PLATFORM", "TYPE", np.full(P, 2))
        _add_int_parameter(c, "FORCE_PLATFORM", "ZERO", np.array([1, 0]))
        corners = np.stack([p.corners.T * 1e3 for p in trial.plates], axis=2)  # [3, 4, P]
        c.add_parameter("FORCE_PLATFORM", "CORNERS", corners)
        origin = np.stack([np.asarray(p.origin) * 1e3 for p in trial.plates], axis=1)  # [3, P]
        c.add_parameter("FORCE_PLATFORM", "ORIGIN", origin)
        channel = np.arange(1, 6 * P + 1).reshape(P, 6).T  # [6, P]
        _add_int_parameter(c, "FORCE_PLATFORM", "CHANNEL", channel)
    first = int(round(trial.start_time_s * trial.point_rate))
    c["header"]["points"]["first_frame"] = first
    for e in trial.events:
        c.add_event(time=[0.0, float(e.time_s)], context="Left" if e.side == "left" else "Right",
                    label="Foot Strike" if e.kind == "foot_strike" else "Foot Off",
                    subject=subject_prefix.rstrip(":"))
    path = Path(path)
    with atomic_path(path) as tmp:
        c.write(str(tmp.with_suffix(".c3d")))
        Path(tmp.with_suffix(".c3d")).replace(tmp)
