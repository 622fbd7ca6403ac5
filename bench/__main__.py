"""Run every benchmark and print one table.

Each row times one operation on a real or default file (best of several repeats) and, where there is one,
a baseline measured in the same run, so that the ratio means something on any machine.
"""
from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

from bench import CheckFailed  # noqa: E402
from bench.timing import best_of  # noqa: E402


def bench_ingest(rows: list) -> None:
    import ezc3d

    from pipeline.gait.preprocess import preprocess
    from pipeline.io.c3d import read_c3d
    from pipeline.io.vicon_csv import read_vicon_csv

    from pipeline.io import layout

    files = layout.raw_trial(ROOT / layout.RAW, "S01_robot_03")
    c3d, csv = files["c3d"], files["csv"]
    n = read_c3d(c3d).n_frames
    t_ez = best_of(lambda: ezc3d.c3d(str(c3d), extract_forceplat_data=True))
    t_ez_plain = best_of(lambda: ezc3d.c3d(str(c3d)))
    t_read = best_of(lambda: read_c3d(c3d))
    t_ingest = best_of(lambda: preprocess(read_c3d(c3d)))
    t_csv = best_of(lambda: read_vicon_csv(csv))
    t_csv_ingest = best_of(lambda: preprocess(read_vicon_csv(csv)))
    rows.append(("ingest", "ezc3d.c3d with plates (baseline)", c3d.name, n / t_ez, "frames/s", 1.0))
    rows.append(("ingest", "ezc3d.c3d without plates", c3d.name, n / t_ez_plain, "frames/s", t_ez / t_ez_plain))
    rows.append(("ingest", "read_c3d", c3d.name, n / t_read, "frames/s", t_ez / t_read))
    rows.append(("ingest", "read_c3d + preprocess", c3d.name, n / t_ingest, "frames/s", t_ez / t_ingest))
    rows.append(("ingest", "read_vicon_csv", csv.name, n / t_csv, "frames/s", t_ez / t_csv))
    rows.append(("ingest", "read_vicon_csv + preprocess", csv.name, n / t_csv_ingest, "frames/s", t_ez / t_csv_ingest))
    shared = ROOT.parent / "shared" / "data" / "gaitkit" / "fukuchi_WBDS19walkT01.c3d"
    if shared.exists():
        n = read_c3d(shared).n_frames
        t_ez = best_of(lambda: ezc3d.c3d(str(shared), extract_forceplat_data=True), 3)
        t_ingest = best_of(lambda: preprocess(read_c3d(shared)), 3)
        rows.append(("ingest", "ezc3d.c3d with plates (baseline)", shared.name, n / t_ez, "frames/s", 1.0))
        rows.append(("ingest", "read_c3d + preprocess", shared.name, n / t_ingest, "frames/s", t_ez / t_ingest))


def _discover() -> dict:
    """``bench_ingest`` here, plus every ``bench/bench_<name>.py`` that defines ``bench_<name>(rows)``."""
    import importlib

    found = {"ingest": bench_ingest}
    for f in sorted(Path(__file__).parent.glob("bench_*.py")):
        name = f.stem[len("bench_"):]
        found[name] = getattr(importlib.import_module(f"bench.{f.stem}"), f.stem)
    return found


BENCHES = _discover()


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m bench", description=__doc__)
    p.add_argument("names", nargs="*", choices=[[], *BENCHES], help="benchmarks to run (default: all)")
    p.add_argument("-q", "--quiet", action="store_true")
    p.add_argument("--sizes", type=lambda s: [int(v) for v in s.split(",") if v],
                   help="archive sizes in trials for the archive benchmark (default 50,100,200,400)")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.WARNING)
    if not args.quiet:
        logging.getLogger("bench").setLevel(logging.INFO)
    rows: list = []
    failed = []
    for name in args.names or sorted(BENCHES):
        print(f"running {name} …", file=sys.stderr) if not args.quiet else None
        try:
            BENCHES[name](rows, **({"sizes": args.sizes} if name == "archive" and args.sizes else {}))
        except CheckFailed as e:
            failed.append(f"error: bench {name}: {e}")
    head = ("bench", "what", "input", "rate", "unit", "× baseline")
    table = [head] + [(b, w, i, f"{r:,.0f}" if r >= 10 else f"{r:.3g}", u, f"{x:.2f}" if x >= 1 else f"{x:.3f}") for b, w, i, r, u, x in rows]
    widths = [max(len(str(r[k])) for r in table) for k in range(len(head))]
    for k, r in enumerate(table):
        print("  ".join(str(c).ljust(w) if j < 3 or j == 4 else str(c).rjust(w) for j, (c, w) in enumerate(zip(r, widths))))
        if k == 0:
            print("  ".join("-" * w for w in widths))
    for line in failed:
        print(line, file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
