"""Export / import of a :class:`~pipeline.dmp.gait_dmp.GaitDMP` as ``dmp.json`` and ``dmp.npz`` (schema
"gait-dmp/1"; every field is documented in docs/dmp_format.md).

- :func:`to_dict` / :func:`from_dict`: the document (plain JSON types) <-> the model.
- :func:`save` writes both files atomically; :func:`load` reads either back (by suffix), checks the schema
  name and version, the fields and their shapes, and that the model reproduces the stored reference rollout;
  any problem is one :class:`~pipeline.errors.InputError` naming the file.
- :func:`reference_rollout`: the rhythmic primitives integrated for ``steps`` steps of ``dt`` with the legs
  locked (phi_L = Omega t / tau, phi_R = phi_L - pi), from the stored y0, yd0 -- what another implementation
  reproduces to check itself.
"""
from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import numpy as np

from pipeline.dmp.gait_dmp import AXES, MIRROR, TASK_PARAMETERS, GaitDMP
from pipeline.dmp.transformation import DiscreteDMP, RhythmicDMP
from pipeline.errors import InputError
from pipeline.io.artifacts import dumps_json, read_npz
from pipeline.io.layout import RobotFolder

SCHEMA_NAME = "gait-dmp"
VERSION = 1
SCHEMA = f"{SCHEMA_NAME}/{VERSION}"
PRIMITIVES = {"left_foot": (AXES, "left", 0.0), "right_foot": (AXES, "right", -math.pi), "cop": (("x", "y"), "left", 0.0)}
REFERENCE_STEPS_PER_CYCLE = 100
REFERENCE_CYCLES = 4
REFERENCE_TOL = 1e-12


# -- reference rollout ----------------------------------------------------------------------------------------
def reference_rollout(model: GaitDMP, steps: int | None = None, dt: float | None = None) -> dict:
    """Rhythmic primitives at their fitted parameters, legs locked, from their stored initial states."""
    dt = model.period / REFERENCE_STEPS_PER_CYCLE if dt is None else dt
    steps = REFERENCE_STEPS_PER_CYCLE * REFERENCE_CYCLES if steps is None else steps
    out = {"dt": dt, "steps": steps, "t": dt * np.arange(steps + 1)}
    for name, (_, _, phase0) in PRIMITIVES.items():
        d = copy.deepcopy(model.rhythmic[name])
        y0, yd0 = model.init_state[name]
        d.reset(phase0, y0, yd0)
        _, y, *_ = d.rollout(dt, steps * dt, method="batch")
        out[name] = y
    return out


# -- document <-> model ---------------------------------------------------------------------------------------
def to_dict(model: GaitDMP, source: dict | None = None, fit_rms: dict | None = None) -> dict:
    """The gait-dmp/1 document of ``model`` (numbers as Python floats / nested lists)."""
    meta = getattr(model, "meta", {})
    source = meta.get("source", {}) if source is None else source
    fit_rms = meta.get("fit_rms_m", {}) if fit_rms is None else fit_rms
    lf = model.rhythmic["left_foot"]
    d0 = model.discrete["x"][0]["dmp"]
    prims = {}
    for name, (dofs, clock, phase0) in PRIMITIVES.items():
        d = model.rhythmic[name]
        y0, yd0 = model.init_state[name]
        entry = {"dofs": list(dofs), "clock": clock, "phase0_rad": phase0, "weights": d.weights_,
                 "baseline": d.g_, "amplitude": d.r_, "tau_s": d.tau_, "y0": y0, "yd0": yd0}
        if name == "right_foot":
            entry.update({"derived_from": "left_foot", "mirror": MIRROR, "phase_offset_rad": model.phase_offset})
        prims[name] = entry
    disc = {}
    for ax in AXES:
        disc[ax] = [{"name": s["name"], "phase_start_rad": s["a"], "phase_end_rad": s["b"],
                     "weights": s["dmp"].weights_[:, 0], "y0": float(s["dmp"].y0_[0]), "goal": float(s["dmp"].g_[0]),
                     "yd0": float(s["dmp"].yd0_[0]), "tau_s": s["dmp"].tau_, "end_normalised": float(s["s_end"])}
                    for s in model.discrete[ax]]
    ref = reference_rollout(model)
    doc = {
        "schema": SCHEMA,
        "units": {"position": "m", "velocity": "m/s", "time": "s", "phase": "rad", "cadence": "steps/min"},
        "frame": "robot root (pelvis) frame of feet.npz: x forward, y left, z up",
        "formulation": {
            "alpha_z": lf.alpha_z, "beta_z": lf.beta_z, "omega": lf.canonical.omega,
            "rhythmic_basis": {"n_basis": lf.n_basis, "centres": lf.centers, "h": lf.h},
            "discrete_basis": {"n_basis": d0.n_basis, "centres": d0.centers, "h": d0.h,
                               "alpha_x": d0.canonical.alpha_x},
        },
        "primitives": prims,
        "discrete": {"left_foot": disc, "right_foot": "left_foot mirrored: y0 and goal of y negated"},
        "legs": {"phase_offset_rad": model.phase_offset, "K_phi": model.K_phi, "tau_s": model.period,
                 "omega": model.osc.omega, "phi_contact_rad": 0.0,
                 "foot_off_phase_rad": (float(model.foot_off_phase) if np.isfinite(model.foot_off_phase)
                                        else None)},
        "mapping": {"coefficients": dict(model.mapping), "nominal": dict(model.nominal)},
        "source": source,
        "fit_rms_m": fit_rms,
        "reference": {"dt_s": ref["dt"], "steps": ref["steps"], "left_foot": ref["left_foot"],
                      "right_foot": ref["right_foot"], "cop": ref["cop"]},
    }
    return json.loads(dumps_json(doc))


def _arr(doc, *keys, shape=None):
    v = doc
    for k in keys:
        v = v[k]
    a = np.asarray(v, dtype=float)
    if shape is not None:
        if a.ndim != len(shape) or any(s is not None and s != n for s, n in zip(shape, a.shape)):
            raise ValueError(f"{'.'.join(map(str, keys))} has shape {a.shape}, expected {shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{'.'.join(map(str, keys))} has non-finite values")
    return a


def from_dict(doc: dict) -> GaitDMP:
    """The model of a gait-dmp/1 document (raises KeyError / ValueError / TypeError on a malformed one)."""
    f = doc["formulation"]
    az, bz, om = float(f["alpha_z"]), float(f["beta_z"]), float(f["omega"])
    rb, db = f["rhythmic_basis"], f["discrete_basis"]
    n, nd = int(rb["n_basis"]), int(db["n_basis"])
    m = GaitDMP()
    m.period = float(doc["legs"]["tau_s"])
    m.K_phi = float(doc["legs"]["K_phi"])
    m.phase_offset = float(doc["legs"]["phase_offset_rad"])
    off = doc["legs"].get("foot_off_phase_rad")
    m.foot_off_phase = float("nan") if off is None else float(off)
    for name, (dofs, _, phase0) in PRIMITIVES.items():
        p = doc["primitives"][name]
        k = len(dofs)
        d = RhythmicDMP(n, alpha_z=az, beta_z=bz, omega=om)
        d.centers = _arr(f, "rhythmic_basis", "centres", shape=(n,))
        d.h = float(rb["h"])
        d.weights_ = _arr(p, "weights", shape=(n, k))
        d.g_, d.r_ = _arr(p, "baseline", shape=(k,)), _arr(p, "amplitude", shape=(k,))
        d.tau_ = float(p["tau_s"])
        d.y0_, d.yd0_ = _arr(p, "y0", shape=(k,)), _arr(p, "yd0", shape=(k,))
        if d.tau_ <= 0:
            raise ValueError(f"primitives.{name}.tau_s must be positive")
        d._squeeze = False
        m.rhythmic[name] = d
        m.init_state[name] = (d.y0_.copy(), d.yd0_.copy())
    for ax in AXES:
        segs = []
        for s in doc["discrete"]["left_foot"][ax]:
            d = DiscreteDMP(nd, alpha_z=az, beta_z=bz, alpha_x=float(db["alpha_x"]))
            d.centers = _arr(f, "discrete_basis", "centres", shape=(nd,))
            d.h = _arr(f, "discrete_basis", "h", shape=(nd,))
            d.weights_ = _arr(s, "weights", shape=(nd,))[:, None]
            d.y0_, d.g_ = np.array([float(s["y0"])]), np.array([float(s["goal"])])
            d.yd0_, d.tau_ = np.array([float(s["yd0"])]), float(s["tau_s"])
            d._squeeze = False
            d.reset()
            segs.append({"name": str(s["name"]), "a": float(s["phase_start_rad"]), "b": float(s["phase_end_rad"]),
                         "dmp": d, "s_end": float(s["end_normalised"])})
        m.discrete[ax] = segs
    m.mapping = {k: float(v) for k, v in doc["mapping"]["coefficients"].items()}
    m.nominal = {k: float(doc["mapping"]["nominal"][k]) for k in TASK_PARAMETERS}
    for k in ("c_step", "c_clear", "c_hip", "c_lat"):
        if k not in m.mapping:
            raise KeyError(f"mapping.coefficients.{k}")
    m.meta = {"source": doc["source"], "fit_rms_m": doc["fit_rms_m"]}
    m.reset()
    return m


# -- files ----------------------------------------------------------------------------------------------------
def _flatten(obj, prefix, arrays):
    """Replace numeric lists by {"__array__": key} and collect them in ``arrays``."""
    if isinstance(obj, dict):
        return {k: _flatten(v, f"{prefix}{k}.", arrays) for k, v in obj.items()}
    if isinstance(obj, list) and obj and not any(isinstance(v, (dict, str)) for v in obj):
        key = prefix[:-1]
        arrays[key] = np.asarray(obj, dtype=float)
        return {"__array__": key}
    if isinstance(obj, list):
        return [_flatten(v, f"{prefix}{i}.", arrays) for i, v in enumerate(obj)]
    return obj


def _unflatten(obj, arrays):
    if isinstance(obj, dict):
        if set(obj) == {"__array__"}:
            return arrays[obj["__array__"]].tolist()
        return {k: _unflatten(v, arrays) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_unflatten(v, arrays) for v in obj]
    return obj


def save(model: GaitDMP, folder: str | Path, source: dict | None = None, fit_rms: dict | None = None) -> dict:
    """Write the robot folder's dmp.json and dmp.npz (same content); returns the document."""
    rf = RobotFolder(Path(folder))
    doc = to_dict(model, source, fit_rms)
    rf.dmp.write_json(doc)
    arrays: dict = {}
    header = _flatten(doc, "", arrays)
    arrays["header"] = np.asarray(json.dumps(header, sort_keys=True))
    rf.dmp_npz.write_npz(arrays)
    return doc


def _check_schema(path, schema) -> None:
    if not isinstance(schema, str) or "/" not in schema:
        raise InputError(path, f"no gait-dmp schema entry (found {schema!r}, expected {SCHEMA!r})")
    name, _, ver = schema.partition("/")
    if name != SCHEMA_NAME:
        raise InputError(path, f"not a gait DMP file (schema {schema!r}, expected {SCHEMA!r})")
    if not ver.isdigit():
        raise InputError(path, f"schema version {ver!r} is not a number (expected {SCHEMA!r})")
    if int(ver) > VERSION:
        raise InputError(path, f"format version {ver} is newer than this reader, which supports {SCHEMA!r}; "
                               "update the project")
    if int(ver) != VERSION:
        raise InputError(path, f"format version {ver} is not supported (expected {SCHEMA!r})")


def read_document(path: str | Path) -> dict:
    """The gait-dmp document of ``dmp.json`` or ``dmp.npz`` (schema checked), as plain JSON types."""
    path = Path(path)
    if path.suffix == ".npz":
        data = read_npz(path)
        _check_schema(path, str(data.get("schema", "")) or None)
        try:
            header = json.loads(str(data["header"]))
            arrays = {k: v for k, v in data.items() if k not in ("schema", "header")}
            doc = _unflatten(header, arrays)
        except (KeyError, ValueError, TypeError) as e:
            raise InputError(path, f"malformed gait DMP archive ({type(e).__name__}: {e})") from None
    elif path.suffix == ".json":
        try:
            doc = json.loads(path.read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise InputError(path, "file not found") from None
        except (UnicodeDecodeError, json.JSONDecodeError) as e:
            raise InputError(path, f"not valid JSON ({e})") from None
        if not isinstance(doc, dict):
            raise InputError(path, "not a gait DMP document (top level is not an object)")
        _check_schema(path, doc.get("schema"))
    else:
        raise InputError(path, "a gait DMP file ends in .json or .npz")
    return doc


def load(path: str | Path, check_reference: bool = True) -> GaitDMP:
    """Read ``dmp.json`` or ``dmp.npz``; with ``check_reference`` the model must reproduce the stored
    reference rollout to 1e-9 m (it does to ~1e-15 for an intact file)."""
    doc = read_document(path)
    try:
        model = from_dict(doc)
        if check_reference:
            ref = reference_rollout(model, int(doc["reference"]["steps"]), float(doc["reference"]["dt_s"]))
            for name in PRIMITIVES:
                stored = _arr(doc, "reference", name, shape=ref[name].shape)
                err = float(np.max(np.abs(stored - ref[name])))
                if err > 1e-9:
                    raise ValueError(f"the primitives do not reproduce reference.{name} (max error {err:.3g} m)")
    except KeyError as e:
        raise InputError(path, f"malformed gait DMP file: missing field {e}") from None
    except (ValueError, TypeError, IndexError, AttributeError) as e:
        raise InputError(path, f"malformed gait DMP file: {e}") from None
    model.document = doc
    return model
