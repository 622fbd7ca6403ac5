"""Preprocessing (pipeline.gait.preprocess): synthetic trials with a known truth, then every real C3D."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from pipeline.errors import InputError, MissingLandmarkError, PipelineError
from pipeline.gait.preprocess import (PreprocessSettings, cut_turns, detect_axes, fill_gaps, lowpass, preprocess,
                                      to_progression_frame)
from pipeline.io.landmarks import landmark, pelvis_centre
from pipeline.trial import Event, ForcePlate, Trial

SHARED_DATA = Path(__file__).resolve().parents[2].parent / "shared" / "data"

# marker offsets in the walker's own frame (forward, left, up) [m] relative to the pelvis path
PELVIS_OFFSETS = {"LASI": (0.12, 0.12, 0.0), "RASI": (0.12, -0.12, 0.0),
                  "LPSI": (-0.08, 0.05, 0.03), "RPSI": (-0.08, -0.05, 0.03)}
FEET = ("LHEE", "LTOE", "RHEE", "RTOE")


def _heading_path(t, speed, turn_at=None, turn_s=0.5, start_at=0.0):
    """Pelvis path [T, 2] and heading [T] [rad]: straight along +x, optionally a 90° left turn at ``turn_at``."""
    heading = np.zeros_like(t)
    if turn_at is not None:
        heading = np.clip((t - turn_at) / turn_s, 0.0, 1.0) * np.pi / 2
    v = np.where(t >= start_at, speed, 0.0)
    dt = t[1] - t[0]
    vel = np.stack([v * np.cos(heading), v * np.sin(heading)], axis=1)
    xy = np.concatenate([[[0.0, 0.0]], np.cumsum(vel[:-1] * dt, axis=0)])
    return xy, heading


def walk_trial(duration=4.0, rate=100.0, speed=1.2, turn_at=None, start_at=0.0, ratio=10, plates=True,
               treadmill=False, source="synthetic.c3d") -> Trial:
    """A Z-up, +x walker in the progression frame's convention: pelvis ~0.95 m, feet on a floor at z = 0."""
    t = np.arange(int(round(duration * rate))) / rate
    if treadmill:
        xy, heading = np.tile([1.0, 0.5], (len(t), 1)) + 0.01 * np.sin(2 * np.pi * 0.3 * t)[:, None], np.zeros_like(t)
    else:
        xy, heading = _heading_path(t, speed, turn_at, start_at=start_at)
    c, s = np.cos(heading), np.sin(heading)
    stride = 2 * np.pi * 0.9 * t
    names, cols = [], []

    def put(name, fwd, left, z):
        names.append(name)
        cols.append(np.stack([xy[:, 0] + c * fwd - s * left, xy[:, 1] + s * fwd + c * left, z], axis=1))

    for n, (f, l, u) in PELVIS_OFFSETS.items():
        put(n, f, l, 0.95 + u + 0.02 * np.sin(2 * stride))
    for side, sign, phase in (("L", 1, 0.0), ("R", -1, np.pi)):
        swing = 0.3 * np.sin(stride + phase)
        lift = 0.03 + 0.04 * np.clip(np.sin(stride + phase + np.pi / 2), 0, None)
        put(side + "HEE", swing - 0.05, sign * 0.1, lift)
        put(side + "TOE", swing + 0.15, sign * 0.1, 0.03 + 0.3 * (lift - 0.03))
    markers = np.stack(cols, axis=1)
    tr = Trial(markers=markers, marker_names=names, point_rate=rate, source=source,
               events=[Event(0.5, "left", "foot_strike"), Event(duration - 0.5, "right", "foot_off")])
    if plates:
        n = len(t) * ratio
        ta = np.arange(n) / (rate * ratio)
        tr.analog_rate = rate * ratio
        for k, x0 in enumerate((1.0, 1.6)):
            load = np.clip(np.sin(np.pi * (ta - 0.5 - 0.6 * k) / 0.6), 0, None) * ((ta > 0.5 + 0.6 * k) & (ta < 1.1 + 0.6 * k))
            force = np.stack([40 * load, 10 * load, 700 * load], axis=1)
            moment = np.stack([5 * load, -3 * load, 2 * load], axis=1)
            cop = np.stack([x0 + 0.2 + 0.1 * load, 0.05 * load, np.zeros(n)], axis=1)
            cop[load * 700 < 20] = np.nan
            corners = np.array([[x0 + 0.6, 0.2, 0], [x0, 0.2, 0], [x0, -0.2, 0], [x0 + 0.6, -0.2, 0]], float)
            tr.plates.append(ForcePlate(force=force, moment=moment, cop=cop, corners=corners, type=2, name=f"p{k}"))
    return tr


def rotation(forward, up):
    """Lab-from-progression rotation: columns are the lab vectors of progression x, y, z."""
    f, u = np.asarray(forward, float), np.asarray(up, float)
    f, u = f / np.linalg.norm(f), u / np.linalg.norm(u)
    return np.stack([f, np.cross(u, f), u], axis=1)


def to_lab(trial: Trial, R: np.ndarray) -> Trial:
    lab = trial.copy()
    lab.markers = lab.markers @ R.T
    for p in lab.plates:
        p.force, p.moment, p.cop, p.corners = p.force @ R.T, p.moment @ R.T, p.cop @ R.T, p.corners @ R.T
    return lab


def assert_unchanged(before: Trial, after: Trial):
    np.testing.assert_array_equal(before.markers, after.markers)
    assert before.log == after.log and before.meta == after.meta and before.frame == after.frame


# -- fill_gaps ----------------------------------------------------------------------------------------------

def smooth_trial(rate=100.0, duration=3.0):
    t = np.arange(int(duration * rate)) / rate
    x = np.stack([0.1 * np.sin(2 * np.pi * 1.0 * t) + 0.5 * t, 0.05 * np.cos(2 * np.pi * 0.7 * t),
                  1.0 + 0.02 * np.sin(2 * np.pi * 1.8 * t)], axis=1)
    return Trial(markers=np.stack([x, x + 0.1], axis=1), marker_names=["A", "B"], point_rate=rate, source="s.c3d"), x


def test_fill_gaps_short_long_and_edge():
    tr, truth = smooth_trial()
    tr.markers[100:105, 0] = np.nan   # 0.05 s interior: filled
    tr.markers[150:180, 0] = np.nan   # 0.3 s interior: left NaN
    tr.markers[:5, 1] = np.nan        # edge gaps: left NaN
    tr.markers[-3:, 1] = np.nan
    before = tr.copy()
    out = fill_gaps(tr, max_gap_s=0.1)
    assert_unchanged(before, tr)
    assert np.abs(out.markers[100:105, 0] - truth[100:105]).max() < 0.5e-3
    assert np.isnan(out.markers[150:180, 0]).all()
    assert np.isnan(out.markers[:5, 1]).all() and np.isnan(out.markers[-3:, 1]).all()
    np.testing.assert_array_equal(out.markers[5:-3, 1], tr.markers[5:-3, 1])
    gaps = out.meta["gaps"]
    assert [(g["marker"], g["filled"]) for g in gaps] == [("B", False), ("A", True), ("A", False), ("B", False)]
    assert gaps[1]["start_s"] == pytest.approx(1.0) and gaps[1]["end_s"] == pytest.approx(1.05)
    assert gaps[2]["start_s"] == pytest.approx(1.5) and gaps[2]["end_s"] == pytest.approx(1.8)
    assert gaps == sorted(gaps, key=lambda g: g["start_s"])
    assert "1 interior gaps" in out.log[-1] and "1 longer" in out.log[-1] and "2 gaps at the start/end" in out.log[-1]
    json.dumps(out.meta)


def test_fill_gaps_threshold_in_samples():
    tr, _ = smooth_trial(rate=50.0)
    tr.markers[40:45, 0] = np.nan   # 5 samples = 0.1 s at 50 Hz: filled
    tr.markers[80:86, 0] = np.nan   # 6 samples: not
    out = fill_gaps(tr, 0.1)
    assert np.isfinite(out.markers[40:45, 0]).all() and np.isnan(out.markers[80:86, 0]).all()


# -- lowpass ------------------------------------------------------------------------------------------------

def sine_trial(rate=200.0, duration=6.0):
    t = np.arange(int(duration * rate)) / rate
    one = np.stack([np.sin(2 * np.pi * 1.0 * t)] * 3, axis=1)
    twenty = np.stack([np.sin(2 * np.pi * 20.0 * t)] * 3, axis=1)
    return Trial(markers=np.stack([one, twenty, one.copy()], axis=1), marker_names=["slow", "fast", "gappy"],
                 point_rate=rate, source="sine.c3d"), t


def test_lowpass_attenuation_and_zero_lag():
    tr, t = sine_trial()
    tr.markers[500:700, 2] = np.nan          # a long gap: two segments filtered on their own
    tr.markers[900:905, 2] = np.nan
    tr.markers[905:910, 2] += 0.3            # a 5-sample segment (too short for filtfilt): left as is
    tr.markers[910:912, 2] = np.nan
    before = tr.copy()
    out = lowpass(tr, marker_cutoff_hz=6.0, plate_cutoff_hz=None)
    assert_unchanged(before, tr)
    inner = slice(200, -200)
    assert np.abs(out.markers[inner, 1]).max() < 0.05 * 1.0
    assert np.abs(out.markers[inner, 0] - tr.markers[inner, 0]).max() < 0.01   # within 1 % of the amplitude
    peaks = lambda x: np.flatnonzero((x[1:-1] > x[:-2]) & (x[1:-1] >= x[2:])) + 1  # noqa: E731
    np.testing.assert_array_equal(peaks(out.markers[inner, 0, 0]), peaks(tr.markers[inner, 0, 0]))
    g = out.markers[:, 2]
    assert np.isnan(g[500:700]).all() and np.isnan(g[900:905]).all() and np.isnan(g[910:912]).all()
    assert np.abs(g[100:450] - tr.markers[100:450, 0]).max() < 0.01          # segment filtered
    assert np.abs(g[750:850] - tr.markers[750:850, 0]).max() < 0.01
    np.testing.assert_array_equal(g[905:910], tr.markers[905:910, 2])         # short segment untouched
    assert out.meta["lowpass"]["marker_short_segments"] == 1
    assert out.meta["lowpass"]["design_order"] == 2 and out.meta["lowpass"]["order"] == 4
    assert "1 marker segments" in out.log[-1]


def test_lowpass_plates_and_nyquist():
    tr = walk_trial()
    out = lowpass(tr)
    p0, p1 = tr.plates[0], out.plates[0]
    np.testing.assert_array_equal(np.isnan(p0.cop), np.isnan(p1.cop))
    assert np.abs(p1.force - p0.force).max() < 0.05 * 700          # smooth bumps barely change
    assert not np.array_equal(p1.force, p0.force)
    with pytest.raises(ValueError, match="Nyquist"):
        lowpass(tr, marker_cutoff_hz=50.0)
    with pytest.raises(ValueError, match="Nyquist"):
        lowpass(tr, plate_cutoff_hz=600.0)
    with pytest.raises(ValueError, match="even"):
        lowpass(tr, order=3)


# -- axes and progression frame -----------------------------------------------------------------------------

LABS = {
    "Z-up, walking -Y": ((0, -1, 0), (0, 0, 1)),
    "Y-up, walking -Z": ((0, 0, -1), (0, 1, 0)),
    "Y-up, walking -X": ((-1, 0, 0), (0, 1, 0)),
    "Y-up, walking at 37 deg in XZ": ((np.cos(0.65), 0, np.sin(0.65)), (0, 1, 0)),
    "Z-up, walking +Y": ((0, 1, 0), (0, 0, 1)),
}


@pytest.mark.parametrize("plates", [True, False], ids=["plates", "no-plates"])
@pytest.mark.parametrize("lab", LABS)
def test_progression_frame_round_trip(lab, plates):
    truth = walk_trial(plates=plates)
    R = rotation(*LABS[lab])
    tr = to_lab(truth, R)
    axes = detect_axes(tr)
    np.testing.assert_allclose(axes["up"], LABS[lab][1], atol=1e-12)
    np.testing.assert_allclose(axes["forward"], R[:, 0], atol=1e-12)
    assert axes["treadmill"] is False and ("force-plate" in axes["method"]) == plates
    before = tr.copy()
    out = to_progression_frame(tr)
    assert_unchanged(before, tr)
    assert out.frame == "progression"
    assert np.abs(out.markers - truth.markers).max() <= 1e-9
    np.testing.assert_allclose(out.meta["lab_to_progression"], R.T, atol=1e-12)
    for p, q in zip(out.plates, truth.plates):
        for a in ("force", "moment", "cop", "corners"):
            np.testing.assert_allclose(getattr(p, a), getattr(q, a), atol=1e-9, equal_nan=True)
        assert p.force[:, 2].max() > 600 and p.force[:, 2].min() >= -1e-9
    assert out.meta["floor_height_m"] == pytest.approx(0.03, abs=0.005)
    assert any("estimated floor height" in line for line in out.log)
    json.dumps(out.meta)


def test_plates_without_corners_use_markers_for_up():
    truth = walk_trial()
    for p in truth.plates:
        p.corners = np.full((4, 3), np.nan)          # plates read from a Nexus CSV export
    R = rotation(*LABS["Y-up, walking -Z"])
    out = to_progression_frame(to_lab(truth, R))
    assert "up from markers" in out.meta["axes"]["method"]
    assert np.abs(out.markers - truth.markers).max() <= 1e-9
    np.testing.assert_allclose(out.plates[0].force, truth.plates[0].force, atol=1e-9)
    assert np.isnan(out.plates[0].corners).all()


def test_preprocess_round_trip_whole_chain():
    truth = walk_trial()
    tr = to_lab(truth, rotation(*LABS["Y-up, walking -Z"]))
    out = preprocess(tr)
    assert out.meta["cut"]["cut_before_s"] == 0 and out.meta["cut"]["cut_after_s"] == 0
    assert np.abs(out.markers - lowpass(truth).markers).max() < 1e-9
    json.dumps(out.meta)


def test_treadmill_forward_from_feet():
    truth = walk_trial(treadmill=True, duration=5.0)
    R = rotation((0, 0, 1), (0, 1, 0))  # Y-up lab, the subject faces +Z
    tr = to_lab(truth, R)
    axes = detect_axes(tr)
    assert axes["treadmill"] is True and "feet" in axes["method"]
    np.testing.assert_allclose(axes["forward"], [0, 0, 1], atol=1e-9)
    out = preprocess(tr)
    assert out.meta["treadmill"] is True and out.n_frames == tr.n_frames
    assert out.meta["cut"]["cut_before_s"] == 0 and "treadmill" in out.meta["cut"]["reason"]
    assert np.abs(out.markers - lowpass(truth).markers).max() < 1e-9


def test_missing_landmarks():
    tr = walk_trial(plates=False)
    no_pelvis = Trial(markers=tr.markers[:, 4:], marker_names=tr.marker_names[4:], point_rate=100, source="x.c3d")
    axes = detect_axes(no_pelvis)  # a cluster-only set still has a direction: the markers' median point moves
    assert "median of all markers" in axes["method"] and axes["forward"] @ [1, 0, 0] > 0.99
    no_feet = Trial(markers=tr.markers[:, :4], marker_names=tr.marker_names[:4], point_rate=100, source="y.c3d")
    with pytest.raises(MissingLandmarkError, match=r"y\.c3d.*LHEE"):
        detect_axes(no_feet)
    still = walk_trial(treadmill=True, plates=True)
    still = Trial(markers=still.markers[:, :5], marker_names=still.marker_names[:5], point_rate=100,
                  plates=still.plates, analog_rate=still.analog_rate, source="z.c3d")  # pelvis + LHEE only
    with pytest.raises(MissingLandmarkError, match=r"z\.c3d.*LTOE"):
        detect_axes(still)


# -- cut_turns ----------------------------------------------------------------------------------------------

def in_progression(tr: Trial) -> Trial:
    tr = tr.copy()
    tr.frame = "progression"
    return tr


def test_cut_turns_keeps_the_straight_part():
    tr = in_progression(walk_trial(duration=6.0, turn_at=3.0))
    tr.start_time_s = 2.0
    tr.events = [Event(2.5, "left", "foot_strike"), Event(7.5, "right", "foot_off")]
    before = tr.copy()
    out = cut_turns(tr)
    assert_unchanged(before, tr)
    cut = out.meta["cut"]
    assert cut["kept_s"][0] == pytest.approx(2.0) and cut["cut_before_s"] == 0
    assert 2.0 + 3.0 <= cut["kept_s"][1] <= 2.0 + 3.5
    assert cut["cut_after_s"] == pytest.approx(6.0 - (cut["kept_s"][1] - 2.0) - 0.01)
    assert "heading beyond" in cut["reason"]
    assert out.n_frames == round((cut["kept_s"][1] - cut["kept_s"][0]) * 100) + 1
    assert out.n_analog == out.n_frames * 10
    assert out.times[0] == pytest.approx(cut["kept_s"][0]) and out.times[-1] == pytest.approx(cut["kept_s"][1])
    assert out.events == [Event(2.5, "left", "foot_strike")] and cut["events_dropped"] == 1
    heading = np.degrees(np.arctan2(*np.diff(pelvis_centre(out)[:, 1::-1], axis=0).T))
    assert np.abs(heading).max() < 30
    assert any(line.startswith("cut_turns: kept") for line in out.log)
    # the whole chain, from a Y-up lab: the same straight part survives, re-aligned on +x
    full = preprocess(to_lab(walk_trial(duration=6.0, turn_at=3.0), rotation(*LABS["Y-up, walking -X"])))
    assert 3.0 <= full.meta["cut"]["kept_s"][1] <= 3.5
    p = pelvis_centre(full)
    assert abs(p[-1, 1] - p[0, 1]) < 0.01 and p[-1, 0] - p[0, 0] > 3.0


def test_cut_turns_start_standing_moves_start_time():
    tr = in_progression(walk_trial(duration=4.0, start_at=1.0))
    out = cut_turns(tr)
    # the heading/speed are averaged over about a stride (0.5 Hz low-pass): a cut is good to ~0.5 s
    assert 0.5 <= out.start_time_s <= 1.1 and out.start_time_s == pytest.approx(out.meta["cut"]["kept_s"][0])
    assert out.meta["cut"]["cut_before_s"] == pytest.approx(out.start_time_s)
    k = int(round(out.start_time_s * 100))
    np.testing.assert_array_equal(out.markers, tr.markers[k:])
    np.testing.assert_array_equal(out.plates[0].force, tr.plates[0].force[k * 10:])
    assert "slower than" in out.meta["cut"]["reason"]


def test_cut_turns_too_short_and_not_moving():
    tr = in_progression(walk_trial(duration=3.0, turn_at=0.6))
    with pytest.raises(InputError, match=r"synthetic\.c3d.*shorter than the 1 s"):
        cut_turns(tr)
    still = in_progression(walk_trial(speed=0.05))
    out = cut_turns(still)
    assert out.n_frames == still.n_frames and "never exceeds" in out.meta["cut"]["reason"]
    with pytest.raises(ValueError, match="progression frame"):
        cut_turns(walk_trial())


# -- real files ---------------------------------------------------------------------------------------------

# file: expected outcome. "walk": level overground walking, pelvis mean height band [m];
# "error": the PipelineError subclass and a phrase of its message.
REAL = {
    "omcs/exampleOverground.c3d": ("walk", (0.5, 0.8)),     # a small subject: the pelvis is at 0.63 m in the raw data
    "c3dorg/gait-pig.c3d": ("walk", (0.7, 1.3)),            # no heel markers: floor from the toes
    "c3dorg/gait-raw.c3d": ("walk", (0.7, 1.3)),
    "c3dorg/Eb015pi.c3d": ("clusters", None),  # cluster markers only: the markers' median point gives the heading
    "c3dorg/newwalk.c3d": ("walk", (0.7, 1.3)),             # pelvis visible 1.1-3.2 s only: the rest is cut
    "gaitalytics/test_small.c3d": ("walk", (0.7, 1.3)),
    "btk/PiG_Motion3_FF.c3d": ("walk", (0.7, 1.3)),         # walks along +y in the lab
    "btk/PiG_Motion-FlatFoot-Full.c3d": ("walk", (0.7, 1.3)),
    "btk/Gait.c3d": ("walk", (0.7, 1.3)),                   # walks along -x; pelvis visible 1.3-3.3 s only
    "opensim/walking2.c3d": ("walk", (0.7, 1.3)),           # RCAL/LCAL heels, RMT2/LMT2 toes
    "gaitkit/figshare_pd_SUB07_off_walk_7.c3d": ("walk", (0.7, 1.3)),  # Y-up; shuffling near the 0.15 m/s threshold
    "gaitkit/fukuchi_WBDS19walkT01.c3d": ("treadmill", (0.7, 1.3)),    # Y-up treadmill
    "pycgm/Movement_trial.c3d": ("stairs", None),           # stair descent, lab origin ~0.15 m above the landing
}


def landmark_or(trial, name):
    return trial.markers[:, trial.marker_names.index(name), :]


def test_real_inventory_is_covered():
    if not SHARED_DATA.is_dir():
        pytest.skip(f"real-data folder {SHARED_DATA} is absent (clone the project beside ../shared)")
    assert {str(p.relative_to(SHARED_DATA)) for p in SHARED_DATA.glob("*/*.c3d")} == set(REAL)


@pytest.mark.parametrize("rel", REAL)
def test_real_files(rel):
    if not SHARED_DATA.is_dir():
        pytest.skip(f"real-data folder {SHARED_DATA} is absent (clone the project beside ../shared)")
    path = SHARED_DATA / rel
    if not path.exists():
        pytest.skip(f"{path} is absent from the real-data folder")
    from pipeline.io.c3d import read_c3d

    trial = read_c3d(path)
    kind, expect = REAL[rel]
    if kind == "error":
        cls, phrase = expect
        with pytest.raises(cls, match=phrase) as info:
            preprocess(trial)
        assert isinstance(info.value, PipelineError) and str(path) in str(info.value)
        return
    out = preprocess(trial)
    if kind == "clusters":
        centre = np.nanmedian(out.markers, axis=1)
        ok = np.isfinite(centre).all(axis=1)
        assert centre[ok][-1, 0] - centre[ok][0, 0] > 1.0                # toward +x
        assert np.nanmean(landmark_or(out, "LFT1")[:, 1]) > np.nanmean(landmark_or(out, "RFT1")[:, 1])  # y left
        assert np.nanmean(centre[:, 2]) > 0.3                            # z up
        return
    json.dumps(out.meta)
    assert out.frame == "progression" and out.n_frames >= out.point_rate * 1.0
    R = np.asarray(out.meta["lab_to_progression"])
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-9)
    assert np.linalg.det(R) == pytest.approx(1.0)
    pelvis = pelvis_centre(out)
    ok = np.isfinite(pelvis).all(axis=1)
    heels = np.stack([landmark(out, n)[:, 2] for n in ("LHEE", "RHEE", "LTOE", "RTOE")
                      if n in _resolved(out)], axis=1)
    assert np.nanmean(pelvis[:, 2]) > np.nanmean(heels) + 0.4             # z is up
    both = ok & np.isfinite(heels).any(axis=1)
    assert both.sum() > 0.5 * out.point_rate and (np.nanmax(heels[both], axis=1) < pelvis[both, 2]).all()
    left, right = [np.nanmean(landmark(out, s + "TOE")[:, 1]) for s in "LR"]
    assert left > right                                                  # y is left
    net = pelvis[ok][-1] - pelvis[ok][0]
    if kind == "treadmill":
        assert out.meta["treadmill"] is True and out.n_frames == trial.n_frames
        assert abs(net[0]) < 0.5
    else:
        assert out.meta["treadmill"] is False
        assert net[0] > 0.5 and abs(net[1]) < 0.2 * net[0]             # toward +x
    if kind == "stairs":
        assert net[2] < -0.5                                             # it goes down
        assert out.meta["floor_height_m"] < -0.05
    else:
        lo, hi = expect
        assert lo <= np.nanmean(pelvis[:, 2]) <= hi
        assert -0.01 <= out.meta["floor_height_m"] <= 0.06


def _resolved(trial):
    from pipeline.io.landmarks import resolve

    return resolve(trial.marker_names)


def test_settings_defaults():
    s = PreprocessSettings()
    assert (s.max_gap_s, s.marker_cutoff_hz, s.plate_cutoff_hz, s.filter_order, s.turn_tolerance_deg,
            s.min_straight_s) == (0.1, 6.0, 25.0, 4, 30.0, 1.0)
