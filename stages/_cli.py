"""What every stage shares: logging on stderr (``-q`` silences it) and the one-line error contract.

A :class:`~pipeline.errors.PipelineError` becomes ``error: <file>: <problem>`` on stderr and exit status 2
(DESIGN §7); anything else is a bug and keeps its traceback.
"""
from __future__ import annotations

import argparse
import contextlib
import logging
import sys
from pathlib import Path
from typing import Callable, Iterable

from pipeline.errors import InputError, PipelineError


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
    from pipeline.io.layout import ROBOTS

    p.add_argument("--out", default=str(ROBOTS), help=f"folder of the robots' artifacts (default {ROBOTS})")


def rule_option(p: argparse.ArgumentParser) -> None:
    """``--rule``: the scaling rule, one of the library's registry (thesis ch. 6.1)."""
    from pipeline.transfer.scaling import SCALING_RULES

    p.add_argument("--rule", default="height", choices=list(SCALING_RULES), help="scaling rule (default height)")


def landmark_options(p: argparse.ArgumentParser, scope: str = "") -> None:
    """``--landmarks NAME=LABEL …`` and ``--landmarks-file``: the file's labels for landmarks the built-in names
    miss (:func:`pipeline.io.landmarks.parse_landmark_options`); ``scope`` begins each help text."""
    p.add_argument("--landmarks", nargs="+", action="extend", metavar="NAME=LABEL",
                   help=f"{scope}the file's label for a landmark the built-in names miss, e.g. LKNE=\"r knee 1\" "
                        "(names: LASI RASI LPSI RPSI SACR, and per side L/R + THI KNE TIB ANK HEE TOE)")
    p.add_argument("--landmarks-file", help=f"{scope}a TOML file of such names (LKNE = \"r knee 1\" lines)")


def landmark_argv(args: argparse.Namespace) -> list[str]:
    """The ``--landmarks`` options of ``args`` checked (a bad name stops here, before any stage runs) and
    written back as arguments for the next command."""
    from pipeline.io.landmarks import parse_landmark_options

    parse_landmark_options(args.landmarks, args.landmarks_file)
    return [*(["--landmarks", *args.landmarks] if args.landmarks else []),
            *(["--landmarks-file", args.landmarks_file] if args.landmarks_file else [])]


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
        if e.path is None:
            raise type(e)(path, e.problem) from None
        if str(e.path) != str(path):
            raise type(e)(path, f"{e.problem} (trial read from {e.path})") from None
        raise


def output_file(arg, suffix: str, inputs: Iterable = (), companions: Iterable[str] = (".json",)) -> Path:
    """The user's ``-o`` as a path, refused (:class:`~pipeline.errors.InputError`, naming the user's path) where
    it would destroy an input or is not the artifact asked for: its suffix is not ``suffix``; it is a folder; it,
    or a companion written beside it (``T.npz`` → ``T.json``), resolves to one of ``inputs``."""
    out = Path(arg)
    if out.suffix.lower() != suffix:
        raise InputError(out, f"-o names the output {suffix} file; this name ends in {out.suffix or 'nothing'!r}")
    if out.is_dir():
        raise InputError(out, f"-o names the output {suffix} file; this is a folder")
    written = {w.resolve() for w in (out, *(out.with_suffix(c) for c in companions if c != suffix))}
    for f in map(Path, inputs):
        if f.exists() and f.resolve() in written:
            raise InputError(out, f"the output would overwrite the input {f}")
    return out
