"""Progress of long work (issue 20): which item of how many, the elapsed and the remaining time.

On a terminal (the log's stream, standard error, is a TTY) a tqdm bar; elsewhere (a log file, CI, a captured
run) plain log lines, at most one per :data:`LINE_EVERY_S` and one at the end, with no control characters; and
nothing at all when the logger does not show INFO (a stage's ``-q``). The library reports through this, never
by printing; a stage's logging set-up (``stages._cli.run``) decides where it goes.

Work done in forked processes counts too: the count lives in shared memory, so a worker's :meth:`Progress.update`
adds to it, and only the process that opened the progress shows it (when it updates, or when it polls while it
waits for its workers: :func:`poll`).
"""
from __future__ import annotations

import logging
import multiprocessing
import os
import sys
import time

LINE_EVERY_S = 10.0   # plain lines: at most one per this many seconds [s]


def _clock(s: float) -> str:
    s = int(round(max(s, 0.0)))
    return f"{s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60}:{s % 60:02d}"


class Progress:
    """``with Progress(total, "push", log) as p: ... p.update()`` — ``total`` items (an upper bound where
    the work may stop early: :meth:`close` then shows where it ended), ``unit`` their name."""

    def __init__(self, total: int, desc: str, logger: logging.Logger, unit: str = "run", stream=None):
        self.total, self.desc, self.unit, self.log = max(int(total), 1), desc, unit, logger
        self.n, self.t0, self._last = 0, time.perf_counter(), -LINE_EVERY_S
        self.enabled = logger.isEnabledFor(logging.INFO) and int(total) > 0   # no work, nothing to show
        self._owner = os.getpid()
        self._count = multiprocessing.get_context("fork").Value("q", 0)
        _OPEN.append(self)
        stream = sys.stderr if stream is None else stream
        self._bar = None
        if self.enabled and getattr(stream, "isatty", lambda: False)():
            from tqdm import tqdm
            self._bar = tqdm(total=self.total, desc=desc, unit=unit, file=stream, leave=True,
                             bar_format="{desc}: {n_fmt}/{total_fmt} {unit}s |{bar}| {elapsed} elapsed, "
                                        "{remaining} left")

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def line(self) -> str:
        """``push: 5/17 runs, 0:42 elapsed, ~1:10 left`` (the remaining time at the mean rate so far)."""
        el = time.perf_counter() - self.t0
        left = f", ~{_clock(el / self.n * (self.total - self.n))} left" if 0 < self.n < self.total else ""
        return f"{self.desc}: {self.n}/{self.total} {self.unit}s, {_clock(el)} elapsed{left}"

    def update(self, n: int = 1) -> None:
        """``n`` more items done (in this process or a forked worker)."""
        with self._count.get_lock():
            self._count.value += n
        self.poll()

    def poll(self) -> None:
        """Show the count so far (in the process that opened the progress; elsewhere nothing)."""
        if os.getpid() != self._owner:
            return
        step = min(int(self._count.value), self.total) - self.n
        self.n += step
        if not self.enabled or step <= 0:
            return
        if self._bar is not None:
            self._bar.update(step)
            return
        now = time.perf_counter()
        if now - self._last >= LINE_EVERY_S and self.n < self.total:
            self._last = now
            self.log.info("%s", self.line())

    def close(self) -> None:
        if os.getpid() != self._owner:
            return
        self.poll()
        if self._bar is not None:
            self._bar.close()
            self._bar = None
        elif self.enabled:
            self.log.info("%s", self.line())
        self.enabled = False
        if self in _OPEN:
            _OPEN.remove(self)


_OPEN: list[Progress] = []


def poll() -> None:
    """Show every open progress of this process (a parent waiting for forked workers calls this)."""
    for p in list(_OPEN):
        p.poll()
