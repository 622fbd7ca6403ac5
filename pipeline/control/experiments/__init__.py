"""The adaptive-locomotion experiments of thesis ch. 7 on the robot, in PyBullet (:mod:`pipeline.control.sim`).

Each experiment is one module with ``run(lab, *, short=False, jobs=...)``, which returns a JSON-ready dict:
``outcome`` (``"ok"``/``"failed"``), the measured ``figures`` beside the ``thesis`` ones
(:mod:`pipeline.thesis_reference`), ``series`` and ``boxes`` for the plots; and ``plot(doc, path)``, its PNG.
``short`` runs the reduced version the tests use (fewer bisection steps, fewer instants); ``jobs`` is how many
simulations may run at once (step-up searches, push bisections, stairs seeds; the single walks ignore it). Each
module registers itself as ``EXPERIMENT`` (:class:`~pipeline.control.experiments.common.Experiment`), collected in
:data:`EXPERIMENTS` in the order of the thesis; a new experiment is one module and a line here. The lab
(:class:`~pipeline.control.lab.Lab`) is passed explicitly; parallel runs fork it (:func:`fork_map`).

Modules: ``planners`` (the four planners), ``common`` (the registry entry, :func:`fork_map`, the terrain runs,
the series, the walk figure), and one per experiment: ``step_up``, ``two_blocks``, ``step_over``, ``narrow_path``,
``turn``, ``stairs``, ``push``.

Terrain is placed on the robot's nominal landings (the calibration run of :mod:`pipeline.control.lab`) and
perceived with Gaussian noise (:class:`~pipeline.control.perception.Perception`); every directive is issued at
the instants the thesis gives (double support, foot-off, foot contact), read off the legs' phases. Block
heights, footprints and push forces are bisected (:func:`pipeline.validate.sweep.bisect`), obstacle heights run
on a grid (``step_over``): "works" is upright at the end and past the obstacle.
"""
from __future__ import annotations

from pipeline.control.experiments import (narrow_path, push, stairs, step_over, step_up, turn,  # noqa: F401
                                          two_blocks)
from pipeline.control.experiments.common import Experiment, fork_map
from pipeline.control.experiments.planners import (HEEL_ZONE_M, NarrowPathPlanner, StepOverPlanner,
                                                    TerrainPlanner, TurnPlanner)
from pipeline.control.experiments.stairs import STAIR_RISE_M
from pipeline.control.experiments.step_up import STRATEGIES, VARIANTS
from pipeline.thesis_reference import ASTI_FOOT_M, ASTI_MASS_KG

EXPERIMENTS: dict[str, Experiment] = {m.EXPERIMENT.name: m.EXPERIMENT for m in (
    step_up, two_blocks, step_over, narrow_path, turn, stairs, push)}

__all__ = ["ASTI_FOOT_M", "ASTI_MASS_KG", "EXPERIMENTS", "HEEL_ZONE_M", "STAIR_RISE_M", "STRATEGIES", "VARIANTS",
           "Experiment", "NarrowPathPlanner", "StepOverPlanner", "TerrainPlanner", "TurnPlanner", "fork_map"]
