"""Exception classes for user-facing errors.

A stage catches :class:`PipelineError` and prints exactly one line, ``error: <file>: <problem>``, then
exits with status 2 (DESIGN §7). Anything else is a bug and keeps its traceback.
"""
from __future__ import annotations

from pathlib import Path


class PipelineError(Exception):
    """A problem with the user's input, reported as one line naming the file.

    Parameters
    ----------
    path
        The file (or setting) at fault; ``None`` when no file is involved.
    problem
        What is wrong, in words a researcher understands (no traceback jargon).
    """

    def __init__(self, path: str | Path | None, problem: str):
        self.path = None if path is None else str(path)
        self.problem = " ".join(str(problem).split())  # one line, always
        super().__init__(self.line())

    def line(self) -> str:
        """The one-line message: ``<file>: <problem>``."""
        return f"{self.path}: {self.problem}" if self.path else self.problem


class InputError(PipelineError):
    """An input file is unreadable, truncated, empty, or has content we cannot interpret."""


class DataError(InputError, ValueError):
    """An input's content cannot give what is asked of it: no complete stride to cut, a segment never seen, a
    cut-off at or above the file's Nyquist frequency. The library raises it without a path (it holds arrays,
    not files); the stage names the file (``stages._cli.about``). Also a ``ValueError``, for callers that test
    arguments."""


class UnitError(InputError):
    """A unit string is unknown, or the data contradict the declared unit."""


class ManifestError(PipelineError):
    """The trials manifest is malformed or names a file that is missing."""


class MissingLandmarkError(PipelineError):
    """A stage needs an anatomical landmark that the trial's marker set does not provide."""
