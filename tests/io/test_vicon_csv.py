"""Tests for :mod:`pipeline.io.vicon_csv`: the shared Nexus samples, a synthetic round trip, bad input."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pipeline.errors import InputError, UnitError
from pipeline.io.vicon_csv import read_vicon_csv, write_vicon_csv
from pipeline.trial import Event, ForcePlate, Trial

DATA = Path(__file__).resolve().parents[2].parent / "shared" / "data"
CSV = DATA / "csv"
needs_data = pytest.mark.skipif(not CSV.is_dir(), reason=f"shared sample data not found at {CSV}")


# -- helpers -------------------------------------------------------------------------------------------------

def synthetic_trial(seed: int = 0, *, n_frames: int = 50, point_rate: float = 100.0,
                    analog_rate: float = 1000.0, start_time_s: float = 0.37) -> Trial:
    """A small walking-like trial: 5 markers with gaps, 2 plates at 10x the marker rate, 4 events."""
    rng = np.random.default_rng(seed)
    names = ["LASI", "RASI", "LHEE", "RHEE", "LASI~2"]
    markers = rng.uniform(-2.0, 2.0, size=(n_frames, len(names), 3))
    markers[3:7, 1] = np.nan
    markers[n_frames // 2, 4] = np.nan
    markers[-1, 2] = np.nan
    n = int(n_frames * analog_rate / point_rate)
    t = np.arange(n) / analog_rate
    plates = []
    for k in range(2):
        fz = np.clip(800.0 * np.sin(2 * np.pi * (t - 0.1 * k) / 0.5), 0.0, None)  # loaded half the time
        force = np.column_stack([rng.normal(0, 30, n), rng.normal(0, 30, n), fz])
        moment = rng.normal(0, 20, (n, 3))  # N·m
        cop = np.column_stack([rng.uniform(0, 0.5, n), rng.uniform(0, 0.6, n), np.zeros(n)])
        cop[fz < 20.0] = np.nan
        plates.append(ForcePlate(force=force, moment=moment, cop=cop, corners=np.full((4, 3), np.nan),
                                 name=f"Force Plate #{k + 1}"))
    events = [Event(0.41, "left", "foot_strike"), Event(0.52, "right", "foot_off"),
              Event(0.63, "right", "foot_strike"), Event(0.74, "left", "foot_off")]
    return Trial(markers=markers, marker_names=names, point_rate=point_rate, start_time_s=start_time_s,
                 analog_rate=analog_rate, plates=plates, events=events)


def assert_one_line_error(exc: pytest.ExceptionInfo, path: Path, *words: str) -> None:
    msg = str(exc.value)
    assert isinstance(exc.value, InputError)
    assert str(path) in msg and "\n" not in msg
    for w in words:
        assert w.lower() in msg.lower(), msg


SMALL = """\
Trajectories,,,,,,,,
100,,,,,,,,
,,S:A,,,S:B,,,
Frame,Sub Frame,X,Y,Z,X,Y,Z,
,,mm,mm,mm,mm,mm,mm,
1,0,1,2,3,4,5,6,
2,0,1.5,2.5,3.5,,,,
"""


# -- the shared samples ----------------------------------------------------------------------------------------

@needs_data
def test_nexus_abridged():
    path = CSV / "nexus_abridged.csv"
    trial = read_vicon_csv(path)
    assert trial.point_rate == 100 and trial.analog_rate == 300 and trial.start_time_s == 0.0
    assert trial.marker_names == ["HV", "CM_E", "CL_E", "ELAST_DP"]
    assert trial.markers.shape == (2, 4, 3)
    assert np.isnan(trial.markers[:, 1]).all() and np.isnan(trial.markers[:, 3]).all()  # gaps
    # first Trajectories data row, checked against the raw text [mm → m]
    lines = path.read_text().splitlines()
    row = lines[lines.index(next(l for l in lines if l.startswith("Trajectories"))) + 5].split(",")
    assert row[:2] == ["1", "0"]
    np.testing.assert_allclose(trial.markers[0, 0], [float(v) / 1000 for v in row[2:5]], rtol=0, atol=1e-12)
    assert [p.name for p in trial.plates] == ["Imported AMTI OR6 Series Force Plate #1",
                                              "Imported AMTI OR6 Series Force Plate #2"]
    for p in trial.plates:
        assert p.force.shape == p.moment.shape == p.cop.shape == (6, 3)  # 2 frames x 300/100
        assert np.isnan(p.corners).all() and p.corners.shape == (4, 3) and p.type == 0
        assert np.isnan(p.cop).all()  # the abridged plates are never loaded
    assert trial.n_analog == 6
    assert any("mm → m" in line for line in trial.log)
    assert any("N.mm → N·m" in line for line in trial.log)
    assert any("EMG2000" in line for line in trial.log)
    assert trial.frame == "lab" and trial.source == str(path) and len(trial.sha256) == 64


@needs_data
def test_pyomeca_markers():
    trial = read_vicon_csv(CSV / "pyomeca_markers.csv")
    assert trial.plates == [] and trial.analog_rate == 0 and trial.point_rate == 100
    assert trial.markers.shape == (580, 51, 3)
    assert all(":" not in n for n in trial.marker_names)
    assert "ASISr" in trial.marker_names and "gauche_ext" in trial.marker_names
    assert np.isnan(trial.markers).any()
    np.testing.assert_allclose(trial.markers[0, 0], [0.0441628, -0.276862, 0.675697], atol=1e-12)
    assert any("prefix" in line for line in trial.log)


@needs_data
def test_pyomeca_analogs_has_no_trajectories():
    path = CSV / "pyomeca_analogs.csv"
    with pytest.raises(InputError) as exc:
        read_vicon_csv(path)
    assert_one_line_error(exc, path, "Trajectories")


# -- round trip ----------------------------------------------------------------------------------------------

def check_same(a: Trial, b: Trial) -> None:
    assert b.marker_names == a.marker_names
    assert b.point_rate == a.point_rate and b.analog_rate == a.analog_rate
    assert b.start_time_s == pytest.approx(a.start_time_s, abs=1e-12)
    assert b.markers.shape == a.markers.shape
    assert (np.isnan(b.markers) == np.isnan(a.markers)).all()
    np.testing.assert_allclose(b.markers, a.markers, rtol=0, atol=1e-5)
    assert len(b.plates) == len(a.plates)
    for pa, pb in zip(a.plates, b.plates):
        assert pb.name == pa.name
        np.testing.assert_allclose(pb.force, pa.force, rtol=0, atol=0.1)
        np.testing.assert_allclose(pb.moment, pa.moment, rtol=0, atol=1e-4)
        assert (np.isnan(pb.cop) == np.isnan(pa.cop)).all()
        np.testing.assert_allclose(pb.cop, pa.cop, rtol=0, atol=1e-5)
    assert len(b.events) == len(a.events)
    for ea, eb in zip(a.events, b.events):
        assert (eb.side, eb.kind) == (ea.side, ea.kind) and eb.time_s == pytest.approx(ea.time_s, abs=1e-6)


def test_round_trip(tmp_path):
    trial = synthetic_trial()
    path = tmp_path / "trial.csv"
    write_vicon_csv(trial, path)
    back = read_vicon_csv(path)
    check_same(trial, back)
    assert back.n_analog == 500
    text = path.read_text()
    assert text.startswith("Devices") and "\n\nTrajectories" in text and "\n\nEvents" in text
    assert "Subject:LASI" in text and "Subject:LASI~2" in text
    assert text.split("\n\nTrajectories")[1].splitlines()[5].startswith("38,0,")  # 0.37 s at 100 Hz


def test_writer_is_deterministic_and_atomic(tmp_path):
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    write_vicon_csv(synthetic_trial(3), a)
    write_vicon_csv(synthetic_trial(3), b)
    assert a.read_bytes() == b.read_bytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.csv", "b.csv"]  # no temporary left behind


def test_semicolon_delimiter(tmp_path):
    trial = synthetic_trial(1)
    comma, semi = tmp_path / "comma.csv", tmp_path / "semi.csv"
    write_vicon_csv(trial, comma)
    semi.write_text(comma.read_text().replace(",", ";"))
    a, b = read_vicon_csv(comma), read_vicon_csv(semi)
    check_same(a, b)
    np.testing.assert_array_equal(a.markers, b.markers)


def test_markers_only_and_subject(tmp_path):
    trial = synthetic_trial(2)
    trial.plates, trial.analog_rate, trial.events = [], 0.0, []
    path = tmp_path / "m.csv"
    write_vicon_csv(trial, path, subject="Angelica")
    text = path.read_text()
    assert text.startswith("Trajectories") and "Angelica:RHEE" in text and "Events" not in text
    check_same(trial, read_vicon_csv(path))


def test_force_on_plate_is_negated(tmp_path):
    trial = synthetic_trial(4)
    for p in trial.plates:
        p.force, p.moment = -p.force, -p.moment  # as an export giving the force applied to the plate
    path = tmp_path / "neg.csv"
    write_vicon_csv(trial, path)
    back = read_vicon_csv(path)
    for pa, pb in zip(synthetic_trial(4).plates, back.plates):
        np.testing.assert_allclose(pb.force, pa.force, atol=0.1)
        np.testing.assert_allclose(pb.moment, pa.moment, atol=1e-4)
        assert np.nanmedian(pb.force[pb.force[:, 2] != 0, 2]) > 0
    assert any("negated" in line for line in back.log)


def test_writer_rejects_non_integer_rate_ratio(tmp_path):
    trial = synthetic_trial(n_frames=12, analog_rate=1000.0, point_rate=120.0)
    trial.plates = [ForcePlate(force=p.force[:100], moment=p.moment[:100], cop=p.cop[:100],
                               corners=p.corners) for p in trial.plates]
    with pytest.raises(ValueError, match="integer multiple"):
        write_vicon_csv(trial, tmp_path / "x.csv")
    assert not (tmp_path / "x.csv").exists()


# -- structural variants --------------------------------------------------------------------------------------

def test_skipped_sections_events_and_short_rows(tmp_path):
    text = ("Events\nSubject,Context,Name,Time (s),Description\nS,Left,Foot Strike,0.01,\n"
            "S,General,Event,0.02,\nS,Right,Foot Off,oops,\n\n"
            + SMALL + "\nModel Outputs,,\n100,,\n,,S:LKneeAngles\nFrame,Sub Frame,X\n,,deg\n1,0,5\n")
    path = tmp_path / "v.csv"
    path.write_text(text)
    trial = read_vicon_csv(path)
    assert trial.marker_names == ["A", "B"]
    np.testing.assert_allclose(trial.markers[1, 0], [0.0015, 0.0025, 0.0035])
    assert np.isnan(trial.markers[1, 1]).all()  # short / empty trailing cells are gaps
    assert trial.events == [Event(0.01, "left", "foot_strike")]
    assert any("Model Outputs" in line for line in trial.log)
    assert sum("ignored" in line and "line" in line for line in trial.log) == 2


def test_devices_fewer_frames_padded_and_no_cop(tmp_path):
    text = ("Devices,,,,,,,\n200,,,,,,,\n,,Plate #1 - Force,,,Plate #1 - Moment,,\n"
            "Frame,Sub Frame,Fx,Fy,Fz,Mx,My,Mz\n,,N,N,N,Nmm,Nmm,Nmm\n"
            "1,0,1,2,700,1000,0,0\n1,1,1,2,710,2000,0,0\n2,0,1,2,720,3000,0,0\n\n" + SMALL)
    path = tmp_path / "d.csv"
    path.write_text(text)
    trial = read_vicon_csv(path)
    (plate,) = trial.plates
    assert trial.analog_rate == 200 and plate.name == "Plate #1" and plate.force.shape == (4, 3)
    np.testing.assert_allclose(plate.force[:3, 2], [700, 710, 720])
    assert np.isnan(plate.force[3]).all()
    np.testing.assert_allclose(plate.moment[:3, 0], [1.0, 2.0, 3.0])
    assert np.isnan(plate.cop).all()
    assert any("padded" in line for line in trial.log) and any("no CoP" in line for line in trial.log)


def test_units_in_metres_and_newton_metres(tmp_path):
    path = tmp_path / "m.csv"
    path.write_text(SMALL.replace("mm", "m"))
    trial = read_vicon_csv(path)
    np.testing.assert_allclose(trial.markers[0], [[1, 2, 3], [4, 5, 6]])
    assert not any("→" in line for line in trial.log)


def test_truncations_raise_only_input_error(tmp_path):
    path = tmp_path / "t.csv"
    write_vicon_csv(synthetic_trial(5, n_frames=6), path)
    data = path.read_bytes()
    for cut in range(1, len(data), max(1, len(data) // 60)):
        part = tmp_path / "part.csv"
        part.write_bytes(data[:cut])
        try:
            read_vicon_csv(part)
        except InputError as e:
            assert "\n" not in str(e) and str(part) in str(e)


# -- bad input -----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("name, content, words", [
    ("empty.csv", b"", ["empty"]),
    ("blank.csv", b"\n  \n", ["empty"]),
    ("binary.csv", bytes(range(256)) * 8, ["not a Vicon Nexus CSV"]),
    ("garbage.csv", np.random.default_rng(0).integers(1, 256, 3000, dtype=np.uint8).tobytes(), ["not a"]),
    ("no_traj.csv", b"Devices,,\n100,,\n,,EMG - Voltage\nFrame,Sub Frame,A\n,,V\n1,0,0.1\n", ["no Trajectories"]),
    ("text.csv", b"hello,world\n1,2\n", ["not a Vicon Nexus CSV"]),
    ("cell.csv", SMALL.replace("1.5,2.5", "1.5,abc").encode(), ["line 7", "column 4", "abc", "not a number"]),
    ("cut.csv", SMALL.split("1,0,")[0].encode(), ["no data rows", "Trajectories"]),
    ("cut_header.csv", SMALL.split("Frame")[0].encode(), ["Trajectories", "truncated"]),
    ("rate.csv", SMALL.replace("100,", "fast,").encode(), ["sample rate", "fast"]),
])
def test_bad_input(tmp_path, name, content, words):
    path = tmp_path / name
    path.write_bytes(content)
    with pytest.raises(InputError) as exc:
        read_vicon_csv(path)
    assert_one_line_error(exc, path, *words)


def test_unknown_unit(tmp_path):
    path = tmp_path / "furlong.csv"
    path.write_text(SMALL.replace(",,mm,mm,mm,mm", ",,furlong,mm,mm,mm"))
    with pytest.raises(UnitError) as exc:
        read_vicon_csv(path)
    assert_one_line_error(exc, path, "furlong", "unknown unit", "column 3")


def test_wrong_kind_of_unit(tmp_path):
    path = tmp_path / "n.csv"
    path.write_text(SMALL.replace(",,mm,mm,mm,mm", ",,N,mm,mm,mm"))
    with pytest.raises(UnitError) as exc:
        read_vicon_csv(path)
    assert_one_line_error(exc, path, "length")


def test_missing_file_and_directory(tmp_path):
    with pytest.raises(InputError) as exc:
        read_vicon_csv(tmp_path / "nope.csv")
    assert_one_line_error(exc, tmp_path / "nope.csv", "not found")
    with pytest.raises(InputError) as exc:
        read_vicon_csv(tmp_path)
    assert_one_line_error(exc, tmp_path)


def test_trajectories_without_markers(tmp_path):
    path = tmp_path / "nomarkers.csv"
    path.write_text("Trajectories\n100\nnames,,\nFrame,Sub Frame\n,,\n1,0\n")
    with pytest.raises(InputError) as exc:
        read_vicon_csv(path)
    assert_one_line_error(exc, path, "no markers")


def _full_export(trial, path):
    """What Nexus writes when every output is ticked: Devices, Joints, Model Outputs, Segments and Trajectories,
    the Trajectories section ending in a 'Trajectory Count' column (the markers seen in each frame)."""
    write_vicon_csv(trial, path)
    text = path.read_text()
    head, traj = text.split("\n\nTrajectories", 1)
    traj, events = traj.split("\n\nEvents", 1) if "\n\nEvents" in traj else (traj, None)
    rows = ("Trajectories" + traj).splitlines()
    seen = np.isfinite(trial.markers).all(axis=2).sum(axis=1)
    rows[2] += ",Trajectory Count"
    rows[3] += ","
    rows[4] += ","
    rows[5:] = [r + f",{n}" for r, n in zip(rows[5:], seen)]
    n = trial.n_frames

    def section(title, groups, comps, units):
        lines = [title, f"{trial.point_rate:g}", ",," + ",".join(g + "," * (len(comps) - 1) for g in groups),
                 "Frame,Sub Frame," + ",".join(comps * len(groups)), ",," + ",".join(units * len(groups))]
        lines += [f"{k + 1},0," + ",".join("0.5" for _ in range(len(comps) * len(groups))) for k in range(n)]
        return "\n".join(lines)

    parts = [head,
             section("Joints", ["Subject:LHip", "Subject:LKnee"], ["RX", "RY", "RZ", "TX", "TY", "TZ"],
                     ["deg"] * 3 + ["mm"] * 3),
             section("Model Outputs", ["Subject:LAnkleAngles", "Subject:LHipMoment"], ["X", "Y", "Z"],
                     ["deg"] * 3),
             section("Segments", ["Subject:LFemur"], ["RX", "RY", "RZ", "TX", "TY", "TZ"], ["deg"] * 3 + ["mm"] * 3),
             "\n".join(rows)]
    path.write_text("\n\n".join(parts) + ("\n\nEvents" + events if events else "\n"))
    return path


def test_a_full_nexus_export_is_read(tmp_path):
    """A full export was refused at its Trajectories header ('Trajectory Count' has no X/Y/Z)."""
    trial = synthetic_trial(2)
    trial.start_time_s = 0.0
    plain = tmp_path / "plain.csv"
    write_vicon_csv(trial, plain)
    full = read_vicon_csv(_full_export(trial, tmp_path / "full.csv"))
    check_same(read_vicon_csv(plain), full)
    assert any("'Trajectory Count' is not a marker" in line for line in full.log)
    for title in ("Joints", "Model Outputs", "Segments"):
        assert any(f"skipped the '{title}' section" in line for line in full.log)


def test_derived_single_component_columns_are_ignored_with_a_note(tmp_path, caplog):
    """A full Nexus export whose Trajectories also hold derived outputs (a one-column ``Magnitude( X )``
    group per marker after the XYZ ones): the markers are read as without them, with one note."""
    import logging

    from pipeline.io.c3d import read_c3d
    from pipeline.io.vicon_csv import read_vicon_csv, write_vicon_csv
    from tests.conftest import ROOT

    t = read_c3d(ROOT / "raw" / "S01_normal_01.c3d")
    plain, mixed = tmp_path / "plain.csv", tmp_path / "mixed.csv"
    write_vicon_csv(t, plain)
    lines = plain.read_text().splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.startswith("Trajectories"))
    end = next((i for i in range(start + 1, len(lines)) if not lines[i].strip(", ")), len(lines))
    extra = {start + 2: ",Subject:LASI,Subject:RASI", start + 3: ",Magnitude( X ),Magnitude( X )",
             start + 4: ",mm,mm"}
    out = [ln + extra.get(i, ",," if start < i < end and i > start + 4 else ",,") if start <= i < end else ln
           for i, ln in enumerate(lines)]
    for i in range(start + 5, end):
        out[i] = lines[i] + ",1.5,2.5"
    mixed.write_text("\n".join(out) + "\n")
    a = read_vicon_csv(plain)
    with caplog.at_level(logging.INFO):
        b = read_vicon_csv(mixed)
    assert b.marker_names == a.marker_names
    assert np.array_equal(a.markers, b.markers, equal_nan=True)
    assert any("derived column group" in ln and "Magnitude" in ln for ln in b.log)
