"""Stage `survey`: every capture of a folder retargeted onto each robot — the trial × robot table of issue 16.

    python -m stages.survey ../shared/data [more files or folders] --robot g1 talos romeo icub \
        --height 1.75 --mass 70 -o processed/survey [--jobs 2]

Each ``.c3d`` / Nexus ``.csv`` / OpenSim ``.trc`` file found (folders are searched recursively) goes through
``python -m stages.retarget FILE --robot R -o OUT/R/<stem>/`` (the whole chain, each stage its own process;
no second copy of the pipeline), ``--jobs`` at a time. ``OUT/survey.json`` (schema survey/1) and
``OUT/survey.csv`` then hold one row per file and robot. A capture named ``…static…`` is a static
calibration trial, not a walk: it is given as ``--static`` to the captures of its folder and format whose
names share the longest start with it (``subject01_static.trc`` to ``subject01_walk1.trc``).

- a file that does not give a demonstration (no walk, no complete stride, markers missing) is a row with its
  one-line reason (``usable: false``), for every robot;
- a usable one has the fit's kept fractions of the scaled stride, clearance and cadence, the step width, the
  least multibody ZMP margin of each gait's replay, PyBullet's fall and distance ratio, the walking speed,
  the scaled demonstration's speed, and the speed criterion: at least ``--min-speed`` of that robot, or 80 %
  of the scaled demonstration's speed when that is lower (a slow, shuffling walk stays slow).

Each run's row is also its folder's ``row.json``; ``--reuse`` keeps the runs already there (newer than their
capture) and runs the rest, so a long survey can be stopped and resumed; ``--collect`` runs nothing and
tables the runs already there. The report shows the table (``make survey`` then ``make report``). Exit status 0 when every usable row passed
every check and the speed criterion, else 1 (after writing the table); 2 for bad arguments.
"""
from __future__ import annotations

import concurrent.futures
import csv
import io
import logging
import subprocess
import sys
from pathlib import Path

from pipeline.errors import InputError
from pipeline.io.layout import SURVEY, RunFolder, is_static_trial, static_trial_beside, survey_files
from pipeline.io.artifacts import read_json
from pipeline.progress import Progress
from stages._cli import landmark_argv, landmark_options, parser, rule_option, run

log = logging.getLogger("stages.survey")
ROW_SCHEMA = RunFolder(Path()).survey_row.schema
SUFFIXES = (".c3d", ".csv", ".trc")
MIN_SPEED_MPS = {"g1": 0.25, "talos": 0.25, "romeo": 0.10, "icub": 0.10}  # issue 16's figures
SPEED_SHARE = 0.8   # of the scaled demonstration's speed, where that is below the robot's minimum
COLUMNS = ("file", "robot", "usable", "passed", "speed_ok", "stride_fraction", "clearance_fraction",
           "cadence_fraction", "step_width_m", "zmp_margin_nominal_mm", "zmp_margin_modulated_mm", "fell",
           "distance_ratio", "walking_speed_mps", "scaled_speed_mps", "problem")


def captures(paths: list[str]) -> list[Path]:
    """The capture files named or found (recursively, sorted) under ``paths``."""
    out = []
    for p in map(Path, paths):
        if p.is_dir():
            out += sorted(f for f in p.rglob("*") if f.is_file() and f.suffix.lower() in SUFFIXES)
        elif p.is_file():
            out.append(p)
        else:
            raise InputError(p, "no such file or folder")
    return out


def run_names(files: list[Path]) -> dict[Path, str]:
    """A folder name per capture: its stem, or where two stems collide (two labs' ``walk01.c3d``) its path
    below the files' common folder, joined by ``_``."""
    import os

    stems = [f.stem for f in files]
    base = Path(os.path.commonpath([str(f.resolve().parent) for f in files])) if files else Path()
    return {f: f.stem if stems.count(f.stem) == 1 else
            "_".join(f.resolve().relative_to(base).with_suffix("").parts) for f in files}


def _last_error(text: str) -> str:
    lines = [ln for ln in text.splitlines() if ln.startswith("error: ")]
    return lines[-1][len("error: "):] if lines else (text.strip().splitlines() or ["failed"])[-1]


def _summary_row(src: Path, robot: str, folder: Path, exit_code: int) -> dict:
    s = read_json(RunFolder(folder).summary.path)
    return {"schema": ROW_SCHEMA, "file": str(src), "robot": robot, "exit": exit_code, "usable": True, "passed": bool(s["passed"]),
            "figures": s.get("figures") or {}, "checks": s.get("checks", []), "fit_lines": s.get("fit_lines", []),
            "problem": None}


def reused_row(src: Path, robot: str, out: Path, name: str) -> dict | None:
    """The row of an earlier run of ``src`` on ``robot`` in ``out`` (``--reuse``), if it is newer than the
    capture: its ``row.json``, or its ``summary.json``; None where there is none."""
    run = RunFolder(out / robot / name)
    for art in (run.survey_row, run.summary):
        f = art.path
        if f.exists() and f.stat().st_mtime >= src.stat().st_mtime:
            return art.read_json() if art == run.survey_row else _summary_row(src, robot, run.path, 0)
    return None


def retarget_one(src: Path, robot: str, out: Path, name: str, common: list[str]) -> dict:
    """One ``stages.retarget`` run into ``out/robot/name``; returns its row (module docstring), also written to
    that folder's ``row.json``."""
    run = RunFolder(out / robot / name)
    folder = run.path
    cmd = [sys.executable, "-m", "stages.retarget", str(src), "--robot", robot, "-o", str(folder), "-q", *common]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if proc.returncode == 2 or not run.summary.exists():
        # a failure before the walk's checks: no demonstration from this file, or a robot stage that stopped
        row = {"schema": ROW_SCHEMA, "file": str(src), "robot": robot, "exit": proc.returncode,
               "usable": run.demo.exists(),
               "passed": False, "problem": _last_error(proc.stderr)}
    else:
        row = _summary_row(src, robot, folder, proc.returncode)
    run.survey_row.write_json(row)
    return row


def judge_speed(row: dict, minimum: float) -> None:
    """Set ``row["speed_ok"]`` and ``row["speed_needed_mps"]`` (module docstring)."""
    f = row.get("figures") or {}
    v, scaled = f.get("walking_speed_mps"), f.get("scaled_speed_mps")
    if v is None:
        row.update(speed_ok=False, speed_needed_mps=None)
        return
    needed = minimum if scaled is None or scaled >= minimum else SPEED_SHARE * scaled
    row.update(speed_ok=bool(v >= needed), speed_needed_mps=needed)


def _csv(rows: list[dict]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    for r in rows:
        f = r.get("figures") or {}
        fr = f.get("fractions") or {}
        z = f.get("zmp_margin_min_m") or {}
        mm = lambda v: "" if v is None else f"{1e3 * v:.1f}"
        num = lambda v, fmt="{:.3f}": "" if v is None else fmt.format(v)
        w.writerow([r["file"], r["robot"], r["usable"], r["passed"], r.get("speed_ok", ""),
                    num(fr.get("stride")), num(fr.get("clearance")), num(fr.get("cadence")),
                    num(f.get("step_width_m")), mm(z.get("nominal")), mm(z.get("modulated")),
                    "" if f.get("fell") is None else f["fell"], num(f.get("distance_ratio")),
                    num(f.get("walking_speed_mps")), num(f.get("scaled_speed_mps")), r.get("problem") or ""])
    return buf.getvalue()


def main(args) -> int:
    files = captures(args.inputs)
    if not files:
        raise InputError(Path(args.inputs[0]), "no .c3d or .csv capture found")
    out = Path(args.output)
    for f in files:
        if out.resolve() == f.resolve() or f.resolve() in out.resolve().parents:
            raise InputError(out, f"the output folder must not be the input {f} or lie inside it")
    minimum = dict(MIN_SPEED_MPS)
    for item in args.min_speed or []:
        name, _, value = item.partition("=")
        try:
            minimum[name] = float(value)
        except ValueError:
            raise InputError(Path(item), "--min-speed takes ROBOT=SPEED (m/s), e.g. g1=0.25") from None
    common = [*(["--height", str(args.height)] if args.height is not None else []),
              *(["--mass", str(args.mass)] if args.mass is not None else []),
              "--robots", args.robots, "--rule", args.rule, *(["--no-render"] if args.no_render else []),
              *landmark_argv(args)]
    found = files
    files = [f for f in found if not is_static_trial(f)]
    statics = {f: static_trial_beside(f, found) for f in files}
    for f in found:
        if is_static_trial(f):
            log.info("%s: a static calibration trial, given as --static to the captures beside it", f.name)
    jobs = [(f, r) for f in files for r in args.robot]
    names = run_names(files)
    rows: dict[tuple, dict] = {}
    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        todo = []
        for f, r in jobs:
            old = reused_row(f, r, out, names[f]) if args.reuse or args.collect else None
            if old is not None:
                judge_speed(old, minimum.get(r, min(MIN_SPEED_MPS.values())))
                rows[f, r] = old
            elif not args.collect:
                todo.append((f, r))
        if len(todo) < len(jobs):
            log.info("%d of %d runs reused from %s", len(jobs) - len(todo), len(jobs), out)
        futures = {pool.submit(retarget_one, f, r, out, names[f],
                               common + (["--static", str(statics[f])] if statics[f] else [])): (f, r)
                   for f, r in todo}
        with Progress(len(todo), "survey", log) as progress:
            for i, fut in enumerate(concurrent.futures.as_completed(futures), 1):
                f, r = futures[fut]
                row = fut.result()
                judge_speed(row, minimum.get(r, min(MIN_SPEED_MPS.values())))
                rows[f, r] = row
                log.info("[%d/%d] %s on %s: %s", i, len(todo), f.name, r,
                         "PASS" if row["passed"] and row["speed_ok"] else
                         ("FAIL" if row["usable"] else "not a usable demonstration") +
                         (f" ({row['problem']})" if row.get("problem") else ""))
                progress.update()
    ordered = [rows[k] for k in jobs if k in rows]   # input order, not finishing order: the same bytes every run
    usable = [r for r in ordered if r["usable"]]
    doc = {"schema": survey_files(Path())[0].schema, "robots": list(args.robot), "min_speed_mps": {r: minimum.get(r) for r in args.robot},
           "speed_share": SPEED_SHARE, "height_m": args.height, "mass_kg": args.mass, "rule": args.rule,
           "rows": ordered,
           "passed": sum(1 for r in usable if r["passed"] and r["speed_ok"]), "usable": len(usable)}
    table, table_csv = survey_files(out)
    table.write_json(doc)
    table_csv.write_text(_csv(ordered))
    log.info("%d of %d usable trial × robot runs pass every check and the speed criterion → %s",
             doc["passed"], len(usable), table.path)
    return 0 if doc["passed"] == len(usable) else 1


def cli(argv=None) -> int:
    p = parser("survey", __doc__)
    p.add_argument("inputs", nargs="+", help="capture files or folders (searched recursively)")
    p.add_argument("-o", "--output", default=str(SURVEY), help=f"output folder (default {SURVEY})")
    p.add_argument("--robot", nargs="+", default=["g1"], help="robot configurations (default g1)")
    p.add_argument("--robots", default="robots", help="folder of robot configurations (default robots)")
    p.add_argument("--height", type=float, help="subject height [m] for every file (default: each file's own, as "
                                                "retarget finds it)")
    p.add_argument("--mass", type=float, help="subject mass [kg] for every file (default: each file's own, as "
                                              "retarget finds it)")
    rule_option(p)
    landmark_options(p, "for every file: ")
    p.add_argument("--jobs", type=int, default=1, help="retargets at a time (default 1)")
    p.add_argument("--reuse", action="store_true",
                   help="keep the runs already in the output folder that are newer than their capture (their "
                        "row.json or summary.json) and run only the others")
    p.add_argument("--collect", action="store_true",
                   help="run nothing: the table of the runs already in the output folder (as --reuse finds them)")
    p.add_argument("--no-render", action="store_true",
                   help="each run without the mesh renders and 3D viewers of replay and dynamics "
                        "(retarget --no-render; G1's replay: 60 s with them, 20 s without)")
    p.add_argument("--min-speed", nargs="*", metavar="ROBOT=M/S",
                   help="the least walking speed per robot (default g1=0.25 talos=0.25 romeo=0.10 icub=0.10)")
    return run(main, p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(cli())
