"""Spatiotemporal scaling of the demonstration to a robot, and the walking plan (thesis ch. 6.1.1).

Scaling rules of ch. 6.1.1: (1) vertical and forward lengths scale by the robot/human height ratio (or, with
``by="leg"``, the leg-length ratio), (2) lateral lengths by the hip-breadth ratio, (3) the cadence is kept.
The ``froude`` option keeps the Froude number v²/(g L) instead (dynamic similarity): lengths scale by the leg
ratio λ and times by √λ, so a smaller robot takes quicker steps.

The plan (world frame: x forward, y left, z up, floor z = 0) turns the scaled cycle into N strides with a start
from standing and a stop: footholds every half stride, each swing following the demonstration's swing profile
(its forward progress and height over the swing, scaled), the desired CoP following the demonstration's path
under and between the feet, and the pelvis height from the scaled demonstration.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from pipeline.blend import quintic
from pipeline.runs import run_list
from pipeline.transfer.demo import Demonstration, relative_stride_length


@dataclass(frozen=True)
class Scale:
    """Factors from human to robot: lengths along x and z, along y, and time (robot time / human time)."""

    vertical: float
    lateral: float
    time: float
    rule: str


# The scaling rules (thesis ch. 6.1): name → (vertical factor from (human height, human leg, robot height, robot
# leg), time factor from the vertical one). The stages' --rule choices come from here; a new rule is one entry.
SCALING_RULES = {
    "height": (lambda hh, hl, rh, rl: rh / hh, lambda v: 1.0),          # thesis rule 1: stature ratio
    "leg": (lambda hh, hl, rh, rl: rl / hl, lambda v: 1.0),             # leg-length ratio
    "froude": (lambda hh, hl, rh, rl: rl / hl, lambda v: np.sqrt(v)),   # leg ratio, time by equal Froude number
}


def scale_factors(human_height: float, human_leg: float, human_hip_width: float, robot_height: float,
                  robot_leg: float, robot_hip_width: float, rule: str = "height") -> Scale:
    """Scale factors by ``rule``, one of :data:`SCALING_RULES`: "height" (thesis rule 1), "leg" (leg-length
    ratio) or "froude" (leg ratio, time by the square root of it)."""
    if rule not in SCALING_RULES:
        raise ValueError(f"unknown scaling rule {rule!r} ({', '.join(SCALING_RULES)})")
    vertical, time = SCALING_RULES[rule]
    v = vertical(human_height, human_leg, robot_height, robot_leg)
    return Scale(vertical=v, lateral=robot_hip_width / human_hip_width, time=time(v), rule=rule)


def scale_demonstration(demo: Demonstration, s: Scale) -> Demonstration:
    """The demonstration in the robot's proportions (pelvis-relative signals scaled, events kept)."""
    k = np.array([s.vertical, s.lateral, s.vertical])
    return replace(demo, cycle_time_s=demo.cycle_time_s * s.time, ankle=demo.ankle * k, sole=demo.sole * k,
                   lift=None if demo.lift is None else demo.lift * s.vertical,
                   foot_clearance_m=demo.foot_clearance_m * s.vertical,
                   cop=demo.cop * k[:2], pelvis_height=demo.pelvis_height * s.vertical,
                   hip_width_m=demo.hip_width_m * s.lateral, stride_length_m=demo.stride_length_m * s.vertical,
                   step_width_m=demo.step_width_m * s.lateral)


@dataclass
class Plan:
    """A walk sampled every ``dt`` [s]: soles [N, 3] m, yaw [N] rad, support per sample ("left", "right",
    "double"), desired CoP [N, 2] m, pelvis height [N] m, footholds [(side, x, y, t_strike)]."""

    t: np.ndarray
    left: np.ndarray
    right: np.ndarray
    left_yaw: np.ndarray
    right_yaw: np.ndarray
    support: np.ndarray
    cop: np.ndarray
    pelvis_z: np.ndarray
    footholds: list
    stride_length_m: float
    step_width_m: float
    cycle_time_s: float
    foot_clearance_m: float

    @property
    def dt(self) -> float:
        return float(self.t[1] - self.t[0])


SWING_EASE = 0.2  # fraction of the swing at each end over which the foot eases from and to rest


def _ease(u: np.ndarray) -> np.ndarray:
    """Window on u ∈ [0, 1]: 0 at both ends with zero slope, 1 on [SWING_EASE, 1 − SWING_EASE] (quintic ramps)."""
    u = np.clip(np.asarray(u, float), 0.0, 1.0)
    return quintic(u / SWING_EASE) * quintic((1.0 - u) / SWING_EASE)


FLAT_FOOT_OFF = 0.25  # a foot off is flat-footed when the sole point is below this share of its swing peak


def flat_foot_off(demo: Demonstration) -> bool:
    """Whether the demonstrated foot leaves the floor flat (the robot-like gait, thesis ch. 5): its sole point
    is at most :data:`FLAT_FOOT_OFF` of its swing peak high at the foot off. A heel-toe foot rolls off its toes
    with the heel up: its sole point is then most of its peak height above the floor (5-9 cm in real walks)."""
    m = demo.phase >= demo.off
    z = demo.sole[m, 2]
    return bool(z.max() <= 0 or z[0] <= FLAT_FOOT_OFF * z.max())


def swing_lift(u: np.ndarray, u_peak: float = 0.5) -> np.ndarray:
    """The flat sole's lift over the swing, as a fraction of its peak: a minimum-jerk rise
    (:func:`~pipeline.blend.quintic` of ``u / u_peak``) over swing time u ∈ [0, ``u_peak``] and a minimum-jerk
    fall (of ``(1 − u) / (1 − u_peak)``) to u = 1. 0 with zero velocity and acceleration at foot off and strike,
    1 with zero velocity and acceleration at ``u_peak`` (clipped to [0.2, 0.8]): C² throughout."""
    u = np.clip(np.asarray(u, float), 0.0, 1.0)
    a = float(np.clip(u_peak, 0.2, 0.8))
    return np.where(u <= a, quintic(u / a), quintic((1.0 - u) / (1.0 - a)))


def swing_profile(demo: Demonstration) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The left foot's swing in the demonstration as the robot's flat sole follows it: swing time 0→1 [M],
    forward progress 0→1 [M] and lift above the floor [M] [m].

    A flat-footed demonstration (:func:`flat_foot_off`, the thesis' robot-like gait) is kept as demonstrated:
    its sole point's height, and its forward progress. (It leaves the floor within a centimetre of it; the
    generation path fades that step, :func:`pipeline.transfer.generate.world_targets`. Easing it here too moved
    the ch. 7 experiments' figures, which were measured on this demonstration: docs/decisions.md.)

    A heel-toe demonstration's sole point is 5-9 cm up at foot off (toe on the floor, heel up); a flat robot
    sole cannot follow that. Its forward progress is kept, eased to rest at the ends (over :data:`SWING_EASE`
    of the swing, minimum-jerk). Its lift is not: the heel-toe foot's clearance (``demo.lift``, its lowest
    landmark's height) rises to its peak in the first 20-30 % of the swing, with the knee flexed and the foot
    pitched toe-down behind the hip. A flat sole lifted that early, still behind the hip, must dorsiflex its
    ankle by the shank's forward lean instead: a small ankle pitch range binds there (measured on a robot
    whose ankle pitch spans -0.52…0.79 rad: at its lower limit at 69 % of the cycle, 13 % of the stride kept),
    and the fast early rise sets the hip pitch speed that limits the cadence. So the flat sole lifts the way
    the thesis' robot-like (flat-footed) demonstration does (Fig. 5.6: one symmetric rise and fall, no early
    peak nor swing-leg retraction), by :func:`swing_lift`: it peaks at *feet adjacent* (Whittle's mid-swing
    event, thesis 5.1), where the swing sole passes the stance sole (the demonstrated progress at ½) and the
    clearance is needed, rising and falling by minimum-jerk blends, at rest (zero velocity and acceleration) at
    foot off and at strike. Its peak is the demonstrated lift's (the straight line between its values at foot
    off and at strike removed), which the plan scales to the clearance (:func:`demo_clearance`).
    """
    ph = demo.phase
    m = (ph >= demo.off) & (ph <= 1.0)
    x = demo.sole[m, 0]
    travel = (ph[m] - demo.off) / (1.0 - demo.off)
    # the foot moves over the ground by its motion relative to the pelvis plus the pelvis' own travel
    stride = demo_stride_length(demo)
    ground = x - x[0]
    progress = (ground + (ph[m] - demo.off) * stride) / (ground[-1] + (1 - demo.off) * stride)
    progress = np.clip(np.maximum.accumulate(progress), 0.0, 1.0)
    if flat_foot_off(demo):
        return travel, progress, demo.sole[m, 2]
    raw = demo.lift[m] if demo.lift is not None else demo.sole[m, 2]
    peak = float(np.max(raw - ((1.0 - travel) * raw[0] + travel * raw[-1])))
    w = _ease(travel)
    mj = quintic(travel)
    progress = np.clip(np.maximum.accumulate(mj + (progress - mj) * w), 0.0, 1.0)
    lift = max(peak, 0.0) * swing_lift(travel, float(np.interp(0.5, progress, travel)))
    if travel[0] > 0:  # the phase grid starts after the foot off: the swing starts at rest at u = 0
        travel, progress, lift = (np.concatenate([[0.0], x]) for x in (travel, progress, lift))
    return travel, progress, lift


def demo_stride_length(demo: Demonstration) -> float:
    """Stride length [m] of the demonstration: the measured mean when known, else the stance foot's backward
    travel relative to the pelvis in single support, extrapolated over the cycle."""
    if np.isfinite(demo.stride_length_m):
        return float(demo.stride_length_m)
    return relative_stride_length(demo.phase, demo.sole, demo.opposite_off, demo.opposite_strike)


def demo_step_width(demo: Demonstration) -> float:
    """Step width [m]: the measured mean when known, else twice the stance sole's median lateral offset."""
    if np.isfinite(demo.step_width_m):
        return float(demo.step_width_m)
    return float(np.median(demo.sole[demo.phase <= demo.off, 1]) * 2)


def demo_clearance(demo: Demonstration) -> float:
    """The demonstration's foot clearance [m]. Flat-footed (:func:`flat_foot_off`): the sole point's peak
    height, as demonstrated. Heel-toe: the thesis' F_c (Table 5-3, Fig. 5.5: the heel marker's peak height in
    swing) when the demonstration has it, which a flat robot sole then lifts to (as far as the robot allows:
    :mod:`pipeline.transfer.fit`), else the swing profile's peak."""
    if flat_foot_off(demo):
        return float(demo.sole[:, 2].max())
    fc = float(getattr(demo, "foot_clearance_m", float("nan")))
    return fc if np.isfinite(fc) and fc > 0 else float(swing_profile(demo)[2].max())


@dataclass(frozen=True)
class GaitSize:
    """The task parameters a plan is made at (thesis ch. 6.1.1's locomotion parameters): stride length [m],
    swing foot clearance [m], step width [m], cycle time [s], and ``bob``, the factor on the demonstration's
    vertical pelvis oscillation (1: as scaled)."""

    stride_m: float
    clearance_m: float
    step_width_m: float
    cycle_time_s: float
    bob: float = 1.0

    @classmethod
    def of(cls, demo: Demonstration) -> "GaitSize":
        """The (scaled) demonstration's own values."""
        return cls(demo_stride_length(demo), demo_clearance(demo), demo_step_width(demo), float(demo.cycle_time_s))


def make_plan(demo: Demonstration, n_strides: int = 10, dt: float = 0.01, stand_s: float = 1.0,
              max_clearance_m: float | None = None, max_stride_m: float | None = None, *,
              size: GaitSize | None = None, cop_box_m: tuple[float, float] | None = None) -> Plan:
    """``n_strides`` strides of the (scaled) demonstration with a start from standing and a stop.

    ``size``: the stride, clearance, step width, cycle time and pelvis oscillation to walk at (default: the
    demonstration's own, :meth:`GaitSize.of`); the swing keeps the demonstration's shape
    (:func:`swing_profile`) scaled to that clearance and stride. ``max_clearance_m`` and ``max_stride_m`` cap
    the clearance and the stride (a user's override: the cadence is kept, so the walk is slower).
    ``cop_box_m``: half-length and half-width [m] of the rectangle about the sole centre that the single-support
    CoP must stay in (see :func:`_plan_cop`); None keeps the demonstration's path as scaled.
    """
    size = size or GaitSize.of(demo)
    T = float(size.cycle_time_s)
    L = float(size.stride_m)
    if max_stride_m is not None:
        L = min(L, float(max_stride_m))
    width = float(size.step_width_m)
    tau_s, progress, height = swing_profile(demo)
    from scipy.interpolate import PchipInterpolator

    prog_fn = PchipInterpolator(tau_s, progress)
    top = float(height.max())
    clearance = float(size.clearance_m)
    if max_clearance_m is not None:
        clearance = min(clearance, float(max_clearance_m))
    height = height * (clearance / top) if top > 0 else height
    height_fn = PchipInterpolator(tau_s, height)
    ds = demo.opposite_off  # opening double support [cycle fraction]
    step_T = T / 2
    swing_T = (1.0 - demo.off) * T
    # footholds: right foot starts beside the left; the left leads with a half step, then full steps
    holds = []  # (side, x, y, strike time)
    t0 = stand_s
    y = {"left": width / 2, "right": -width / 2}
    x = {"left": 0.0, "right": 0.0}
    n_steps = 2 * n_strides
    t_strike = t0
    for k in range(n_steps + 1):
        side = "left" if k % 2 == 0 else "right"
        length = L / 4 if k == 0 else (L / 4 if k == n_steps else L / 2)
        other = "right" if side == "left" else "left"
        x[side] = x[other] + length if k > 0 else length
        t_strike = t0 + swing_T + k * step_T
        holds.append((side, x[side], y[side], t_strike))
    t_end = holds[-1][3] + ds * T + stand_s
    t = np.arange(0.0, t_end + 1e-9, dt)
    feet = {s: np.zeros((len(t), 3)) for s in ("left", "right")}
    for s in feet:
        feet[s][:, 1] = y[s]
    on = {s: np.ones(len(t), bool) for s in feet}
    last = {"left": (0.0, -np.inf), "right": (0.0, -np.inf)}  # x, strike time of the current foothold
    for side, hx, hy, ts in holds:
        x_prev = last[side][0]
        lift = ts - swing_T
        m_swing = (t > lift) & (t < ts)
        u = (t[m_swing] - lift) / swing_T
        # shape-preserving cubic (C¹) through the demonstration's samples: linear interpolation would give the
        # swing foot a velocity kink at every sample, i.e. impulses in the whole-body momentum rate
        feet[side][m_swing, 0] = x_prev + prog_fn(u) * (hx - x_prev)
        feet[side][m_swing, 2] = np.maximum(height_fn(u), 0.0)
        on[side][m_swing] = False
        after = t >= ts
        feet[side][after, 0] = hx
        feet[side][after, 2] = 0.0
        last[side] = (hx, ts)
    support = np.where(on["left"] & on["right"], "double", np.where(on["left"], "left", "right"))
    cop = _plan_cop(t, feet, on, demo, holds, stand_s, cop_box_m)
    mean_z = demo.pelvis_height.mean()
    pelvis = np.interp((t - t0) % T / T, demo.phase, demo.pelvis_height)
    if size.bob != 1.0:
        pelvis = mean_z + size.bob * (pelvis - mean_z)
    pelvis[t < t0] = mean_z
    pelvis[t > holds[-1][3]] = mean_z
    return Plan(t=t, left=feet["left"], right=feet["right"], left_yaw=np.zeros(len(t)), right_yaw=np.zeros(len(t)),
                support=support, cop=cop, pelvis_z=pelvis, footholds=holds, stride_length_m=L, step_width_m=width,
                cycle_time_s=T, foot_clearance_m=clearance)


def fit_in_box(rel: np.ndarray, half: tuple[float, float]) -> np.ndarray:
    """``rel`` [M, 2] (a CoP path about the sole centre) moved and shrunk, per axis, into ``[-half, half]``: a
    path that already fits is returned unchanged; one that does not keeps its shape, shifted to the box's
    centre by the least needed and scaled about its own midpoint so that its range spans at most the box."""
    out = np.array(rel, float)
    for k, h in enumerate(half):
        lo, hi = float(out[:, k].min()), float(out[:, k].max())
        if lo >= -h and hi <= h:
            continue
        mid, span = 0.5 * (lo + hi), 0.5 * (hi - lo)
        f = min(1.0, h / span) if span > 0 else 1.0
        centre = float(np.clip(mid, -h + f * span, h - f * span))
        out[:, k] = centre + f * (out[:, k] - mid)
    return out


def _plan_cop(t, feet, on, demo: Demonstration, holds, stand_s: float,
              box: tuple[float, float] | None = None) -> np.ndarray:
    """Desired CoP [N, 2]: between the feet while standing; under the stance foot along the demonstration's
    path relative to that foot in single support; moving across in double support.

    ``box``: the single-support path is fitted into that rectangle about the sole centre (:func:`fit_in_box`).
    A heel-toe demonstration's CoP rolls from behind the heel marker to the toes: scaled, it can run past a
    robot's sole, whose flat foot cannot roll over its edge; the robot keeps the shape of the rollover within
    its own support."""
    # the demonstration's CoP relative to the left sole during left single support, as a function of phase
    ph = demo.phase
    ss = (ph >= demo.opposite_off) & (ph <= demo.opposite_strike)
    rel = demo.cop[ss] - demo.sole[ss, :2]
    if box is not None:
        rel = fit_in_box(rel, box)
    sigma = (ph[ss] - demo.opposite_off) / (demo.opposite_strike - demo.opposite_off)
    cop = np.zeros((len(t), 2))
    mid = 0.5 * (feet["left"][:, :2] + feet["right"][:, :2])
    single_l, single_r = on["left"] & ~on["right"], on["right"] & ~on["left"]
    for side, mask, lat in (("left", single_l, 1.0), ("right", single_r, -1.0)):
        for a, b in run_list(mask, inclusive=True):
            u = np.linspace(0, 1, b - a + 1)
            r = np.column_stack([np.interp(u, sigma, rel[:, 0]), lat * np.interp(u, sigma, rel[:, 1])])
            cop[a:b + 1] = feet[side][a:b + 1, :2] + r
    both = on["left"] & on["right"]
    # double support: blend from where the CoP was to where it will be (ends of the adjacent single supports)
    for a, b in run_list(both, inclusive=True):
        p0 = cop[a - 1] if a > 0 and not both[a - 1] else mid[a]
        p1 = cop[b + 1] if b + 1 < len(t) and not both[b + 1] else mid[b]
        if a == 0:
            p0 = mid[a]
        if b == len(t) - 1:
            p1 = mid[b]
        u = np.linspace(0, 1, b - a + 1)
        s = 0.5 * (1 - np.cos(np.pi * u))
        cop[a:b + 1] = (1 - s)[:, None] * p0 + s[:, None] * p1
    return cop
