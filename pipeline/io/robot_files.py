"""The robot folder's joint trajectories and walks, read and written in one place (processed/robots/<robot>/):
the joints CSV layout (joints.csv, joints_30hz.csv, walk_<gait>.csv) and the walk artifacts walk_<gait>.npz +
.json (schema walk/1) and dmp.json, which the walk, replay, dynamics, sweep and experiments stages share."""
from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from pipeline.errors import InputError
from pipeline.io.artifacts import read_json, read_npz

WALK_SCHEMA = "walk/1"
GAITS = ("nominal", "modulated")


def joint_columns(model) -> list[str]:
    """CSV column names: time, root pose, then every one-DoF joint of the model in q order."""
    names = ["time_s", "root_x_m", "root_y_m", "root_z_m", "root_qx", "root_qy", "root_qz", "root_qw"]
    for j in range(2, model.njoints):  # 0 universe, 1 the free flyer
        if model.joints[j].nq == 1:
            names.append(f"{model.names[j]}_rad")
    return names


def joints_csv(t: np.ndarray, q: np.ndarray, columns: list[str]) -> str:
    """The text of a joints CSV: one row per sample, time then the configuration, in ``columns``' order."""
    buf = io.StringIO()
    buf.write(",".join(columns) + "\n")
    for tt, row in zip(t, q):
        buf.write(",".join([f"{tt:.6f}"] + [f"{x:.9f}" for x in row]) + "\n")
    return buf.getvalue()


def walk_paths(folder: Path, gait: str) -> dict[str, Path]:
    return {"npz": folder / f"walk_{gait}.npz", "json": folder / f"walk_{gait}.json",
            "csv": folder / f"walk_{gait}.csv"}


def load_walk(folder: Path, gait: str) -> dict:
    """The arrays of walk_<gait>.npz (a one-line InputError if it is missing or malformed)."""
    path = walk_paths(folder, gait)["npz"]
    if not path.exists():
        raise InputError(path, "missing (run the walk stage first)")
    w = read_npz(path, WALK_SCHEMA)
    for k in ("t", "q", "support", "cop", "left", "right"):
        if k not in w:
            raise InputError(path, f"array {k!r} missing")
    w["support"] = np.asarray(w["support"]).astype(str)
    return w


def load_demonstration_walk(folder: Path) -> dict:
    """walk_nominal.npz's arrays with ``cadence`` [steps/min] of its task (walk_nominal.json): the ch. 7
    controller's demonstration, which needs the oscillator ``phases`` too (one-line InputErrors)."""
    w = load_walk(folder, "nominal")
    meta_path = walk_paths(folder, "nominal")["json"]
    if not meta_path.exists():
        raise InputError(meta_path, "missing (run the walk stage first)")
    try:
        w["cadence"] = float(read_json(meta_path)["task"]["cadence"])
    except (KeyError, TypeError, ValueError) as e:
        raise InputError(meta_path, f"no task cadence ({e})") from None
    if "phases" not in w:
        raise InputError(walk_paths(folder, "nominal")["npz"], "array 'phases' missing (rerun the walk stage)")
    return w


def load_gait(folder: Path):
    path = folder / "dmp.json"
    if not path.exists():
        raise InputError(path, "missing (run the dmp stage first)")
    from pipeline.dmp import export  # the DMP format's own reader (docs/dmp_format.md)

    return path, export.load(path)
