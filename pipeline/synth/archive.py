"""A synthetic lab archive (issue 19): many subjects, each with several passes of both conditions, the physics
of the default data (:mod:`pipeline.synth.lab`) and its labelled truth per trial, plus one manifest.

Subjects differ the way a cohort does: stature ~ N(1.72, 0.09) m (clipped to 1.50-1.95), mass from a body-mass
index ~ N(23.5, 2.5) kg/m²; each subject walks at a speed of their own: the conditions' stride scaled by stature
(the default data's subject is 1.85 m) and by a personal factor ~ N(1, 0.06), the cadence by another ~ N(1,
0.05). So the condition effect (normal vs robot-like, Tables 5-3/5-4) comes with a between-subject variance, the
case a mixed model with the subject as a random effect is for. Same seed, same bytes.
"""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from pipeline.io import layout
from pipeline.io.artifacts import write_json, write_text
from pipeline.synth.anthropometry import Body
from pipeline.synth.conditions import NORMAL, ROBOT_LIKE
from pipeline.synth.dataset import manifest_text, write_subject

DEFAULT_HEIGHT_M = 1.85   # the default data's subject (Body's default)


def subject_id(k: int) -> str:
    return f"P{k:03d}"


def cohort(n: int, seed: int) -> list[dict]:
    """``n`` subjects: id, Body, stride and cadence factors (module docstring)."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(1, n + 1):
        h = float(np.clip(rng.normal(1.72, 0.09), 1.50, 1.95))
        bmi = float(np.clip(rng.normal(23.5, 2.5), 18.0, 32.0))
        out.append({"id": subject_id(k), "body": Body(height=round(h, 3), mass=round(bmi * h * h, 1)),
                    "stride_factor": float(rng.normal(1.0, 0.06)), "cadence_factor": float(rng.normal(1.0, 0.05))})
    return out


def build_archive(folder: str | Path, subjects: int, trials: int, seed: int = 1) -> list[Path]:
    """Write ``subjects`` × ``trials`` passes (``trials // 2`` robot-like, the rest normal, at least one each)
    and ``trials.toml`` into ``folder``, plus ``.cohort.json`` (:func:`pipeline.io.layout.cohort_in`: each subject's anthropometry and factors: the
    truth of the between-subject differences). Returns the files written (sorted)."""
    if subjects < 1 or trials < 2:
        raise ValueError("an archive needs at least 1 subject and 2 trials per subject (one per condition)")
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    n_robot = max(trials // 2, 1)
    written, manifest = [], []
    people = cohort(subjects, seed)
    for i, s in enumerate(people):
        body = s["body"]
        scale = body.height / DEFAULT_HEIGHT_M
        conds = {c.name: replace(c, stride=c.stride * scale * s["stride_factor"],
                                 stride_sd=c.stride_sd * scale, cadence=c.cadence * s["cadence_factor"])
                 for c in (NORMAL, ROBOT_LIKE)}
        passes = {"robot-like": (ROBOT_LIKE, "robot", n_robot), "normal": (NORMAL, "normal", trials - n_robot)}
        files, entries = write_subject(folder, s["id"], body, passes, seed=seed * 100_003 + 1000 * i,
                                       csv_pass=None, conditions=conds)
        written += files
        manifest.append((s["id"], body, entries))
    path = layout.manifest_in(folder)
    write_text(path, manifest_text(manifest, f"a synthetic archive, {subjects} subjects × {trials} trials, "
                                             f"seed {seed} (stages.raw)"))
    truth = layout.cohort_in(folder)
    write_json(truth, {"schema": "synth-cohort/1", "seed": seed, "subjects": [
        {"id": s["id"], "height_m": s["body"].height, "mass_kg": s["body"].mass,
         "stride_factor": s["stride_factor"], "cadence_factor": s["cadence_factor"]} for s in people]})
    return sorted([*written, path, truth])
