"""One artifact layer (issue 18): only pipeline/io/layout.py spells an artifact's file name, and its paths are
the ones the stages write."""
from __future__ import annotations

import ast
import re

from pipeline.io import layout
from pipeline.io.layout import GAITS, RobotFolder
from tests.conftest import ROOT

# a whole string that is a file name or a glob of one (prose that mentions a file is not a path)
FILE_NAME = re.compile(r"(?:[\w{}<>*.-]+/)*[\w{}<>*-]*[\w}>*]\.(?:npz|json|csv|png|gif|html|pdf)")


def _strings(tree: ast.AST):
    """``(line, text)`` of every string constant that is not a docstring; an f-string as its text with ``{}``."""
    skip = set()
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if isinstance(node, (ast.Module, ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)) and body:
            if isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                skip.add(id(body[0].value))
    for node in ast.walk(tree):
        if isinstance(node, ast.JoinedStr):
            skip.update(id(v) for v in node.values)
            yield node.lineno, "".join(v.value if isinstance(v, ast.Constant) else "{}" for v in node.values)
        elif isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in skip:
            yield node.lineno, node.value


def test_only_the_layout_spells_a_file_name():
    found = []
    for folder in ("pipeline", "stages", "bench"):
        for f in sorted((ROOT / folder).rglob("*.py")):
            rel = f.relative_to(ROOT).as_posix()
            if rel == "pipeline/io/layout.py":
                continue
            for line, text in _strings(ast.parse(f.read_text(encoding="utf-8"))):
                if FILE_NAME.fullmatch(text.strip()):
                    found.append(f"{rel}:{line}: {text!r}")
    assert not found, "file names outside pipeline/io/layout.py:\n" + "\n".join(found)


def test_the_policy_sees_what_it_forbids():
    """The scan flags a plain name, an f-string name and a glob, and passes prose and bare suffixes."""
    src = 'a = "plan.json"\nb = f"walk_{g}.npz"\nc = "*.json"\nd = "the plan.json file"\ne = ".npz"\n'
    flagged = [t for _, t in _strings(ast.parse(src)) if FILE_NAME.fullmatch(t.strip())]
    assert flagged == ["plan.json", "walk_{}.npz", "*.json"]


def test_the_robot_folder_holds_every_robot_artifact_once(tmp_path):
    rf = RobotFolder.of(tmp_path, "g1")
    arts = [rf.plan, rf.plan_meta, rf.joints, rf.joints_30hz, rf.feet, rf.ik, rf.dmp, rf.dmp_npz, rf.replay,
            rf.dynamics, rf.dynamics_series, rf.dynamics_png, rf.sweep_csv, rf.sweep, rf.calibration,
            *(f(g) for g in GAITS for f in (rf.walk, rf.walk_meta, rf.walk_csv, rf.replay_series, rf.replay_png,
                                             rf.replay_gif)),
            *(f(n) for n in ("push", "stairs") for f in (rf.experiment, rf.experiment_png))]
    paths = [a.path for a in arts]
    assert len(set(paths)) == len(paths)
    assert all(p.parent in (rf.path, rf.experiments) for p in paths)
    assert all(a.made_by for a in arts)


def test_a_missing_artifact_names_the_stage_that_makes_it(tmp_path):
    import pytest

    from pipeline.errors import InputError

    with pytest.raises(InputError, match=r"missing \(run the scale stage first\)"):
        RobotFolder.of(tmp_path, "g1").plan.read_npz()
    assert RobotFolder.of(tmp_path, "g1").replay.read_optional() is None


def test_defaults_are_the_make_tree():
    assert layout.TRIALS.as_posix() == "processed/trials" and layout.DEMO.as_posix() == "processed/demo.npz"
    assert RobotFolder.of(layout.ROBOTS, "g1").plan.path.as_posix() == "processed/robots/g1/plan.npz"
