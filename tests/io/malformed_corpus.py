"""A corpus of malformed lab files, built from the committed default data only (issue 17).

:func:`build_corpus` writes, under a (temporary) folder, one sub-folder per case holding the damaged input, and
returns the :class:`Case` list. Every file is made from ``raw/S01_normal_04.c3d`` (the shortest default C3D) or
``raw/S01_normal_03.csv`` (its Nexus CSV export): bit flips (header, parameter section, data section),
truncations, lying units, impossible samples, broken CSVs, files that are not C3D at all, a broken
``POINT:RATE``, and hostile ``-o`` paths for the ingest, events and strides stages. Nothing else is read: the
corpus is hermetic, and the same seeds give the same bytes.

Outputs of a case go beside its input: ``trial.npz`` (+ ``trial.json``), ``events.json``, ``strides.json``
(+ ``strides.npz``) unless :attr:`Case.outputs` names another ``-o`` for a stage (the hostile cases).
"""
from __future__ import annotations

import os
import re
import struct
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
RAW = ROOT / "raw"
BASE_C3D = RAW / "S01_normal_04.c3d"   # the shortest default C3D (350 frames)
BASE_CSV = RAW / "S01_normal_03.csv"   # Nexus CSV export of S01_normal_03
HEIGHT_M, MASS_KG = 1.85, 76.0         # subject S01 of raw/trials.toml

STAGES = ("ingest", "events", "strides")
DEFAULT_OUT = {"ingest": "trial.npz", "events": "events.json", "strides": "strides.json"}
EXPECTS = ("any", "refused", "processed")


@dataclass(frozen=True)
class Case:
    """One malformed input.

    ``expect``: ``"processed"`` (every stage must succeed), ``"refused"`` (the stage ``refuse_at`` must exit 2,
    the stages before it 0) or ``"any"`` (0 or 2, plausible figures on 0). ``outputs``: stage → the ``-o`` path
    given to it, where it is not the default beside the input. ``words``: what the error line must contain.
    """

    name: str
    path: Path
    kind: str
    expect: str = "any"
    note: str = ""
    refuse_at: str | None = None
    outputs: dict = field(default_factory=dict)
    words: tuple[str, ...] = ()   # what the refusal must say, in the user's words

    def __post_init__(self):
        assert self.expect in EXPECTS, self.expect
        assert self.refuse_at is None or (self.refuse_at in STAGES and self.expect == "refused")

    @property
    def folder(self) -> Path:
        return self.path.parent

    def out(self, stage: str) -> Path:
        """The ``-o`` given to ``stage``."""
        return Path(self.outputs.get(stage, self.folder / DEFAULT_OUT[stage]))

    @property
    def hostile(self) -> bool:
        return bool(self.outputs)


# -- C3D byte layout -----------------------------------------------------------------------------------------

def _u16(buf, off: int) -> int:
    return struct.unpack_from("<H", buf, off)[0]


def c3d_layout(buf: bytes) -> dict:
    """Byte offsets of a little-endian (Intel) C3D: parameter start, data start, and each parameter's data."""
    param_start = (buf[0] - 1) * 512
    data_start = (_u16(buf, 16) - 1) * 512            # header word 9: first block of the data section
    assert buf[param_start + 3] == 84, "the default data are Intel C3Ds"
    nblocks = buf[param_start + 2]
    end = param_start + 512 * nblocks
    groups, params = {}, {}
    pos = param_start + 4
    while pos < end:
        nlen = struct.unpack_from("<b", buf, pos)[0]
        gid = struct.unpack_from("<b", buf, pos + 1)[0]
        if nlen == 0:
            break
        n = abs(nlen)
        name = buf[pos + 2:pos + 2 + n].decode("ascii")
        p = pos + 2 + n
        nxt = struct.unpack_from("<h", buf, p)[0]
        body = p + 2
        if gid < 0:
            groups[-gid] = name
        else:
            typ = struct.unpack_from("<b", buf, body)[0]
            nd = buf[body + 1]
            dims = list(buf[body + 2:body + 2 + nd])
            params[(gid, name)] = (body + 2 + nd, typ, dims)
        if nxt == 0:
            break
        pos = p + nxt
    by_name = {(groups.get(g, str(g)), n): v for (g, n), v in params.items()}
    return {"param_start": param_start, "param_end": end, "data_start": data_start, "params": by_name}


def _flip(buf: bytes, lo: int, hi: int, seed: int) -> tuple[bytes, str]:
    rs = np.random.RandomState(seed)
    out = bytearray(buf)
    flips = []
    for _ in range(rs.randint(1, 4)):
        pos, bit = int(rs.randint(lo, hi)), int(rs.randint(0, 8))
        out[pos] ^= 1 << bit
        flips.append(f"byte {pos} bit {bit}")
    return bytes(out), ", ".join(flips)


# -- CSV text ------------------------------------------------------------------------------------------------

def _csv_lines(text: str) -> list[str]:
    return text.splitlines(keepends=True)


def _traj_rows(lines: list[str]) -> tuple[int, int, int]:
    """Index of the Trajectories title line, of its units row, and one past its last data row."""
    t = next(i for i, ln in enumerate(lines) if ln.split(",")[0].strip() == "Trajectories")
    units = t + 4
    end = units + 1
    while end < len(lines) and lines[end].strip(", \r\n"):
        end += 1
    return t, units, end


def _map_traj_values(lines: list[str], fn) -> list[str]:
    """Apply ``fn(row_index, col_index, value)`` to every non-empty coordinate cell of the Trajectories data."""
    _, units, end = _traj_rows(lines)
    out = list(lines)
    for r in range(units + 1, end):
        body = out[r].rstrip("\r\n")
        eol = out[r][len(body):]
        cells = body.split(",")
        for c in range(2, len(cells)):
            if cells[c].strip():
                cells[c] = fn(r - units - 1, c, cells[c])
        out[r] = ",".join(cells) + eol
    return out


# -- the builder ---------------------------------------------------------------------------------------------

class _Builder:
    def __init__(self, dst: Path):
        self.dst = Path(dst)
        self.cases: list[Case] = []
        self.c3d = BASE_C3D.read_bytes()
        self.csv = BASE_CSV.read_bytes()
        self.layout = c3d_layout(self.c3d)

    def folder(self, name: str) -> Path:
        d = self.dst / name
        d.mkdir(parents=True, exist_ok=False)
        return d

    def add(self, name: str, kind: str, data: bytes | None = None, *, suffix: str = ".c3d", filename: str = "",
            write=None, **kw) -> Case:
        d = self.folder(name)
        path = d / (filename or f"lab{suffix}")
        if write is not None:
            write(path)
        else:
            path.write_bytes(data)
        case = Case(name, path, kind, **kw)
        self.cases.append(case)
        return case

    def ezc3d_case(self, name: str, kind: str, edit, **kw) -> Case:
        """A C3D rewritten by ezc3d after ``edit(c)``: a valid file whose content lies."""
        import ezc3d

        def write(path):
            c = ezc3d.c3d(str(BASE_C3D))
            edit(c)
            c.write(str(path))
        return self.add(name, kind, write=write, **kw)

    def param_bytes(self, group: str, name: str, value: float, buf: bytes | None = None) -> bytes:
        off, typ, _ = self.layout["params"][(group, name)]
        assert typ == 4, (group, name, typ)
        out = bytearray(self.c3d if buf is None else buf)
        struct.pack_into("<f", out, off, value)
        return bytes(out)

    # ---- the classes
    def controls(self):
        self.add("control_c3d", "control", self.c3d, expect="processed", note="the base C3D, untouched")
        self.add("control_csv", "control", self.csv, suffix=".csv", expect="processed",
                 note="the base Nexus CSV, untouched")

    def bit_flips(self, n: int = 10):
        lay = self.layout
        sections = {"header": (0, 512), "params": (512, lay["data_start"]),
                    "data": (lay["data_start"], len(self.c3d))}
        for k, (sec, (lo, hi)) in enumerate(sections.items()):
            for seed in range(n):
                data, where = _flip(self.c3d, lo, hi, 1000 * (k + 1) + seed)
                self.add(f"bitflip_{sec}_{seed:02d}", f"bitflip_{sec}", data, note=where)

    def truncations(self):
        lay, n = self.layout, len(self.c3d)
        cuts = {"0b": 0, "10b": 10, "300b": 300, "mid_params": (lay["param_start"] + lay["data_start"]) // 2,
                "50pct": n // 2, "90pct": n * 9 // 10, "last_byte": n - 1}
        for label, size in cuts.items():
            self.add(f"truncated_{label}", "truncated", self.c3d[:size],
                     expect="any" if label == "last_byte" else "refused",
                     refuse_at=None if label == "last_byte" else "ingest", note=f"first {size} of {n} bytes")
        self.add("truncated_at_data_start", "truncated", self.c3d[:lay["data_start"]], expect="refused",
                 refuse_at="ingest", note="header and parameters, no data block")
        n = len(self.csv)
        for label, size in (("10pct", n // 10), ("50pct", n // 2), ("90pct", n * 9 // 10)):
            self.add(f"truncated_csv_{label}", "truncated", self.csv[:size], suffix=".csv", expect="refused",
                     refuse_at="ingest", note=f"first {size} of {n} bytes of the CSV")
        self.add("truncated_csv_last_byte", "truncated", self.csv[:-1], suffix=".csv", expect="refused",
                 refuse_at="ingest", note="the final line end missing: a complete last row cannot be told from one "
                                          "cut inside its last number (90pct), so it is refused with the fix")
        lines = _csv_lines(self.csv.decode("utf-8"))
        _, urow, end = _traj_rows(lines)
        self.add("truncated_csv_at_a_line_end", "truncated", "".join(lines[:(urow + end) // 2]).encode(),
                 suffix=".csv", note="cut after a whole Trajectories row: half the frames, no Events section")

    def lying_units_c3d(self):
        def units(u):
            def edit(c):
                c["parameters"]["POINT"]["UNITS"]["value"] = [u]
            return edit

        def scale_points(f, u=None):
            def edit(c):
                c["data"]["points"][:3] *= f
                if u:
                    c["parameters"]["POINT"]["UNITS"]["value"] = [u]
            return edit

        def scale_param(s):
            def edit(c):
                c["parameters"]["POINT"]["SCALE"]["value"] = np.array([s])
            return edit

        self.ezc3d_case("units_c3d_cm_on_mm", "lying_units_c3d", units("cm"), note="POINT:UNITS 'cm', data in mm")
        self.ezc3d_case("units_c3d_mm_on_m", "lying_units_c3d", scale_points(1e-3),
                        note="POINT:UNITS 'mm', data in metres")
        self.ezc3d_case("units_c3d_m_on_mm", "lying_units_c3d", units("m"), note="POINT:UNITS 'm', data in mm")
        self.ezc3d_case("units_c3d_m_on_cm", "lying_units_c3d", scale_points(0.1, "m"),
                        note="POINT:UNITS 'm', data in cm")
        self.ezc3d_case("units_c3d_inch", "lying_units_c3d", units("in"), note="POINT:UNITS 'in', data in mm")
        self.ezc3d_case("units_c3d_scale_-10", "lying_units_c3d", scale_param(-10.0),
                        note="POINT:SCALE -10 on float data in mm (header scale stays -1)")
        self.ezc3d_case("units_c3d_scale_0", "lying_units_c3d", scale_param(0.0),
                        note="POINT:SCALE 0: ezc3d reads every coordinate as 0")

    def lying_units_csv(self):
        text = self.csv.decode("utf-8")
        lines = _csv_lines(text)
        _, urow, _ = _traj_rows(lines)

        def units_row(ls, u):
            ls = list(ls)
            ls[urow] = ",".join(u if c.strip() == "mm" else c for c in ls[urow].rstrip("\r\n").split(",")) + "\n"
            return ls
        self.add("units_csv_m_on_mm", "lying_units_csv", "".join(units_row(lines, "m")).encode(), suffix=".csv",
                 note="Trajectories units row 'm', data in mm")
        metres = _map_traj_values(lines, lambda r, c, v: f"{float(v) / 1000:.9f}")
        self.add("units_csv_mm_on_m", "lying_units_csv", "".join(metres).encode(), suffix=".csv",
                 note="Trajectories units row 'mm', data in metres")

    def impossible_samples(self):
        # (marker, frame, axis) of a handful of samples: LASI, LHEE, LTOE twice, C7
        spots = [(0, 50, 2), (8, 120, 0), (9, 200, 1), (9, 201, 1), (16, 300, 2)]
        for label, mm in (("1252m", 1252e3), ("4.8e18m", 4.8e21)):
            def edit(c, mm=mm):
                for m, f, a in spots:
                    c["data"]["points"][a, m, f] = mm
            self.ezc3d_case(f"impossible_c3d_{label}", "impossible_samples", edit,
                            note=f"{len(spots)} samples set to {mm / 1000:g} m")
            lines = _csv_lines(self.csv.decode("utf-8"))
            cells = {(f, 2 + 3 * m + a) for m, f, a in spots}
            out = _map_traj_values(lines, lambda r, c, v, mm=mm: f"{mm:.6f}" if (r, c) in cells else v)
            self.add(f"impossible_csv_{label}", "impossible_samples", "".join(out).encode(), suffix=".csv",
                     note=f"{len(spots)} Trajectories cells set to {mm / 1000:g} m")

    def broken_csvs(self):
        text = self.csv.decode("utf-8")
        lines = _csv_lines(text)
        t, urow, end = _traj_rows(lines)
        rs = np.random.RandomState(17)

        def csv(name, data, expect="any", note=""):
            self.add(name, "broken_csv", data if isinstance(data, bytes) else data.encode("utf-8"), suffix=".csv",
                     expect=expect, refuse_at="ingest" if expect == "refused" else None, note=note)

        csv("csv_empty", b"", "refused", "0 bytes")
        csv("csv_whitespace_only", "\n\n ,,,\n", "refused", "blank lines")
        csv("csv_only_header_devices", "".join(lines[:5]), "refused", "the Devices header rows, nothing else")
        csv("csv_only_header_trajectories", "".join(lines[t:urow + 1]), "refused",
            "the Trajectories header rows, no data")
        ragged = list(lines)
        for r in rs.choice(np.arange(urow + 1, end), 12, replace=False):
            cells = ragged[r].rstrip("\r\n").split(",")
            ragged[r] = ",".join(cells[:rs.randint(3, len(cells) - 1)]) + "\n"
        csv("csv_ragged_short_rows", "".join(ragged), note="12 Trajectories rows cut short")
        longer = list(lines)
        for r in rs.choice(np.arange(urow + 1, end), 12, replace=False):
            longer[r] = longer[r].rstrip("\r\n") + ",1.0,2.0,3.0\n"
        csv("csv_ragged_long_rows", "".join(longer), note="12 Trajectories rows with 3 extra cells")
        bad = list(lines)
        cells = bad[urow + 40].rstrip("\r\n").split(",")
        cells[5] = "abc"
        bad[urow + 40] = ",".join(cells) + "\n"
        csv("csv_non_numeric_cell", "".join(bad), "refused", "one Trajectories cell 'abc'")
        bad = list(lines)
        cells = bad[urow + 40].rstrip("\r\n").split(",")
        cells[0] = "#REF!"
        bad[urow + 40] = ",".join(cells) + "\n"
        csv("csv_non_numeric_frame", "".join(bad), "any", "one Trajectories Frame cell '#REF!'")
        csv("csv_semicolon", text.replace(",", ";"), "processed", "';' delimiter, '.' decimals")
        csv("csv_semicolon_decimal_comma", re.sub(r"(?<=\d)\.(?=\d)", ",", text.replace(",", ";")), "processed",
            "';' delimiter, ',' decimals (a European Nexus export)")
        csv("csv_utf8_bom", b"\xef\xbb\xbf" + self.csv, "processed", "UTF-8 byte order mark")
        csv("csv_crlf", text.replace("\n", "\r\n"), "processed", "CRLF line ends")
        csv("csv_no_trajectories", "".join(lines[:t] + lines[end:]), "refused", "Trajectories section removed")
        last = lines[-1].rstrip("\r\n")
        csv("csv_truncated_last_line", "".join(lines[:-1]) + last[:len(last) // 2], "refused",
            "the last line cut in its middle, no line end")
        mid = (urow + end) // 2
        csv("csv_truncated_mid_trajectories", "".join(lines[:mid]) + lines[mid][:len(lines[mid]) // 2], "refused",
            "cut in the middle of a Trajectories row")
        csv("csv_binary_garbage", np.random.RandomState(5).bytes(4096), "refused", "4 KiB of random bytes")
        csv("csv_latin1_garbage", bytes(range(128, 256)) * 20, "refused", "high bytes, no NUL")

    def not_c3d(self):
        rs = np.random.RandomState(11)
        refused = dict(expect="refused", refuse_at="ingest")
        self.add("notc3d_png", "not_c3d", b"\x89PNG\r\n\x1a\n" + rs.bytes(2000), note="PNG signature",
                 words=("not a C3D file (a PNG image)",), **refused)
        self.add("notc3d_empty", "not_c3d", b"", note="0 bytes", **refused)
        self.add("notc3d_random", "not_c3d", rs.bytes(8192), note="8 KiB of random bytes", **refused)
        blob = bytearray(rs.bytes(8192))
        blob[0], blob[1] = 2, 0x50
        self.add("notc3d_random_signature", "not_c3d", bytes(blob), note="random bytes after a C3D signature",
                 **refused)
        self.add("notc3d_text", "not_c3d", b"This is not a C3D file.\n" * 100, note="plain text", **refused)
        self.add("notc3d_csv_named_c3d", "not_c3d", self.csv, note="the Nexus CSV renamed .c3d", **refused)

    def rates(self):
        for label, v in (("neg", -100.0), ("zero", 0.0), ("nan", float("nan"))):
            head = bytearray(self.c3d)
            struct.pack_into("<f", head, 20, v)                       # header words 11-12: frame rate
            said = (f"POINT:RATE is {v:g}",)   # was: unreadable C3D (vector::_M_default_append)
            self.add(f"rate_header_{label}", "bad_rate", bytes(head), note=f"header frame rate {v}",
                     expect="refused", refuse_at="ingest", words=said + ("header",))
            self.add(f"rate_param_{label}", "bad_rate", self.param_bytes("POINT", "RATE", v),
                     note=f"POINT:RATE {v}, header rate 100", expect="refused", refuse_at="ingest",
                     words=said + ("parameter section",))
            self.add(f"rate_both_{label}", "bad_rate", self.param_bytes("POINT", "RATE", v, bytes(head)),
                     expect="refused", refuse_at="ingest", note=f"header rate and POINT:RATE {v}", words=said)

    def csv_rates(self):
        lines = _csv_lines(self.csv.decode("utf-8"))
        t, _, _ = _traj_rows(lines)
        for label, v in (("neg", "-100"), ("zero", "0"), ("nan", "nan"), ("text", "fast")):
            out = list(lines)
            out[t + 1] = v + out[t + 1][out[t + 1].index(","):]
            self.add(f"rate_csv_{label}", "bad_rate", "".join(out).encode(), suffix=".csv", expect="refused",
                     refuse_at="ingest", note=f"Trajectories rate row {v!r}")

    def trc_files(self):
        """OpenSim TRC walks (with their .mot beside them) written from the base C3D, then damaged."""
        from pipeline.io.readers import read_trial
        from pipeline.io.trc import write_trc

        trial = read_trial(BASE_C3D)

        def trc(name, expect, note, damage=None, mot_damage=None, up="z", newline="\n", **kw):
            def write(path):
                write_trc(trial, path, up=up, newline=newline)
                if damage is not None:
                    path.write_text(damage(path.read_text()), newline="")
                mot = path.with_name(f"{path.stem}_grf.mot")
                if mot_damage is not None:
                    mot.write_text(mot_damage(mot.read_text()))
            self.add(name, "trc", suffix=".trc", write=write, expect=expect, note=note, **kw)

        refused = dict(expect="refused", refuse_at="ingest")
        lines = lambda text: text.split("\n")   # noqa: E731
        trc("trc_control", "processed", "the base trial as TRC (z up) with its .mot")
        trc("trc_y_up_crlf", "processed", "OpenSim's y-up ground, CRLF line ends", up="y", newline="\r\n")
        trc("trc_cut_mid_row", note="the last row cut in its middle, no line end",
            damage=lambda t: t.rstrip("\n")[:-200], words=("cut inside a row",), **refused)
        trc("trc_cut_rows", note="the last 100 rows gone (NumFrames says more)",
            damage=lambda t: "\n".join(lines(t)[:-101]) + "\n", words=("NumFrames", "cut"), **refused)
        count = f"\t{len(trial.marker_names)}\tmm"
        trc("trc_wrong_marker_count", note="NumMarkers one more than the names",
            damage=lambda t: t.replace(count, f"\t{len(trial.marker_names) + 1}\tmm", 1), words=("NumMarkers",),
            **refused)
        trc("trc_lying_units", "processed", "Units says m, the data are mm (corrected against the stature)",
            damage=lambda t: t.replace("\tmm\t", "\tm\t", 1))
        trc("trc_not_a_number", note="a cell of the third row 'abc'",
            damage=lambda t: "\n".join(lines(t)[:8] + [lines(t)[8].replace("\t", "\tabc", 3)] + lines(t)[9:]),
            words=("not a number",), **refused)
        trc("mot_cut", note="the .mot's last 500 rows gone (nRows says more)",
            mot_damage=lambda t: "\n".join(lines(t)[:-501]) + "\n", words=("nRows", "cut"), **refused)
        trc("mot_cut_mid_row", note="the .mot's last row cut in its middle",
            mot_damage=lambda t: t.rstrip("\n")[:-40], words=("cut inside a row",), **refused)
        trc("mot_no_endheader", note="the .mot's header line endheader removed",
            mot_damage=lambda t: t.replace("endheader\n", ""), words=("endheader",), **refused)
        trc("mot_lying_units", "processed", "the .mot's points of application in mm, not m (rescaled, printed)",
            mot_damage=_mot_points_in_mm)

    def hostile_outputs(self):
        def hostile(name, stage, out, note, setup=None, filename=""):
            d = self.folder(name)
            path = d / (filename or "lab.c3d")
            path.write_bytes(self.c3d)
            if setup is not None:
                setup(d, path)
            out = out(d, path) if callable(out) else d / out
            self.cases.append(Case(name, path, "hostile_o", "refused", note, refuse_at=stage,
                                   outputs={stage: out}))

        def folder_with_file(name):
            def setup(d, path):
                (d / name).mkdir()
                (d / name / "keep.txt").write_text("keep me\n")
            return setup

        def symlink_companion(d, path):
            os.symlink(path.name, d / "trial.json")

        hostile("o_ingest_is_input", "ingest", lambda d, p: p, "ingest -o the input C3D")
        hostile("o_ingest_json", "ingest", "x.json", "ingest -o x.json")
        hostile("o_ingest_folder", "ingest", "trial.npz", "ingest -o an existing folder", folder_with_file("trial.npz"))
        hostile("o_ingest_companion_is_input", "ingest", "trial.npz",
                "ingest -o trial.npz whose companion trial.json is a link to the input", symlink_companion)
        hostile("o_ingest_companion_is_input_c3d", "ingest", "lab.npz",
                "ingest -o lab.npz on an input named lab.json (a C3D): the companion is the input",
                filename="lab.json")
        hostile("o_ingest_under_a_file", "ingest", lambda d, p: p / "trial.npz",
                "ingest -o lab.c3d/trial.npz: a folder that is the input file")
        hostile("o_events_is_input", "events", "trial.npz", "events -o the trial npz")
        hostile("o_events_is_companion", "events", "trial.json", "events -o the trial's json")
        hostile("o_events_folder", "events", "events.json", "events -o an existing folder",
                folder_with_file("events.json"))
        hostile("o_events_suffix", "events", "events.txt", "events -o events.txt")
        hostile("o_strides_is_events", "strides", "events.json", "strides -o the events json")
        hostile("o_strides_is_trial_json", "strides", "trial.json",
                "strides -o trial.json: its companion .npz is the trial")
        hostile("o_strides_folder", "strides", "strides.json", "strides -o an existing folder",
                folder_with_file("strides.json"))
        hostile("o_strides_suffix", "strides", "trial.npz", "strides -o the trial npz (wrong suffix)")


def _mot_points_in_mm(text: str) -> str:
    """The .mot ``text`` with every ``*force_p*`` column × 1000."""
    head, _, body = text.partition("endheader\n")
    rows = body.strip("\n").split("\n")
    names = rows[0].split("\t")
    cols = [i for i, n in enumerate(names) if "force_p" in n]
    out = [rows[0]]
    for row in rows[1:]:
        v = row.split("\t")
        for i in cols:
            v[i] = f"{float(v[i]) * 1000:.8g}"
        out.append("\t".join(v))
    return head + "endheader\n" + "\n".join(out) + "\n"


def build_corpus(dst: Path) -> list[Case]:
    """Write the malformed corpus under ``dst`` (one sub-folder per case); returns its cases."""
    b = _Builder(dst)
    b.controls()
    b.bit_flips()
    b.truncations()
    b.lying_units_c3d()
    b.lying_units_csv()
    b.impossible_samples()
    b.broken_csvs()
    b.not_c3d()
    b.rates()
    b.csv_rates()
    b.trc_files()
    b.hostile_outputs()
    names = [c.name for c in b.cases]
    assert len(names) == len(set(names))
    return b.cases
