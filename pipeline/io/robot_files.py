"""The robot folder's joint trajectories and walks (:class:`pipeline.io.layout.RobotFolder` names the files):
the joints CSV layout (its writer, reader and resampler), and the loaders of the walks and the gait DMP that
the walk, replay, dynamics, sweep and experiments stages share."""
from __future__ import annotations

import csv
import io
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from pipeline.errors import InputError
from pipeline.io.layout import GAITS, RobotFolder

if TYPE_CHECKING:
    from pipeline.transfer.robot import Robot

__all__ = ["GAITS", "joint_columns", "joints_csv", "read_joints_csv", "resample", "load_walk",
           "load_demonstration_walk", "load_gait"]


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


def resample(model, t: np.ndarray, q: np.ndarray, rate: float) -> tuple[np.ndarray, np.ndarray]:
    """Configurations at ``rate`` [Hz], interpolated on the configuration manifold (quaternion slerp)."""
    tn = np.arange(t[0], t[-1] + 1e-9, 1.0 / rate)
    out = np.empty((len(tn), q.shape[1]))
    for k, tt in enumerate(tn):
        i = min(int(np.searchsorted(t, tt, side="right")) - 1, len(t) - 2)
        a = (tt - t[i]) / (t[i + 1] - t[i])
        out[k] = pin.interpolate(model, q[i], q[i + 1], float(np.clip(a, 0.0, 1.0)))
    return tn, out


def read_joints_csv(robot: Robot, path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """``(t [N], q [N, nq])`` from a ``joints.csv`` of the ``ik`` stage (columns by name; joints the file lacks
    keep their ``q_nominal`` value)."""
    path = Path(path)
    try:
        with path.open(encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
    except OSError as exc:
        raise InputError(path, f"cannot read the file ({exc})") from None
    if len(rows) < 3:
        raise InputError(path, "needs a header and at least 2 rows")
    head = rows[0]
    try:
        data = np.array(rows[1:], dtype=float)
    except ValueError:
        raise InputError(path, "non-numeric value in the table") from None
    col = {n: i for i, n in enumerate(head)}
    need = ["time_s", "root_x_m", "root_y_m", "root_z_m", "root_qx", "root_qy", "root_qz", "root_qw"]
    missing = [n for n in need if n not in col]
    if missing:
        raise InputError(path, f"missing column(s) {', '.join(missing)}")
    model = robot.model
    q = np.tile(robot.q_nominal, (len(data), 1))
    q[:, :7] = data[:, [col[n] for n in need[1:]]]
    for j in range(2, model.njoints):
        name = f"{model.names[j]}_rad"
        if model.joints[j].nq == 1 and name in col:
            q[:, model.joints[j].idx_q] = data[:, col[name]]
    q[:, 3:7] /= np.linalg.norm(q[:, 3:7], axis=1, keepdims=True)
    return data[:, col["time_s"]], q


def load_walk(folder: Path, gait: str) -> dict:
    """The arrays of walk_<gait>.npz (a one-line InputError if it is missing or malformed)."""
    w = RobotFolder(Path(folder)).walk(gait).read_npz(required=("t", "q", "support", "cop", "left", "right"))
    w["support"] = np.asarray(w["support"]).astype(str)
    return w


def load_demonstration_walk(folder: Path) -> dict:
    """walk_nominal.npz's arrays with ``cadence`` [steps/min] of its task (walk_nominal.json): the ch. 7
    controller's demonstration, which needs the oscillator ``phases`` too (one-line InputErrors)."""
    rf = RobotFolder(Path(folder))
    w = load_walk(folder, "nominal")
    meta = rf.walk_meta("nominal")
    try:
        w["cadence"] = float(meta.read_json()["task"]["cadence"])
    except (KeyError, TypeError, ValueError) as e:
        raise InputError(meta.path, f"no task cadence ({e})") from None
    if "phases" not in w:
        raise InputError(rf.walk("nominal").path, "array 'phases' missing (rerun the walk stage)")
    return w


def load_gait(folder: Path):
    """``(path, model)`` of the robot folder's dmp.json (a one-line InputError if missing or malformed)."""
    dmp = RobotFolder(Path(folder)).dmp
    dmp.require()
    from pipeline.dmp import export  # the DMP format's own reader (docs/dmp_format.md)

    return dmp.path, export.load(dmp.path)
