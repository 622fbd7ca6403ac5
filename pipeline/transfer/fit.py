"""Fit the scaled demonstration to the robot: the gait the robot walks that keeps the most of the human's (thesis
ch. 6.1.1 carried to its end).

The scaling rules of ch. 6.1.1 give the robot the human's stride, clearance, step width and cadence in its own
proportions (:func:`pipeline.transfer.scaling.scale_demonstration`). A real walk scaled to a small humanoid asks
for more than its joints allow: a 1.3 m human stride becomes 1 m on a 1.3 m robot, and no flat-footed robot
leg reaches that. :func:`fit_gait` finds the walkable gait that keeps the most of it, as one constrained
search (:mod:`pipeline.transfer.search`: the variables, the objective and the solver).

**The constraints**, cheap to dear:

1. the plan's test (:func:`evaluate`), the search's constraint: the transfer itself on a short walk
   (``strides`` strides from standing to standing, the stride taken ``headroom`` × longer, so that the walk
   stage's modulated gait fits too): the plan at that size (:func:`pipeline.transfer.scaling.make_plan`; the
   single-support CoP within the robot's support rectangle less its margin); the CoG from the CoP by the LIPM
   (eq. 6.2, :func:`plan_cog`); the CoG-Jacobian IK (eqs. 6.6-6.31): every frame solved, no leg joint within
   :data:`LIMIT_MARGIN_RAD` of a position limit, every joint speed within its URDF velocity limit; the
   dynamics filter of the generation path (:mod:`pipeline.transfer.generate`) and the multibody ZMP
   (:func:`pipeline.validate.replay.replay_metrics`) inside the support polygon by ``zmp_margin_m`` on every
   sample. Its ``score`` is graded (a near miss from a far one), so that the solver can follow it;
2. the walks the plan becomes (:func:`verify_walks`): the plan's IK gives the feet, gait DMPs are fitted to
   them, and the walk stage's two gaits (nominal and :data:`MODULATION`) are generated from them
   (:func:`pipeline.transfer.generate.generate_walk`, 2 strides) and replayed: every sample's multibody ZMP
   inside the support polygon;
3. with ``simulate`` (the scale stage's default), the nominal walk of the stage's length in PyBullet, open
   loop, as the dynamics stage will walk it: no fall, the planned distance covered. The multibody ZMP of the
   kinematic replay is necessary, not sufficient: the servos track the joints with an error and an ankle's
   torque saturates, which a wide, fast gait's lateral sway turns into a roll about the stance sole's outer
   edge (measured: docs/decisions.md).

The search runs on the first; the answer then goes through the second and third. Where a walk fails, that
failure becomes a constraint of the next search (:func:`walk_cut`): nothing may ask more of the robot than the
failed gait did, and less as :data:`CUTS` says: after a fall, a narrower step times a slower rhythm by 0.72
(the objective chooses the split, each giving at least :data:`EACH_SHARE` of the step), after a DMP walk stopped
by a limit a smaller swing (stride and clearance). A DMP walk
that left the support polygon also raises the plan test's ZMP margin (:data:`ZMP_TIGHTEN_M`). At most
:data:`TIGHTEN_ROUNDS` such rounds. So the simulation is spent on the search's answers only, a handful per fit.

Every parameter's adaptation is recorded with its size and the constraint that binds it (:func:`_binding`:
the failing test of one step the way the objective would have the parameter go), as :class:`Adaptation`; the
search is deterministic (same inputs, same result).

Frames and units: world frame of DESIGN §3 (x forward, y left, z up); metres, seconds, radians.
"""
from __future__ import annotations

import logging
import math
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from pipeline.errors import PipelineError
from pipeline.transfer.demo import Demonstration
from pipeline.transfer.ik import IKError, IKTargets, UnreachableError, solve_ik
from pipeline.transfer.lipm import SineHeight, cog_from_cop
from pipeline.transfer.robot import Robot
from pipeline.transfer.scaling import GaitSize, Plan, demo_clearance, make_plan
from pipeline.transfer.search import FitSpace, Record, cached, objective, solve

log = logging.getLogger(__name__)

FOOT_GAP_M = 0.02       # least lateral gap between the two soles' support rectangles [m]
COP_MARGIN = (0.4, 0.9)  # the plan's single-support CoP keeps these fractions of the sole's half-length and
                          # half-width free: it rolls within the middle 60 % of the sole's length, within 10 %
                          # of its centre line (thesis 6.1.2: "moving along the foot"; docs/decisions.md)
LIMIT_MARGIN_RAD = 0.05  # a leg joint closer than this to a position limit binds: the DMP's reproduction of the
                          # plan (and its modulated gait) moves the joints by a few hundredths of a radian
MODULATION = {"step_length": 1.2, "foot_clearance": 0.8}  # the walk stage's default modulated gait (factors)
HEIGHT_RANGE = 0.04     # the hip height searched about the user's, × the leg length [m]
TIGHTEN_ROUNDS = 6      # searches after the first where a walk failed what the plan's test passed (each one
                        # PyBullet walk of the stage's length at most: 10-15 s on a 1.3 m robot here)
ZMP_TIGHTEN_M = 0.005   # the least ZMP margin added to the plan's test per DMP walk that left the polygon (half
                        # the walk's own deficit where that is more, at most twice this: a one-frame spike
                        # of 60 mm asked for a margin no gait had) [m]
CUTS = {"dynamics": ("product", ("step_width", "cadence"), 0.72),   # a fall: narrower × slower by 0.72
        "walk": ("uniform", ("stride", "clearance"), 0.9)}           # a DMP walk stopped: a smaller swing
BOUNDED = {"dynamics": ("stride", "clearance", "cadence", "step_width"),  # no more of these than the failed
           "walk": ("stride", "clearance", "step_width")}                 # gait (a limit's walk may quicken)
EACH_SHARE = 0.25      # of a product cut's step, the least each of its dimensions gives (where its bound allows)
CUT_WORDS = {"stride": "long", "clearance": "high", "cadence": "quick", "step_width": "wide"}
WARM_START = {"radius": 1.0 / 16, "max_tests": 40}  # the search again from the ways out of a walk's cut
FILTER_PASSES = 3       # dynamics-filter passes of the test (the walk stage runs 3)
ZMP_SCALE_M = 0.01      # the ZMP slack's unit in the search's score [m]
IK_RESIDUAL_SCALE_M = 0.02  # the unit of an unsolved IK frame's residual in the search's score [m]
CADENCE_CEILING = 140.0     # steps/min: about the fastest rhythm of human walking (fast walking, 120-140 steps/min;
CADENCE_CEILING_LEG_M = 0.9  # faster, humans run), at a human leg length [m]; step 5 scales it by dynamic similarity


class FitError(PipelineError):
    """Not even the smallest part of the demonstration is walkable on the robot."""


@dataclass
class Adaptation:
    """One task parameter's fit: the demonstrated (human) value, the scaled value, the kept one, their ratio,
    and the binding constraint (None where the scaled value was kept)."""

    parameter: str
    unit: str
    demonstrated: float
    scaled: float
    kept: float
    binding: str | None = None

    @property
    def fraction(self) -> float:
        return self.kept / self.scaled if self.scaled else 1.0

    def line(self) -> str:
        """``stride 1.341 m → scaled 1.012 m → 0.520 m (51 %): right knee at its lower limit at 38 % of the cycle``."""
        f = lambda v: f"{v:.3f} {self.unit}" if self.unit != "steps/min" else f"{v:.1f} {self.unit}"
        head = f"{self.parameter} {f(self.demonstrated)} → scaled {f(self.scaled)}"
        if self.binding is None and abs(self.kept - self.scaled) <= 1e-9 * max(1.0, abs(self.scaled)):
            return head + " (kept)"
        return head + f" → {f(self.kept)} ({100 * self.fraction:.0f} %)" + (f": {self.binding}" if self.binding else "")

    def as_dict(self) -> dict:
        return {**asdict(self), "fraction": self.fraction}


@dataclass
class Evaluation:
    """The outcome of one test: passed or not, what bound it, the worst ZMP margin [m] and joint speed ratio."""

    ok: bool
    binding: str | None = None
    kind: str | None = None          # "reach", "position", "velocity", "balance"
    zmp_margin_m: float = float("nan")
    velocity_ratio: float = float("nan")
    simulation: dict | None = None   # the PyBullet walk of :func:`verify_walks`: fell, fall time, distance ratio
    joints: tuple = ()               # the joints at a position limit where the IK stopped (names)
    score: float = float("nan")      # the graded slack the search's constraint reads (:func:`evaluate`): ≥ 0
                                      # where the test passes, the least of its slacks; below 0, how far off


@dataclass
class GaitFit:
    """The result of :func:`fit_gait`: the size to plan at, the fractions of the scaled gait, the adaptations,
    the last test's figures and the number of tests run."""

    size: GaitSize
    scaled: GaitSize
    fractions: dict
    adaptations: list
    evaluation: Evaluation
    tests: int
    notes: list = field(default_factory=list)
    simulation: dict | None = None   # the last PyBullet walk of the verification (``simulate``)
    passed: bool = True              # the last verification passed
    pelvis_offset_m: float = 0.0     # the hip height to walk at, from the nominal posture's [m]

    def as_dict(self) -> dict:
        return {"fractions": dict(self.fractions), "adaptations": [a.as_dict() for a in self.adaptations],
                "tests": self.tests, "zmp_margin_min_m": self.evaluation.zmp_margin_m,
                "velocity_ratio": self.evaluation.velocity_ratio, "notes": list(self.notes),
                "verified": self.passed, "simulation": self.simulation, "pelvis_offset_m": self.pelvis_offset_m,
                "lines": [a.line() for a in self.adaptations]}


def cop_box(robot: Robot) -> tuple[float, float]:
    """Half-length and half-width [m] of the rectangle about the sole centre that the plan's single-support CoP
    keeps to: the support rectangle less :data:`COP_MARGIN` of each half-dimension."""
    return ((1 - COP_MARGIN[0]) * robot.foot_length_m / 2, (1 - COP_MARGIN[1]) * robot.foot_width_m / 2)


def plan_cog(robot: Robot, plan: Plan, pelvis_offset_m: float = 0.0):
    """The LIPM CoG of ``plan`` (eq. 6.2) and the pelvis height [N] on the robot.

    The CoG height rides the plan's pelvis oscillation about the nominal posture's CoM height (raised by
    ``pelvis_offset_m``), fitted by a sine at the step period (:class:`~pipeline.transfer.lipm.SineHeight`).
    Returns ``(cog, height_model, pelvis_z)``."""
    pelvis0 = float(robot.frame_placement(robot.q_nominal, robot.root_frame_id).translation[2]) + pelvis_offset_m
    com0 = float(robot.com(robot.q_nominal)[2]) + pelvis_offset_m
    cog_z = plan.pelvis_z - plan.pelvis_z.mean() + com0
    height = SineHeight.fit(plan.t, cog_z, period_s=plan.cycle_time_s / 2)
    return cog_from_cop(plan.t, plan.cop, height), height, plan.pelvis_z - plan.pelvis_z.mean() + pelvis0


def plan_targets(plan: Plan, cog, cog_xy: np.ndarray | None = None) -> IKTargets:
    """IK targets of a plan and its CoG (``cog_xy``: a corrected horizontal CoG instead of ``cog.pos``)."""
    return IKTargets(t=plan.t, left_foot=plan.left, right_foot=plan.right, left_yaw=plan.left_yaw,
                     right_yaw=plan.right_yaw, cog_xy=cog.pos if cog_xy is None else cog_xy, cog_z=cog.height,
                     support=plan.support)


def _phase(plan: Plan, k: int) -> str:
    """Where frame ``k`` lies: ``at 38 % of the cycle (t = 2.41 s)`` from the left strike, or standing."""
    t = float(plan.t[k])
    stepping = np.flatnonzero(plan.support != "double")
    if not stepping.size or k < stepping[0] or k > stepping[-1]:
        return f"at t = {t:.2f} s (standing)"
    strike = plan.footholds[0][3]
    return f"at {100 * (((t - strike) / plan.cycle_time_s) % 1.0):.0f} % of the cycle (t = {t:.2f} s)"


def evaluate(robot: Robot, scaled: Demonstration, size: GaitSize, *, strides: int = 2, dt: float = 0.01,
             pelvis_offset_m: float = 0.0, zmp_margin_m: float = 0.0, headroom: float = 1.2,
             limit_margin_rad: float = LIMIT_MARGIN_RAD) -> Evaluation:
    """Test one gait size on the robot (module docstring, steps 1-4).

    The result's ``score`` is the search's constraint (:mod:`pipeline.transfer.search`), graded so that a
    solver can tell a near miss from a far one: where the test passes, the least of the joints' slack to their
    position limits (in units of ``limit_margin_rad``), the joint speeds' slack to their URDF limits (1 − the
    speed ratio) and the ZMP's slack to ``zmp_margin_m`` (in units of :data:`ZMP_SCALE_M`); where it fails,
    the failing one's slack (below 0), or -1 - the IK's residual where it stopped (in units of
    :data:`IK_RESIDUAL_SCALE_M`, at most -2), or -3 where the LIPM cannot hold the CoG."""
    from pipeline.transfer.multibody import multibody_zmp
    from pipeline.validate.replay import replay_metrics

    test = replace(size, stride_m=size.stride_m * headroom)
    plan = make_plan(scaled, n_strides=strides, dt=dt, size=test, cop_box_m=cop_box(robot))
    unsolved = lambda e: -1.0 - min(1.0, e.residual_m / IK_RESIDUAL_SCALE_M) if np.isfinite(e.residual_m) else -2.0  # noqa: E731
    try:
        cog, height, _ = plan_cog(robot, plan, pelvis_offset_m)
    except ValueError as e:  # a CoG height the LIPM cannot hold
        return Evaluation(False, f"the LIPM cannot hold the CoG ({e})", "balance", score=-3.0)
    tg = plan_targets(plan, cog)
    try:
        res = solve_ik(robot, tg, time_scaling=False)
    except UnreachableError as e:
        return Evaluation(False, f"the {e.joints[0][0]} out of reach {_phase(plan, e.frame)}", "reach",
                          score=unsolved(e))
    except IKError as e:
        if e.frame is None:
            raise
        what = ", ".join(f"{n} at its {w} limit ({v:+.2f} rad)" for n, v, w in e.joints) or "no IK solution"
        return Evaluation(False, f"{what} {_phase(plan, e.frame)}", "position",
                          joints=tuple(j[0] for j in e.joints), score=unsolved(e))
    position = _position_slack(robot, res, plan, limit_margin_rad)
    if not position.ok:
        return position
    if res.velocity_ratio > 1.0:
        k = int(np.argmax(np.max(np.abs(np.diff(res.q[:, 7:], axis=0)), axis=1)))
        return Evaluation(False, f"{res.limiting_joint} at {res.velocity_ratio:.2f} × its velocity limit "
                                 f"{_phase(plan, k)}", "velocity", velocity_ratio=res.velocity_ratio,
                          joints=(res.limiting_joint,), score=1.0 - res.velocity_ratio)
    # the dynamics filter of the generation path: the multibody ZMP error fed back into the CoG
    cog_xy = cog.pos.copy()
    cop = plan.cop
    for _ in range(FILTER_PASSES):
        mb = multibody_zmp(robot.model, res.q, dt)
        err = mb["zmp"] - cop
        err[~np.isfinite(err)] = 0.0
        cog_xy = cog_xy + cog_from_cop(plan.t, -err, height).pos
        tg = plan_targets(plan, cog, cog_xy)
        try:
            res = solve_ik(robot, tg, time_scaling=False)
        except IKError as e:
            return Evaluation(False, f"the balanced CoG is out of reach ({e.problem})", "balance", score=-1.0)
    m = replay_metrics(robot, res.t, res.q, targets=tg, support=plan.support)
    margin = float(m["zmp_margin_min_m"])
    vr = float(res.velocity_ratio)
    zmp_slack = (margin - zmp_margin_m) / ZMP_SCALE_M if np.isfinite(margin) else -1.0
    if not margin >= zmp_margin_m:
        k = int(np.nanargmin(m["zmp_margin"]))
        return Evaluation(False, f"the multibody ZMP {1e3 * margin:.1f} mm from the support polygon's edge "
                                 f"({plan.support[k]} support) {_phase(plan, k)}", "balance", margin, vr,
                          score=zmp_slack)
    if vr > 1.0:
        return Evaluation(False, f"{res.limiting_joint} at {vr:.2f} × its velocity limit once balanced",
                          "velocity", margin, vr, joints=(res.limiting_joint,), score=1.0 - vr)
    return Evaluation(True, None, None, margin, vr, score=min(position.score, 1.0 - vr, zmp_slack))


def _position_slack(robot: Robot, res, plan: Plan, limit_margin_rad: float) -> Evaluation:
    """Whether every leg joint of the IK result ``res`` stays ``limit_margin_rad`` from its position limits;
    ``score``: the least slack in units of that margin (below 0: within it)."""
    m = robot.model
    names = list(res.leg_joints)
    iq = np.array([m.joints[m.getJointId(n)].idx_q for n in names], dtype=int)
    legs = res.q[:, iq]
    lo, hi = m.lowerPositionLimit[iq] + limit_margin_rad, m.upperPositionLimit[iq] - limit_margin_rad
    slack = np.minimum(legs - lo, hi - legs) / limit_margin_rad
    k, i = np.unravel_index(int(np.argmin(slack)), slack.shape)
    score = float(slack[k, i])
    if score >= 0:
        return Evaluation(True, score=score)
    side = "lower" if legs[k, i] < lo[i] else "upper"
    return Evaluation(False, f"{names[i]} at its {side} limit ({legs[k, i]:+.2f} rad, within "
                             f"{limit_margin_rad:g} rad) {_phase(plan, int(k))}", "position",
                      joints=(names[i],), score=score)


def fit_space(robot: Robot, full: GaitSize, *, caps: dict, pelvis_offset_m: float, floor: float,
              min_cadence: float, search_height: bool, keep_speed: bool) -> tuple[FitSpace, float]:
    """The search's bounds (:class:`~pipeline.transfer.search.FitSpace`) about the scaled gait ``full``, and
    the step width [m] its width fraction is relative to (the scaled one, widened where the soles would come
    closer than :data:`FOOT_GAP_M`).

    Stride and clearance up to the user's caps and down to ``floor`` × those; the cadence from ``min_cadence`` up to
    :data:`CADENCE_CEILING` at :data:`CADENCE_CEILING_LEG_M` × √(that leg / the robot's) (about the fastest
    human walking rhythm, carried to the robot's leg by equal Froude numbers), or to the scaled cadence with
    ``keep_speed`` off; the step width down to the soles' least gap; the hip height within
    ±:data:`HEIGHT_RANGE` of the leg about the user's (``search_height``)."""
    leg = float(robot.leg_length_m)
    narrowest = robot.foot_width_m + FOOT_GAP_M
    width = max(full.step_width_m, narrowest)
    cap_s = min(1.0, caps.get("stride_m", math.inf) / full.stride_m)
    cap_c = min(1.0, caps.get("clearance_m", math.inf) / full.clearance_m) if full.clearance_m > 0 else 1.0
    lo_c = floor * cap_c
    ceiling = CADENCE_CEILING * math.sqrt(CADENCE_CEILING_LEG_M / leg) / (120.0 / full.cycle_time_s)
    hi_k = max(1.0, ceiling) if keep_speed else 1.0
    dh = HEIGHT_RANGE * leg if search_height else 0.0
    bounds = {"stride": (min(floor, cap_s), cap_s), "clearance": (lo_c, cap_c), "cadence": (min_cadence, hi_k),
              "step_width": (min(1.0, narrowest / width), 1.0), "hip_height_oscillation": (0.0, 1.0),
              "hip_height": (pelvis_offset_m - dh, pelvis_offset_m + dh)}
    start = {"stride": cap_s, "clearance": cap_c, "cadence": 1.0, "step_width": 1.0, "hip_height_oscillation": 1.0,
             "hip_height": pelvis_offset_m}
    return FitSpace(bounds, start, height_scale_m=max(dh, 1e-9), speed_reference=cap_s), width


def conservative_corners(space: FitSpace) -> list:
    """Points of the search's space that ask least of the robot, tried in order where the scaled gait fails
    (:func:`pipeline.transfer.search.anchor`): the demonstration's proportions shrunk uniformly to the
    search's floor (stride, clearance and the pelvis' oscillation, as ch. 6.1.1's uniform scaling), then
    also the narrowest step, then also a quicker rhythm (a small sole holds a short, quick sway better than
    a long, slow one); one group of these at each of the user's hip height, the lowest and the highest."""
    b = space.bounds
    small = {**space.start, "stride": b["stride"][0], "clearance": b["clearance"][0], "hip_height_oscillation": 0.0}
    narrow = {**small, "step_width": b["step_width"][0]}
    quick = {**narrow, "cadence": min(b["cadence"][1], max(1.0, math.sqrt(b["cadence"][1])))}
    return [[{k: round(v, 9) for k, v in {**c, "hip_height": h}.items()} for c in (small, narrow, quick)]
            for h in dict.fromkeys((space.start["hip_height"], b["hip_height"][0], b["hip_height"][1]))]


def size_at(full: GaitSize, width_m: float, values: dict) -> GaitSize:
    """The gait size at a point of the search: fractions of the scaled gait ``full``, the width of
    ``width_m`` [m], the pelvis' oscillation × the stride fraction (it never outgrows the step)."""
    fs = values["stride"]
    return GaitSize(stride_m=full.stride_m * fs, clearance_m=full.clearance_m * values["clearance"],
                    step_width_m=width_m * values["step_width"], cycle_time_s=full.cycle_time_s / values["cadence"],
                    bob=min(fs, 1.0) * values["hip_height_oscillation"])


def fit_gait(robot: Robot, scaled: Demonstration, human: Demonstration, *, strides: int = 2, dt: float = 0.01,
             pelvis_offset_m: float = 0.0, zmp_margin_m: float = 0.0, headroom: float = 1.2,
             floor: float = 0.1, min_cadence: float = 0.5, steps: int = 6,
             caps: dict | None = None, walk_strides: int = 4, simulate: bool = False,
             sim_strides: int | None = None, search_height: bool = True, keep_speed: bool = True) -> GaitFit:
    """The gait the robot walks that keeps the most of the scaled demonstration ``scaled`` (module docstring):
    one constrained search (:func:`pipeline.transfer.search.solve`) over stride, clearance, cadence, step
    width, the pelvis' oscillation and the hip height, the plan's test (:func:`evaluate`) its constraint, then
    the walks the plan becomes (:func:`verify_walks`, in PyBullet with ``simulate``) as the final word.

    Where a walk fails what the plan's test passed, that failure cuts the search (:func:`walk_cut`; a DMP
    walk out of the support polygon also raises the test's ZMP margin by :data:`ZMP_TIGHTEN_M`) and the
    search runs again from the ways out of the cut (:func:`ways_out`), at most :data:`TIGHTEN_ROUNDS` times.
    ``human`` is the demonstration before scaling (for the record); ``caps``: the user's upper bounds
    ``{"stride_m", "clearance_m"}``; ``steps``: the search's resolution, 2^-steps of each variable's range;
    ``keep_speed`` off keeps the cadence at most the scaled one. Raises :class:`FitError` where no point of the
    search's space passes the plan's test."""
    caps = {k: v for k, v in (caps or {}).items() if v is not None}
    full = GaitSize.of(scaled)
    if not (np.isfinite(full.stride_m) and full.stride_m > 0 and full.cycle_time_s > 0):
        raise FitError(None, f"the demonstration's stride ({full.stride_m:.3f} m) and cycle "
                             f"({full.cycle_time_s:.3f} s) must be positive: not a walk to transfer")
    space, width = fit_space(robot, full, caps=caps, pelvis_offset_m=pelvis_offset_m, floor=floor,
                             min_cadence=min_cadence, search_height=search_height, keep_speed=keep_speed)
    margins = {"zmp": zmp_margin_m}
    notes, n_tests, starts, failed = [], 0, None, []

    def plan_test(values):
        cut = walk_cut(failed, values, space)
        if cut is not None:
            return cut
        return evaluate(robot, scaled, size_at(full, width, values), strides=strides, dt=dt,
                        pelvis_offset_m=values["hip_height"], zmp_margin_m=margins["zmp"], headroom=headroom)

    def walks_test(values):
        return verify_walks(robot, scaled, size_at(full, width, values), dt=dt, pelvis_offset_m=values["hip_height"],
                            plan_strides=walk_strides,
                            simulate_strides=(sim_strides or walk_strides) if simulate else None)

    for round_ in range(TIGHTEN_ROUNDS + 1):
        record = Record()
        corners = [[within_cuts(space, c, failed) for c in g] for g in conservative_corners(space)]
        best = solve(space, plan_test, record, starts=starts, corners=corners,
                     resolution=2.0 ** -steps, **({} if starts is None else WARM_START))
        n_tests += len(record.tests)
        if best is None and margins["zmp"] > zmp_margin_m:
            margins["zmp"] = zmp_margin_m   # a margin nothing passes: the cuts alone (a new record: the
            record = Record()               # tests at the higher margin are not these)
            best = solve(space, plan_test, record, starts=starts, corners=corners,
                         resolution=2.0 ** -steps, **WARM_START)
            n_tests += len(record.tests)
        if best is None:
            if starts is None:
                raise FitError(None, _nothing_walks(robot, space, full, record))
            break   # nothing passes the cuts: the last answer stands, its walk's failure said
        values, ev = best
        check = walks_test(values)
        n_tests += 1
        log.debug("fit round %d: %s → %s", round_, values, "passes" if check.ok else check.binding)
        if check.ok:
            break
        failed.append((values, check))
        tightened = _tighten(margins, check)
        notes.append(f"the walks failed at stride × {values['stride']:.3f}, cadence × {values['cadence']:.3f}, "
                     f"width × {values['step_width']:.3f} ({check.binding}); {tightened}")
        starts = ways_out(space, values, check)
    if not check.ok:
        notes.append(f"the walks still fail after {len(failed)} rounds: {check.binding}")
    size = size_at(full, width, values)
    adaptations = record_adaptations(robot, human, scaled, full, size, values, space,
                                     probe=cached(plan_test, record), walks_failed=failed)
    if headroom != 1.0:
        notes.append(f"tested at {headroom:g} × the kept stride (room for the walk stage's modulated gait)")
    if pelvis_offset_m:
        notes.append(f"pelvis {1e3 * pelvis_offset_m:+.0f} mm from the nominal posture (the user's setting)")
    fractions = {"stride": values["stride"], "clearance": values["clearance"], "cadence": values["cadence"],
                 "step_width": size.step_width_m / full.step_width_m, "hip_height_oscillation": size.bob}
    return GaitFit(size=size, scaled=full, fractions=fractions, adaptations=adaptations, evaluation=ev,
                   tests=n_tests, notes=notes, simulation=check.simulation, passed=bool(check.ok),
                   pelvis_offset_m=values["hip_height"])


def walk_cut(failed: list, values: dict, space: FitSpace) -> Evaluation | None:
    """The search's cuts by the walks that failed (``failed``: their points and failures). A walk's demand
    grows with each of stride, clearance, cadence and step width, so after a failure the search asks no more
    of them than the failed gait did (:data:`BOUNDED`: after a DMP walk stopped by a joint or reach limit the
    cadence may still rise, to buy back the speed a smaller swing costs), and less as :data:`CUTS` says for that
    failure's kind (each dimension down to its search bound at most): after a fall, the product of the step
    width's and the cadence's ratios to the fallen gait's at most 0.72 (a fall is the lateral balance's; a
    narrower step alone, or a slower rhythm alone, did not make a falling walk walk: docs/decisions.md; the
    objective chooses the split, each dimension giving at least :data:`EACH_SHARE` of the step where its bound
    allows); after a DMP walk stopped by a limit, a smaller swing (stride and clearance
    each × 0.9, as ch. 6.1.1 scales uniformly). None where ``values`` is clear of every cut; the score is the
    graded slack of the nearest way out (log units of 0.1)."""
    for point, check in failed:
        mode, dims, factor = CUTS[_cut_kind(check)]
        ratios = [math.log(values[n]) - math.log(point[n]) for n in dims]
        room = [math.log(space.bounds[n][0]) - math.log(point[n]) for n in dims]   # the most each can give
        need = max(math.log(factor), sum(room)) if mode == "product" else None
        if mode == "product":
            # the split is the objective's, but each dimension gives at least EACH_SHARE of the step (where its
            # bound allows): a cheap dimension alone would take every step (a narrower step, fall after fall)
            each = [max(EACH_SHARE * math.log(factor), r0) - r for r, r0 in zip(ratios, room)]
            gap = min([need - sum(ratios), *each])
        else:
            gap = min(max(math.log(factor), r0) - r for r, r0 in zip(ratios, room))
        below = min(math.log(point[n]) - math.log(values[n]) for n in BOUNDED[_cut_kind(check)])
        slack = (min(gap, below) + 1e-9) / 0.1
        if slack < 0:
            what = " and ".join(CUT_WORDS[n] for n in dims)
            return Evaluation(False, f"as {what} as a gait whose walk failed ({check.binding})", check.kind,
                              score=slack)
    return None


def within_cuts(space: FitSpace, point: dict, failed: list) -> dict:
    """``point`` moved inside every cut of ``failed`` (:func:`walk_cut`): no more of the bounded dimensions than
    a failed gait, and each cut's step down (a product's split evenly), within the space's bounds."""
    out = dict(point)
    for values, check in failed:
        mode, dims, factor = CUTS[_cut_kind(check)]
        each = math.exp(math.log(factor) / len(dims)) if mode == "product" else factor
        for n in BOUNDED[_cut_kind(check)]:
            top = values[n] * (each if n in dims else 1.0) * (1 - 1e-6)
            out[n] = round(max(space.bounds[n][0], min(out[n], top)), 9)
    return out


def _cut_kind(check: Evaluation) -> str:
    return "dynamics" if check.kind == "dynamics" else "walk"


def ways_out(space: FitSpace, values: dict, check: Evaluation) -> list:
    """Where the search starts again after the walk of ``values`` failed (``check``): points just out of that
    failure's cut (:func:`walk_cut`): for a product cut, the whole step down taken by each dimension in turn
    (as far as its bound allows, the rest by the others) and split evenly; for a uniform one, every dimension
    × its factor. Within the space's bounds."""
    mode, dims, factor = CUTS[_cut_kind(check)]
    lo = {n: space.bounds[n][0] for n in dims}
    if mode != "product":
        return [{**values, **{n: round(max(lo[n], factor * values[n]), 9) for n in dims}}]
    out = []
    least = EACH_SHARE * math.log(factor)
    for i in range(len(dims)):      # each dimension in turn takes the most of the step, the others the least
        order = list(dims[i:]) + list(dims[:i])
        point, owed = dict(values), 0.0      # owed: what a bound kept a dimension from giving, passed on
        for k, n in enumerate(order):
            want = (math.log(factor) - least * (len(order) - 1) if k == 0 else least) + owed
            step = max(want, math.log(lo[n]) - math.log(values[n]))
            owed = want - step
            point[n] = round(values[n] * math.exp(step - 1e-6), 9)
        out.append(point)
    even = math.exp(math.log(factor) / len(dims))
    out.append({**values, **{n: round(max(lo[n], even * values[n] * (1 - 1e-6)), 9) for n in dims}})
    return out


def _tighten(margins: dict, check: Evaluation) -> str:
    """Raise the plan test's ZMP margin where ``check`` (a failed walk) left the support polygon; every failure
    also cuts the search (:func:`walk_cut`). Returns what was done."""
    mode, dims, factor = CUTS[_cut_kind(check)]
    cut = (f"gaits as demanding ruled out ({' × '.join(CUT_WORDS[n] for n in dims)} "
           f"{'together' if mode == 'product' else 'each'} × {factor:g} at most)")
    if check.kind != "balance":
        return cut
    deficit = -check.zmp_margin_m if np.isfinite(check.zmp_margin_m) else 0.0
    margins["zmp"] += min(max(ZMP_TIGHTEN_M, 0.5 * deficit), 2 * ZMP_TIGHTEN_M)
    return f"{cut}, the plan's multibody ZMP kept {1e3 * margins['zmp']:.0f} mm inside the support polygon"


def _nothing_walks(robot: Robot, space: FitSpace, full: GaitSize, record: Record) -> str:
    """The FitError's problem: the search's bounds and the nearest miss's binding."""
    near = max(record.tests.values(), key=lambda r: r[1].score)[1] if record.tests else None
    lo = space.bounds
    return (f"{robot.name} cannot walk any gait the search tried ({len(record.tests)} tests: stride "
            f"{lo['stride'][0] * full.stride_m:.3f}-{lo['stride'][1] * full.stride_m:.3f} m, cadence "
            f"{120 * lo['cadence'][0] / full.cycle_time_s:.0f}-{120 * lo['cadence'][1] / full.cycle_time_s:.0f} "
            f"steps/min, hip height within ±{100 * HEIGHT_RANGE:.0f} % of the leg); the nearest: "
            f"{near.binding if near else 'none tested'}. Check the robot config's posture and feet")


CAP_WORDS = {"stride": "stride_max_m / --max-stride", "clearance": "foot_clearance_max_m / --max-clearance"}
PROBE_STEP = 1.0 / 32    # the record's probe, in the search's unit coordinates (two resolution steps)
PARAMETERS = (("stride", "stride", "m"), ("clearance", "clearance", "m"), ("step width", "step_width", "m"),
              ("cadence", "cadence", "steps/min"), ("hip height", "hip_height", "m"),
              ("hip height oscillation", "hip_height_oscillation", "m"))


def record_adaptations(robot: Robot, human: Demonstration, scaled: Demonstration, full: GaitSize, size: GaitSize,
                       values: dict, space: FitSpace, probe, walks_failed: list) -> list:
    """One :class:`Adaptation` per task parameter: the human's, the scaled and the kept value, and what bound
    the kept one (:func:`_binding`)."""
    pelvis0 = float(robot.frame_placement(robot.q_nominal, robot.root_frame_id).translation[2])
    user = space.start["hip_height"]
    bob = float(np.ptp(scaled.pelvis_height))
    figures = {
        "stride": (float(human.stride_length_m), full.stride_m, size.stride_m),
        "clearance": (demo_clearance(human), full.clearance_m, size.clearance_m),
        "step_width": (float(human.step_width_m), full.step_width_m, size.step_width_m),
        "cadence": (120.0 / human.cycle_time_s, 120.0 / full.cycle_time_s, 120.0 / size.cycle_time_s),
        "hip_height": (float(np.mean(human.pelvis_height)), pelvis0 + user, pelvis0 + values["hip_height"]),
        "hip_height_oscillation": (float(np.ptp(human.pelvis_height)), bob, bob * size.bob),
    }
    out = []
    for label, name, unit in PARAMETERS:
        binding = _binding(space, values, name, probe, walks_failed)
        if name == "step_width" and full.step_width_m < size.step_width_m - 1e-9:
            binding = (f"the soles ({robot.foot_width_m:.3f} m wide) would come within "
                       f"{1e3 * (full.step_width_m - robot.foot_width_m):.0f} mm of each other; widened to a "
                       f"{1e3 * FOOT_GAP_M:.0f} mm gap")
        if name == "cadence" and values["cadence"] > 1.0 + 1e-6:
            binding = (f"raised to keep the scaled speed (the stride kept {100 * values['stride']:.0f} % of the "
                       f"scaled one)" + (f"; {binding}" if binding else ""))
        if name == "hip_height_oscillation" and binding is None and size.bob < 1.0 - 1e-6:
            binding = "follows the stride"
        out.append(Adaptation(label, unit, *figures[name], binding))
    return out


def _binding(space: FitSpace, values: dict, name: str, probe, walks_failed: list) -> str | None:
    """What holds ``name`` at its kept value: None where it is the scaled one; the user's cap where it is at
    that cap; else the failing test of a step (:data:`PROBE_STEP`) the way the objective would have it go,
    the search's bound where that step leaves the space, the last walk's failure where the step passes the
    plan's test but a walk failed, or the objective's own balance of speed and shape."""
    scaled = space.start[name] if name == "hip_height" else 1.0
    if abs(values[name] - scaled) <= 1e-6 * max(1.0, abs(scaled)):
        return None
    hi = space.bounds[name][1]
    if name in CAP_WORDS and hi < 1.0 and values[name] >= hi - 1e-6:
        return f"the user's cap ({CAP_WORDS[name]})"
    if name not in space.free:
        return None
    i = space.free.index(name)
    u = space.unit(values)
    steps = []
    for sign in (1.0, -1.0):
        v = u.copy()
        v[i] += sign * PROBE_STEP
        steps.append((objective(space, space.values(v)), sign, v))
    j, sign, v = min(steps, key=lambda r: (r[0], r[1]))
    if j >= objective(space, values) - 1e-12:
        return "the balance of the walk's speed and its shape (the search's objective)"
    if not 0.0 <= v[i] <= 1.0:
        return f"the search's {'upper' if sign > 0 else 'lower'} bound"
    ev = probe(space.values(v))
    if not ev.ok:
        return ev.binding
    return walks_failed[-1][1].binding if walks_failed else "none: the search stopped short (a step further passes)"


def _walk_phase(gait, dt: float, task: dict, frame) -> str:
    """Where frame ``frame`` of the 2-stride DMP walk of ``task`` lies (:func:`verify_walks`):
    `` at 38 % of the cycle (t = 3.45 s)``, the cycle from the left strike (the left leg's DMP phase 0, as in
    :func:`_phase`), or `` at t = 1.20 s (standing)``; empty where the frame is unknown. The targets are the
    walk's own before its IK (a walk slowed for a joint speed is regenerated: there the phase is approximate)."""
    from pipeline.transfer.generate import rollout_from_standing, world_targets

    if frame is None:
        return ""
    try:
        w = world_targets(rollout_from_standing(gait, strides=2, dt=dt, task=task))
    except (IKError, ValueError):
        return ""
    k = int(min(max(frame, 0), len(w.t) - 1))
    t = float(w.t[k])
    if w.forward[k] <= 0.0 and w.in_place[k] <= 0.0:
        return f" at t = {t:.2f} s (standing)"
    return f" at {100 * ((float(w.phases[k, 0]) / (2 * math.pi)) % 1.0):.0f} % of the cycle (t = {t:.2f} s)"


def verify_walks(robot: Robot, scaled: Demonstration, size: GaitSize, *, dt: float = 0.01,
                 pelvis_offset_m: float = 0.0, modulation: dict | None = None, plan_strides: int = 4,
                 simulate_strides: int | None = None) -> Evaluation:
    """Walk ``size`` through the generation path (module docstring): plan of ``plan_strides`` strides → IK →
    feet → gait DMPs → the nominal and modulated walks of 2 strides → their multibody ZMP margins; then, with
    ``simulate_strides``, the nominal walk of that many strides in PyBullet, as the dynamics stage runs it
    (:func:`pipeline.validate.pybullet_check.run_check` at its defaults: open loop, box soles): it must not fall
    and must cover :data:`~pipeline.validate.checks.MIN_DISTANCE_RATIO` of its planned distance. With
    ``plan_strides`` and ``dt`` those of the scale stage, the walk is the one the walk stage will generate."""
    from pipeline.dmp.gait_dmp import fit_from_feet
    from pipeline.transfer.robot import feet_relative_to_pelvis
    from pipeline.validate.checks import MIN_DISTANCE_RATIO
    from pipeline.transfer.generate import generate_walk
    from pipeline.validate.replay import replay_metrics

    modulation = MODULATION if modulation is None else modulation
    plan = make_plan(scaled, n_strides=plan_strides, dt=dt, size=size, cop_box_m=cop_box(robot))
    try:
        cog, _, _ = plan_cog(robot, plan, pelvis_offset_m)
        res = solve_ik(robot, plan_targets(plan, cog), time_scaling=False)
        feet = feet_relative_to_pelvis(robot, res.q, plan.cop)
        feet.update(t=res.t, support=plan.support)
        strikes = np.array([h[3] for h in plan.footholds if h[0] == "left"])
        gait, _ = fit_from_feet(feet, plan.cycle_time_s, left_strikes=strikes)
    except (IKError, ValueError) as e:
        return Evaluation(False, f"the fitted plan does not transfer ({e})", "position")
    worst = Evaluation(True, None, None, float("inf"))
    walks = {}
    for name, task in (("nominal", {}), ("modulated", {k: gait.nominal[k] * f for k, f in modulation.items()})):
        try:
            w = walks[name] = generate_walk(robot, gait, strides=2, dt=dt, task=task)
        except (IKError, ValueError) as e:
            where = _walk_phase(gait, dt, task, getattr(e, "frame", None))
            return Evaluation(False, f"the {name} walk cannot be generated{where} ({getattr(e, 'problem', e)})",
                              "reach" if isinstance(e, UnreachableError) else "position",
                              joints=tuple(j[0] for j in getattr(e, "joints", []) or []))
        m = replay_metrics(robot, w.t, w.q, support=w.support)
        margin = float(m["zmp_margin_min_m"])
        if not margin > 0:
            k = int(np.nanargmin(m["zmp_margin"]))
            return Evaluation(False, f"the {name} walk's multibody ZMP {1e3 * margin:.1f} mm from the support "
                                     f"polygon's edge ({w.support[k]} support) at t = {w.t[k]:.2f} s", "balance",
                              margin)
        worst.zmp_margin_m = min(worst.zmp_margin_m, margin)
    if simulate_strides:
        from pipeline.validate.pybullet_check import run_check

        try:
            # a 2-stride simulation walks the nominal walk just replayed (generate_walk is deterministic)
            w = walks["nominal"] if simulate_strides == 2 else generate_walk(robot, gait, strides=simulate_strides,
                                                                             dt=dt)
        except (IKError, ValueError) as e:
            return Evaluation(False, f"the nominal walk cannot be generated ({getattr(e, 'problem', e)})", "position")
        sim = run_check(robot, w.t, w.q, support=w.support, cop_ref=w.cop)
        worst.simulation = {k: sim[k] for k in ("fell", "fall_time_s", "fall_reason", "distance_ratio")}
        ratio = sim["distance_ratio"]
        if sim["fell"]:
            return replace(worst, ok=False, kind="dynamics",
                           binding=f"the nominal walk fell in PyBullet at {sim['fall_time_s']:.2f} s "
                                   f"({sim['fall_reason']}) of {w.t[-1]:.1f} s")
        if ratio is None or ratio < MIN_DISTANCE_RATIO:
            return replace(worst, ok=False, kind="dynamics",
                           binding=f"the nominal walk covered {ratio or 0:.3f} of its planned distance in PyBullet "
                                   f"(≥ {MIN_DISTANCE_RATIO:g} needed)")
    return worst
