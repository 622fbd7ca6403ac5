"""The online gait controller of thesis ch. 7.2 (Fig. 7.1): coupled leg oscillators (eq. 7.1) with phase
resetting on foot contact, the feet's rhythmic/discrete DMPs driven by them, leg IK, joint position targets.

One control step (:meth:`GaitController.step`, every ``dt`` [s], default 10 ms):

1. **Sensing** (force sensors of ch. 7.1.1): the normal force of each foot [N]. A *contact* is the force rising
   through ``contact_threshold`` × body weight while the leg is in the late swing or the early stance of its
   phase; with ``phase_reset`` it schedules the reset of that leg's phase to the strike phase 0 after
   ``reset_delay_s`` (the delta term of eq. 7.1, Δt). Contacts are logged either way.
2. **Directives** (the high-level layer): the per-leg task parameters (step length, foot clearance, hip height,
   lateral offset; cadence shared), rhythmic overrides of one axis' baseline/amplitude, the rhythmic ↔
   discrete switch of a leg with its goals (:meth:`pipeline.dmp.gait_dmp.GaitDMP.request_discrete`), and the
   curvature of a turn. They are plain attributes and calls (:meth:`set_task`, :meth:`override`,
   :meth:`discrete`, :attr:`curvature`) that an experiment's planner makes between steps.
3. **Pattern generation**: the task parameters → each leg's primitive parameters (the mapping of
   :mod:`pipeline.dmp.gait_dmp`, right = mirror); the DMPs integrate ``substeps`` times.
   The walk starts from standing by ramps of the same parameters (minimum jerk in the left leg's cycles):
   clearance and lateral sway over ``[0, R)``, step length over ``[R, 2R)`` (R = ``ramp_cycles``), as the
   generation path does (:func:`pipeline.transfer.generate.ramped_parameters`).
4. **IK** (:class:`pipeline.control.leg_ik.LegIK`): the feet in the pelvis' heading frame (x forward, y left, z up;
   the root frame turned by ``Robot.heading_rotation``) → leg joint angles; with a turn of curvature κ [1/m] each
   foot also yaws by κ (x − x̄) in that frame (x̄ its x baseline), so that the
   pelvis turns by κ × (step length) per step over the stance foot, and the step lengths differ per leg by
   ±κ w (w the lateral offset): the arc of radius 1/κ. (The thesis' Asti turned by the feet slipping;
   PyBullet's loaded soles hold, measured at < 0.1° per stance, so the yaw is commanded.)

No postural feedback: nothing here reads the trunk's orientation or the CoM (ch. 7.1.2, "without ... a
closed-loop postural control system"). Units: m, s, rad, N. Deterministic: no randomness here.
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field

import numpy as np

from pipeline.blend import min_jerk
from pipeline.control.leg_ik import SIDES, LegIK
from pipeline.dmp.canonical import TWO_PI
from pipeline.dmp.gait_dmp import AXES, MIRROR, GaitDMP
from pipeline.transfer.generate import ramped_parameters
from pipeline.transfer.robot import Robot

LEG_TASK = ("step_length", "foot_clearance", "hip_height", "lateral_offset")


@dataclass
class ControllerSettings:
    """Fixed settings of a run (the thesis keeps "the same set of model and control unit parameters")."""

    dt: float = 0.01                   # control period [s]
    substeps: int = 10                 # DMP integration steps per control step
    K_phi: float = 2.0                 # oscillator coupling of eq. 7.1 (docs/decisions.md)
    phase_reset: bool = True           # reset the leg's phase on foot contact (eq. 7.1)
    reset_delay_s: float = 0.0         # Δt of eq. 7.1 [s]
    contact_phase: float = 0.0         # phi_contact of eq. 7.1: the phase a contact resets to [rad]
    early_margin: float = 0.1          # only contacts this much before phi_contact reset [rad]
    contact_threshold: float = 0.1     # contact when the foot's normal force rises through this × weight
    release_threshold: float = 0.02    # the foot is off the floor below this × weight (arms the next contact)
    ramp_cycles: float = 1.0           # start-from-standing ramps [cycles]
    lateral_sway: float = 1.0


@dataclass
class Contact:
    t: float
    leg: str
    phase: float          # the leg's phase at contact, wrapped to [-pi, pi) around the strike [rad]
    reset: bool
    early: bool = False   # sooner than expected: more than early_margin before phi_contact (resets if enabled)


@dataclass
class GaitController:
    """Online controller (module docstring). ``gait``: the controller's :class:`GaitDMP` (copied)."""

    robot: Robot
    gait: GaitDMP
    settings: ControllerSettings = field(default_factory=ControllerSettings)

    def __post_init__(self):
        self.gait = copy.deepcopy(self.gait)
        self.ik = LegIK(self.robot)
        self.weight_n = self.robot.mass * 9.81
        self.task = {s: {k: float(self.gait.nominal[k]) for k in LEG_TASK} for s in SIDES}
        self.cadence = float(self.gait.nominal["cadence"])
        self.curvature = 0.0
        self.overrides: dict = {}            # (side, axis) -> {"baseline": v | None, "amplitude": v | None}
        # per leg, additions to its task parameters on top of the directives (the balance layer's step
        # adjustment, :meth:`~pipeline.validate.pybullet_check.balance.OnlineBalanceState.step_offsets`); empty: none
        self.task_offsets: dict = {s: {} for s in SIDES}
        self.contacts: list[Contact] = []
        self.t = 0.0
        self._armed = [False, False]
        self._fz_prev = np.zeros(2)
        self.phi_off = self.gait.stance_phase_end()
        self.out: dict = {}

    # ------------------------------------------------------------------------------------------ directives
    def set_task(self, side: str | None = None, **task) -> None:
        """Set task parameters of one leg (``side``) or both (``None``); ``cadence`` is shared."""
        if "cadence" in task:
            self.cadence = float(task.pop("cadence"))
        bad = set(task) - set(LEG_TASK)
        if bad:
            raise ValueError(f"unknown task parameter(s) {sorted(bad)}")
        for s in (SIDES if side is None else (side,)):
            self.task[s].update({k: float(v) for k, v in task.items()})

    def restore(self, side: str | None = None, *keys) -> None:
        """Back to the demonstration's values (all task parameters, or ``keys``) for one leg or both."""
        for s in (SIDES if side is None else (side,)):
            for k in (keys or LEG_TASK):
                self.task[s][k] = float(self.gait.nominal[k])

    def override(self, side: str, axis: str, baseline: float | None = None, amplitude: float | None = None,
                 stop: bool = False) -> None:
        """Pin one axis' rhythmic baseline and/or amplitude of a leg (in that leg's root-frame coordinates);
        both ``None`` removes the override. ``stop``: also zero that axis' velocity in the leg's rhythmic state,
        so the output stays where it is and settles on the new baseline (the primitive "reset to the current
        value" of ch. 7.3.1) rather than carrying its momentum on."""
        if stop:
            self.gait.rhythmic[f"{side}_foot"].yd[AXES.index(axis)] = 0.0
        if baseline is None and amplitude is None:
            self.overrides.pop((side, axis), None)
        else:
            self.overrides[(side, axis)] = {"baseline": baseline, "amplitude": amplitude}

    def discrete(self, side: str, on: bool = True, goals: dict | None = None) -> None:
        """Switch a leg to its discrete primitives (or back) at the next segment boundaries (ch. 7.2.2)."""
        self.gait.request_discrete(side, on, goals)

    # ------------------------------------------------------------------------------------------ state
    @property
    def phases(self) -> np.ndarray:
        return self.gait.osc.phases.copy()

    @property
    def cycle(self) -> float:
        """Cycles of the left leg since the start."""
        return float(self.gait.osc.phases[0] / TWO_PI)

    def leg_phase(self, side: str) -> float:
        """The leg's phase wrapped to [0, 2 pi)."""
        return float(self.gait.osc.phases[SIDES.index(side)] % TWO_PI)

    def in_stance(self, side: str) -> bool:
        """The leg's phase is in the demonstration's stance part [0, foot-off)."""
        return self.leg_phase(side) < self.phi_off

    def ramps(self) -> tuple[float, float]:
        """(forward, in-place) start ramp factors at the current cycle."""
        R = self.settings.ramp_cycles
        c = self.cycle
        return min_jerk((c - R) / R), min_jerk(c / R)

    @property
    def walking(self) -> bool:
        """Past the start ramps: the legs step with the full parameters."""
        return self.cycle >= 2 * self.settings.ramp_cycles

    # ------------------------------------------------------------------------------------------ running
    def _leg_parameters(self, side: str, s_f: float, s_p: float) -> dict:
        task = dict(self.task[side])
        for k, v in self.task_offsets[side].items():
            task[k] += v
        if self.curvature:
            task["step_length"] *= 1.0 + (1 if side == "right" else -1) * self.curvature * task["lateral_offset"]
        # the lateral sway keeps its ratio to the stance width, the mean of the legs' lateral offsets (a LIPM's
        # CoM amplitude is proportional to its CoP's at a given period): wider feet with the demonstration's
        # sway leave the CoM inside the stance foot
        sway = self.settings.lateral_sway * np.mean([self.task[s]["lateral_offset"] for s in SIDES]) \
            / float(self.gait.nominal["lateral_offset"])
        pp = ramped_parameters(self.gait, {**task, "cadence": self.cadence}, s_f, s_p, sway)
        g, r = pp["foot_baseline"], pp["foot_amplitude"]
        for i, ax in enumerate(AXES):
            ov = self.overrides.get((side, ax))
            if ov:
                m = MIRROR[i] if side == "right" else 1.0
                if ov["baseline"] is not None:
                    g[i] = m * ov["baseline"]
                if ov["amplitude"] is not None:
                    r[i] = ov["amplitude"]
        return pp

    def _apply(self) -> None:
        s_f, s_p = self.ramps()
        g = self.gait
        for side in SIDES:
            pp = self._leg_parameters(side, s_f, s_p)
            d = g.rhythmic[f"{side}_foot"]
            d.baseline = pp["foot_baseline"] * (MIRROR if side == "right" else 1.0)
            d.amplitude = pp["foot_amplitude"]
            d.period = pp["period"]
            if side == "left":
                cp = g.rhythmic["cop"]
                cp.baseline, cp.amplitude, cp.period = pp["cop_baseline"], pp["cop_amplitude"], pp["period"]
                g.osc.period = pp["period"]

    def start(self) -> np.ndarray:
        """At rest on both feet, every amplitude zero; returns the standing configuration (soles on z = 0,
        their midpoint at the origin)."""
        s_f, s_p = 0.0, 0.0
        self.gait.reset_at_rest(self._leg_parameters("left", s_f, s_p))
        self.gait.osc.K_phi = self.settings.K_phi
        self._apply()
        for d in self.gait.rhythmic.values():
            d.y, d.yd = np.array(d.baseline, dtype=float), np.zeros_like(d.y)
        self.gait.out = {s: (self.gait.rhythmic[f"{s}_foot"].y.copy(), np.zeros(3)) for s in SIDES}
        self.t = 0.0
        q = self._ik()
        self.q = self.ik.root_to_floor(q)
        return self.q.copy()

    def start_walking(self, past_strike_s: float = 0.0) -> None:
        """At the left strike of steady walking: phases (0, -pi), the demonstration's state, nominal task
        parameters with the ramps complete (used after a lead-in walk that ends at a left strike); then the
        primitives advance by ``past_strike_s`` [s] (the lead-in's last sample comes that long after its
        strike: without it the feet lag the walk by up to one sample, mm in swing)."""
        self.gait.reset(K_phi=self.settings.K_phi)
        self.gait.osc.phases += TWO_PI * 2.0 * self.settings.ramp_cycles      # past the ramps
        for d in self.gait.rhythmic.values():
            d.canonical.phase += TWO_PI * 2.0 * self.settings.ramp_cycles
        self._apply()
        n = int(math.ceil(past_strike_s / (self.settings.dt / self.settings.substeps) - 1e-9))
        for _ in range(n):
            self.gait.step(past_strike_s / n)
        self.t = 0.0
        self.q = self._ik()

    def sense(self, fz) -> None:
        """Foot normal forces [N] (left, right) at the end of the last control step: contact events."""
        fz = np.asarray(fz, float)
        st = self.settings
        swing = TWO_PI - self.phi_off
        for i, side in enumerate(SIDES):
            ph = self.leg_phase(side)
            # armed once the foot is off the floor in the first half of its swing: one contact per swing
            if fz[i] < st.release_threshold * self.weight_n and self.phi_off <= ph < self.phi_off + 0.5 * swing:
                self._armed[i] = True
            window = ph >= self.phi_off + 0.3 * swing or ph < 0.5 * self.phi_off
            if (self._armed[i] and window and self.cycle >= self.settings.ramp_cycles + 0.5
                    and fz[i] >= st.contact_threshold * self.weight_n > self._fz_prev[i]):
                self._armed[i] = False
                rel = float((ph - st.contact_phase + math.pi) % TWO_PI - math.pi)    # < 0: early
                # "a phase reset is applied as soon as the robot senses the foot has hit the ground sooner
                # than expected" (ch. 7.5.1): on time or late, the primitive goes on
                early = bool(rel < -st.early_margin)
                reset = st.phase_reset and early
                self.contacts.append(Contact(self.t, side, float((ph + math.pi) % TWO_PI - math.pi), reset, early))
                if reset:
                    self.gait.osc.reset(side, st.contact_phase, st.reset_delay_s)
        self._fz_prev = fz

    def _ik(self) -> np.ndarray:
        targets = {}
        for side in SIDES:
            y = self.gait.out[side][0]
            yaw = 0.0
            if self.curvature:
                x0 = self.gait.rhythmic[f"{side}_foot"].baseline[0]
                yaw = self.curvature * (y[0] - x0)
            targets[side] = (y, yaw)
        self.out = {s: targets[s][0].copy() for s in SIDES}
        self.out_yaw = {s: targets[s][1] for s in SIDES}
        return self.ik.solve(targets)

    def step(self) -> np.ndarray:
        """Advance by ``dt``; returns the joint configuration (heading frame at the origin) to track."""
        st = self.settings
        self._apply()
        h = st.dt / st.substeps
        for _ in range(st.substeps):
            self.gait.step(h)
        self.t += st.dt
        self.q = self._ik()
        return self.q.copy()
