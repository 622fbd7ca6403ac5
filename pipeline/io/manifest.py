"""The trials manifest (``raw/trials.toml``, DESIGN §4).

::

    [subjects.S01]
    height_m = 1.85
    mass_kg = 76.0
    leg_length_m = 0.908        # optional: asis_breadth_m, knee_width_m, ankle_width_m, foot_length_m

    [[trials]]
    id = "S01_robot_01"         # optional, defaults to the file's stem
    file = "S01_robot_01.c3d"   # relative to the manifest's folder
    subject = "S01"
    condition = "robot-like"    # "normal" | "robot-like" | any label
    truth = "S01_robot_01.truth.json"       # optional: ground truth of a synthetic trial
    plates = { 1 = "left", 2 = "right" }    # optional plate → foot hints
    frames = [120, 480]                     # optional: first and last frame to keep (file numbering)
    landmarks = { LHEE = "L_HEEL" }         # optional landmark-name overrides
    export_of = "S01_robot_03"              # optional: this file is another export of that trial

A trial with ``export_of`` is ingested (it exercises its reader) but left out of per-condition statistics.
"""
from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from pipeline.errors import ManifestError

SUBJECT_KEYS = {"height_m", "mass_kg", "leg_length_m", "asis_breadth_m", "knee_width_m", "ankle_width_m",
                "foot_length_m"}
TRIAL_KEYS = {"id", "file", "subject", "condition", "truth", "plates", "frames", "landmarks", "export_of"}
READABLE = (".c3d", ".csv")


@dataclass(frozen=True)
class Subject:
    id: str
    height_m: float
    mass_kg: float
    extra: dict = field(default_factory=dict)  # the optional anthropometry [m]


@dataclass(frozen=True)
class TrialEntry:
    id: str
    path: Path
    subject: Subject
    condition: str
    truth: Path | None = None
    plates: dict = field(default_factory=dict)
    frames: tuple[int, int] | None = None
    landmarks: dict = field(default_factory=dict)
    export_of: str | None = None


@dataclass(frozen=True)
class Manifest:
    path: Path
    subjects: dict[str, Subject]
    trials: list[TrialEntry]
    unlisted: list[Path]  # files in the folder that no entry names

    def trial(self, trial_id: str) -> TrialEntry:
        for t in self.trials:
            if t.id == trial_id:
                return t
        raise ManifestError(self.path, f"no trial {trial_id!r} in the manifest")


def _number(path, where: str, key: str, value, positive: bool = True) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ManifestError(path, f"{where}: {key} must be a number, got {value!r}")
    if positive and not value > 0:
        raise ManifestError(path, f"{where}: {key} must be positive, got {value!r}")
    return float(value)


def load_manifest(path: str | Path, *, check_files: bool = True) -> Manifest:
    """Read and validate a manifest; every problem is a :class:`ManifestError` naming the manifest."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ManifestError(path, "manifest not found") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise ManifestError(path, f"not valid TOML ({e})") from None
    unknown = set(data) - {"subjects", "trials"}
    if unknown:
        raise ManifestError(path, f"unknown top-level keys {sorted(unknown)} (expected subjects, trials)")
    subjects = {}
    for sid, s in sorted(data.get("subjects", {}).items()):
        where = f"subjects.{sid}"
        if not isinstance(s, dict):
            raise ManifestError(path, f"{where} must be a table")
        bad = set(s) - SUBJECT_KEYS
        if bad:
            raise ManifestError(path, f"{where}: unknown keys {sorted(bad)}")
        for req in ("height_m", "mass_kg"):
            if req not in s:
                raise ManifestError(path, f"{where}: {req} is required")
        extra = {k: _number(path, where, k, v) for k, v in sorted(s.items()) if k not in ("height_m", "mass_kg")}
        height, mass = _number(path, where, "height_m", s["height_m"]), _number(path, where, "mass_kg", s["mass_kg"])
        if not 0.5 <= height <= 2.5:
            raise ManifestError(path, f"{where}: height_m = {height:g} is not a stature in metres"
                                      f"{' (centimetres?)' if height > 50 else ''}")
        if not 10 <= mass <= 300:
            raise ManifestError(path, f"{where}: mass_kg = {mass:g} is not a body mass in kilograms")
        for k, v in extra.items():
            if v > 3.0:
                raise ManifestError(path, f"{where}: {k} = {v:g} is not a length in metres")
        subjects[sid] = Subject(sid, height, mass, extra)
    trials, seen = [], set()
    root = path.parent
    for n, t in enumerate(data.get("trials", []), start=1):
        where = f"trial {n}"
        if not isinstance(t, dict):
            raise ManifestError(path, f"{where} must be a table")
        bad = set(t) - TRIAL_KEYS
        if bad:
            raise ManifestError(path, f"{where}: unknown keys {sorted(bad)}")
        for req in ("file", "subject", "condition"):
            if req not in t:
                raise ManifestError(path, f"{where}: {req} is required")
        file = root / str(t["file"])
        tid = str(t.get("id", Path(t["file"]).stem))
        where = f"trial {tid!r}"
        if tid in seen:
            raise ManifestError(path, f"{where}: duplicate id")
        seen.add(tid)
        if t["subject"] not in subjects:
            raise ManifestError(path, f"{where}: subject {t['subject']!r} is not defined under [subjects]")
        if file.suffix.lower() not in READABLE:
            raise ManifestError(path, f"{where}: {file.name} is not a .c3d or .csv file")
        if check_files and not file.is_file():
            raise ManifestError(file, f"named in {path.name} ({where}) but missing")
        truth = root / t["truth"] if "truth" in t else None
        if truth is not None and check_files and not truth.is_file():
            raise ManifestError(truth, f"named in {path.name} ({where}) but missing")
        frames = None
        if "frames" in t:
            fr = t["frames"]
            if not (isinstance(fr, list) and len(fr) == 2 and all(isinstance(x, int) for x in fr) and fr[0] < fr[1]):
                raise ManifestError(path, f"{where}: frames must be [first, last] frame numbers, got {fr!r}")
            frames = (int(fr[0]), int(fr[1]))
        from pipeline.io.landmarks import CANONICAL

        bad_marks = sorted(set(t.get("landmarks", {})) - set(CANONICAL))
        if bad_marks:
            raise ManifestError(path, f"{where}: unknown landmark names {bad_marks} in landmarks (known: "
                                      f"{', '.join(CANONICAL)})")
        plates = {str(k): str(v) for k, v in sorted(t.get("plates", {}).items())}
        if any(v not in ("left", "right", "none") for v in plates.values()):
            raise ManifestError(path, f"{where}: plate hints must be 'left', 'right' or 'none'")
        trials.append(TrialEntry(id=tid, path=file, subject=subjects[t["subject"]], condition=str(t["condition"]),
                                 truth=truth, plates=plates, frames=frames,
                                 landmarks={str(k): str(v) for k, v in sorted(t.get("landmarks", {}).items())},
                                 export_of=t.get("export_of")))
    if not trials:
        raise ManifestError(path, "no [[trials]] entries")
    ids = {t.id for t in trials}
    for t in trials:
        if t.export_of is not None and t.export_of not in ids:
            raise ManifestError(path, f"trial {t.id!r}: export_of names unknown trial {t.export_of!r}")
    named = {t.path.resolve() for t in trials} | {t.truth.resolve() for t in trials if t.truth} | {path.resolve()}
    unlisted = sorted(p for p in root.iterdir() if p.is_file() and not p.name.startswith(".")
                      and p.resolve() not in named)
    return Manifest(path=path, subjects=subjects, trials=trials, unlisted=unlisted)
