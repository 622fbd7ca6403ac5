"""Where every artifact lives, what it is called, its schema, and how it is read and written: the one module that
spells an artifact's file name (a test scans the sources for any other, tests/io/test_layout.py).

The tree ``make all`` builds (DESIGN §6)::

    raw/trials.toml, raw/<trial>.c3d|.csv            the lab files and their manifest (inputs, never written)
    processed/trials/<trial>.npz + .json             ingest   (trial/1)
    processed/events/<trial>.json                    events   (events/1)
    processed/strides/<trial>.json + .npz            strides  (strides/1)
    processed/joints/<trial>.npz + .json             filter   (joints/1)
    processed/comparison.csv + .json                 compare  (comparison/1)
    processed/demo.npz + .json                       demo     (demo/1)
    processed/robots/<robot>/                        the robot stages: :class:`RobotFolder`
    processed/survey/                                survey   (survey/1, one folder per run)
    reports/gait_report.html + .pdf                  report

An :class:`Artifact` is one file: its path, its schema, and the stage that makes it (so that a missing input
says which stage to run). Stages and the report ask this module for paths and artifacts; the generic JSON/NPZ
encoding (atomic writes, schema checks) stays in :mod:`pipeline.io.artifacts`.
"""
from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pipeline.errors import InputError
from pipeline.io import artifacts

log = logging.getLogger(__name__)

RAW = Path("raw")
MANIFEST = RAW / "trials.toml"
PROCESSED = Path("processed")
TRIALS = PROCESSED / "trials"
EVENTS = PROCESSED / "events"
STRIDES = PROCESSED / "strides"
JOINTS = PROCESSED / "joints"
COMPARISON = PROCESSED / "comparison.csv"
STRIDE_TABLE = PROCESSED / "stride_table.parquet"   # every stride of the archive (+ .csv beside it)
SUBJECT_SUMMARY = PROCESSED / "subject_summary.csv"   # per subject and condition (+ its curves' .npz beside it)
DEMO = PROCESSED / "demo.npz"
ROBOTS = PROCESSED / "robots"
SURVEY = PROCESSED / "survey"
REPORTS = Path("reports")
TRIAL_RULES = PROCESSED / ".trials.mk"   # the per-trial Make targets of the manifest (stages.trial_rules)
TRIAL_ENTRIES = PROCESSED / ".entries"   # one manifest entry per trial, the per-trial targets' prerequisite
REPORT_HTML, REPORT_PDF = "gait_report.html", "gait_report.pdf"


@dataclass(frozen=True)
class Artifact:
    """One artifact file: ``path``, its ``schema`` (None for CSV/PNG/GIF) and the stage that ``made_by`` it."""

    path: Path
    schema: str | None = None
    made_by: str = ""

    @property
    def name(self) -> str:
        return self.path.name

    def exists(self) -> bool:
        return self.path.exists()

    def require(self) -> None:
        """A one-line InputError naming the stage that makes the file, where it is missing."""
        if not self.path.exists():
            raise InputError(self.path, f"missing (run the {self.made_by} stage first)" if self.made_by else "missing")

    def read_json(self) -> dict:
        """The JSON document (one-line InputError when missing, unreadable or of another schema)."""
        self.require()
        return artifacts.read_json(self.path, self.schema)

    def read_npz(self, required: tuple[str, ...] = ()) -> dict[str, np.ndarray]:
        """The arrays, each of ``required`` checked present (one-line InputErrors)."""
        self.require()
        arrays = artifacts.read_npz(self.path, self.schema)
        for k in required:
            if k not in arrays:
                raise InputError(self.path, f"array {k!r} missing")
        return arrays

    def read_optional(self, required: tuple[str, ...] = ()) -> dict | None:
        """The JSON document or arrays (with ``required``) where the file exists and is valid, else None, with a
        warning when it exists but is not valid (the report shows what was built and leaves out the rest)."""
        if not self.path.is_file():
            return None
        try:
            return self.read_npz(required) if self.path.suffix == ".npz" else self.read_json()
        except InputError as e:
            log.warning("warning: %s skipped (%s)", self.path, e.problem)
            return None

    def write_json(self, doc: dict) -> None:
        artifacts.write_json(self.path, doc)

    def write_npz(self, arrays: dict) -> None:
        artifacts.write_npz(self.path, self.schema, arrays)

    def write_text(self, text: str) -> None:
        artifacts.write_text(self.path, text)


def companion(path: Path, suffix: str) -> Path:
    """The file beside ``path`` that holds its other half (``T.npz`` → ``T.json``)."""
    return Path(path).with_suffix(suffix)


# -- per-trial artifacts ---------------------------------------------------------------------------------------

def trial_npz(folder: Path, trial_id: str) -> Path:
    return Path(folder) / f"{trial_id}.npz"


def events_json(folder: Path, trial_id: str) -> Path:
    return Path(folder) / f"{trial_id}.json"


def strides_json(folder: Path, trial_id: str) -> Path:
    return Path(folder) / f"{trial_id}.json"


def trial_entry(folder: Path, trial_id: str) -> Path:
    """The record of one trial's manifest entry (:func:`pipeline.io.make_rules.write_entries`)."""
    return Path(folder) / f"{trial_id}.json"


def joints_npz(folder: Path, trial_id: str) -> Path:
    return Path(folder) / f"{trial_id}.npz"


def trial_artifacts(folder: Path) -> list[Path]:
    """The trial artifacts (npz) of an ingest folder, in name order."""
    return sorted(Path(folder).glob("*.npz"))


def events_artifacts(folder: Path) -> list[Path]:
    """Every events document in ``folder`` (sorted)."""
    return sorted(Path(folder).glob("*.json"))


def strides_artifacts(folder: Path) -> list[Path]:
    """The strides documents (json) of a strides folder, in name order."""
    return sorted(Path(folder).glob("*.json"))


def raw_trial(folder: Path, trial_id: str) -> dict[str, Path]:
    """The files the synthetic lab writes for one trial: its C3D, its optional Nexus CSV export, its truth."""
    folder = Path(folder)
    return {"c3d": folder / f"{trial_id}.c3d", "csv": folder / f"{trial_id}.csv",
            "truth": folder / f"{trial_id}.truth.json"}


def manifest_in(folder: Path) -> Path:
    return Path(folder) / MANIFEST.name


def cohort_in(folder: Path) -> Path:
    """A synthetic archive's subjects and their figures (hidden: the manifest's check of unnamed files skips it)."""
    return Path(folder) / ".cohort.json"


def report_files(out: Path) -> tuple[Path, Path]:
    """The report's HTML page and PDF in ``out``."""
    return Path(out) / REPORT_HTML, Path(out) / REPORT_PDF


# -- the robot folder ------------------------------------------------------------------------------------------

GAITS = ("nominal", "modulated")


@dataclass(frozen=True)
class RobotFolder:
    """``processed/robots/<robot>/``: every artifact of one robot, from the plan to the experiments."""

    path: Path

    @classmethod
    def of(cls, out: Path | str, robot: str) -> "RobotFolder":
        """The folder of ``robot`` under the robots' output folder ``out``."""
        return cls(Path(out) / robot)

    def _a(self, name: str, schema: str | None, made_by: str) -> Artifact:
        return Artifact(self.path / name, schema, made_by)

    # scale
    @property
    def plan(self) -> Artifact:
        return self._a("plan.npz", "plan/1", "scale")

    @property
    def plan_meta(self) -> Artifact:
        return self._a("plan.json", "plan/1", "scale")

    # ik
    @property
    def joints(self) -> Artifact:
        return self._a("joints.csv", None, "ik")

    @property
    def joints_30hz(self) -> Artifact:
        return self._a("joints_30hz.csv", None, "ik")

    @property
    def feet(self) -> Artifact:
        return self._a("feet.npz", "feet/1", "ik")

    @property
    def ik(self) -> Artifact:
        return self._a("ik.json", "ik/1", "ik")

    # dmp
    @property
    def dmp(self) -> Artifact:
        return self._a("dmp.json", "gait-dmp/1", "dmp")

    @property
    def dmp_npz(self) -> Artifact:
        return self._a("dmp.npz", "gait-dmp/1", "dmp")

    # walk
    def walk(self, gait: str) -> Artifact:
        return self._a(f"walk_{gait}.npz", "walk/1", "walk")

    def walk_meta(self, gait: str) -> Artifact:
        return self._a(f"walk_{gait}.json", "walk/1", "walk")

    def walk_csv(self, gait: str) -> Artifact:
        return self._a(f"walk_{gait}.csv", None, "walk")

    # motion
    def motion(self, gait: str) -> Artifact:
        return self._a(f"motion_{gait}.npz", "motion/1", "motion")

    # replay
    @property
    def replay(self) -> Artifact:
        return self._a("replay.json", "replay/2", "replay")

    def replay_series(self, gait: str) -> Artifact:
        return self._a(f"replay_{gait}.npz", "replay-series/1", "replay")

    def replay_png(self, gait: str) -> Artifact:
        return self._a(f"replay_{gait}.png", None, "replay")

    def replay_gif(self, gait: str) -> Artifact:
        return self._a(f"replay_{gait}.gif", None, "replay")

    def replay_mesh_png(self, gait: str) -> Artifact:
        return self._a(f"replay_{gait}_robot.png", None, "replay")

    def replay_mesh_gif(self, gait: str) -> Artifact:
        return self._a(f"replay_{gait}_robot.gif", None, "replay")

    def replay_viewer(self, gait: str) -> Artifact:
        """The interactive 3D viewer of the walk: one self-contained HTML page (pipeline.validate.viewer)."""
        return self._a(f"replay_{gait}_viewer.html", None, "replay")

    # dynamics
    @property
    def dynamics(self) -> Artifact:
        return self._a("dynamics.json", "dynamics/2", "dynamics")

    @property
    def dynamics_series(self) -> Artifact:
        return self._a("dynamics.npz", "dynamics-series/1", "dynamics")

    @property
    def dynamics_png(self) -> Artifact:
        return self._a("dynamics.png", None, "dynamics")

    def dynamics_mesh_png(self, gait: str) -> Artifact:
        """The simulated robot drawn with its meshes, snapshots (pipeline.validate.render)."""
        return self._a(f"dynamics_{gait}_robot.png", None, "dynamics")

    def dynamics_mesh_gif(self, gait: str) -> Artifact:
        return self._a(f"dynamics_{gait}_robot.gif", None, "dynamics")

    # sweep
    @property
    def sweep_csv(self) -> Artifact:
        return self._a("sweep.csv", None, "sweep")

    @property
    def sweep(self) -> Artifact:
        return self._a("sweep.json", "sweep/1", "sweep")

    # experiments
    @property
    def experiments(self) -> Path:
        return self.path / "experiments"

    def experiment(self, name: str) -> Artifact:
        return Artifact(self.experiments / f"{name}.json", "experiment/1", "experiments")

    def experiment_png(self, name: str) -> Artifact:
        return Artifact(self.experiments / f"{name}.png", None, "experiments")

    def experiment_track(self, name: str) -> Artifact:
        """The run the experiment's figure shows, as the robot's configurations (the mesh renders' input)."""
        return Artifact(self.experiments / f"{name}_robot.npz", "experiment-track/1", "experiments")

    def experiment_mesh_png(self, name: str) -> Artifact:
        """That run drawn with the robot's meshes, snapshots (pipeline.validate.render)."""
        return Artifact(self.experiments / f"{name}_robot.png", None, "experiments")

    def experiment_mesh_gif(self, name: str) -> Artifact:
        return Artifact(self.experiments / f"{name}_robot.gif", None, "experiments")

    @property
    def calibration(self) -> Artifact:
        return Artifact(self.experiments / "calibration.json", "experiment-calibration/1", "experiments")


# -- a one-file run (stages.retarget) and the survey ------------------------------------------------------------

@dataclass(frozen=True)
class RunFolder:
    """The folder ``stages.retarget`` fills for one capture: the per-trial artifacts, the demonstration, the
    robot folder and a summary."""

    path: Path

    @property
    def trials(self) -> Path:
        return self.path / "trials"

    @property
    def events(self) -> Path:
        return self.path / "events"

    @property
    def demo(self) -> Path:
        return self.path / DEMO.name

    @property
    def robots(self) -> Path:
        return self.path / ROBOTS.name

    @property
    def summary(self) -> Artifact:
        return Artifact(self.path / "summary.json", "retarget/1", "retarget")

    @property
    def survey_row(self) -> Artifact:
        return Artifact(self.path / "row.json", "survey-row/1", "survey")


def survey_files(out: Path) -> tuple[Artifact, Artifact]:
    """The survey's table: ``survey.json`` (survey/1) and ``survey.csv`` in ``out``."""
    out = Path(out)
    return Artifact(out / "survey.json", "survey/1", "survey"), Artifact(out / "survey.csv", None, "survey")


def is_static_trial(path: Path) -> bool:
    """Whether a capture is a static calibration trial by its name (``…static…``, any case: Vicon's ``Static``
    trials, OpenSim's ``subject01_static.trc``)."""
    return "static" in Path(path).stem.lower()


def static_trial_beside(capture: Path, candidates: list[Path]) -> Path | None:
    """The static calibration trial of ``capture`` among ``candidates``: one in the same folder, of the same
    format, whose name shares the longest start with the capture's (``subject01_static`` for
    ``subject01_walk1``); None where the folder has none."""
    capture = Path(capture)
    same = [c for c in candidates if is_static_trial(c) and c.parent == capture.parent
            and c.suffix.lower() == capture.suffix.lower()]
    if not same:
        return None

    def shared(c: Path) -> int:
        n = 0
        for a, b in zip(c.stem.lower(), capture.stem.lower()):
            if a != b:
                break
            n += 1
        return n
    return max(sorted(same), key=shared)
