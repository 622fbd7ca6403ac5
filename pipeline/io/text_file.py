"""Reading a lab's text export (Nexus CSV, OpenSim TRC and .mot) into a string, with the one-line errors of an
unreadable, empty or binary file."""
from __future__ import annotations

import logging
from pathlib import Path

from pipeline.errors import InputError


class Notes:
    """Collect a trial's log lines and mirror them to :mod:`logging` (``logger``, at debug level)."""

    def __init__(self, logger: logging.Logger):
        self.lines: list[str] = []
        self._once: set = set()
        self._logger = logger

    def __call__(self, line: str) -> None:
        self.lines.append(line)
        self._logger.debug(line)

    def once(self, key, line: str) -> None:
        """Record ``line`` only the first time ``key`` is seen."""
        if key not in self._once:
            self._once.add(key)
            self(line)


def read_text(path: Path, kind: str) -> str:
    """The file's text (UTF-8, else Windows-1252, else Latin-1); InputError naming ``kind`` (what the file
    should be, e.g. "a CSV file", "a Vicon Nexus CSV export") where it is missing, a folder, empty or binary."""
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise InputError(path, "file not found") from None
    except IsADirectoryError:
        raise InputError(path, f"is a directory, not {kind}") from None
    except OSError as e:
        raise InputError(path, f"cannot read the file ({e.strerror or e})") from None
    if not data.strip():
        raise InputError(path, "file is empty")
    if b"\x00" in data[:65536]:
        raise InputError(path, f"binary file, not {kind}")
    for enc in ("utf-8-sig", "cp1252"):
        try:
            return data.decode(enc)
        except UnicodeDecodeError:
            continue
    return data.decode("latin-1")
