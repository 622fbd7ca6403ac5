"""Fixtures of the online-controller tests: G1's validated 10-stride walk of the default data (the walk stage,
from the default DMP) and the experiment bench built on it."""
from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def g1_walk_folder(default_feet, tmp_path_factory):
    """processed/robots/<robot>-like folder with dmp.json and walk_nominal.npz/.json (10 strides)."""
    from stages import dmp as dmp_stage
    from stages import walk as walk_stage

    feet, plan = default_feet
    out = tmp_path_factory.mktemp("g1_walk")
    (out / "g1").mkdir()
    for f in (feet, plan, feet.parent / "ik.json"):
        if f.exists():
            shutil.copy(f, out / "g1" / f.name)
    assert dmp_stage.cli(["-q", "--robot", "g1", "--out", str(out)]) == 0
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

    return make_lab(g1_robot, g1_walk)


def wrapped(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi
