"""C3D reader on every real file of ../shared/data (INVENTORY.md) and on hand-made bad input."""
from __future__ import annotations

import numpy as np
import pytest
import ezc3d

from conftest import shared_file
from pipeline.errors import InputError
from pipeline.io.c3d import plate_frame, read_c3d, write_c3d
from pipeline.trial import Event, ForcePlate, Trial

# file: (point rate, analog rate, frames, points in file, plates declared, plates wired, labelled events)
INVENTORY = {
    "omcs/exampleOverground.c3d": (100, 2400, 459, 85, 2, 2, 5),
    "c3dorg/gait-pig.c3d": (50, 800, 142, 77, 2, 2, 9),
    "c3dorg/gait-raw.c3d": (50, 800, 142, 27, 2, 2, 0),
    "c3dorg/Eb015pi.c3d": (50, 200, 450, 26, 2, 2, 0),
    "c3dorg/newwalk.c3d": (60, 960, 360, 25, 2, 2, 0),
    "gaitalytics/test_small.c3d": (100, 1000, 337, 191, 4, 4, 13),
    "btk/PiG_Motion3_FF.c3d": (100, 1000, 293, 97, 3, 3, 12),
    "btk/PiG_Motion-FlatFoot-Full.c3d": (100, 1000, 315, 193, 2, 2, 12),
    "btk/Gait.c3d": (100, 1000, 487, 33, 2, 2, 0),
    "opensim/walking2.c3d": (250, 2000, 1249, 44, 2, 2, 0),
    "gaitkit/figshare_pd_SUB07_off_walk_7.c3d": (150, 450, 2371, 71, 7, 6, 57),  # 7 declared, 6 wired
    "gaitkit/fukuchi_WBDS19walkT01.c3d": (150, 300, 4500, 22, 2, 2, 123),
    "pycgm/Movement_trial.c3d": (120, 1080, 323, 239, 4, 4, 0),
}


# Fukuchi labels every event twice (RHS and RON at the same instant, LTO and LOFF, …): kept once
DUPLICATE_EVENTS = {"gaitkit/fukuchi_WBDS19walkT01.c3d": 61}
# the first two labelled events (capture time [s], side, kind). FlatFoot-Full stores EVENT:TIMES flat, as
# (minutes, seconds) pairs; read as pairs its events fall inside the capture (1.47-4.62 s), unlike the
# INVENTORY's listing (0.000 s and 93.9 s …), which split the array the wrong way.
FIRST_EVENTS = {
    "omcs/exampleOverground.c3d": [(1.195, "right", "foot_strike"), (1.3, "left", "foot_off")],
    "c3dorg/gait-pig.c3d": [(0.57, "left", "foot_strike"), (1.036, "right", "foot_strike")],
    "gaitalytics/test_small.c3d": [(2.5, "right", "foot_off"), (2.89, "right", "foot_strike")],
    "btk/PiG_Motion3_FF.c3d": [(7.31, "right", "foot_strike"), (7.43, "left", "foot_off")],
    "btk/PiG_Motion-FlatFoot-Full.c3d": [(1.53, "right", "foot_strike"), (2.02, "left", "foot_strike")],
    "gaitkit/figshare_pd_SUB07_off_walk_7.c3d": [(0.18, "right", "foot_off"), (0.46, "right", "foot_strike")],
    "gaitkit/fukuchi_WBDS19walkT01.c3d": [(0.473, "right", "foot_strike"), (1.047, "left", "foot_off")],
}


@pytest.mark.parametrize("rel", sorted(INVENTORY))
def test_real_file_matches_inventory(rel):
    rate, arate, frames, points, _declared, wired, n_events = INVENTORY[rel]  # noqa: F841
    t = read_c3d(shared_file(rel))
    assert t.point_rate == rate
    assert t.analog_rate == arate
    assert t.n_frames == frames
    assert t.meta["n_points_in_file"] == points
    assert len(t.plates) == wired and t.meta["n_plates_declared"] == _declared
    assert t.meta["n_event_labels"] == n_events
    assert len(t.events) == n_events - DUPLICATE_EVENTS.get(rel, 0)
    if rel in FIRST_EVENTS:
        assert [(round(e.time_s, 3), e.side, e.kind) for e in t.events[:2]] == FIRST_EVENTS[rel]
    span = (t.start_time_s - 0.5, t.start_time_s + t.duration_s + 0.5)
    assert all(span[0] <= e.time_s <= span[1] for e in t.events), "labelled events outside the capture"
    assert all(":" not in n for n in t.marker_names)
    assert len(set(t.marker_names)) == len(t.marker_names)
    assert t.n_analog == frames * arate // rate
    # markers in metres: a walking lab spans metres, not kilometres
    finite = t.markers[np.isfinite(t.markers)]
    assert 0.1 < np.percentile(np.abs(finite), 95) < 20
    for p in t.plates:
        # under a real load (> 200 N) the CoP lies on the plate (a few cm of slack for edge contacts)
        ok = np.isfinite(p.cop[:, 0]) & (np.linalg.norm(p.force, axis=1) > 200)
        if ok.any():
            lo, hi = p.corners.min(0) - 0.05, p.corners.max(0) + 0.05
            assert np.all((p.cop[ok] >= lo) & (p.cop[ok] <= hi))


def test_event_times_are_capture_times():
    """INVENTORY: omcs events Right Foot Strike 1.195, Left Foot Off 1.300 … (first frame 2 at 100 Hz)."""
    t = read_c3d(shared_file("omcs/exampleOverground.c3d"))
    assert t.start_time_s == pytest.approx(0.01)
    got = [(round(e.time_s, 3), e.side, e.kind) for e in t.events]
    assert got == [(1.195, "right", "foot_strike"), (1.3, "left", "foot_off"), (1.71, "left", "foot_strike"),
                   (1.8, "right", "foot_off"), (2.17, "right", "foot_strike")]


def test_abbreviated_event_labels():
    t = read_c3d(shared_file("gaitkit/figshare_pd_SUB07_off_walk_7.c3d"))
    assert t.events[0] == Event(pytest.approx(0.18, abs=1e-3), "right", "foot_off")
    assert {e.kind for e in t.events} == {"foot_strike", "foot_off"}
    assert any("not wired" in line for line in t.log)


def test_prefixed_and_duplicated_labels():
    t = read_c3d(shared_file("c3dorg/gait-pig.c3d"))
    assert "RKNE" in t.marker_names and "LHipAngles" not in t.marker_names
    t = read_c3d(shared_file("c3dorg/newwalk.c3d"))
    assert "RANK" in t.marker_names and "RANK~2" in t.marker_names


def _hand_cop(path, k, threshold=20.0):
    """CoP of plate k from its raw type-2 channels, the plate ORIGIN and corners, by the textbook formulas.

    The sensor origin O sits below the surface centre S; ORIGIN relates them in plate axes.
    Moment about S: M_S = M_O + (O - S) × F. CoP on the surface: (-M_Sy / F_z, M_Sx / F_z) in plate axes.
    """
    c = ezc3d.c3d(str(path))
    p = c["parameters"]["FORCE_PLATFORM"]
    ch = np.asarray(p["CHANNEL"]["value"])[:6, k] - 1
    a = c["data"]["analogs"][0][ch].T  # [N, 6] N and N·mm, plate axes
    origin = np.asarray(p["ORIGIN"]["value"], float)[:, k]
    # C3D writers disagree on ORIGIN's direction; the transducer is always below the surface, so a positive
    # z means the vector points from the surface to the transducer (O - S), a negative one the reverse.
    s_minus_o = -origin if origin[2] > 0 else origin
    F, M_o = a[:, :3], a[:, 3:]
    M_s = M_o + np.cross(-s_minus_o, F)
    with np.errstate(invalid="ignore", divide="ignore"):
        local = np.column_stack([-M_s[:, 1] / F[:, 2], M_s[:, 0] / F[:, 2], np.zeros(len(F))])
    corners = np.asarray(p["CORNERS"]["value"], float)[:, :, k].T
    R = plate_frame(corners)
    cop = (local @ R.T + corners.mean(0)) * 1e-3
    cop[np.abs(F[:, 2]) < threshold] = np.nan
    return cop


# every file whose plates are type 2 and not re-zeroed by the reader (FORCE_PLATFORM:ZERO changes the wrench)
@pytest.mark.parametrize("rel", ["omcs/exampleOverground.c3d", "btk/PiG_Motion3_FF.c3d",
                                 "btk/PiG_Motion-FlatFoot-Full.c3d", "gaitalytics/test_small.c3d",
                                 "opensim/walking2.c3d", "pycgm/Movement_trial.c3d", "c3dorg/Eb015pi.c3d"])
def test_cop_matches_hand_computation(rel):
    path = shared_file(rel)
    t = read_c3d(path)
    for k, plate in enumerate(t.plates):
        if any(line.startswith(f"{plate.name}: offset") for line in t.log):
            continue  # re-zeroed by the reader: its wrench is no longer the raw channels'
        hand = _hand_cop(path, k)
        both = np.isfinite(hand[:, 0]) & np.isfinite(plate.cop[:, 0])
        if not both.any():
            continue
        assert np.max(np.abs(hand[both] - plate.cop[both])) < 1e-3  # 1 mm


def _toy_trial(n=100, rate=100.0, arate=1000.0):
    rng = np.random.default_rng(0)
    markers = rng.normal(size=(n, 3, 3)) * 0.1 + [0, 0, 1.0]
    markers[10:13, 1] = np.nan
    N = int(n * arate / rate)
    t = np.arange(N) / arate
    corners = np.array([[0.5, 0.25, 0], [-0.5, 0.25, 0], [-0.5, -0.25, 0], [0.5, -0.25, 0]])
    force = np.column_stack([10 * np.sin(t), 5 * np.cos(t), 600 + 50 * np.sin(3 * t)])
    cop_true = np.column_stack([0.1 * np.sin(2 * t), 0.05 * np.cos(t), np.zeros(N)])
    tz = 2.0 * np.sin(t)
    moment = np.cross(cop_true, force) + tz[:, None] * [0, 0, 1]
    plate = ForcePlate(force=force, moment=moment, cop=cop_true.copy(), corners=corners,
                       origin=np.array([0.001, -0.002, 0.04]), type=2, name="plate 1")
    return Trial(markers=markers, marker_names=["LASI", "RASI", "SACR"], point_rate=rate, start_time_s=0.5,
                 analog_rate=arate, plates=[plate], events=[Event(0.7, "left", "foot_strike"),
                                                              Event(0.9, "right", "foot_off")])


def test_write_then_read_round_trip(tmp_path):
    t = _toy_trial()
    out = tmp_path / "toy.c3d"
    write_c3d(t, out, subject_prefix="Sub01:")
    r = read_c3d(out)
    assert r.marker_names == t.marker_names
    assert np.allclose(r.markers, t.markers, atol=1e-6, equal_nan=True)
    assert r.start_time_s == pytest.approx(0.5)
    assert r.point_rate == 100 and r.analog_rate == 1000
    assert np.allclose(r.plates[0].force, t.plates[0].force, atol=1e-3)
    assert np.allclose(r.plates[0].moment, t.plates[0].moment, atol=1e-5)
    assert np.allclose(r.plates[0].cop, t.plates[0].cop, atol=1e-6)
    assert [(e.side, e.kind) for e in r.events] == [("left", "foot_strike"), ("right", "foot_off")]
    assert [e.time_s for e in r.events] == pytest.approx([0.7, 0.9], abs=1e-5)


@pytest.mark.parametrize("content, problem", [
    (b"", "empty file"),
    (b"hello, this is not a c3d file" * 100, "not a C3D"),
    (b"\x02\x50" + b"\x00" * 100, "truncated"),
])
def test_bad_files(tmp_path, content, problem):
    f = tmp_path / "bad.c3d"
    f.write_bytes(content)
    with pytest.raises(InputError) as e:
        read_c3d(f)
    assert problem in str(e.value) and str(f) in str(e.value) and "\n" not in str(e.value)


def _default_c3d() -> bytearray:
    from tests.conftest import ROOT

    return bytearray((ROOT / "raw" / "S01_normal_01.c3d").read_bytes())


@pytest.mark.parametrize("rate, words", [(-100.0, "POINT:RATE is -100"), (float("nan"), "POINT:RATE is nan"),
                                         (0.0, "POINT:RATE is 0")])
def test_a_header_rate_that_is_no_rate_is_named(tmp_path, rate, words):
    """ezc3d read a negative or NaN rate as a negative size: 'unreadable C3D (vector::_M_default_append)'."""
    import struct

    data = _default_c3d()
    data[20:24] = struct.pack("<f", rate)   # header words 11-12 (the file is Intel)
    f = tmp_path / "rate.c3d"
    f.write_bytes(bytes(data))
    with pytest.raises(InputError, match=words):
        read_c3d(f)


@pytest.mark.parametrize("magic, kind", [(b"\x89PNG\r\n\x1a\n", "a PNG image"), (b"%PDF-1.4\n", "a PDF document")])
def test_another_format_is_named(tmp_path, magic, kind):
    """A PNG's second byte is 'P' (0x50), the C3D signature: it was called a truncated C3D."""
    f = tmp_path / "image.c3d"
    f.write_bytes(magic + bytes(range(256)) * 8)
    with pytest.raises(InputError, match=f"not a C3D file \\({kind}\\)"):
        read_c3d(f)


def test_truncated_real_file(tmp_path):
    src = shared_file("omcs/exampleOverground.c3d").read_bytes()
    f = tmp_path / "cut.c3d"
    f.write_bytes(src[: len(src) // 2])
    with pytest.raises(InputError, match="truncated"):
        read_c3d(f)


def test_missing_file(tmp_path):
    with pytest.raises(InputError, match="not found"):
        read_c3d(tmp_path / "nope.c3d")


@pytest.mark.parametrize("byte, bit", [(1011, 5), (1014, 3), (949, 2)])
def test_a_file_that_crashes_the_reader_is_one_error(tmp_path, capsys, byte, bit):
    """One flipped bit in the parameter section (found by flipping bits of a default C3D) makes ezc3d crash
    inside its constructor (SIGSEGV) with this build: the stage still ends with exit 2 and one line, and writes
    nothing. Whatever another ezc3d does with the file, the stage ends with 0 or 2, never a crash."""
    import os
    import signal

    import ezc3d

    from stages import ingest as ingest_stage

    from tests.conftest import ROOT

    data = bytearray((ROOT / "raw" / "S01_normal_01.c3d").read_bytes())
    data[byte] ^= 1 << bit
    bad = tmp_path / "flipped.c3d"
    bad.write_bytes(bytes(data))
    pid = os.fork()
    if pid == 0:   # does this ezc3d crash on it?
        import faulthandler

        faulthandler.disable()
        os.close(2)
        try:
            ezc3d.c3d(str(bad))
        except Exception:
            pass
        os._exit(0)
    _, status = os.waitpid(pid, 0)
    crashes = os.WIFSIGNALED(status) and os.WTERMSIG(status) == signal.SIGSEGV
    code = ingest_stage.cli(["-q", str(bad), "-o", str(tmp_path / "t.npz")])
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert code in (0, 2)
    if crashes:
        assert code == 2 and len(err) == 1 and err[0].startswith(f"error: {bad}: unreadable C3D (the C3D reader crashed")
        assert not (tmp_path / "t.npz").exists() and not list(tmp_path.glob(".*"))
