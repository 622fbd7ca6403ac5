"""Atomic artifact writing and the trial artifact format (DESIGN §5).

Every write goes to a temporary file in the destination folder and is renamed into place, so a crash or a
user error never leaves half an artifact. Arrays go to ``.npz`` without pickles, with a ``schema`` entry;
metadata to ``.json`` with a ``"schema": "<name>/<version>"`` key.
"""
from __future__ import annotations

import contextlib
import glob
import hashlib
import io
import json
import os
import tempfile
import zipfile
from pathlib import Path

import numpy as np

from pipeline.errors import InputError
from pipeline.trial import Event, ForcePlate, Trial

TRIAL_SCHEMA = "trial/1"


def sha256_file(path: str | Path) -> str:
    """Hex sha256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:   # another user's process
        return True
    return True


def remove_stale_temps(path: Path) -> list[Path]:
    """Remove the temporary files a killed run left beside ``path`` (``.<name>.<pid>.<random>.tmp`` of a process
    that is gone); a live writer's are kept. Returns what was removed."""
    gone = []
    for f in path.parent.glob(f".{glob.escape(path.name)}.*.tmp"):
        pid = f.name[len(path.name) + 2:].split(".", 1)[0]
        if pid.isdigit() and int(pid) != os.getpid() and not _alive(int(pid)):
            with contextlib.suppress(FileNotFoundError):
                f.unlink()
                gone.append(f)
    return gone


@contextlib.contextmanager
def atomic_path(path: str | Path):
    """Yield a temporary path beside ``path`` (named after this process, so that the next run can tell a killed
    run's leftovers from a live writer's and remove them); rename it onto ``path`` only if the block
    succeeds."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_temps(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.{os.getpid()}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; an artifact gets the user's usual mode
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def write_bytes(path: str | Path, data: bytes) -> None:
    with atomic_path(path) as tmp:
        Path(tmp).write_bytes(data)


def write_text(path: str | Path, text: str) -> None:
    write_bytes(path, text.encode("utf-8"))


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, float) and not np.isfinite(obj):
        return None  # JSON has no NaN; null reads back as "unknown"
    return obj


def dumps_json(obj: dict) -> str:
    """Deterministic JSON text (sorted keys, NaN as null, trailing newline)."""
    return json.dumps(_jsonable(obj), indent=2, sort_keys=True, allow_nan=False) + "\n"


def write_json(path: str | Path, obj: dict) -> None:
    if "schema" not in obj:
        raise ValueError("artifact JSON needs a 'schema' entry")
    write_text(path, dumps_json(obj))


def read_json(path: str | Path, schema: str | None = None) -> dict:
    """Read an artifact JSON; with ``schema`` ("name/version"), refuse any other name or version."""
    try:
        obj = json.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(path, "file not found") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise InputError(path, f"not valid JSON ({e})") from None
    if not isinstance(obj, dict):
        raise InputError(path, f"not an artifact (a JSON object expected, found a {type(obj).__name__})")
    if schema is not None and obj.get("schema") != schema:
        raise InputError(path, f"schema is {obj.get('schema')!r}, expected {schema!r}")
    return obj


def write_npz(path: str | Path, schema: str, arrays: dict[str, np.ndarray]) -> None:
    """Write arrays to ``.npz`` (uncompressed, no pickles) with a ``schema`` entry, atomically.

    The bytes depend only on the arrays (zip timestamps are fixed), so the same inputs give the same file.
    """
    import zipfile

    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED) as z:
        for name in ["schema", *sorted(arrays)]:
            value = np.asarray(schema) if name == "schema" else np.asarray(arrays[name])
            if value.dtype == object:
                raise ValueError(f"array {name!r} has dtype object; artifacts hold no pickles")
            member = io.BytesIO()
            np.lib.format.write_array(member, value, allow_pickle=False)
            info = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            z.writestr(info, member.getvalue())
    write_bytes(path, buf.getvalue())


def read_npz(path: str | Path, schema: str | None = None) -> dict[str, np.ndarray]:
    try:
        with np.load(path, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
    except FileNotFoundError:
        raise InputError(path, "file not found") from None
    except (OSError, ValueError, zipfile.BadZipFile) as e:
        raise InputError(path, f"not a readable .npz artifact ({e})") from None
    if schema is not None and str(data.get("schema", "")) != schema:
        raise InputError(path, f"schema is {str(data.get('schema', ''))!r}, expected {schema!r}")
    return data


# -- the trial artifact -----------------------------------------------------------------------------------

def trial_arrays(trial: Trial) -> dict[str, np.ndarray]:
    arrays = {"markers": trial.markers, "marker_names": np.asarray(trial.marker_names, dtype=str)}
    for i, p in enumerate(trial.plates):
        for key in ("force", "moment", "cop", "corners", "origin"):
            arrays[f"plate{i}_{key}"] = getattr(p, key)
    return arrays


def trial_metadata(trial: Trial) -> dict:
    return {
        "schema": TRIAL_SCHEMA,
        "subject": trial.subject,
        "condition": trial.condition,
        "subject_height_m": trial.subject_height_m,
        "subject_mass_kg": trial.subject_mass_kg,
        "point_rate_hz": trial.point_rate,
        "analog_rate_hz": trial.analog_rate,
        "start_time_s": trial.start_time_s,
        "n_frames": trial.n_frames,
        "n_markers": len(trial.marker_names),
        "plates": [{"name": p.name, "type": p.type} for p in trial.plates],
        "events": [{"side": e.side, "kind": e.kind, "time_s": e.time_s} for e in trial.events],
        "source": trial.source,
        "sha256": trial.sha256,
        "frame": trial.frame,
        "log": trial.log,
        "meta": trial.meta,
    }


def save_trial(trial: Trial, npz_path: str | Path) -> Path:
    """Write ``<name>.npz`` (arrays) and ``<name>.json`` (metadata) for a trial; returns the JSON path."""
    npz_path = Path(npz_path)
    json_path = npz_path.with_suffix(".json")
    meta = trial_metadata(trial)
    write_npz(npz_path, TRIAL_SCHEMA, trial_arrays(trial))
    write_json(json_path, meta)
    return json_path


def load_trial(npz_path: str | Path) -> Trial:
    """Read a trial artifact written by :func:`save_trial`; InputError naming the file if it is malformed."""
    npz_path = Path(npz_path)
    try:
        return _load_trial(npz_path)
    except (KeyError, TypeError, ValueError) as e:
        raise InputError(npz_path, f"not a complete trial artifact (missing or bad entry {e})") from None


def _load_trial(npz_path: Path) -> Trial:
    arrays = read_npz(npz_path, TRIAL_SCHEMA)
    meta = read_json(npz_path.with_suffix(".json"), TRIAL_SCHEMA)

    def num(x):
        return float("nan") if x is None else float(x)

    plates = []
    for i, pm in enumerate(meta["plates"]):
        plates.append(ForcePlate(**{k: arrays[f"plate{i}_{k}"] for k in ("force", "moment", "cop", "corners", "origin")},
                                 type=int(pm["type"]), name=pm["name"]))
    return Trial(
        markers=arrays["markers"], marker_names=[str(s) for s in arrays["marker_names"]],
        point_rate=float(meta["point_rate_hz"]), start_time_s=float(meta["start_time_s"]),
        analog_rate=float(meta["analog_rate_hz"]), plates=plates,
        events=[Event(float(e["time_s"]), e["side"], e["kind"]) for e in meta["events"]],
        subject=meta["subject"], condition=meta["condition"],
        subject_height_m=num(meta["subject_height_m"]), subject_mass_kg=num(meta["subject_mass_kg"]),
        source=meta["source"], sha256=meta["sha256"], frame=meta["frame"], log=list(meta["log"]),
        meta=dict(meta.get("meta", {})),
    )
