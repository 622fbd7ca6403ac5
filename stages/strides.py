"""Stage `strides`: cycles foot strike → foot strike per side, time-normalised curves, per-stride parameters,
CoP foot regions per plate contact.

    python -m stages.strides                      # every processed/trials/*.npz with its processed/events/*.json
    python -m stages.strides T.npz E.json -o S.json

Writes processed/strides/<trial>.json (strides kept with their parameters, strides dropped with the reason,
plate contacts with their CoP regions) and processed/strides/<trial>.npz (the curves).
"""
from __future__ import annotations

import logging
import sys
from pathlib import Path

import numpy as np

from pipeline.errors import InputError
from pipeline.gait.cop import contacts, cop_in_foot_frame, foot_length, grf_curves, region_times
from pipeline.gait.feet import heel_fallback_note
from pipeline.gait.parameters import belt_speed, standing_hip_height, stride_curves, stride_parameters
from pipeline.gait.strides import find_strides, landmark_gaps
from pipeline.io import layout
from pipeline.io.artifacts import load_trial, read_json, write_json, write_npz
from pipeline.kinematics.joint_centres import hip_joint_centres
from stages._cli import about, output_file, parser, run

log = logging.getLogger("stages.strides")
SCHEMA = "strides/1"


def analyse(trial_path: Path, events_path: Path, out: Path) -> tuple[dict, dict]:
    """Strides, parameters and contacts of one trial: the JSON document and the arrays (nothing written)."""
    trial = load_trial(trial_path)
    ev = read_json(events_path, "events/1")
    events = ev.get("events")
    if not isinstance(events, list) or any(not {"side", "kind", "time_s"} <= set(e) for e in events):
        raise InputError(events_path, "not an events file: each event needs side, kind and time_s")
    sides = {e["side"] for e in events}
    if sides != {"left", "right"}:
        raise InputError(events_path, f"events on one side only ({', '.join(sorted(sides)) or 'none'}): a stride "
                                      f"needs both feet's strikes and offs")
    sset = find_strides(events, t_first=float(trial.times[0]), t_last=float(trial.times[-1]), gaps=landmark_gaps(trial))
    if not sset.kept:
        reasons = ", ".join(f"{k} ×{v}" for k, v in sset.reasons().items()) or "fewer than two strikes of a foot"
        raise InputError(trial_path, f"no usable stride ({reasons})")
    treadmill = bool(trial.meta.get("treadmill", False))
    speed = belt_speed(trial, sset.kept) if treadmill else None
    hjc = hip_joint_centres(trial)
    standing = standing_hip_height(trial)
    strides, curves = [], {}
    for s in sset.kept:
        params = stride_parameters(trial, s, hjc=hjc, standing_hip=standing, treadmill_speed=speed)
        strides.append({"side": s.side, "start_s": s.start_s, "end_s": s.end_s, "opposite_off_s": s.opposite_off_s,
                        "opposite_strike_s": s.opposite_strike_s, "off_s": s.off_s, "parameters": params})
        for k, v in stride_curves(trial, s, hjc=hjc, standing_hip=standing).items():
            curves.setdefault(k, []).append(v)
    cts = contacts(trial, sset.kept)
    contact_rows, grf, cop_foot = [], {}, []
    for c in cts:
        contact_rows.append({"side": c.side, "plate": c.plate + 1, "foot_strike_s": c.foot_strike_s,
                             "foot_off_s": c.foot_off_s, "regions": region_times(trial, c)})
        for k, v in grf_curves(trial, c).items():
            grf.setdefault(k, []).append(v)
        cop_foot.append(cop_in_foot_frame(trial, c)[0])
    doc = {
        "schema": SCHEMA, "trial": trial.meta.get("trial_id", trial_path.stem), "condition": trial.condition,
        "subject": trial.subject, "export_of": trial.meta.get("export_of"), "treadmill": treadmill,
        "belt_speed_m_s": speed, "events_method": ev.get("method"), "standing_hip_height_m": standing,
        "foot_length_m": foot_length(trial), "subject_mass_kg": trial.subject_mass_kg,
        "strides": strides, "dropped": sset.dropped,
        "counts": {"kept": len(sset.kept), "dropped": len(sset.dropped), "reasons": sset.reasons()},
        "contacts": contact_rows, "inputs": {"trial_sha256": trial.sha256, "events": str(events_path)},
    }
    arrays = {k: np.asarray(v) for k, v in curves.items()}
    arrays.update({k: np.asarray(v) for k, v in grf.items()})
    arrays["stride_side"] = np.asarray([s.side for s in sset.kept], dtype=str)
    arrays["contact_side"] = np.asarray([c.side for c in cts], dtype=str)
    arrays["contact_cop_foot_m"] = np.asarray(cop_foot).reshape(len(cts), 101, 2)
    doc["notes"] = [n for side in ("left", "right") if (n := heel_fallback_note(trial, side))]
    log.info("%s: %d strides kept, %d dropped %s, %d plate contacts", doc["trial"], len(sset.kept),
             len(sset.dropped), sset.reasons() or "", len(cts))
    return doc, arrays


def write(out: Path, doc: dict, arrays: dict) -> None:
    write_npz(layout.companion(out, ".npz"), SCHEMA, arrays)
    write_json(layout.companion(out, ".json"), doc)


def main(args) -> int:
    if args.trial:
        if not args.events:
            raise InputError(args.trial, "give the events file too: python -m stages.strides T.npz E.json")
        trial = Path(args.trial)
        out = output_file(args.output, ".json", [trial, layout.companion(trial, ".json"), args.events],
                          companions=(".npz",)) if args.output else layout.strides_json(Path(args.out), trial.stem)
        with about(args.trial):
            write(out, *analyse(Path(args.trial), Path(args.events), out))
        return 0
    trials = layout.trial_artifacts(Path(args.trials))
    if not trials:
        raise InputError(args.trials, "no trial artifacts (run the ingest stage first)")
    results = []
    for i, t in enumerate(trials, 1):
        log.info("[%d/%d] %s", i, len(trials), t.stem)
        ev = layout.events_json(Path(args.events_dir), t.stem)
        if not ev.exists():
            raise InputError(ev, "events file missing (run the events stage first)")
        out = layout.strides_json(Path(args.out), t.stem)
        with about(t):
            results.append((out, *analyse(t, ev, out)))
    for out, doc, arrays in results:  # every trial analysed before anything is written: no partial output
        write(out, doc, arrays)
    return 0


def cli(argv=None) -> int:
    p = parser("strides", __doc__)
    p.add_argument("trial", nargs="?", help="one trial .npz (with its events .json)")
    p.add_argument("events", nargs="?", help="the events .json of that trial")
    p.add_argument("-o", "--output", help="with TRIAL: output .json (an .npz is written beside it)")
    p.add_argument("--trials", default=str(layout.TRIALS), help="folder of trial artifacts")
    p.add_argument("--events-dir", default=str(layout.EVENTS), help="folder of events artifacts")
    p.add_argument("--out", default=str(layout.STRIDES), help="output folder")
    return run(main, p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(cli())
