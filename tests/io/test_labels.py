"""pipeline.io.labels: subject prefixes, duplicate marker names, and the dialects of gait-event labels."""
from __future__ import annotations

import pytest

from pipeline.io.labels import parse_event_label, strip_prefix, unique_names


def test_prefixes_and_duplicates():
    assert strip_prefix(" A22:RKNE ") == "RKNE" and strip_prefix("a:b: LHEE") == "LHEE"
    assert strip_prefix("LHEE") == "LHEE"
    names, log = unique_names(["RANK", "LANK", "RANK", "RANK"])
    assert names == ["RANK", "LANK", "RANK~2", "RANK~3"] and len(set(names)) == 4
    assert log == ["duplicate marker label 'RANK': occurrence 2 renamed RANK~2",
                   "duplicate marker label 'RANK': occurrence 3 renamed RANK~3"]
    assert unique_names([]) == ([], [])


@pytest.mark.parametrize("context, label, expected", [
    ("Left", "Foot Strike", ("left", "foot_strike")),          # Vicon: the side in the context
    ("Right", "Foot Off", ("right", "foot_off")),
    ("", "Left Foot Strike", ("left", "foot_strike")),         # the side in the label
    ("", "right toe-off", ("right", "foot_off")),
    ("Right", "Heel Strike", ("right", "foot_strike")),
    ("", "RHS", ("right", "foot_strike")), ("", "LTO", ("left", "foot_off")),
    ("", "RON", ("right", "foot_strike")), ("", "LOFF", ("left", "foot_off")),
    ("", "LFS", ("left", "foot_strike")), ("", "RIC", ("right", "foot_strike")),
    ("", "l.hs", ("left", "foot_strike")), ("", "Right.FO", ("right", "foot_off")),
    ("Right", "off", ("right", "foot_off")),
    ("Left", "Initial Contact", ("left", "foot_strike")),
])
def test_event_dialects(context, label, expected):
    assert parse_event_label(context, label) == expected


@pytest.mark.parametrize("context, label", [
    ("Right", "Opposite Foot Off"),     # the other foot's event, seen from this one
    ("Left", "Heel Rise"), ("Left", "Heel Off"),
    ("", "Foot Strike"),                # no side
    ("Left", "Event"), ("General", "Right Foot Strike"),   # Vicon's General context: not a foot's event
    ("Left", "Knee flexion max"),
])
def test_not_gait_events(context, label):
    assert parse_event_label(context, label) is None
