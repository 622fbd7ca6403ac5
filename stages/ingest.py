"""Stage `ingest`: lab files → processed/trials/<trial>.npz + .json (SI units, progression frame, gaps filled,
filtered, plates with CoP).

    python -m stages.ingest                       # every trial of raw/trials.toml
    python -m stages.ingest --trial S01_normal_01 # one trial of it (make's per-trial target)
    python -m stages.ingest FILE.c3d -o T.npz     # one file outside the manifest (.c3d, Nexus .csv, OpenSim .trc)
    python -m stages.ingest WALK.trc --forces WALK_grf.mot --static STATIC.trc -o T.npz
"""
from __future__ import annotations

import logging
import sys
from dataclasses import asdict
from pathlib import Path

from pipeline.errors import InputError
from pipeline.gait.preprocess import PreprocessSettings, preprocess
from pipeline.io import layout
from pipeline.io.artifacts import save_trial
from pipeline.io.manifest import TrialEntry, load_manifest
from pipeline.io.anthropometry import DEFAULT_HEIGHT_M, subject_figures
from pipeline.io.landmarks import parse_landmark_options
from pipeline.io.readers import read_trial
from pipeline.trial import Trial
from stages._cli import about, landmark_options, output_file, parser, run

log = logging.getLogger("stages.ingest")


def _keep_frames(trial: Trial, frames: tuple[int, int], path: Path) -> Trial:
    """Keep the manifest's frame range (C3D numbering: the first sample is frame start_time·rate + 1)."""
    first = int(round(trial.start_time_s * trial.point_rate)) + 1
    a, b = frames[0] - first, frames[1] - first + 1
    if a < 0 or b > trial.n_frames or a >= b:
        raise InputError(path, f"frames {list(frames)} outside the file's frames {first}..{first + trial.n_frames - 1}")
    out = trial.copy()
    out.markers = out.markers[a:b]
    if out.plates:
        r = int(round(out.analog_rate / out.point_rate))
        for p in out.plates:
            p.force, p.moment, p.cop = p.force[a * r:b * r], p.moment[a * r:b * r], p.cop[a * r:b * r]
    out.start_time_s = trial.start_time_s + a / trial.point_rate
    out.note(f"kept frames {frames[0]}..{frames[1]} (manifest)")
    return out


def _check_labels(trial: Trial, landmarks: dict, path: Path, where: str) -> None:
    """Warn about landmark names that are not a marker of this file (a typo is likelier than intent)."""
    names = {n.lower() for n in trial.marker_names}
    for canon, label in landmarks.items():
        if label.lower() not in names and label.split(":")[-1].lower() not in names:
            log.warning("warning: %s: %s %s = %r is not a marker of this file; the built-in names are used",
                        path, where, canon, label)


def _check_hints(trial: Trial, entry: TrialEntry, path: Path) -> None:
    """Warn about manifest hints that this file cannot honour (a typo is likelier than intent)."""
    _check_labels(trial, entry.landmarks, path, "landmarks table:")
    for plate in entry.plates:
        if not plate.isdigit() or not 1 <= int(plate) <= len(trial.plates):
            log.warning("warning: %s: plate hint %r but the file has %d plates", path, plate, len(trial.plates))


def _subject(trial: Trial, path: Path, height: float | None, mass: float | None,
             standing: Trial | None = None) -> tuple[float, float]:
    """The subject's stature and mass for a file ingested alone, with their sources (the user's, the file's,
    an estimate from the markers, or the defaults: :func:`pipeline.io.anthropometry.subject_figures`), printed,
    and recorded in the trial's JSON (``anthropometry``)."""
    fig = subject_figures(trial, path, height, mass, standing)
    h, m = fig["height_m"], fig["mass_kg"]
    log.info("  %s: subject height %.3f m (%s), mass %.1f kg (%s)", path.name, h.value, h.source, m.value, m.source)
    trial.meta["anthropometry"] = {k: {"value": f.value, "source": f.source} for k, f in fig.items()}
    defaults = [k for k, f in fig.items() if f.source.startswith("default")]
    if defaults:
        trial.note(f"subject anthropometry not given: {', '.join(defaults)} by default ({h.value:g} m, {m.value:g} kg)")
        trial.meta["anthropometry_defaults"] = True
    if h.source.startswith("estimated"):
        trial.note(f"subject height {h.value:.3f} m {h.source} (--height sets it)")
    return h.value, m.value


def ingest_one(path: Path, out: Path, *, subject: str, condition: str, height: float | None, mass: float | None,
               settings: PreprocessSettings, entry: TrialEntry | None = None,
               cop_threshold_n: float = 20.0, forces: Path | None = None,
               static: Path | None = None, landmarks: dict[str, str] | None = None) -> Trial:
    """Read, preprocess and save one trial (atomic npz + json); returns the preprocessed trial. ``forces``: an
    OpenSim external-loads ``.mot`` for a TRC file; ``static``: the subject's static calibration trial, whose
    anatomical landmarks the walk lacks are carried onto it (:mod:`pipeline.gait.static_calibration`)."""
    trial = read_trial(path, cop_threshold_n=cop_threshold_n, height_m=DEFAULT_HEIGHT_M if height is None else height,
                       forces=forces, stature_from_file=height is None)
    for line in trial.log:  # every reader correction on the console too, not only in the JSON log
        log.info("  %s: %s", path.name, line)
    standing = None
    if static is not None:
        from pipeline.gait.static_calibration import add_static_landmarks

        standing = read_trial(static, cop_threshold_n=cop_threshold_n, height_m=DEFAULT_HEIGHT_M if height is None
                              else height, stature_from_file=height is None)
        trial = add_static_landmarks(trial, standing)
    if landmarks:
        _check_labels(trial, landmarks, path, "--landmarks")
        trial.meta["landmarks"] = dict(landmarks)
    trial.subject, trial.condition = subject, condition
    if entry is None:
        height, mass = _subject(trial, path, height, mass, standing)
    trial.subject_height_m, trial.subject_mass_kg = height, mass
    if entry is not None:
        _check_hints(trial, entry, path)
        trial.meta.update({"trial_id": entry.id, "landmarks": entry.landmarks, "plate_hints": entry.plates,
                           "subject_extra": entry.subject.extra})
        if entry.export_of:
            trial.meta["export_of"] = entry.export_of
        if entry.frames:
            trial = _keep_frames(trial, entry.frames, path)
    with about(path):  # settings the file cannot take (a cut-off above its Nyquist frequency, …)
        trial = preprocess(trial, settings)
    trial.meta["preprocess"] = asdict(settings)
    save_trial(trial, out)
    log.info("%s → %s (%d frames, %d plates, %d events)", path.name, out, trial.n_frames, len(trial.plates),
             len(trial.events))
    return trial


def main(args) -> int:
    settings = PreprocessSettings(max_gap_s=args.max_gap, marker_cutoff_hz=args.marker_cutoff,
                                  plate_cutoff_hz=args.plate_cutoff, min_speed_m_s=args.min_speed)
    if args.height is not None and not 0.5 <= args.height <= 2.5:
        raise InputError("--height", f"{args.height:g} is not a stature in metres"
                                     f"{' (centimetres?)' if args.height > 50 else ''}")
    if args.file:
        path = Path(args.file)
        out = output_file(args.output, ".npz", [path]) if args.output else \
            layout.trial_npz(layout.TRIALS, path.stem)
        ingest_one(path, out, subject=args.subject, condition=args.condition, height=args.height, mass=args.mass,
                   settings=settings, cop_threshold_n=args.cop_threshold,
                   forces=Path(args.forces) if args.forces else None,
                   static=Path(args.static) if args.static else None,
                   landmarks=parse_landmark_options(args.landmarks, args.landmarks_file))
        return 0
    manifest = load_manifest(args.manifest)
    for p in manifest.unlisted:
        log.warning("warning: %s is in %s but no manifest entry names it: not used", p.name, p.parent)
    out_dir = Path(args.out)
    entries = [manifest.trial(t) for t in args.trial] if args.trial else manifest.trials
    for i, entry in enumerate(entries, start=1):
        log.info("[%d/%d] %s", i, len(entries), entry.id)
        ingest_one(entry.path, layout.trial_npz(out_dir, entry.id), subject=entry.subject.id, condition=entry.condition,
                   height=entry.subject.height_m, mass=entry.subject.mass_kg, settings=settings, entry=entry,
                   cop_threshold_n=args.cop_threshold)
    return 0


def cli(argv=None) -> int:
    p = parser("ingest", __doc__)
    p.add_argument("file", nargs="?", help="one C3D, Nexus CSV or OpenSim TRC file to ingest outside the manifest")
    p.add_argument("--forces", help="with a TRC FILE: its OpenSim external-loads .mot (default: the one beside it "
                                    "whose name starts with the TRC's)")
    p.add_argument("-o", "--output", help="with FILE: the output .npz (a .json is written beside it)")
    p.add_argument("--manifest", default=str(layout.MANIFEST), help=f"trials manifest (default: {layout.MANIFEST})")
    p.add_argument("--out", default=str(layout.TRIALS), help="output folder for the manifest's trials")
    p.add_argument("--trial", action="append", default=[],
                   help="only this trial of the manifest (its id; repeatable): the Makefile's per-trial targets")
    p.add_argument("--static", help="with FILE: the subject's static calibration trial (a standing capture with the "
                                    "anatomical markers that the walk's clusters stand in for)")
    landmark_options(p, "with FILE: ")
    p.add_argument("--subject", default="", help="with FILE: subject id")
    p.add_argument("--condition", default="", help="with FILE: condition label (normal, robot-like, …)")
    p.add_argument("--height", type=float, help="with FILE: subject height [m] (default: the file's, C3D PROCESSING:"
                                                "Height or SUBJECT:HEIGHT or a Vicon .mp beside it, else estimated "
                                                "from the legs' markers)")
    p.add_argument("--mass", type=float, help="with FILE: subject mass [kg] (default: the file's, else 75, noted)")
    p.add_argument("--cop-threshold", type=float, default=20.0,
                   help="force along the plate normal [N] below which the CoP is masked (default 20)")
    p.add_argument("--min-speed", type=float, default=0.15,
                   help="pelvis speed [m/s] above which a frame counts as walking, for turn cutting (default 0.15; "
                        "lowered automatically for very slow walkers)")
    p.add_argument("--max-gap", type=float, default=0.1, help="longest gap filled by splines [s] (default 0.1)")
    p.add_argument("--marker-cutoff", type=float, default=6.0, help="marker low-pass cut-off [Hz] (default 6)")
    p.add_argument("--plate-cutoff", type=float, default=25.0, help="plate low-pass cut-off [Hz] (default 25)")
    return run(main, p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(cli())
