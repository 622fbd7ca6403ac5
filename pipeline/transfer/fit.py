"""Fit the scaled demonstration to the robot: the largest part of the human gait the robot can walk (thesis
ch. 6.1.1 carried to its end).

The scaling rules of ch. 6.1.1 give the robot the human's stride, clearance, step width and cadence in its own
proportions (:func:`pipeline.transfer.scaling.scale_demonstration`). A real walk scaled to a small humanoid asks
for more than its joints allow: a 1.3 m human stride becomes 1 m on a 1.3 m robot, and no flat-footed robot
leg reaches that. :func:`fit_gait` finds, by bisection, how much of the scaled gait the robot can do.

The test (:func:`evaluate`) is the transfer itself on a short walk (``strides`` strides from standing to
standing, the stride taken ``headroom`` × longer, so that the walk stage's modulated gait fits too):

1. the plan at that size (:func:`pipeline.transfer.scaling.make_plan`; the single-support CoP within the
   robot's support rectangle less its margin);
2. the CoG from the CoP by the LIPM (eq. 6.2, :func:`plan_cog`);
3. the CoG-Jacobian IK (eqs. 6.6-6.31): every frame solved, no leg joint at a position limit, every joint
   speed within its URDF velocity limit;
4. the dynamics filter of the generation path (:mod:`pipeline.transfer.generate`) and the multibody ZMP
   (:func:`pipeline.validate.replay.replay_metrics`): inside the support polygon (by ``zmp_margin_m``, default
   0) on every sample.

The search (:func:`fit_gait`), each fraction relative to the scaled value:

- the scaled gait as it is, if it passes;
- else a *uniform* bisection on ``s`` ∈ [``floor``, 1]: stride, clearance and the pelvis' vertical oscillation
  all × s, which keeps the demonstration's proportions (the spirit of ch. 6.1.1's uniform scaling), at each
  hip height of :data:`HEIGHT_STEPS` (the robot's nominal posture plus ``pelvis_offset_m``, the user's setting,
  plus a few hundredths of the leg length either way: a lower pelvis reaches further, a higher one leaves an
  ankle or knee more room); the height that keeps the largest ``s`` wins, the user's on a tie;
- then each parameter alone, by bisection in [s, 1] with the others held: the stride first (it sets the
  speed), then the clearance;
- the cadence throughout: where a joint would exceed its velocity limit, the cadence is lowered by that
  ratio (joint speeds scale with it for the same path, ch. 4.4.2) and the test repeated, down to
  ``min_cadence`` of the scaled one;
- speed before clearance: where the cadence was lowered so, the clearance is lowered instead as far as that
  buys the cadence back (bisection, down to :data:`CLEARANCE_FLOOR_LEG` × the leg length): a flat sole on flat
  ground needs little lift, and stride × cadence is the walk's speed; a heel-toe demonstration's clearance is
  its heel's peak (F_c), 15-20 cm on a human, and swinging a robot's foot that high at the human's rhythm is
  what binds its knee's and hip's speed (measured on a 1.75 m robot: 55 % of the cadence at 81 % of the clearance);
  then the pelvis' vertical oscillation the same way, down to none (the LIPM holds the CoG at one height);
- the speed (``keep_speed``): where a joint or reach limit cut the stride and the scaled cadence held, the
  cadence rises instead, up to the one that restores the scaled speed (stride × cadence) and to
  :data:`CADENCE_CEILING` at :data:`CADENCE_CEILING_LEG_M`, × √(that leg / the robot's) (dynamic similarity:
  equal Froude numbers), as far as joint speeds allow; the thesis' scaling keeps the human's rhythm, but a
  robot leg that cannot take the human's stride at that rhythm walks at a fraction of the speed (a slow
  treadmill walk on a 0.69 m leg: 61 % of the stride, 104 steps/min for 63), and a walk that falls in PyBullet
  at the faster rhythm returns to the scaled one first;
- the step width: the scaled one, widened only where the soles would come closer than
  :data:`FOOT_GAP_M`.

Then the fitted gait is checked through the generation path it will be walked by (:func:`verify_walks`): its
plan's IK gives the feet, gait DMPs are fitted to them, and the walk stage's two gaits (nominal and
:data:`MODULATION`) are generated from them (:func:`pipeline.transfer.generate.generate_walk`, 2 strides) and
replayed: every sample's multibody ZMP inside the support polygon. The DMP walk starts and stops by ramps the
plan does not have, and the modulated gait asks for more; where either fails, stride and clearance shrink
together by :data:`VERIFY_SHRINK` until both pass (at most :data:`VERIFY_ROUNDS` rounds); where a leg of the DMP
walk is out of reach (its weight shift stretches the far leg further than the plan did), the pelvis is lowered
by :data:`REACH_LOWER` of the leg instead (at most :data:`REACH_ROUNDS` times); where a roll joint (ankle or
hip, by its axis) stops the DMP walk at a limit, the step width narrows by :data:`SIM_WIDTH` instead (at most
:data:`SIM_ROUNDS` times). With ``simulate``
(the scale stage's default), the nominal walk of the stage's length is then walked in PyBullet, open loop, as
the dynamics stage will walk it; where it falls, the step width narrows and the cadence falls
(:data:`SIM_WIDTH`, :data:`SIM_CADENCE`, at most :data:`SIM_ROUNDS` rounds); once it walks, the last round's
narrower step is tried at the cadence before that round, which is kept where it walks too (one more
simulation: a slow, short-stepped walk falls by its width, not its rhythm). The multibody ZMP of the
kinematic replay is necessary, not sufficient: the servos track the joints with an error and an ankle's torque
saturates (35 N m on the default robot), which a wide, fast gait's lateral sway turns into a roll about the stance sole's
outer edge (measured: docs/decisions.md).

Every adaptation is recorded with its size and the constraint that bound it (joint, limit, cycle phase), as
:class:`Adaptation`; the search is deterministic (same inputs, same result).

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

log = logging.getLogger(__name__)

FOOT_GAP_M = 0.02       # least lateral gap between the two soles' support rectangles [m]
COP_MARGIN = (0.4, 0.9)  # the plan's single-support CoP keeps these fractions of the sole's half-length and
                          # half-width free: it rolls within the middle 60 % of the sole's length, within 10 %
                          # of its centre line (thesis 6.1.2: "moving along the foot"; docs/decisions.md)
LIMIT_MARGIN_RAD = 0.05  # a leg joint closer than this to a position limit binds: the DMP's reproduction of the
                          # plan (and its modulated gait) moves the joints by a few hundredths of a radian
MODULATION = {"step_length": 1.2, "foot_clearance": 0.8}  # the walk stage's default modulated gait (factors)
VERIFY_SHRINK = 0.93    # stride and clearance factor per failed verification round
VERIFY_ROUNDS = 6
HEIGHT_STEPS = (0.0, -0.02, 0.02, -0.04, 0.04)  # hip heights searched, relative to the user's, × leg length
REACH_LOWER = 0.01      # pelvis lowering per DMP walk out of reach, × leg length
REACH_ROUNDS = 3
SIM_ROUNDS = 3          # PyBullet rounds after the first (fit_gait's ``simulate``)
SIM_WIDTH = 0.75        # step-width factor per fallen PyBullet walk (measured: a fall of a 0.21 m gait, default robot
SIM_CADENCE = 0.85      # became a walk at 0.6 × the width and 0.8 × the cadence, neither alone sufficed)
FILTER_PASSES = 3       # dynamics-filter passes of the test (the walk stage runs 3)
CADENCE_CEILING = 140.0     # steps/min: about the fastest rhythm of human walking (fast walking, 120-140 steps/min;
CADENCE_CEILING_LEG_M = 0.9  # faster, humans run), at a human leg length [m]; step 5 scales it by dynamic similarity
CLEARANCE_FLOOR_LEG = 0.05   # the least swing clearance step 4 lowers to, × the leg length (3 cm on a 0.6 m leg:
                              # a flat sole over flat ground; a human's minimum toe clearance is 1-2 cm)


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
             pelvis_offset_m: float = 0.0, zmp_margin_m: float = 0.0, headroom: float = 1.2) -> Evaluation:
    """Test one gait size on the robot (module docstring, steps 1-4)."""
    from pipeline.transfer.multibody import multibody_zmp
    from pipeline.validate.replay import replay_metrics

    test = replace(size, stride_m=size.stride_m * headroom)
    plan = make_plan(scaled, n_strides=strides, dt=dt, size=test, cop_box_m=cop_box(robot))
    try:
        cog, height, _ = plan_cog(robot, plan, pelvis_offset_m)
    except ValueError as e:  # a CoG height the LIPM cannot hold
        return Evaluation(False, f"the LIPM cannot hold the CoG ({e})", "balance")
    tg = plan_targets(plan, cog)
    try:
        res = solve_ik(robot, tg, time_scaling=False)
    except UnreachableError as e:
        return Evaluation(False, f"the {e.joints[0][0]} out of reach {_phase(plan, e.frame)}", "reach")
    except IKError as e:
        if e.frame is None:
            raise
        what = ", ".join(f"{n} at its {w} limit ({v:+.2f} rad)" for n, v, w in e.joints) or "no IK solution"
        return Evaluation(False, f"{what} {_phase(plan, e.frame)}", "position")
    m = robot.model
    names = list(res.leg_joints)
    iq = np.array([m.joints[m.getJointId(n)].idx_q for n in names], dtype=int)
    legs = res.q[:, iq]
    lo, hi = m.lowerPositionLimit[iq] + LIMIT_MARGIN_RAD, m.upperPositionLimit[iq] - LIMIT_MARGIN_RAD
    near = (legs < lo) | (legs > hi)
    if near.any():
        k, i = (int(x) for x in np.argwhere(near)[0])
        side = "lower" if legs[k, i] < lo[i] else "upper"
        return Evaluation(False, f"{names[i]} at its {side} limit ({legs[k, i]:+.2f} rad, within "
                                 f"{LIMIT_MARGIN_RAD:g} rad) {_phase(plan, k)}", "position")
    if res.velocity_ratio > 1.0:
        k = int(np.argmax(np.max(np.abs(np.diff(res.q[:, 7:], axis=0)), axis=1)))
        return Evaluation(False, f"{res.limiting_joint} at {res.velocity_ratio:.2f} × its velocity limit "
                                 f"{_phase(plan, k)}", "velocity", velocity_ratio=res.velocity_ratio)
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
            return Evaluation(False, f"the balanced CoG is out of reach ({e.problem})", "balance")
    m = replay_metrics(robot, res.t, res.q, targets=tg, support=plan.support)
    margin = float(m["zmp_margin_min_m"])
    vr = float(res.velocity_ratio)
    if not margin >= zmp_margin_m:
        k = int(np.nanargmin(m["zmp_margin"]))
        return Evaluation(False, f"the multibody ZMP {1e3 * margin:.1f} mm from the support polygon's edge "
                                 f"({plan.support[k]} support) {_phase(plan, k)}", "balance", margin, vr)
    if vr > 1.0:
        return Evaluation(False, f"{res.limiting_joint} at {vr:.2f} × its velocity limit once balanced",
                          "velocity", margin, vr)
    return Evaluation(True, None, None, margin, vr)


def fit_gait(robot: Robot, scaled: Demonstration, human: Demonstration, *, strides: int = 2, dt: float = 0.01,
             pelvis_offset_m: float = 0.0, zmp_margin_m: float = 0.0, headroom: float = 1.2,
             floor: float = 0.1, min_cadence: float = 0.5, steps: int = 6,
             caps: dict | None = None, walk_strides: int = 4, simulate: bool = False,
             sim_strides: int | None = None, search_height: bool = True, keep_speed: bool = True) -> GaitFit:
    """The largest part of the scaled gait ``scaled`` that ``robot`` walks (module docstring).

    ``human`` is the demonstration before scaling (for the record). ``caps``: user overrides,
    ``{"stride_m", "clearance_m"}`` upper bounds that the search never exceeds. ``steps``: bisection steps per
    search (resolution 2^-steps of the searched range). Raises :class:`FitError` if the gait at ``floor`` × the
    scaled stride and clearance, at ``min_cadence`` × its cadence, still fails.

    ``walk_strides``: strides of the plan the DMP walks are fitted to (the scale stage's, so that they are the
    walks the walk stage will generate). ``simulate``: the nominal walk of ``sim_strides`` strides (default
    ``walk_strides``; the walk stage's ``--strides``) must also
    walk in PyBullet (:func:`verify_walks`); where it falls, the step width narrows by :data:`SIM_WIDTH`
    (down to the soles' least gap) and the cadence falls by :data:`SIM_CADENCE` (down to ``min_cadence``),
    at most :data:`SIM_ROUNDS` times: a narrower, slower gait asks less of the open-loop lateral balance."""
    caps = {k: v for k, v in (caps or {}).items() if v is not None}
    full = GaitSize.of(scaled)
    if not (np.isfinite(full.stride_m) and full.stride_m > 0 and full.cycle_time_s > 0):
        raise FitError(None, f"the demonstration's stride ({full.stride_m:.3f} m) and cycle "
                             f"({full.cycle_time_s:.3f} s) must be positive: not a walk to transfer")
    width = full.step_width_m
    notes = []
    gap = width - robot.foot_width_m
    width_binding = None
    if gap < FOOT_GAP_M:
        width_binding = (f"the soles ({robot.foot_width_m:.3f} m wide) would come within {1e3 * gap:.0f} mm of "
                         f"each other; widened to a {1e3 * FOOT_GAP_M:.0f} mm gap")
        width = robot.foot_width_m + FOOT_GAP_M
    cap_s = min(1.0, caps.get("stride_m", math.inf) / full.stride_m)
    cap_c = min(1.0, caps.get("clearance_m", math.inf) / full.clearance_m) if full.clearance_m > 0 else 1.0
    n_tests = 0
    cache: dict = {}
    offset = pelvis_offset_m   # the hip height the tests run at (searched in step 2)

    bob_cap = None   # the pelvis oscillation's factor where step 4 lowered it (else it follows the stride)

    def size_of(fs, fc, cad, bob=None):
        bob = min(fs, 1.0) if bob is None and bob_cap is None else (bob_cap if bob is None else bob)
        return GaitSize(stride_m=full.stride_m * fs, clearance_m=full.clearance_m * fc, step_width_m=width,
                        cycle_time_s=full.cycle_time_s / cad, bob=min(bob, fs, 1.0))

    def test(fs, fc, cad=1.0, bob=None):
        """Evaluate at stride / clearance fractions (fs, fc), lowering the cadence from ``cad`` where a joint
        speed binds; returns (Evaluation, cadence fraction)."""
        nonlocal n_tests
        key = (round(fs, 9), round(fc, 9), round(cad, 9), round(offset, 9),
               None if bob is None and bob_cap is None else round(bob_cap if bob is None else bob, 9))
        if key in cache:
            return cache[key]
        ev = None
        for _ in range(4):
            n_tests += 1
            ev = evaluate(robot, scaled, size_of(fs, fc, cad, bob), strides=strides, dt=dt,
                          pelvis_offset_m=offset, zmp_margin_m=zmp_margin_m, headroom=headroom)
            log.debug("fit test stride ×%.3f clearance ×%.3f cadence ×%.3f: %s", fs, fc, cad,
                      "passes" if ev.ok else ev.binding)
            if ev.kind != "velocity" or not np.isfinite(ev.velocity_ratio):
                break
            new = cad / (ev.velocity_ratio * 1.03)
            if new < min_cadence:
                break
            cad = new
        cache[key] = (ev, cad)
        return ev, cad

    def bisect(ok_at, lo, hi, fn):
        """Largest x in [lo, hi] with fn(x) passing, given fn(lo) passes (``ok_at`` its result); returns
        (x, its result, the result of the smallest failing x tried or None)."""
        best, fail = ok_at, None
        if hi - lo <= 1e-9:
            return lo, best, fail
        r = fn(hi)
        if r[0].ok:
            return hi, r, None
        fail = r
        for _ in range(steps):
            mid = 0.5 * (lo + hi)
            r = fn(mid)
            if r[0].ok:
                lo, best = mid, r
            else:
                hi, fail = mid, r
        return lo, best, fail

    # 1. the scaled gait (within the user's caps)
    fs, fc = cap_s, cap_c
    ev, cad = test(fs, fc)
    binding = {"stride": None, "clearance": None}
    height_binding = None
    if not ev.ok:
        # 2. uniform: stride, clearance and the pelvis bob together, at each candidate hip height; the height
        # that keeps the most wins (the user's on a tie within the bisection's resolution)
        leg = float(robot.leg_length_m)
        results = {}
        for f in (HEIGHT_STEPS if search_height else (0.0,)):
            offset = pelvis_offset_m + f * leg
            base = test(floor * cap_s, floor * cap_c)
            if not base[0].ok:
                results[offset] = (-1.0, base, base)
                continue
            x, r, fail = bisect(base, floor, 1.0, lambda v: test(v * cap_s, v * cap_c))
            results[offset] = (x, r, fail)
        best = max(results, key=lambda o: (results[o][0] - (0.0 if o == pelvis_offset_m else 1.5 * 2.0 ** -steps),
                                           -abs(o - pelvis_offset_m)))
        s_best, r, fail = results[best]
        if s_best < 0:
            raise FitError(None, f"{robot.name} cannot walk even {100 * floor:.0f} % of the demonstration's "
                                 f"stride ({floor * cap_s * full.stride_m:.3f} m) and clearance "
                                 f"({floor * cap_c * full.clearance_m:.3f} m) at any hip height within "
                                 f"±{100 * max(HEIGHT_STEPS):.0f} % of the leg: {results[pelvis_offset_m][1][0].binding}. "
                                 f"Check the robot config's posture and feet")
        offset = best
        if best != pelvis_offset_m:
            s_user = results[pelvis_offset_m][0]
            height_binding = (f"keeps {100 * s_best:.0f} % of the stride and clearance (uniformly) against "
                              + (f"{100 * s_user:.0f} %" if s_user >= 0 else "none") + " at the nominal height")
        s, (ev, cad) = s_best, r
        fs, fc = s * cap_s, s * cap_c
        uniform_fail = fail[0].binding if fail else None
        # 3. each alone: the stride, then the clearance
        x, (ev, cad), fail = bisect((ev, cad), fs, cap_s, lambda v: test(v, fc, cad))
        binding["stride"] = fail[0].binding if fail else None
        fs = x
        x, (ev, cad), fail = bisect((ev, cad), fc, cap_c, lambda v: test(fs, v, cad))
        binding["clearance"] = fail[0].binding if fail else None
        fc = x
        if uniform_fail and not binding["stride"] and fs < cap_s:
            binding["stride"] = uniform_fail
    def at_least_scaled(r):
        """A test's (Evaluation, cadence) passing only where it kept at least the scaled cadence."""
        e, c = r
        return replace(e, ok=e.ok and c >= 1.0 - 1e-9), c

    def trade_for_cadence(at, low, high, r_low, cad_now):
        """Step 4's trade: where the test at ``low`` (its result ``r_low``) walks faster than ``cad_now``, the
        largest value in [low, high] that walks at the scaled cadence (bisection), else ``low``; returns
        (value, its (Evaluation, cadence)), or None where lowering buys nothing. ``at(v)`` is the test at v."""
        if not (r_low[0].ok and r_low[1] > cad_now + 1e-9):
            return None

        at_full_cadence = lambda v: at_least_scaled(at(v))   # noqa: E731
        x = bisect(at_full_cadence(low), low, high, at_full_cadence)[0] if r_low[1] >= 1.0 - 1e-9 else low
        return x, at(x)

    if cad < 1.0 - 1e-9 and ev.ok and full.clearance_m > 0:
        # 4. speed before clearance: where joint speeds bind the cadence, a lower swing (the knee and hip flex
        # less, and less fast) buys it back; the largest clearance, down to CLEARANCE_FLOOR_LEG × the leg, that
        # walks at the scaled cadence, else the floor where that walks faster
        low = min(fc, CLEARANCE_FLOOR_LEG * float(robot.leg_length_m) / full.clearance_m)
        traded = trade_for_cadence(lambda v: test(fs, v), low, fc,
                                   test(fs, low) if low < fc - 1e-9 else (ev, cad), cad)
        if traded is not None:
            before = cad
            x, (ev, cad) = traded
            binding["clearance"] = (f"lowered for the cadence ({100 * cad:.0f} % of the scaled one, against "
                                    f"{100 * before:.0f} % at {100 * fc:.0f} % of the clearance): joint speeds "
                                    "bind a higher swing")
            fc = x
    bob_binding = None
    if cad < 1.0 - 1e-9 and ev.ok:
        # ... and the pelvis' vertical oscillation likewise (down to none: the LIPM of eq. 6.2 holds the CoG at
        # one height; the human's bob is what the knee must follow at the human's rhythm)
        traded = trade_for_cadence(lambda v: test(fs, fc, bob=v), 0.0, min(fs, 1.0), test(fs, fc, bob=0.0), cad)
        if traded is not None:
            before = cad
            bob_cap, (ev, cad) = traded
            bob_binding = (f"lowered for the cadence ({100 * cad:.0f} % of the scaled one, against {100 * before:.0f} % "
                           f"with the oscillation following the stride)")
    raised_binding = None
    if keep_speed and cad >= 1.0 - 1e-9 and ev.ok and fs < cap_s - 1e-9:
        # 5. the speed: a stride cut by a joint or reach limit (not by the user's cap) at the scaled cadence walks
        # slower than the scaled demonstration; a faster rhythm buys the speed back (stride × cadence), up to the
        # scaled speed and to the fastest human walking rhythm at the robot's leg length (dynamic similarity:
        # cadence ∝ √(g / leg)), where joint speeds allow
        scaled_cadence = 120.0 / full.cycle_time_s
        ceiling = CADENCE_CEILING * math.sqrt(CADENCE_CEILING_LEG_M / float(robot.leg_length_m))
        top = min(cap_s / fs, ceiling / scaled_cadence)
        if top > 1.0 + 1e-9:
            at_cadence = lambda v: at_least_scaled(test(fs, fc, v))   # noqa: E731
            # the top first (bisect tries it first): where only joint speeds bind, the test itself lowers the
            # cadence to their limit
            _, raised, fail = bisect(at_cadence(1.0), 1.0, top, at_cadence)
            why = fail[0].binding if fail else None
            if fail is None and raised[1] < top - 1e-9:
                why = "joint velocity limits"
            elif fail is None and top < cap_s / fs - 1e-9:
                why = f"the fastest rhythm of human walking at the robot's leg length ({ceiling:.0f} steps/min)"
            if raised[1] > 1.0 + 1e-9:
                ev, cad = raised
                raised_binding = (f"raised to keep the scaled speed (the stride kept {100 * fs / cap_s:.0f} % of "
                                  f"the scaled one)" + (f"; {why}" if why else ""))
    if fs < 1.0 and binding["stride"] is None and cap_s < 1.0:
        binding["stride"] = "the user's cap (stride_max_m / --max-stride)"
    if fc < 1.0 and binding["clearance"] is None and cap_c < 1.0:
        binding["clearance"] = "the user's cap (foot_clearance_max_m / --max-clearance)"
    # the generation path: the DMP walks (nominal and modulated) of the fitted gait, and in PyBullet
    rounds = sim_rounds = reach_rounds = 0
    narrowest = robot.foot_width_m + FOOT_GAP_M
    sim_binding = lateral_binding = None
    width_rounds = 0
    cad_before_sim = cad_fitted = cad    # the cadence before the last PyBullet round; before any
    while True:
        check = verify_walks(robot, scaled, size_of(fs, fc, cad), dt=dt, pelvis_offset_m=offset,
                             plan_strides=walk_strides,
                             simulate_strides=(sim_strides or walk_strides) if simulate else None)
        n_tests += 1
        log.debug("fit verification (stride ×%.3f, clearance ×%.3f, width %.3f m, cadence ×%.3f): %s", fs, fc,
                  width, cad, "passes" if check.ok else check.binding)
        if check.ok:
            break
        if check.kind == "dynamics" and cad > 1.0 + 1e-9:
            # a walk that falls at step 5's faster rhythm returns to the scaled cadence first (the walk the fit
            # had before it)
            notes.append(f"the cadence raised to × {cad:.3f} falls in PyBullet ({check.binding}); back to the "
                         "scaled cadence")
            cad = cad_before_sim = cad_fitted = 1.0
            raised_binding = None
            continue
        if check.kind == "dynamics":
            new_width, new_cad = max(narrowest, width * SIM_WIDTH), max(min_cadence, cad * SIM_CADENCE)
            if sim_rounds >= SIM_ROUNDS or (new_width >= width - 1e-9 and new_cad >= cad - 1e-9):
                break
            sim_rounds += 1
            cad_before_sim = cad
            width, cad, sim_binding = new_width, new_cad, check.binding
            continue
        if (check.kind == "position" and check.joints and all(_lateral(robot, j) for j in check.joints)
                and width > narrowest + 1e-9 and width_rounds < SIM_ROUNDS):
            # a roll joint (ankle or hip) at its limit in the DMP walk's weight shift: the step is too wide for
            # it, and a narrower step, not a shorter one, is what it asks for
            width_rounds += 1
            width = max(narrowest, width * SIM_WIDTH)
            lateral_binding = check.binding
            continue
        if check.kind == "reach" and reach_rounds < REACH_ROUNDS:
            # a leg a fraction of a millimetre short (the DMP walk's weight shift stretches the far leg further
            # than the plan did): a lower pelvis, not a shorter stride
            reach_rounds += 1
            offset -= REACH_LOWER * float(robot.leg_length_m)
            height_binding = f"{check.binding}; lowered ({reach_rounds} rounds)"
            continue
        if rounds >= VERIFY_ROUNDS:
            break
        rounds += 1
        fs, fc = fs * VERIFY_SHRINK, fc * VERIFY_SHRINK
        binding["stride"] = binding["clearance"] = check.binding
    if check.ok and sim_rounds and cad < cad_before_sim - 1e-9:
        # the last PyBullet round narrowed the step and lowered the cadence together: the narrower step alone
        # may be enough (a slow, short-stepped walk's lateral sway is the width's), which keeps the speed
        faster = verify_walks(robot, scaled, size_of(fs, fc, cad_before_sim), dt=dt, pelvis_offset_m=offset,
                              plan_strides=walk_strides,
                              simulate_strides=(sim_strides or walk_strides) if simulate else None)
        n_tests += 1
        if faster.ok:
            notes.append(f"the last narrowing alone walks in PyBullet: cadence × {cad_before_sim:.3f} kept "
                         f"(not × {cad:.3f})")
            check, cad = faster, cad_before_sim
    if not check.ok:
        notes.append(f"the walks still fail after {rounds + sim_rounds + reach_rounds + width_rounds} rounds: "
                     f"{check.binding}")
    elif rounds:
        notes.append(f"stride and clearance × {VERIFY_SHRINK ** rounds:.3f} for the DMP walks ({rounds} rounds)")
    if lateral_binding:
        width_binding = f"{lateral_binding}; narrowed ({width_rounds} rounds)"
    if sim_binding:
        width_binding = f"{sim_binding}; narrowed ({sim_rounds} rounds" + (
            ", with the cadence)" if cad < cad_fitted - 1e-9 else ")")
    cadence_binding = None
    if sim_binding and cad < cad_fitted - 1e-9:
        cadence_binding = f"{sim_binding}; lowered ({sim_rounds} rounds, with the step width)"
    elif raised_binding and cad > 1.0 + 1e-9:
        cadence_binding = raised_binding
    elif cad < 1.0:
        cadence_binding = "joint velocity limits (lowered until every joint speed is within its URDF limit)"
    size = size_of(fs, fc, cad)
    human_cad = 120.0 / human.cycle_time_s
    pelvis0 = float(robot.frame_placement(robot.q_nominal, robot.root_frame_id).translation[2])
    adaptations = [
        Adaptation("stride", "m", float(human.stride_length_m), full.stride_m, size.stride_m, binding["stride"]),
        Adaptation("clearance", "m", demo_clearance(human), full.clearance_m, size.clearance_m,
                   binding["clearance"]),
        Adaptation("step width", "m", float(human.step_width_m), full.step_width_m, size.step_width_m,
                   width_binding),
        Adaptation("cadence", "steps/min", human_cad, 120.0 / full.cycle_time_s, 120.0 / size.cycle_time_s,
                   cadence_binding),
        Adaptation("hip height", "m", float(np.mean(human.pelvis_height)), pelvis0 + pelvis_offset_m, pelvis0 + offset,
                   height_binding),
        Adaptation("hip height oscillation", "m", float(np.ptp(human.pelvis_height)), float(np.ptp(scaled.pelvis_height)),
                   float(np.ptp(scaled.pelvis_height)) * size.bob,
                   bob_binding or ("follows the stride" if size.bob < 1.0 else None)),
    ]
    if headroom != 1.0:
        notes.append(f"tested at {headroom:g} × the kept stride (room for the walk stage's modulated gait)")
    if pelvis_offset_m:
        notes.append(f"pelvis {1e3 * pelvis_offset_m:+.0f} mm from the nominal posture (the user's setting)")
    fractions = {"stride": fs, "clearance": fc, "cadence": cad, "step_width": size.step_width_m / full.step_width_m,
                 "hip_height_oscillation": size.bob}
    return GaitFit(size=size, scaled=full, fractions=fractions, adaptations=adaptations, evaluation=ev,
                   tests=n_tests, notes=notes, simulation=check.simulation, passed=bool(check.ok),
                   pelvis_offset_m=offset)


def _lateral(robot: Robot, joint: str) -> bool:
    """Whether ``joint`` turns about the forward axis (a roll joint: its axis within 45° of world x at the
    nominal posture), from its column of the joint Jacobian."""
    import pinocchio as pin

    m = robot.model
    if not m.existJointName(joint):
        return False
    jid = m.getJointId(joint)
    if m.joints[jid].nv != 1:
        return False
    data = m.createData()
    pin.computeJointJacobians(m, data, robot.q_nominal)
    axis = pin.getJointJacobian(m, data, jid, pin.ReferenceFrame.WORLD)[3:, m.joints[jid].idx_v]
    n = float(np.linalg.norm(axis))
    return n > 0 and abs(float(axis[0])) / n > math.cos(math.pi / 4)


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
