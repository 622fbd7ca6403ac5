"""No stage imports another stage: what stages share (artifact readers and writers, checks) is library code."""
from __future__ import annotations

import ast

from tests.conftest import ROOT


def test_no_stage_imports_another_stage():
    offenders = []
    for path in sorted((ROOT / "stages").glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            names = [node.module or ""] if isinstance(node, ast.ImportFrom) else \
                [a.name for a in node.names] if isinstance(node, ast.Import) else []
            offenders += [f"{path.name}: {n}" for n in names if n.startswith("stages.") and n != "stages._cli"]
    assert not offenders, offenders
    assert (ROOT / "stages" / "walk.py").exists()  # the scan read the stages
