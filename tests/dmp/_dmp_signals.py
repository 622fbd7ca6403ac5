"""Demonstration signals and fixtures for the DMP tests (no conftest.py here: it would shadow tests/conftest.py)."""
from __future__ import annotations

import numpy as np
import pytest


def fig41(t, period=1.0):
    """The thesis Fig. 4.1 signal sin(w t) + sin(3 w t) / 3, w = 2 pi / period (amplitude 1)."""
    w = 2 * np.pi / period
    return np.sin(w * t) + np.sin(3 * w * t) / 3.0


def min_jerk(s):
    return 10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5


@pytest.fixture
def fig41_demo():
    """One period of the Fig. 4.1 signal at 100 Hz: (t, y, period, dt)."""
    dt, period = 0.01, 1.0
    t = np.arange(0.0, period, dt)
    return t, fig41(t, period), period, dt
