"""pipeline.progress: a bar on a terminal, plain lines elsewhere, nothing under -q; forked workers count."""
from __future__ import annotations

import io
import logging
import multiprocessing

from pipeline import progress as P


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def _logger(stream, level=logging.INFO) -> logging.Logger:
    log = logging.getLogger(f"test_progress.{id(stream)}")
    log.handlers[:] = [logging.StreamHandler(stream)]
    log.setLevel(level)
    log.propagate = False
    return log


def test_plain_lines_when_not_a_terminal(monkeypatch):
    out = io.StringIO()
    monkeypatch.setattr(P, "LINE_EVERY_S", 0.0)
    with P.Progress(4, "push", _logger(out), unit="simulation", stream=out) as p:
        for _ in range(3):
            p.update()
    text = out.getvalue()
    lines = text.strip().splitlines()
    assert lines[0].startswith("push: 1/4 simulations, 0:00 elapsed, ~0:00 left")
    assert lines[-1].startswith("push: 3/4 simulations")       # where it ended: 3 of at most 4
    assert "\r" not in text and "\x1b" not in text              # no progress-bar control characters


def test_a_bar_on_a_terminal_and_nothing_when_quiet():
    tty = _Tty()
    with P.Progress(3, "sweep", _logger(tty), stream=tty) as p:
        for _ in range(3):
            p.update()
    assert "\r" in tty.getvalue() and "sweep: 3/3 runs" in tty.getvalue()
    quiet = _Tty()
    with P.Progress(3, "sweep", _logger(quiet, logging.WARNING), stream=quiet) as p:
        p.update(3)
    assert quiet.getvalue() == ""


def test_forked_workers_count():
    out = io.StringIO()
    with P.Progress(6, "runs", _logger(out), stream=out) as p:
        ctx = multiprocessing.get_context("fork")
        procs = [ctx.Process(target=p.update, args=(2,)) for _ in range(3)]
        for w in procs:
            w.start()
        for w in procs:
            w.join()
        P.poll()
        assert p.n == 6
    assert out.getvalue().strip().splitlines()[-1].startswith("runs: 6/6 runs")


def test_no_work_shows_nothing():
    out = io.StringIO()
    with P.Progress(0, "survey", _logger(out), stream=out):
        pass
    assert out.getvalue() == ""
