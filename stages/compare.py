"""Stage `compare`: per-condition gait statistics, normal vs robot-like (Tables 5-3, 5-4) → processed/comparison.csv.

    python -m stages.compare [--a normal --b robot-like]

Trials marked ``export_of`` in the manifest (a second export of a pass) are left out so no stride counts twice.
"""
from __future__ import annotations

import csv
import io
import logging
import math
import sys
from pathlib import Path

from pipeline.errors import InputError
from pipeline.gait.compare import compare
from pipeline.io import layout
from pipeline.io.artifacts import read_json, write_json, write_text
from stages._cli import output_file, parser, run

log = logging.getLogger("stages.compare")


def collect(folder: Path) -> tuple[dict, list[dict]]:
    """Per condition, per parameter: the per-stride (and per-contact) values of every trial in ``folder``."""
    values: dict = {}
    docs = []
    for f in layout.strides_artifacts(folder):
        d = read_json(f, "strides/1")
        docs.append(d)
        if d.get("export_of"):
            continue
        cond = values.setdefault(d["condition"], {})
        for s in d["strides"]:
            for k, v in s["parameters"].items():
                cond.setdefault(k, []).append(v)
        for c in d["contacts"]:
            for k, v in (c["regions"] or {}).items():
                cond.setdefault(k, []).append(v)
    return values, docs


def _fmt(v):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return ""
    return f"{v:.6g}" if isinstance(v, float) else str(v)


def main(args) -> int:
    out = output_file(args.output, ".csv", layout.strides_artifacts(Path(args.strides)))
    values, docs = collect(Path(args.strides))
    if not docs:
        raise InputError(args.strides, "no strides artifacts (run the strides stage first)")
    for c in (args.a, args.b):
        if c not in values:
            raise InputError(args.strides, f"no trial of condition {c!r} (conditions: {', '.join(sorted(values))})")
    rows = compare(values, args.a, args.b)
    buf = io.StringIO()
    header = list(rows[0])
    unit_cols = {k: k for k in header}
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([unit_cols[k] for k in header])
    for r in rows:
        w.writerow([_fmt(r[k]) for k in header])
    write_text(out, buf.getvalue())
    write_json(layout.companion(out, ".json"), {"schema": "comparison/1", "a": args.a, "b": args.b, "rows": rows,
                                          "trials": [d["trial"] for d in docs]})
    log.info("%s: %d parameters, %s vs %s", out, len(rows), args.a, args.b)
    return 0


def cli(argv=None) -> int:
    p = parser("compare", __doc__)
    p.add_argument("--a", default="normal", help="first condition (default: normal)")
    p.add_argument("--b", default="robot-like", help="second condition (default: robot-like)")
    p.add_argument("--strides", default=str(layout.STRIDES), help="folder of strides artifacts")
    p.add_argument("-o", "--output", default=str(layout.COMPARISON), help="output table (.csv; a .json beside it)")
    return run(main, p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(cli())
