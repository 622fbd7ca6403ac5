"""The experiment bench of thesis ch. 7: the controller's demonstration, its lead-in walk, a calibration run,
and helpers for planners (phase events) and outcome checks. Used by :mod:`pipeline.control.experiments`.

Calibration (one flat run with no directive and no reset): ``contact_phase`` (phi_contact of eq. 7.1) is the
mean phase at which the feet's contact forces rise in unperturbed walking, so that a reset is a no-op unless a
contact comes early; the nominal landings (time, side, sole x/y) place the terrain of an experiment where the
feet would land, as a planner would from perception. Times are the controller's (0 at the hand-over, a left
strike of steady walking, left phase 2 R cycles).
"""
from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field, replace

import numpy as np

from pipeline.control.controller import ControllerSettings, GaitController
from pipeline.control.demonstration import fit_control_gait
from pipeline.control.perception import Perception
from pipeline.control.sim import PHYSICS, LeadIn, Prelude, SimResult, lead_in, simulate
from pipeline.dmp.canonical import TWO_PI
from pipeline.dmp.gait_dmp import GaitDMP
from pipeline.progress import Progress
from pipeline.transfer.robot import Robot

log = logging.getLogger(__name__)
LEAD_IN_CYCLES = 4.0       # the walk's ramps last two cycles; two more let its DMP state settle (22 → 0.6 mm)


@dataclass
class Lab:
    robot: Robot
    gait: GaitDMP
    lead: LeadIn
    settings: ControllerSettings
    sigma_m: float = 0.002
    seed: int = 0
    calibration: dict = field(default_factory=dict)
    _prelude: Prelude | None = field(default=None, repr=False, compare=False)   # see run
    progress: Progress | None = field(default=None, repr=False, compare=False)  # counts each run (any process)

    @property
    def period(self) -> float:
        return 120.0 / float(self.gait.nominal["cadence"])

    @property
    def start_cycle(self) -> float:
        """Left-leg cycles at the hand-over (t = 0)."""
        return 2.0 * self.settings.ramp_cycles

    def time_of(self, cycle: float) -> float:
        """Controller time [s] at which the left leg reaches ``cycle`` cycles (nominal timing)."""
        return (cycle - self.start_cycle) * self.period

    def perception(self) -> Perception:
        return Perception(self.sigma_m, self.seed)

    def controller(self, **settings) -> GaitController:
        return GaitController(self.robot, self.gait, replace(self.settings, **settings))

    def run(self, *, duration_s: float, boxes=(), planner=None, pushes=(), stop=None, checkpoints=(), resume=None,
            balance=None, **settings) -> SimResult:
        """One run of the controller (``settings`` override the lab's) from the hand-over, for ``duration_s`` [s]:
        the settling and the lead-in walk are simulated once per process (:class:`~pipeline.control.sim.Prelude`)
        and restored for every run. ``checkpoints`` / ``resume``: :func:`~pipeline.control.sim.simulate`'s (a
        run paused at given times, in the result's ``checkpoints``; a run continued from one of them);
        ``balance``: its balance layer (None: the thesis' open loop)."""
        ctrl = self.controller(**settings)
        n_sub = max(int(round(ctrl.settings.dt / 1e-3)), 1)
        if self._prelude is None or not self._prelude.matches(self.robot, self.lead, dt=ctrl.settings.dt / n_sub,
                                                              **PHYSICS):
            # forked workers inherit it, a copy of the world in their own memory
            self._prelude = Prelude(self.robot, self.lead.q[0], self.lead, dt=ctrl.settings.dt / n_sub, **PHYSICS)
        res = simulate(self.robot, ctrl, duration_s=duration_s, boxes=boxes, planner=planner, pushes=pushes,
                       start=self.lead, stop=stop, prelude=self._prelude, checkpoints=checkpoints, resume=resume,
                       balance=balance)
        if self.progress is not None:
            self.progress.update()
        return res

    def landings(self, side: str) -> list[dict]:
        return [l for l in self.calibration["landings"] if l["side"] == side]


def landing_positions(res: SimResult) -> list[dict]:
    """Sole x, y [m] (world) of every contact event of a run, at the contact's control step."""
    t = res.series["t"]
    out = []
    for c in res.contacts:
        k = int(np.clip(np.searchsorted(t, c["t_s"] - 1e-9), 0, len(t) - 1))
        i = 0 if c["leg"] == "left" else 1
        out.append({"t_s": float(c["t_s"]), "side": c["leg"], "x_m": float(res.series["soles"][k, i, 0]),
                    "y_m": float(res.series["soles"][k, i, 1]), "phase_rad": float(c["phase_rad"])})
    return out


class ControllerFell(Exception):
    """The calibration walk on flat ground fell: a result (the robot's, not the user's input), which the
    experiments stage reports as a failed check; ``result`` is the run."""

    def __init__(self, result):
        self.result = result
        super().__init__(f"the controller does not walk the demonstration on flat ground (fell at "
                         f"{result.fall_time_s:.2f} s, {result.fall_reason})")


def make_lab(robot: Robot, walk: dict, *, sigma_m: float = 0.002, seed: int = 0, settings=None,
             calibration_s: float = 6.0) -> Lab:
    """Fit the controller's demonstration on ``walk`` (arrays of ``walk_nominal.npz`` + ``cadence``), cut the
    lead-in, run the calibration (module docstring)."""
    gait, _ = fit_control_gait(robot, walk)
    settings = settings or ControllerSettings()
    lab = Lab(robot, gait, lead_in(walk, LEAD_IN_CYCLES), settings, sigma_m, seed)
    res = lab.run(duration_s=calibration_s, phase_reset=False)
    if res.fell:
        raise ControllerFell(res)
    lands = landing_positions(res)
    steady = [l["phase_rad"] for l in lands if l["t_s"] > 0.5]
    phi_c = float(np.mean(steady)) if steady else 0.0
    lab.settings = replace(settings, contact_phase=phi_c)
    lab.calibration = {"contact_phase_rad": phi_c, "contact_phase_sd_rad": float(np.std(steady)) if steady else 0.0,
                       "landings": lands, "speed_mps": float((res.series["root"][-1, 0] - res.series["root"][0, 0])
                                                           / res.series["t"][-1]),
                       "step_length_m": float(gait.nominal["step_length"]), "period_s": lab.period}
    log.info("calibration: contact phase %.3f ± %.3f rad, speed %.3f m/s", phi_c,
             lab.calibration["contact_phase_sd_rad"], lab.calibration["speed_mps"])
    return lab


class Planner:
    """Base of an experiment's high-level layer: called every control step with the observation and the
    controller; :meth:`crossed` tells when a leg's phase passes a given point; :attr:`log` keeps the
    directives issued (time [s], text) for the figures."""

    def __init__(self):
        self.prev = None
        self.log: list[tuple[float, str]] = []
        self.n_contacts = 0

    def __call__(self, obs, ctrl) -> None:
        ph = ctrl.phases
        if self.prev is None:
            self.prev = ph.copy()
        new = ctrl.contacts[self.n_contacts:]
        self.n_contacts = len(ctrl.contacts)
        self.tick(obs, ctrl, self.prev, ph, new)
        self.prev = ph.copy()

    def tick(self, obs, ctrl, prev, ph, contacts) -> None:   # pragma: no cover - overridden
        pass

    @staticmethod
    def crossed(side: str, cycle_phase: float, prev, ph) -> bool:
        """The leg's unwrapped phase passed ``cycle_phase`` [rad] (e.g. 2 pi × cycle + phi) since the last call."""
        i = 0 if side == "left" else 1
        return prev[i] < cycle_phase <= ph[i]

    @classmethod
    def struck(cls, prev, ph) -> list[str]:
        """The legs whose phase passed a strike (a whole turn) since the last call, left first."""
        return [s for i, s in enumerate(("left", "right"))
                if cls.crossed(s, cycle_phase(math.floor(ph[i] / TWO_PI), 0.0) + 1e-9, prev, ph)]

    def note(self, t: float, text: str) -> None:
        self.log.append((round(float(t), 3), text))


def survived(res: SimResult, x_beyond: float | None = None) -> bool:
    """Upright at the end of the run (and, with ``x_beyond``, the pelvis past that x [m])."""
    if res.fell:
        return False
    return x_beyond is None or float(res.series["root"][-1, 0]) > x_beyond


def phase_difference_deg(res: SimResult) -> np.ndarray:
    """phi_L - phi_R per control step, wrapped to [0, 360) degrees."""
    ph = res.series["phases"]
    return np.degrees((ph[:, 0] - ph[:, 1]) % TWO_PI)


def cycle_phase(cycle: float, phase: float) -> float:
    return TWO_PI * cycle + phase



