"""The demonstration artifact, processed/demo.npz + demo.json (schema demo/1): its arrays and metadata, read
and written in one place (the demo stage writes it, the scale and dmp stages and the benchmarks read it)."""
from __future__ import annotations

from dataclasses import asdict
from pathlib import Path

import numpy as np

from pipeline.io.artifacts import read_json, read_npz, write_json, write_npz
from pipeline.transfer.demo import Demonstration

SCHEMA = "demo/1"
ARRAYS = ("phase", "ankle", "sole", "cop", "pelvis_height", "lift")


def save_demo(demo: Demonstration, out: Path, inputs: dict) -> None:
    """Write ``demo`` to ``out`` (.npz arrays) and its .json sibling (metadata, ``inputs``)."""
    d = asdict(demo)
    write_npz(out, SCHEMA, {k: np.asarray(d[k]) for k in ARRAYS if d[k] is not None})
    meta = {k: v for k, v in d.items() if k not in ARRAYS}
    write_json(Path(out).with_suffix(".json"), {"schema": SCHEMA, **meta, "inputs": inputs})


def load_demo(path: str | Path) -> Demonstration:
    """The demonstration at ``path`` (.npz and its .json sibling)."""
    path = Path(path)
    arrays = read_npz(path, SCHEMA)
    meta = read_json(path.with_suffix(".json"), SCHEMA)
    meta = {k: v for k, v in meta.items() if k not in ("schema", "inputs")}
    # a demonstration written before the foot lift was recorded has none: the plan then uses the sole height
    return Demonstration(**meta, **{k: arrays[k] for k in ARRAYS if k in arrays})
