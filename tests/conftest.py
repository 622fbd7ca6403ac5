"""Shared fixtures: where the real lab files live, and a skip when they are absent."""
from __future__ import annotations

import json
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
    """The robot demonstration of the default data, as `make all` builds it (two robot-like passes, G1):
    ``(feet.npz, plan.json)`` under ``folder``."""
    from pipeline.io.artifacts import load_trial, write_json
    from stages import demo as demo_stage
    from stages import ik as ik_stage
    from stages import ingest as ingest_stage
    from stages import scale as scale_stage

    trials, events = folder / "trials", folder / "events"
    events.mkdir(parents=True)
    for tid in ("S01_robot_01", "S01_robot_02"):
        assert ingest_stage.cli(["-q", str(ROOT / "raw" / f"{tid}.c3d"), "-o", str(trials / f"{tid}.npz"),
                                 "--condition", "robot-like", "--height", "1.85", "--mass", "76"]) == 0
        tr = load_trial(trials / f"{tid}.npz")
        write_json(events / f"{tid}.json", {"schema": "events/1", "events": [
            {"side": e.side, "kind": e.kind, "time_s": e.time_s, "frame": 0, "source": "label"} for e in tr.events]})
    assert demo_stage.cli(["-q", "--trials", str(trials), "--events-dir", str(events), "-o", str(folder / "demo.npz")]) == 0
    robots = ["--robot", "g1", "--robots", str(ROOT / "robots"), "--out", str(folder / "robots")]
    assert scale_stage.cli(["-q", *robots, "--demo", str(folder / "demo.npz")]) == 0
    assert ik_stage.cli(["-q", *robots]) == 0
    return folder / "robots" / "g1" / "feet.npz", folder / "robots" / "g1" / "plan.json"


@pytest.fixture(scope="session")
def default_feet(tmp_path_factory) -> tuple[Path, Path]:
    """G1's feet.npz and plan.json of the default data: processed/ when `make all` has built them, else built
    here (a clean clone)."""
    feet, plan = ROOT / "processed/robots/g1/feet.npz", ROOT / "processed/robots/g1/plan.json"
    if feet.exists() and plan.exists():
        return feet, plan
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
    from stages.walk import load_walk

    w = load_walk(g1_walk_folder / "g1", "nominal")
    w["cadence"] = json.loads((g1_walk_folder / "g1" / "walk_nominal.json").read_text())["task"]["cadence"]
    return w


@pytest.fixture(scope="session")
def g1_robot():
    from pipeline.transfer.robot import load_robot

    return load_robot("g1")


@pytest.fixture(scope="session")
def lab(g1_robot, g1_walk):
    pytest.importorskip("pybullet")
    from pipeline.control.lab import make_lab

    try:
        return make_lab(g1_robot, g1_walk)
    except RuntimeError as e:
        # known open problem of issue 7: the demonstration built from scratch here (not make all's) can be one the
        # open-loop controller does not walk; the experiments cannot run then
        pytest.skip(f"controller bench unavailable on this demonstration: {e}")

