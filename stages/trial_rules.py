"""Stage `trial_rules`: the manifest's per-trial Make targets → processed/.trials.mk (included by the Makefile).

    python -m stages.trial_rules [--manifest raw/trials.toml] [-o processed/.trials.mk]

One ingest target per trial of the manifest (``TRIAL_IDS`` and ``processed/trials/<id>.npz: <its file>``); the
Makefile's pattern rules make each trial's events, strides and joint centres from it, so that ``make -j N``
runs trials in parallel and a new trial rebuilds only its own targets and the aggregates (compare, demo,
report). Make remakes the file whenever the manifest changes (pipeline/io/make_rules.py).
"""
from __future__ import annotations

import logging
import sys
from pathlib import Path

from pipeline.io import layout
from pipeline.io.artifacts import write_text
from pipeline.io.make_rules import trial_rules, write_entries
from pipeline.io.manifest import load_manifest
from stages._cli import output_file, parser, run

log = logging.getLogger("stages.trial_rules")


def main(args) -> int:
    manifest = load_manifest(args.manifest)
    out = output_file(args.output, ".mk", [manifest.path, *(t.path for t in manifest.trials)], companions=())
    changed = write_entries(manifest, Path(args.entries))
    write_text(out, trial_rules(manifest) + "\n")
    log.info("%d trial targets → %s (%d manifest entries new or changed)", len(manifest.trials), out, len(changed))
    return 0


def cli(argv=None) -> int:
    p = parser("trial_rules", __doc__)
    p.add_argument("--manifest", default=str(layout.MANIFEST), help=f"trials manifest (default {layout.MANIFEST})")
    p.add_argument("--entries", default=str(layout.TRIAL_ENTRIES),
                   help=f"folder of the per-trial manifest entries (default {layout.TRIAL_ENTRIES})")
    p.add_argument("-o", "--output", default=str(layout.TRIAL_RULES), help=f"output (default {layout.TRIAL_RULES})")
    return run(main, p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(cli())
