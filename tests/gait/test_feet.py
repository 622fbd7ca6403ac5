"""A heel the file lacks, placed on the foot's ankle and toe markers (pipeline/gait/feet.py): exact on a rigid
synthetic foot, close to the real heel on the default data, and what makes real Plug-in Gait trials without a
heel (or with an empty one) give a demonstration."""
from __future__ import annotations

import numpy as np
import pytest

from pipeline.gait.feet import HEEL_BEHIND_ANKLE, foot_landmark, virtual_heel
from pipeline.io.artifacts import load_trial
from stages import demo as demo_stage
from stages import events as events_stage
from stages import ingest as ingest_stage
from tests.conftest import ROOT, shared_file


def _rotate_y(p, pivot, angle):
    c, s = np.cos(angle), np.sin(angle)
    r = p - pivot
    return pivot + np.column_stack([c * r[:, 0] + s * r[:, 2], r[:, 1], -s * r[:, 0] + c * r[:, 2]])


def test_a_rigid_foot_s_heel_follows_its_pitch():
    """A foot flat on the floor, then rolling about its toe (heel-off, 0 → 40°): the placed heel is the rigid
    foot's own heel point on every frame."""
    n = 50
    toe = np.tile([0.18, 0.1, 0.02], (n, 1))
    ankle0, heel0 = np.array([0.05, 0.1, 0.08]), np.array([0.05 - HEEL_BEHIND_ANKLE * 0.13, 0.1, 0.02])
    angle = np.radians(np.linspace(0.0, 40.0, n))
    ankle = np.array([_rotate_y(ankle0[None], toe[0], a)[0] for a in angle])
    heel = np.array([_rotate_y(heel0[None], toe[0], a)[0] for a in angle])
    got = virtual_heel(ankle, toe)
    assert np.abs(got - heel).max() < 1e-9
    assert got[-1, 2] - got[0, 2] > 0.1                  # the heel rises with the roll


@pytest.fixture(scope="module")
def default_trial(tmp_path_factory):
    out = tmp_path_factory.mktemp("feet") / "T.npz"
    assert ingest_stage.cli(["-q", str(ROOT / "raw" / "S01_robot_01.c3d"), "-o", str(out), "--condition",
                             "robot-like", "--height", "1.85", "--mass", "76"]) == 0
    return load_trial(out)


def _placed_error(trial, part: str) -> dict:
    """Per side, the largest distance [m] over the frames between ``part`` placed with its markers renamed
    away and the real marker (the trial's names restored after)."""
    names = list(trial.marker_names)
    real = {s: foot_landmark(trial, s, part).copy() for s in ("left", "right")}
    trial.marker_names = [n + "_gone" if n in ("L" + part, "R" + part) else n for n in names]
    try:
        return {s: float(np.nanmax(np.linalg.norm(foot_landmark(trial, s, part) - real[s], axis=1)))
                for s in ("left", "right")}
    finally:
        trial.marker_names = names


def test_without_its_heel_markers_a_trial_s_heel_is_placed_near_the_real_one(default_trial):
    """The default data's robot-like pass with its heel markers renamed away: the placed heel lies within 3 cm
    of the real heel marker on every frame (anthropometric proportions, not the subject's own foot)."""
    err = _placed_error(default_trial, "HEE")
    assert max(err.values()) < 0.03, err


@pytest.mark.parametrize("rel", ["c3dorg/gait-pig.c3d", "c3dorg/gait-raw.c3d"])
def test_real_trials_without_a_heel_give_a_demonstration(rel, tmp_path):
    """Plug-in Gait's lower body without heel markers (gait-pig), and one whose heel markers are empty
    (gait-raw): each gives a demonstration."""
    t, e = tmp_path / "t" / "T.npz", tmp_path / "e" / "T.json"
    assert ingest_stage.cli(["-q", str(shared_file(rel)), "-o", str(t), "--condition", "normal",
                             "--height", "1.75"]) == 0
    assert events_stage.cli(["-q", str(t), "--method", "auto", "-o", str(e)]) == 0
    assert demo_stage.cli(["-q", str(t), "--events-dir", str(e.parent), "-o", str(tmp_path / "demo.npz")]) == 0


def test_without_its_ankle_markers_a_trial_s_ankle_is_placed_near_the_real_one(default_trial):
    """The default robot-like pass with its ankle markers renamed away (BTS' Davis set has none): the ankle placed
    on the heel and toe lies within 4 cm of the real ankle marker on every frame."""
    err = _placed_error(default_trial, "ANK")
    assert max(err.values()) < 0.04, err


def test_a_bts_davis_walk_without_malleoli_gives_a_demonstration(tmp_path):
    """The default walk under BTS' Davis names (``r asis``, ``r knee 1``, ``r heel``, ``r met``…) with no
    malleolus marker, as a TRC: ingest → events → demo gives a demonstration."""
    from pipeline.io.c3d import read_c3d
    from pipeline.io.trc import write_trc

    t = read_c3d(ROOT / "raw" / "S01_normal_01.c3d")
    bts = {"ASI": "asis", "PSI": "psis", "THI": "bar 1", "KNE": "knee 1", "TIB": "bar 2", "HEE": "heel", "TOE": "met"}
    keep = [i for i, n in enumerate(t.marker_names) if n[1:] != "ANK"]
    t.markers = t.markers[:, keep]
    t.marker_names = [f"{n[0].lower()} {bts[n[1:]]}" if n[1:] in bts else n for n in (t.marker_names[i] for i in keep)]
    trc = tmp_path / "bts.trc"
    write_trc(t, trc)
    out = tmp_path / "run"
    assert ingest_stage.cli(["-q", str(trc), "-o", str(out / "T.npz"), "--height", "1.85"]) == 0
    assert events_stage.cli(["-q", str(out / "T.npz"), "--method", "auto", "-o", str(out / "e" / "T.json")]) == 0
    assert demo_stage.cli(["-q", str(out / "T.npz"), "--events-dir", str(out / "e"), "-o", str(out / "d.npz")]) == 0
