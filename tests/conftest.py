"""Shared fixtures: where the real lab files live, and a skip when they are absent."""
from __future__ import annotations

import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SHARED_DATA = ROOT.parent / "shared" / "data"


def shared_file(rel: str) -> Path:
    """Path of a real trial in ../shared/data; skips the test when that folder or file is absent."""
    p = SHARED_DATA / rel
    if not SHARED_DATA.is_dir():
        pytest.skip(f"real-data folder {SHARED_DATA} is absent (clone the project beside ../shared)")
    if not p.exists():
        pytest.skip(f"{p} is absent from the real-data folder")
    return p


@pytest.fixture
def shared():
    return shared_file


def build_default_feet(folder: Path) -> tuple[Path, Path]:
    """The robot demonstration of the default data exactly as `make all` builds it (raw/trials.toml, events by
    the auto method, the robot-like demonstration, G1 scaled by height, 10 strides): ``(feet.npz, plan.json)``
    under ``folder``. The same stages and settings as the Makefile, so a clean clone tests what `make all`
    ships (a demonstration built differently once walked in PyBullet when make all's did not, and vice versa)."""
    from stages import demo as demo_stage
    from stages import events as events_stage
    from stages import ik as ik_stage
    from stages import ingest as ingest_stage
    from stages import scale as scale_stage

    trials, events = folder / "trials", folder / "events"
    assert ingest_stage.cli(["-q", "--manifest", str(ROOT / "raw" / "trials.toml"), "--out", str(trials)]) == 0
    assert events_stage.cli(["-q", "--method", "auto", "--trials", str(trials), "--out", str(events)]) == 0
    assert demo_stage.cli(["-q", "--condition", "robot-like", "--trials", str(trials), "--events-dir", str(events),
                           "-o", str(folder / "demo.npz")]) == 0
    robots = ["--robot", "g1", "--robots", str(ROOT / "robots"), "--out", str(folder / "robots")]
    # --no-sim: the default walks whole, so the fit's PyBullet walk changes no array of the plan, only its record
    assert scale_stage.cli(["-q", *robots, "--demo", str(folder / "demo.npz"), "--rule", "height",
                            "--strides", "10", "--no-sim"]) == 0
    assert ik_stage.cli(["-q", *robots]) == 0
    return folder / "robots" / "g1" / "feet.npz", folder / "robots" / "g1" / "plan.json"


@pytest.fixture(scope="session")
def default_feet(tmp_path_factory) -> tuple[Path, Path]:
    """G1's feet.npz and plan.json of the default data, built here as `make all` builds them (never read from
    processed/: the tests see what a clean clone sees)."""
    return build_default_feet(tmp_path_factory.mktemp("default_feet"))


@pytest.fixture(scope="session")
def g1_dmp_folder(default_feet, tmp_path_factory) -> Path:
    """A processed/robots-like folder whose g1/ holds the default feet, plan and the dmp stage's dmp.json."""
    from stages import dmp as dmp_stage

    feet, plan = default_feet
    out = tmp_path_factory.mktemp("g1_dmp")
    (out / "g1").mkdir()
    for f in (feet, plan, feet.parent / "ik.json"):
        if f.exists():
            shutil.copy(f, out / "g1" / f.name)
    assert dmp_stage.cli(["-q", "--robot", "g1", "--out", str(out)]) == 0
    return out


@pytest.fixture(scope="session")
def g1_gait(g1_dmp_folder):
    """G1's gait DMP of the default data, fitted by the dmp stage (so the file format is in the loop)."""
    from pipeline.dmp import export

    return export.load(g1_dmp_folder / "g1" / "dmp.json")


# -- the online controller (tests/control) --------------------------------------------------------------
@pytest.fixture(scope="session")
def g1_walk_folder(g1_dmp_folder):
    """The same folder with the walk stage's walk_nominal.npz/.json (10 strides) added."""
    from stages import walk as walk_stage

    out = g1_dmp_folder
    assert walk_stage.cli(["-q", "--robot", "g1", "--robots", str(ROOT / "robots"), "--out", str(out)]) == 0
    return out


@pytest.fixture(scope="session")
def g1_walk(g1_walk_folder):
    from pipeline.io.robot_files import load_demonstration_walk

    return load_demonstration_walk(g1_walk_folder / "g1")


@pytest.fixture(scope="session")
def g1_robot():
    from pipeline.transfer.robot import load_robot

    return load_robot("g1")


@pytest.fixture(scope="session")
def lab(g1_robot, g1_walk):
    pytest.importorskip("pybullet")
    from pipeline.control.lab import make_lab

    return make_lab(g1_robot, g1_walk)
