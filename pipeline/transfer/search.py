"""The fit's search space, objective and solver: one constrained search over the gait's task parameters
(thesis ch. 6.1.1's locomotion parameters, carried from scaling to what the robot can walk).

The variables, each relative to the scaled demonstration (:class:`FitSpace`):

==========================  ==================================  =====================================
variable                    value                               bounds
==========================  ==================================  =====================================
``stride``                  fraction of the scaled stride       [floor, the user's cap]
``clearance``               fraction of the scaled clearance    [the least lift, the user's cap]
``cadence``                 fraction of the scaled cadence      [``min_cadence``, the fastest rhythm]
``step_width``              fraction of the scaled width        [the soles' least gap, 1]
``hip_height_oscillation``  fraction of the pelvis' bob         [0, 1], × the stride fraction
``hip_height``              pelvis offset [m]                   the user's ± ``height_range`` × leg
==========================  ==================================  =====================================

Fractions and the cadence are searched in log space, so that halving and doubling are the same distance; each
variable is mapped onto [0, 1] for the solver (:meth:`FitSpace.unit`).

The objective (:func:`objective`) says what a user of the walk values: first the scaled demonstration's
speed, stride × cadence (weight :data:`SPEED_WEIGHT`), then its shape, each parameter's squared log-ratio to
its scaled value with the weights of :data:`SHAPE_WEIGHTS`. Stride and cadence weigh alike: they are the
speed's two factors, and with the speed weighing 4 × either, a stride cut to a fraction f is made up by a
cadence of f^-0.8 where the joints allow (4/(4+1) of the lost speed). Clearance and step width weigh a quarter:
a flat sole over flat ground needs little lift, and a narrower step is a person's own answer to a narrow
base. The pelvis' oscillation weighs least (the LIPM holds the CoG at one height), the hip height less still
(a tie goes to the user's posture).

The solver is scipy's COBYQA (:func:`scipy.optimize.minimize`, bounds and one nonlinear constraint, the
constraint's graded slack ``score`` ≥ 0 of :class:`pipeline.transfer.fit.Evaluation`), deterministic for the
same inputs. Every test is cached on its point; the answer is the best feasible point of the whole record,
whatever the solver's last iterate (:func:`solve`).
"""
from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field

import numpy as np

log = logging.getLogger(__name__)

SPEED_WEIGHT = 4.0
SHAPE_WEIGHTS = {"stride": 1.0, "cadence": 1.0, "clearance": 0.25, "step_width": 0.25,
                 "hip_height_oscillation": 0.1, "hip_height": 0.05}
NAMES = ("stride", "clearance", "cadence", "step_width", "hip_height_oscillation", "hip_height")
LOG_VARIABLES = ("stride", "clearance", "cadence", "step_width")


@dataclass(frozen=True)
class FitSpace:
    """Bounds of the search (``bounds[name] = (lo, hi)``, fractions of the scaled value, the hip height in
    metres from the user's), the starting point ``start`` (the scaled demonstration within the bounds),
    ``height_scale_m``, the hip-height range that the objective's hip term is measured in, and
    ``speed_reference``, the speed the objective's first term keeps (a user's stride cap is a choice: the
    capped walk's speed is the one kept, and no quicker rhythm makes up for the cap)."""

    bounds: dict
    start: dict
    height_scale_m: float = 1.0
    speed_reference: float = 1.0   # the speed the objective keeps, × the scaled one (the user's stride cap)

    @property
    def free(self) -> tuple:
        """The variables the solver moves (those whose bounds are not one point)."""
        return tuple(n for n in NAMES if self.bounds[n][1] - self.bounds[n][0] > 1e-12)

    def _ends(self, name: str) -> tuple[float, float]:
        lo, hi = self.bounds[name]
        return (math.log(lo), math.log(hi)) if name in LOG_VARIABLES else (lo, hi)

    def unit(self, values: dict) -> np.ndarray:
        """``values`` mapped onto [0, 1] per free variable."""
        out = []
        for n in self.free:
            a, b = self._ends(n)
            v = math.log(values[n]) if n in LOG_VARIABLES else values[n]
            out.append(min(1.0, max(0.0, (v - a) / (b - a))))
        return np.array(out)

    def values(self, u) -> dict:
        """The point of the unit vector ``u`` (fixed variables at their one value), rounded to 1e-9 so that
        a cached test is found again."""
        out = {n: self.bounds[n][0] for n in NAMES}
        for n, x in zip(self.free, np.clip(np.asarray(u, dtype=float), 0.0, 1.0)):
            a, b = self._ends(n)
            v = a + float(x) * (b - a)
            out[n] = math.exp(v) if n in LOG_VARIABLES else v
        return {n: round(v, 9) for n, v in out.items()}


def objective(space: FitSpace, values: dict) -> float:
    """The search's objective (module docstring): the speed's and each parameter's weighted squared log-ratio
    to the scaled demonstration (0 is the scaled gait itself)."""
    speed = math.log(values["stride"]) + math.log(values["cadence"]) - math.log(space.speed_reference)
    j = SPEED_WEIGHT * speed ** 2
    for n in LOG_VARIABLES:
        j += SHAPE_WEIGHTS[n] * math.log(values[n]) ** 2
    j += SHAPE_WEIGHTS["hip_height_oscillation"] * (1.0 - values["hip_height_oscillation"]) ** 2
    j += SHAPE_WEIGHTS["hip_height"] * ((values["hip_height"] - space.start["hip_height"]) / space.height_scale_m) ** 2
    return float(j)


@dataclass
class Record:
    """Every point tested by one test function: ``tests[key] = (values, evaluation)`` in the order tested."""

    tests: dict = field(default_factory=dict)

    def best(self, space: FitSpace):
        """The feasible point of least objective and its evaluation, or None; ties go to the first tested."""
        ok = [(objective(space, v), i, v, e) for i, (v, e) in enumerate(self.tests.values()) if e.ok]
        if not ok:
            return None
        _, _, v, e = min(ok, key=lambda r: (r[0], r[1]))
        return v, e


def cached(test, record: Record):
    """``test(values) -> Evaluation`` remembered in ``record`` by its point."""
    def run(values: dict):
        key = tuple(values[n] for n in NAMES)
        if key not in record.tests:
            record.tests[key] = (values, test(values))
        return record.tests[key][1]
    return run


def anchor(space: FitSpace, run, start: dict, corners: list) -> dict | None:
    """A feasible point on the way from ``start`` (which fails) to the first of ``corners`` that passes: the
    boundary along that segment found by Brent's method on the test's graded slack
    (:func:`scipy.optimize.brentq`), then its passing side. None where no corner passes."""
    from scipy.optimize import brentq

    u0 = space.unit(start)
    for corner in corners:
        if not run(corner).ok:
            continue
        u1 = space.unit(corner)
        along = lambda s: space.values(u0 + s * (u1 - u0))   # noqa: E731
        try:
            s = brentq(lambda s: run(along(s)).score, 0.0, 1.0, xtol=1.0 / 256, maxiter=12)
        except (ValueError, RuntimeError):   # no sign change found: the corner itself
            return corner
        for x in (s, s + 1.0 / 128, s + 1.0 / 32, 1.0):
            if run(along(min(x, 1.0))).ok:
                return along(min(x, 1.0))
    return None


def solve(space: FitSpace, test, record: Record, *, starts: list | None = None, corners: tuple = (),
          radius: float = 0.25, resolution: float = 1.0 / 64, max_tests: int = 80, runs: int = 2):
    """Minimise :func:`objective` subject to ``test(values).score >= 0`` over ``space`` by COBYQA.

    From the best ``runs`` of ``starts`` (default the space's start) that pass, by objective; where none
    passes, from one feasible point per group of ``corners`` (a list of lists of points), between the first
    start and the group's first passing corner (:func:`anchor`): the constraint is not convex (a lower pelvis
    opens a longer stride, for example), so the solver runs from each, ``max_tests`` tests at most each.
    ``radius`` and ``resolution``: the solver's first and last trust radius in unit coordinates. Returns the
    best feasible point of ``record`` (None where none was found)."""
    run = cached(test, record)
    starts = starts or [space.start]
    good = sorted((p for p in starts if run(p).ok), key=lambda p: objective(space, p))[:runs]
    if good and objective(space, good[0]) <= 1e-12:
        return record.best(space)   # the scaled gait itself walks: nothing to search
    if not good:
        good = [a for a in (anchor(space, run, starts[0], list(g)) for g in corners) if a is not None]
    for s in dict.fromkeys(tuple(sorted(a.items())) for a in good):
        _cobyqa(space, run, dict(s), radius, resolution, max_tests)
    best = record.best(space)
    log.debug("fit search: %d tests, best %s", len(record.tests), None if best is None else best[0])
    return best


def _cobyqa(space: FitSpace, run, start: dict, radius: float, resolution: float, max_tests: int) -> None:
    """One run of COBYQA from ``start``; its points land in the record behind ``run``."""
    from scipy.optimize import NonlinearConstraint, minimize

    if not space.free:
        return
    minimize(lambda u: objective(space, space.values(u)), space.unit(start), method="COBYQA",
             bounds=[(0.0, 1.0)] * len(space.free),
             constraints=NonlinearConstraint(lambda u: run(space.values(u)).score, 0.0, np.inf),
             options={"maxfev": max_tests, "initial_tr_radius": radius, "final_tr_radius": resolution,
                      "feasibility_tol": 1e-6})
