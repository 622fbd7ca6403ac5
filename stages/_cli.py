"""What every stage shares: logging on stderr (``-q`` silences it) and the one-line error contract.

A :class:`~pipeline.errors.PipelineError` becomes ``error: <file>: <problem>`` on stderr and exit status 2
(DESIGN §7); anything else is a bug and keeps its traceback.
"""
from __future__ import annotations

import argparse
import contextlib
import logging
import sys
from typing import Callable

from pipeline.errors import PipelineError


def parser(prog: str, description: str) -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=f"python -m stages.{prog}", description=description)
    p.add_argument("-q", "--quiet", action="store_true", help="no progress messages")
    return p


def robot_options(p: argparse.ArgumentParser, robots: bool = True) -> None:
    """``--robot``, ``--robots`` (the configurations' folder; omitted with ``robots=False``) and ``--out`` (the
    robots' artifacts) of the robot stages."""
    p.add_argument("--robot", default="g1", help="robot configuration in robots/ (default g1)")
    if robots:
        p.add_argument("--robots", default="robots", help="folder of robot configurations (default robots)")
    p.add_argument("--out", default="processed/robots", help="folder of the robots' artifacts "
                                                             "(default processed/robots)")


def run(main: Callable[[argparse.Namespace], int | None], args: argparse.Namespace) -> int:
    logging.basicConfig(level=logging.WARNING if args.quiet else logging.INFO,
                        format="%(message)s", stream=sys.stderr)
    try:
        return int(main(args) or 0)
    except PipelineError as e:
        print(f"error: {e.line()}", file=sys.stderr)
        return 2
    except OSError as e:  # an output folder that cannot be written, a disk that is full: the user's to fix
        where = e.filename or "output"
        print(f"error: {where}: {e.strerror or e}", file=sys.stderr)
        return 2


@contextlib.contextmanager
def about(path):
    """Report a user error met while processing the artifact ``path`` as an error of ``path`` (the file the user
    gave), keeping the original file in the message: ``error: T.npz: <problem> (trial read from lab.c3d)``."""
    try:
        yield
    except PipelineError as e:
        if e.path is not None and str(e.path) != str(path):
            raise type(e)(path, f"{e.problem} (trial read from {e.path})") from None
        raise
