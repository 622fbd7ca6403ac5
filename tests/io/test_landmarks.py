"""Landmark names across marker sets, overrides, and the error when one is missing."""
from __future__ import annotations

import numpy as np
import pytest

from conftest import shared_file
from pipeline.errors import MissingLandmarkError
from pipeline.io.c3d import read_c3d
from pipeline.io.landmarks import landmark, resolve
from pipeline.trial import Trial


@pytest.mark.parametrize("names, canon", [
    (["LHEE", "LTOE", "LASI"], {"LHEE": 0, "LTOE": 1, "LASI": 2}),
    (["L.Heel", "L.MT2", "L.ASIS"], {"LHEE": 0, "LTOE": 1, "LASI": 2}),
    (["left heel", "left toe", "left asis"], {"LHEE": 0, "LTOE": 1, "LASI": 2}),
    (["l heel", "l toe", "l asis"], {"LHEE": 0, "LTOE": 1, "LASI": 2}),            # Davis
    (["l heel", "l met", "r met", "r heel"], {"LHEE": 0, "LTOE": 1, "RTOE": 2, "RHEE": 3}),  # Davis toes
    (["R Heel", "R Knee", "R ASIS"], {"RHEE": 0, "RKNE": 1, "RASI": 2}),
    (["L_FCC", "L_FM1", "L_IAS"], {"LHEE": 0, "LTOE": 1, "LASI": 2}),
    (["LCAL", "LMT2", "LASI"], {"LHEE": 0, "LTOE": 1, "LASI": 2}),
])
def test_common_marker_sets(names, canon):
    found = resolve(names)
    assert {k: found[k] for k in canon} == canon


def test_override_and_empty_markers():
    assert resolve(["HeelL", "LHEE"], {"LHEE": "HeelL"})["LHEE"] == 0
    # SACR is present but never seen; the later VSAC alias with data wins
    assert resolve(["SACR", "VSAC"], None, np.array([False, True]))["SACR"] == 1


def test_missing_landmark_names_file_and_landmark():
    t = Trial(markers=np.zeros((3, 1, 3)), marker_names=["XYZ"], point_rate=100, source="lab/trial.c3d")
    with pytest.raises(MissingLandmarkError) as e:
        landmark(t, "LHEE")
    assert "lab/trial.c3d" in str(e.value) and "LHEE" in str(e.value)


@pytest.mark.parametrize("rel, expected", [
    ("opensim/walking2.c3d", {"LHEE", "RHEE", "LTOE", "RTOE", "LASI", "RPSI"}),
    ("gaitkit/fukuchi_WBDS19walkT01.c3d", {"LHEE", "RHEE", "LTOE", "RTOE", "LASI", "RPSI", "LKNE", "LANK"}),
    ("c3dorg/newwalk.c3d", {"LHEE", "RTOE", "LASI", "SACR", "LKNE"}),
])
def test_real_marker_sets_resolve(rel, expected):
    t = read_c3d(shared_file(rel))
    assert expected <= set(resolve(t.marker_names))
