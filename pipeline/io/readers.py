"""One entry point for any lab file: :func:`read_trial` picks the reader from the file's extension (C3D, Vicon
Nexus CSV, OpenSim TRC)."""
from __future__ import annotations

from pathlib import Path

from pipeline.errors import InputError
from pipeline.io.c3d import read_c3d
from pipeline.io.trc import read_trc
from pipeline.io.vicon_csv import read_vicon_csv
from pipeline.trial import Trial

READERS = {".c3d": read_c3d, ".csv": read_vicon_csv, ".trc": read_trc}


def read_trial(path: str | Path, *, cop_threshold_n: float = 20.0, height_m: float | None = None,
               forces: str | Path | None = None, stature_from_file: bool = False) -> Trial:
    """Read a C3D, Vicon Nexus CSV or OpenSim TRC file into a lab-frame :class:`Trial` (SI units), its length
    unit checked against the subject's stature ``height_m`` [m] when given (:mod:`pipeline.io.plausibility`).
    ``forces``: an OpenSim external-loads ``.mot`` for a TRC file (a TRC finds the one beside it otherwise);
    the other formats carry their own plates. ``stature_from_file``: a C3D that carries the subject's stature
    (:mod:`pipeline.io.anthropometry`) is checked against its own instead of ``height_m``."""
    path = Path(path)
    reader = READERS.get(path.suffix.lower())
    if reader is None:
        raise InputError(path, f"unknown file type {path.suffix!r} (readable: {', '.join(sorted(READERS))})")
    if reader is read_trc:
        return read_trc(path, cop_threshold_n=cop_threshold_n, height_m=height_m, forces=forces)
    if forces is not None:
        raise InputError(Path(forces), f"--forces is for an OpenSim TRC file; {path.name} carries its own plates")
    if reader is read_c3d:
        return read_c3d(path, cop_threshold_n=cop_threshold_n, height_m=height_m, stature_from_file=stature_from_file)
    return reader(path, cop_threshold_n=cop_threshold_n, height_m=height_m)
