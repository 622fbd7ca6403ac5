"""One entry point for any lab file: :func:`read_trial` picks the reader from the file's extension."""
from __future__ import annotations

from pathlib import Path

from pipeline.errors import InputError
from pipeline.io.c3d import read_c3d
from pipeline.io.vicon_csv import read_vicon_csv
from pipeline.trial import Trial

READERS = {".c3d": read_c3d, ".csv": read_vicon_csv}


def read_trial(path: str | Path, *, cop_threshold_n: float = 20.0, height_m: float | None = None) -> Trial:
    """Read a C3D or Vicon Nexus CSV file into a lab-frame :class:`Trial` (SI units), its length unit checked
    against the subject's stature ``height_m`` [m] when given (:mod:`pipeline.io.plausibility`)."""
    path = Path(path)
    reader = READERS.get(path.suffix.lower())
    if reader is None:
        raise InputError(path, f"unknown file type {path.suffix!r} (readable: {', '.join(sorted(READERS))})")
    return reader(path, cop_threshold_n=cop_threshold_n, height_m=height_m)
