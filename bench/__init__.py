"""Benchmarks (`make bench`): speed figures printed as a table, ratios against a baseline in the same run."""


class CheckFailed(RuntimeError):
    """A benchmark's own check failed (e.g. two builds that must write the same bytes did not): its rows are in
    the table, and ``python -m bench`` exits 1 after printing it."""
