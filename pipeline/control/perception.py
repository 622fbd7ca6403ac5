"""Perception as thesis ch. 7.1.1 assumes it: the positions and sizes of the objects in the scene are known, up
to additive Gaussian noise (``sigma_m`` [m], standard deviation per coordinate and per extent), drawn once per
object from a seeded generator so that every run of an experiment is the same. World frame, metres."""
from __future__ import annotations

import numpy as np

from pipeline.control.sim import Box


class Perception:
    """Noisy estimates of :class:`~pipeline.control.sim.Box` objects (one draw per object name)."""

    def __init__(self, sigma_m: float = 0.005, seed: int = 0):
        if sigma_m < 0:
            raise ValueError("sigma_m must be >= 0")
        self.sigma_m = float(sigma_m)
        self.seed = int(seed)
        self._cache: dict[str, Box] = {}

    def estimate(self, box: Box) -> Box:
        """The robot's estimate of ``box``: centre and size each perturbed by N(0, sigma²); heights stay ≥ 0."""
        if box.name not in self._cache:
            # one generator per object, seeded by the seed and the name: independent of the query order
            rng = np.random.default_rng([self.seed, *box.name.encode()])
            dc = rng.normal(0.0, self.sigma_m, 3)
            ds = rng.normal(0.0, self.sigma_m, 3)
            size = np.maximum(np.asarray(box.size, float) + ds, 0.0)
            centre = np.asarray(box.centre, float) + dc
            centre[2] = 0.5 * size[2] + (box.centre[2] - 0.5 * box.size[2])       # still resting where it was
            self._cache[box.name] = Box(box.name, tuple(centre), tuple(size), box.terrain)
        return self._cache[box.name]
