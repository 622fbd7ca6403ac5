"""gait-dmp/1 files: exact round trip (JSON and npz), the plain-numpy example of docs/dmp_format.md, clear errors."""
from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from pipeline.dmp import export
from pipeline.dmp.gait_dmp import fit_from_feet
from pipeline.errors import InputError
from pipeline.io.artifacts import dumps_json, read_npz, write_json, write_npz
from test_gait_dmp import synthetic_feet

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs/dmp_format.md"


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    feet, period = synthetic_feet()
    model, _ = fit_from_feet(feet, period)
    folder = tmp_path_factory.mktemp("dmp")
    doc = export.save(model, folder, source={"robot": "synthetic", "feet_npz_sha256": "0" * 64},
                      fit_rms=model.fit_rms())
    return folder, doc, model


@pytest.mark.parametrize("name", ["dmp.json", "dmp.npz"])
def test_round_trip_exact(saved, name):
    folder, doc, _ = saved
    m = export.load(folder / name)
    assert export.to_dict(m) == doc
    assert dumps_json(export.to_dict(m)) == (folder / "dmp.json").read_text()
    ref = export.reference_rollout(m)
    for prim in export.PRIMITIVES:
        assert np.abs(ref[prim] - np.array(doc["reference"][prim])).max() <= 1e-12
    assert 200 <= doc["reference"]["steps"] <= 1000


def test_numpy_example_in_docs(saved):
    folder, _, _ = saved
    blocks = re.findall(r"```python\n(.*?)```", DOC.read_text(), flags=re.S)
    assert blocks, "no python example in docs/dmp_format.md"
    code = blocks[0]
    assert len(code.strip().splitlines()) <= 20
    assert "pipeline" not in code
    code = code.replace('"processed/robots/g1/dmp.json"', repr(str(folder / "dmp.json")))
    exec(compile(code, str(DOC), "exec"), {})


@pytest.mark.parametrize("case", ["garbage", "future", "other_schema", "no_schema", "missing_field", "bad_shape",
                                  "corrupt_weights", "list_top", "wrong_suffix", "missing_file"])
def test_malformed_json_one_clear_error(saved, tmp_path, case):
    folder, doc, _ = saved
    doc = json.loads(json.dumps(doc))
    path = tmp_path / "dmp.json"
    if case == "garbage":
        path.write_text("{not json")
    elif case == "list_top":
        path.write_text("[1, 2]")
    elif case == "wrong_suffix":
        path = tmp_path / "dmp.txt"
        path.write_text("{}")
    elif case == "missing_file":
        path = tmp_path / "absent.json"
    else:
        if case == "future":
            doc["schema"] = "gait-dmp/2"
        elif case == "other_schema":
            doc["schema"] = "feet/1"
        elif case == "no_schema":
            del doc["schema"]
        elif case == "missing_field":
            del doc["primitives"]["left_foot"]["weights"]
        elif case == "bad_shape":
            doc["primitives"]["cop"]["baseline"] = [0.0, 1.0, 2.0]
        elif case == "corrupt_weights":
            doc["primitives"]["left_foot"]["weights"][3][0] += 0.1
        path.write_text(json.dumps(doc))
    with pytest.raises(InputError) as e:
        export.load(path)
    msg = str(e.value)
    assert str(path) in msg and "\n" not in msg
    if case == "future":
        assert "newer" in msg


def test_malformed_npz(saved, tmp_path):
    folder, _, _ = saved
    data = read_npz(folder / "dmp.npz")
    arrays = {k: v for k, v in data.items() if k != "schema"}
    write_npz(tmp_path / "future.npz", "gait-dmp/3", arrays)
    with pytest.raises(InputError, match="newer"):
        export.load(tmp_path / "future.npz")
    del arrays["primitives.left_foot.weights"]
    write_npz(tmp_path / "cut.npz", "gait-dmp/1", arrays)
    with pytest.raises(InputError, match="cut.npz"):
        export.load(tmp_path / "cut.npz")
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(InputError, match="junk.npz"):
        export.load(tmp_path / "junk.npz")


def test_stage_writes_files(tmp_path, capsys):
    from stages import dmp as stage
    feet, period = synthetic_feet()
    folder = tmp_path / "g1"
    write_npz(folder / "feet.npz", "feet/1", {**feet, "support": feet["support"].astype(str)})
    write_json(folder / "plan.json", {"schema": "plan/1", "cycle_time_s": period, "footholds": []})
    assert stage.cli(["--robot", "g1", "--out", str(tmp_path), "-q"]) == 0
    m = export.load(folder / "dmp.json")
    assert export.load(folder / "dmp.npz").period == m.period == period
    doc = json.loads((folder / "dmp.json").read_text())
    assert doc["source"]["robot"] == "g1" and len(doc["source"]["feet_npz_sha256"]) == 64
    assert stage.cli(["--robot", "none", "--out", str(tmp_path), "-q"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:") and "feet.npz" in err[0]
