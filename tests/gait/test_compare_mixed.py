"""The conditions compared with subject as a random effect (issue 19, pipeline.gait.compare.mixed_effect), on
synthetic archives with a known condition effect and between-subject variance; and in the compare stage."""
from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from pipeline.gait.compare import MIN_SUBJECTS, compare, mixed_effect
from pipeline.io.artifacts import write_json
from stages import compare as compare_stage


def _archive(seed: int, subjects: int = 15, effect: float = -0.15, between_sd: float = 0.08,
             within_sd: float = 0.04):
    """(xa, sa, xb, sb): per subject a random intercept, 4-14 strides per condition (unbalanced)."""
    rng = np.random.default_rng(seed)
    xa, sa, xb, sb = [], [], [], []
    for k in range(subjects):
        u = rng.normal(0.0, between_sd)
        for x, s, shift in ((xa, sa, 0.0), (xb, sb, effect)):
            n = int(rng.integers(4, 15))
            x += list(1.3 + u + shift + rng.normal(0.0, within_sd, n))
            s += [f"P{k:02d}"] * n
    return xa, sa, xb, sb


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_known_effect_is_inside_its_ci(seed):
    r = mixed_effect(*_archive(seed))
    assert r["subjects"] == 15 and r["note"] == ""
    assert r["ci_low"] < -0.15 < r["ci_high"] and r["ci_low"] < r["estimate"] < r["ci_high"]
    assert r["ci_high"] - r["ci_low"] < 0.05 and r["p"] < 1e-6


def test_no_effect_is_not_found():
    xa, sa, xb, sb = _archive(4, effect=0.0)
    r = mixed_effect(xa, sa, xb, sb)
    assert r["ci_low"] < 0.0 < r["ci_high"]


def test_one_subject_does_not_apply():
    xa, sa, xb, sb = _archive(0, subjects=1)
    r = mixed_effect(xa, sa, xb, sb)
    assert np.isnan(r["estimate"]) and "does not apply" in r["note"] and r["subjects"] == 1
    row = next(x for x in compare({"normal": {"cadence_steps_min": xa}, "robot-like": {"cadence_steps_min": xb}})
               if x["parameter"] == "cadence_steps_min")
    assert "does not apply" in row["mixed_note"] and np.isfinite(row["welch_p"])   # Welch's figures stay
    assert MIN_SUBJECTS >= 2


def test_compare_stage_writes_the_mixed_model_beside_welch(tmp_path):
    xa, sa, xb, sb = _archive(5, subjects=6)
    st = tmp_path / "strides"
    st.mkdir()
    for cond, xs, ss in (("normal", xa, sa), ("robot-like", xb, sb)):
        for subject in sorted(set(ss)):
            strides = [{"parameters": {"stride_length_m": x}} for x, s in zip(xs, ss) if s == subject]
            write_json(st / f"{subject}_{cond}.json", {"schema": "strides/1", "trial": f"{subject}_{cond}",
                                                       "condition": cond, "subject": subject, "strides": strides,
                                                       "contacts": []})
    out = tmp_path / "comparison.csv"
    assert compare_stage.cli(["-q", "--strides", str(st), "-o", str(out)]) == 0
    row = next(r for r in csv.DictReader(out.open()) if r["parameter"] == "stride_length_m")
    assert int(row["mixed_subjects"]) == 6 and row["welch_p"]
    lo, hi = float(row["mixed_ci_low"]), float(row["mixed_ci_high"])
    assert lo < float(row["mixed_estimate"]) < hi and lo < -0.15 < hi
    # the stride table: every stride, Parquet and CSV alike, and the query of docs/formats.md runs on it
    import pandas as pd
    table = tmp_path / "stride_table.parquet"
    par, text = pd.read_parquet(table), pd.read_csv(tmp_path / "stride_table.csv")
    assert len(par) == len(text) == len(xa) + len(xb) and set(par["subject"]) == set(sa)
    assert np.allclose(par["stride_length_m"], text["stride_length_m"], rtol=1e-8)
    docs = (Path(__file__).parents[2] / "docs" / "formats.md").read_text(encoding="utf-8")
    block = docs[docs.index("stride_table.parquet` + `.csv`"):]
    code = block[block.index("```python\n") + 10:block.index("```", block.index("```python\n") + 10)]
    assert len(code.strip().splitlines()) == 3
    env: dict = {}
    exec(code.replace("processed/stride_table.parquet", str(table)).replace("print(", "result = ("), env)
    means = env["result"]["mean"]
    assert means.loc[("P00", "robot-like")] == pytest.approx(np.mean([x for x, s in zip(xb, sb) if s == "P00"]))
    before = table.read_bytes()
    assert compare_stage.cli(["-q", "--strides", str(st), "-o", str(out)]) == 0
    assert table.read_bytes() == before                    # same inputs, same bytes
