"""Shared fixtures: where the real lab files live, and a skip when they are absent."""
from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SHARED_DATA = ROOT.parent / "shared" / "data"


def shared_file(rel: str) -> Path:
    """Path of a real trial in ../shared/data; skips the test when that folder or file is absent."""
    p = SHARED_DATA / rel
    if not SHARED_DATA.is_dir():
        pytest.skip(f"real-data folder {SHARED_DATA} is absent (clone the project beside ../shared)")
    if not p.exists():
        pytest.skip(f"{p} is absent from the real-data folder")
    return p


@pytest.fixture
def shared():
    return shared_file
