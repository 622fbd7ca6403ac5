"""The four planners of the ch. 7 experiments (:class:`~pipeline.control.lab.Planner`): each issues the
experiment's directives to the controller at the instants the thesis gives (double support, foot-off, foot
contact), read off the legs' phases.

- :class:`TerrainPlanner`: steps on (and off) terrain boxes (7.3.1-7.3.2, 7.5.1: step-up, two blocks, stairs);
- :class:`StepOverPlanner`: lowers the hip, places the last foot and steps over an obstacle (7.4.1);
- :class:`NarrowPathPlanner`: stops and side-steps through an opening in a wall (7.4.2);
- :class:`TurnPlanner`: curves around an obstacle and back (7.4.3).

Lengths [m] in the world frame (x forward, y left, z up); times [s] of the controller.
"""
from __future__ import annotations

import math

import numpy as np

from pipeline.control.lab import Lab, Planner, cycle_phase
from pipeline.control.sim import Box

# a landing heel this close past a higher edge gets the step-down clearance: the learned swing's last forward
# travel below the upper level (5.8 cm on the default robot)
HEEL_ZONE_M = 0.06


def _strike_z(lab: Lab) -> float:
    """The left sole's height in the root frame at the strike (phase 0) of the demonstration [m]."""
    return float(lab.gait.demo["left"][0, 2])


class TerrainPlanner(Planner):
    """Steps on (and off) terrain boxes on the feet's paths, one swing at a time (thesis 7.3.1-7.3.2, 7.5.1).

    Each nominal landing is moved along x so that the foot lands whole on one level, ``margin`` from the
    perceived edges (:meth:`foothold`; a block narrower than the sole: its middle). For each swing that lands on
    or leaves a box or was moved, at the double support before it the step length is set from perception to
    reach that foothold (back to the demonstration's for a step down onto open floor), and at its foot-off the
    clearance is raised to clear the higher of the two levels (more on a step down, see :meth:`tick`); then,
    by ``strategy``:

    - ``"none"``: nothing at all (no step length, no clearance);
    - ``"rhythmic"``: at the foot's contact the z baseline of that leg is reset to the height where the foot
      met the terrain (its commanded z then, above the demonstration's strike height by about the rise), so the
      hip stops rising; the amplitude is kept, and the baseline is released at the leg's next foot-off (7.3.1);
    - ``"rhythmic_flat"``: the thesis' literal wording, the baseline reset to the current value *and* the
      amplitude set to zero: on the default robot this freezes the stance leg's 2-3 cm vertical motion of the
      demonstration, which its balance needs (reported beside the others, not ranked);
    - ``"discrete"``: at the foot-off the leg's vertical axis switches to the discrete primitive whose goal is
      the strike height minus the height of the terrain it lands on (the hip height minus the block), and back
      after the foot has landed on flat ground again (7.3.2).

    ``lateral``: also centre the foot on the box laterally, through the leg's lateral offset from foot-off to
    the next contact of the other leg (7.3.2, Fig. 7.11).
    """

    def __init__(self, lab: Lab, boxes, strategy: str, lateral: bool = False, margin: float = 0.015,
                 step_length: float | None = None, landings: list | None = None, down_gain: float = 2.0):
        super().__init__()
        self.lab, self.strategy, self.lateral, self.down_gain = lab, strategy, lateral, float(down_gain)
        per = lab.perception()
        self.est = [per.estimate(b) for b in boxes if b.terrain]
        self.phi_off = lab.gait.stance_phase_end()
        self.z0 = _strike_z(lab)
        self.nominal = dict(lab.gait.nominal)
        # ``step_length``: the walk's own step for this terrain, set at the first tick (the landings then are
        # those of a run with it, ``landings``); restores go back to it instead of the demonstration's
        self._start_step = step_length
        if step_length is not None:
            self.nominal["step_length"] = float(step_length)
        self.foot = lab.robot.contact_size_m
        self.margin = margin
        self.plan = {}                # (side, cycle) of the landing -> {"height", "x" (target), "y", "box"}
        for l in (lab.calibration["landings"] if landings is None else landings):
            cyc = round(lab.start_cycle + (l["t_s"] / lab.period) - (0.5 if l["side"] == "right" else 0.0))
            x, box = self.foothold(l["x_m"], l["y_m"])
            h = box.top if box is not None else 0.0
            self.plan[(l["side"], cyc)] = {"height": h, "x": x, "y": l["y_m"], "box": box,
                                           "moved": abs(x - l["x_m"]) > 1e-9,
                                           "heel_gap": self._heel_gap(x, l["y_m"], h)}
        self.active = {"left": None, "right": None}

    def _under(self, y) -> list:
        """The perceived boxes under a foot's lateral extent at ``y``."""
        hw = 0.5 * self.foot[1]
        return [b for b in self.est if b.y_range()[0] < y + hw and y - hw < b.y_range()[1]]

    def _heel_gap(self, x, y, level) -> float:
        """How far behind the heel of a foot landing at ``x`` on ``level`` the nearest higher edge is [m]
        (inf when none): a step down whose heel lands within :data:`HEEL_ZONE_M` of it gets more clearance."""
        heel = x - 0.5 * self.foot[0]
        # boxes higher than the landing that begin behind the heel (0 when the heel overhangs one: a foot
        # centred in a gap narrower than the sole)
        ends = [b.x_range()[1] for b in self._under(y) if b.top > level + 1e-9 and b.x_range()[0] < heel]
        return max(heel - max(ends), 0.0) if ends else np.inf

    def foothold(self, x, y):
        """Where a foot aimed at ``(x, y)`` lands whole on one level (the physical sole, ``margin`` from the
        edges): the box whose x range holds ``x``, or the floor between boxes; returns (x, box or None)."""
        boxes = sorted(self._under(y), key=lambda b: b.x_range()[0])
        half = 0.5 * self.foot[0] + self.margin
        box = next((b for b in boxes if b.x_range()[0] <= x <= b.x_range()[1]), None)
        if box is not None:
            lo, hi = box.x_range()
        else:
            lo = max([b.x_range()[1] for b in boxes if b.x_range()[1] < x], default=-np.inf)
            hi = min([b.x_range()[0] for b in boxes if b.x_range()[0] > x], default=np.inf)
        if hi - lo < 2 * half:
            return 0.5 * (lo + hi), box                   # narrower than the foot: its middle
        return float(np.clip(x, lo + half, hi - half)), box

    def _restore_step(self, ctrl) -> None:
        ctrl.set_task(step_length=self.nominal["step_length"])

    def _landing(self, side, cyc):
        return self.plan.get((side, cyc))

    def tick(self, obs, ctrl, prev, ph, contacts):
        if self._start_step is not None:
            self._restore_step(ctrl)
            self.note(obs.t, f"step length {self._start_step:.3f} m for the terrain ahead")
            self._start_step = None
        for side in ("left", "right"):
            i = 0 if side == "left" else 1
            other = "right" if side == "left" else "left"
            cyc_now = math.floor(ph[i] / (2 * math.pi))
            # the swing of this cycle lands at the strike of cycle cyc_now + 1
            land = self._landing(side, cyc_now + 1)
            prev_land = self._landing(side, cyc_now)
            h_new = land["height"] if land else 0.0
            h_old = prev_land["height"] if prev_land else 0.0
            # double support before the swing: the other leg's strike
            if self.strategy != "none" and land and (h_new or h_old or land["moved"]) and \
                    self.crossed(other, cycle_phase(math.floor(ph[1 - i] / (2 * math.pi)), 0.0) + 1e-9, prev, ph):
                if land["box"] is not None or land["moved"]:
                    # from perception: the step that puts the foot whole on its level (7.3.1, last paragraph)
                    step = float(np.clip(land["x"] - obs.soles[other][0],
                                         0.5 * self.nominal["step_length"], 1.6 * self.nominal["step_length"]))
                    ctrl.set_task(step_length=step)
                    self.note(obs.t, f"{side} step length {step:.3f} m")
                else:       # stepping down onto open floor: no edge to clear, the demonstration's step
                    self._restore_step(ctrl)
                    self.note(obs.t, f"{side} step length restored")
            if not self.crossed(side, cycle_phase(cyc_now, self.phi_off), prev, ph):
                # contact of this leg
                if self.strategy.startswith("rhythmic") and self.active[side] == "landing" and \
                        any(c.leg == side for c in contacts):
                    z = float(ctrl.out[side][2])
                    if self.strategy == "rhythmic_flat":
                        ctrl.override(side, "z", baseline=z, amplitude=0.0)
                        self.note(obs.t, f"{side} contact: z baseline held at {z:.3f} m, amplitude 0")
                    else:
                        g = float(ctrl.gait.rhythmic[f"{side}_foot"].baseline[2]) + (z - self.z0)
                        ctrl.override(side, "z", baseline=g, stop=True)
                        self.note(obs.t, f"{side} contact {100 * (z - self.z0):.1f} cm high: z baseline {g:.3f} m")
                    self.active[side] = "held"
                continue
            # foot-off of this leg
            if self.active[side] == "held":
                ctrl.override(side, "z")
                self.active[side] = None
                self.note(obs.t, f"{side} foot-off: z baseline released")
            if self.active[side] == "discrete" and not (land and h_new):
                ctrl.discrete(side, False)
                self.active[side] = None
                self.note(obs.t, f"{side} foot-off: back to rhythmic")
            rise = h_new - h_old
            if self.strategy == "none" or not land or not (h_new or h_old):
                ctrl.restore(side, "foot_clearance")
                if not (land and (h_new or h_old or land["moved"])) and self.strategy != "none":
                    self._restore_step(ctrl)
                    if self.lateral:
                        ctrl.restore(side, "lateral_offset")
                continue
            # the learned swing clears the level its profile is relative to: the floor in the discrete strategy
            # (the hip keeps its height, the legs take up the terrain), the level it leaves in the rhythmic one
            # (the hip follows the terrain); raised so that it clears the higher of the two levels by 1 cm more.
            # A step down whose heel lands close past the upper edge: by ``down_gain`` × the drop again, as the
            # learned swing descends its last centimetres while still moving forward (default robot: 2.3 cm above
            # the landing with 5.8 cm to go): without it the heel lands on the edge, early, and the step falls short
            ref = 0.0 if self.strategy == "discrete" else h_old
            near_edge = land["heel_gap"] < HEEL_ZONE_M
            raise_m = max(h_old, h_new) - ref + 0.01 + near_edge * self.down_gain * max(-rise, 0.0)
            ctrl.set_task(side, foot_clearance=self.nominal["foot_clearance"] + raise_m)
            if self.lateral and land["box"] is not None:
                dy = land["box"].centre[1] - land["y"]
                sign = 1.0 if side == "left" else -1.0
                ctrl.set_task(side, lateral_offset=self.nominal["lateral_offset"] + sign * dy)
                self.note(obs.t, f"{side} foot-off: lateral offset {sign * dy:+.3f} m")
            if self.strategy == "discrete":
                goal = self.z0 + h_new
                ctrl.discrete(side, True, {("z", "lower"): goal})
                self.active[side] = "discrete"
                self.note(obs.t, f"{side} foot-off: discrete z, goal {goal:.3f} m (terrain {h_new * 100:.1f} cm)")
            elif self.strategy.startswith("rhythmic") and rise > 0:
                self.active[side] = "landing"
            self.note(obs.t, f"{side} foot-off: clearance +{100 * raise_m:.1f} cm")



class StepOverPlanner(Planner):
    """7.4.1, Fig. 7.14: lower the hip (``hip_drop``) at a double support; place the last foot before the
    obstacle, its toes ``toe_margin`` from it (the foot that leaves last, toes first); then both legs step over
    with the step length that puts the landing heel ``margin`` past it and the clearance raised by the perceived
    height plus ``clear_margin``; then restore the learned step length and clearance, and two steps later the
    hip height (restoring all at once, after the long high steps, fell on the default robot).

    The thesis lowers the hip "to promote increased stability"; on the default robot a 2 cm drop and its
    restoration made the walk fall after 1-4 cm obstacles that it clears without (0 by default). The thesis
    sets the step so the foot passes the obstacle at its apex; with the default robot's 0.20 m
    sole and 0.18 m steps the swing from behind spans about three foot lengths, its apex short of the obstacle,
    so the clearance margin is large instead."""

    def __init__(self, lab: Lab, obstacle: Box, hip_drop: float = 0.0, margin: float = 0.02,
                 toe_margin: float | None = 0.07, clear_margin: float = 0.08):
        super().__init__()
        self.lab = lab
        self.est = lab.perception().estimate(obstacle)
        self.phi_off = lab.gait.stance_phase_end()
        self.nom = lab.gait.nominal
        self.hip_drop, self.margin = hip_drop, margin
        # the foot placed before the obstacle leaves it last, toes first: its own (larger) margin
        self.toe_margin = margin if toe_margin is None else toe_margin
        self.clear_margin = clear_margin
        self.state = "approach"

    def tick(self, obs, ctrl, prev, ph, contacts):
        x0, x1 = self.est.x_range()
        foot = self.lab.robot.contact_size_m[0]
        for side in self.struck(prev, ph):              # this leg's strike: a double support begins
            x_st = obs.soles[side][0]
            if self.state == "approach" and x0 - x_st < 1.0:
                ctrl.set_task(hip_height=self.nom["hip_height"] - self.hip_drop)
                self.note(obs.t, f"hip height -{100 * self.hip_drop:.0f} cm")
                self.state = "lowered"
            elif self.state == "lowered" and x0 - x_st < 2.6 * self.nom["step_length"]:
                # the next foot lands with its toes `margin` before the obstacle (foot placement, ch. 7.4.1)
                step = x0 - self.toe_margin - 0.5 * foot - x_st
                ctrl.set_task(step_length=float(np.clip(step, 0.5 * self.nom["step_length"],
                                                        1.5 * self.nom["step_length"])))
                self.note(obs.t, f"step length {step:.3f} m (foot placement before the obstacle)")
                self.state = "placed"
            elif self.state == "placed":
                # both legs step over: the swing foot's apex above the obstacle, clearance raised by its height
                step = foot + (x1 - x0) + self.toe_margin + self.margin
                clear = self.nom["foot_clearance"] + self.est.size[2] + self.clear_margin
                ctrl.set_task(step_length=step, foot_clearance=clear)
                self.note(obs.t, f"step length {step:.3f} m, clearance {clear:.3f} m")
                self.state, self.crossings = "over", 0
            elif self.state == "over":
                self.crossings += 1
                if self.crossings >= 2:
                    ctrl.restore(None, "step_length", "foot_clearance")
                    self.note(obs.t, "learned step length and clearance restored")
                    self.state, self.crossings = "settle", 0
            elif self.state == "settle":
                # the hip rises back once the gait has settled from the long, high steps (two steps later)
                self.crossings += 1
                if self.crossings >= 2:
                    ctrl.restore(None, "hip_height")
                    self.note(obs.t, "learned hip height restored")
                    self.state = "done"



class NarrowPathPlanner(Planner):
    """7.4.2, Fig. 7.16: stop the forward motion (step-length amplitude 0) before the wall, side-step by moving
    one leg's lateral baseline by ``shift`` while it stands and restoring it when the other stands, resume:
    ``steps`` side-steps, or with ``target_y`` (the perceived opening's centre) as many as bring the feet's
    midpoint within ``shift`` / 2 of it (at most 3 × ``steps``)."""

    def __init__(self, lab: Lab, wall_x: float, shift: float, steps: int = 2, target_y: float | None = None):
        super().__init__()
        self.lab, self.wall_x, self.shift, self.steps, self.target_y = lab, wall_x, shift, steps, target_y
        self.nom = lab.gait.nominal
        self.state, self.done_steps = "approach", 0

    def tick(self, obs, ctrl, prev, ph, contacts):
        for side in self.struck(prev, ph):              # this leg's strike: a double support begins
            front = max(obs.soles["left"][0], obs.soles["right"][0])
            if self.state == "approach" and self.wall_x - front < 0.45:
                ctrl.set_task(step_length=0.0)
                self.note(obs.t, "step length 0 (stop)")
                self.state = "stopping"
            elif self.state == "stopping":
                self.state = "shift"
            elif self.state == "shift" and side == "right":
                # right foot down: moving its baseline right shifts the pelvis (and the swinging left foot) left
                ctrl.set_task("right", lateral_offset=self.nom["lateral_offset"] + self.shift)
                self.note(obs.t, f"right lateral baseline -{100 * self.shift:.0f} cm")
                self.state = "restore"
            elif self.state == "restore" and side == "left":
                ctrl.restore("right", "lateral_offset")
                self.done_steps += 1
                self.note(obs.t, "right lateral baseline restored")
                # with a target (the opening's centre, from perception) step on until the feet are centred on it
                mid = 0.5 * (obs.soles["left"][1] + obs.soles["right"][1])
                more = self.done_steps < self.steps if self.target_y is None else \
                    (mid < self.target_y - 0.5 * self.shift and self.done_steps < 3 * self.steps)
                self.state = "shift" if more else "resume"
            elif self.state == "resume":
                ctrl.restore(None, "step_length")
                self.note(obs.t, "step length restored (resume)")
                self.state = "done"



class TurnPlanner(Planner):
    """7.4.3: curve around an obstacle: from a double support, per-leg step lengths of an arc (curvature κ),
    then the opposite arc back to the original heading, then straight."""

    def __init__(self, lab: Lab, start_x: float, curvature: float, steps: int):
        super().__init__()
        self.start_x, self.k, self.steps = start_x, curvature, steps
        self.count, self.state = 0, "approach"

    def tick(self, obs, ctrl, prev, ph, contacts):
        for side in self.struck(prev, ph):              # this leg's strike: a double support begins
            if self.state == "approach" and obs.root[0] > self.start_x:
                ctrl.curvature = self.k
                self.state, self.count = "out", 0
                self.note(obs.t, f"turn left, curvature {self.k:.2f} 1/m")
            elif self.state == "out":
                self.count += 1
                if self.count >= self.steps:
                    ctrl.curvature = -self.k
                    self.state, self.count = "back", 0
                    self.note(obs.t, f"turn right, curvature {-self.k:.2f} 1/m")
            elif self.state == "back":
                self.count += 1
                if self.count >= self.steps:
                    ctrl.curvature = 0.0
                    self.state = "straight"
                    self.note(obs.t, "straight")

