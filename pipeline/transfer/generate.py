"""The generation path of thesis ch. 6.1.2: a (possibly modulated) gait DMP rollout → world targets → CoG from the
CoP by the LIPM (eq. 6.2) → joint angles by the CoG-Jacobian IK (eqs. 6.6-6.31), with a dynamics filter.

One function, :func:`generate_walk`, used by the replay, the dynamic check, the range sweep and the experiments.

Steps
-----
1. **Rollout from standing** (:func:`rollout_from_standing`). The :class:`~pipeline.dmp.gait_dmp.GaitDMP` starts at
   rest on its baselines with every amplitude zero (:meth:`GaitDMP.reset_at_rest`: the robot stands); the
   CoP's lateral sway rises first (weight shifting on both feet), then the feet amplitudes, which stay for
   ``strides`` cycles and fall back to zero, and, both feet on the floor again, the sway falls (minimum-jerk
   ramps of ``ramp_cycles`` cycles in the left leg's phase). Start and stop are thus DMP modulations
   (ch. 4.2.5), not a separate controller. The schedule is in phase, so a cadence change stretches it in
   time. Feet and CoP are in the root (pelvis) frame; the DMPs are integrated at ``dt / substeps``.
2. **World targets** (:func:`world_targets`). A leg is on the floor while its phase is in
   ``[0, foot_off_phase)`` (the demonstration's stance) while the legs step, and always otherwise. A foot
   on the floor is *anchored* where it landed (z = 0, its yaw 0); the pelvis is where the anchored feet put it
   (``anchor − foot_in_pelvis``), blended across each double support from the trailing to the leading foot with a
   quintic weight (C², so the pelvis has no acceleration jump when the DMP's two feet disagree by a fraction of
   a millimetre); the swing foot follows ``pelvis + foot_in_pelvis``, with the mismatch at lift-off and the
   height at touch-down faded in and out by the same quintic so that it leaves and reaches the floor at rest
   with z = 0. The CoP is ``pelvis + cop_in_pelvis``.
3. **CoG** (:func:`pipeline.transfer.lipm.cog_from_cop`): the tridiagonal LIPM solve of eq. 6.2 with per-sample
   CoG heights (the pelvis height plus the nominal posture's CoM-to-pelvis offset), at rest at both ends.
4. **IK** (:func:`pipeline.transfer.ik.solve_ik`): feet and CoG targets, CoG-Jacobian with embedded motion.
5. **Dynamics filter** (Kajita et al. 2003; measured on the default robot: 98 → 3.3 mm RMS in 3 passes): the
   multibody ZMP of the IK result (:func:`pipeline.transfer.multibody.multibody_zmp`) misses the reference CoP because the
   limbs and the angular momentum are not in the LIPM; its error ``e = zmp − cop`` is fed back through the same
   tridiagonal solve (``Δc = LIPM⁻¹(−e)``, linear in the CoP) as a CoG correction and the IK is redone,
   ``filter_passes`` times.

Frames and units: world frame of DESIGN §3 (x forward, y left, z up, floor z = 0), the walk starts with the
pelvis above the origin; metres, seconds, radians.
"""
from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np

from pipeline.dmp.canonical import TWO_PI
from pipeline.dmp.gait_dmp import TASK_PARAMETERS, GaitDMP
from pipeline.errors import DataError
from pipeline.runs import run_list
from pipeline.blend import quintic as _quintic
from pipeline.transfer.ik import IKResult, IKTargets, solve_ik
from pipeline.transfer.lipm import cog_from_cop
from pipeline.transfer.multibody import multibody_zmp
from pipeline.transfer.robot import Robot

log = logging.getLogger(__name__)
SIDES = ("left", "right")
SOFT_FLOOR_M = 2e-4   # width of the swing foot's smooth floor [m]
SETTLE_CYCLES = 0.5   # the primitives come to rest (amplitudes zero) for this long before the final stand


def ramped_parameters(gait: GaitDMP, task: dict, s_f: float, s_p: float, lateral_sway: float = 1.0) -> dict:
    """Primitive parameters of ``task`` (any task parameters, the rest nominal) with the *forward* group (step
    length, the CoP's forward amplitude) scaled by ``s_f`` and the *in-place* group (foot clearance, the feet's
    and the CoP's lateral sway × ``lateral_sway``) by ``s_p``: the start/stop ramps of step 1."""
    task_c = {**gait.nominal, **task}
    pp = gait.primitive_parameters(**{**task_c, "step_length": s_f * task_c["step_length"],
                                      "foot_clearance": s_p * task_c["foot_clearance"]})
    pp["foot_amplitude"][1] *= s_p * lateral_sway
    pp["cop_amplitude"][1] *= s_p * lateral_sway
    return pp


# ----------------------------------------------------------------------------------------------- 1. rollout
def rollout_from_standing(gait: GaitDMP, *, strides: int = 10, dt: float = 0.01, substeps: int = 10,
                          ramp_cycles: float = 1.0, task: dict | None = None, schedule: list | None = None,
                          lateral_sway: float = 1.0, max_cycles: float | None = None) -> dict:
    """The gait DMP from standing to standing (module docstring, step 1).

    Two groups of parameters ramp separately (minimum-jerk, in cycles of the left leg's phase; R =
    ``ramp_cycles``, S = ``strides``):

    - *in place*: the foot clearance, the feet's and the CoP's lateral sway (a single support needs the CoP
      under the stance foot and a swing foot that clears the floor from the first step, else a foot scuffs or
      the CoP leaves the support polygon): 0 → 1 over ``[0, R)`` with both feet on the floor (weight shifting),
      back to 0 over R cycles once the legs have stopped stepping;
    - *forward*: the step length (and the CoP's forward amplitude with it): 0 → 1 over ``[R, 2R)``, 1 until
      ``2R + S``, back to 0 over ``[2R + S, 3R + S)``.

    The legs step (each on the floor in the stance part of its phase) from cycle R to the first double support
    after ``3R + S``. ``task``: task parameters of the walk (any of
    :data:`~pipeline.dmp.gait_dmp.TASK_PARAMETERS`, the rest nominal). ``schedule``: ``[(cycle, {task
    parameter: value})]``, changes applied when the left leg's phase reaches ``cycle`` cycles after the start.
    ``lateral_sway`` scales the lateral oscillation of the feet and the CoP (Table 6-1's "70 % lat. oscillation").
    Returns ``t`` [S], ``left``/``right`` [S, 3] and ``cop`` [S, 2] in the root frame, ``phases`` [S, 2] (left,
    right, unwrapped), ``forward`` and ``in_place`` [S] (the two ramp factors), ``stepping`` [S] bool, ``task``
    (the last applied), ``walk_cycles`` = 3R + S and ``foot_off_phase``.
    """
    if strides < 0 or ramp_cycles <= 0 or substeps < 1 or dt <= 0:
        raise ValueError("rollout: strides ≥ 0, ramp_cycles > 0, substeps ≥ 1 and dt > 0 are required")
    cur = {k: v for k, v in (task or {}).items() if v is not None}
    bad = set(cur) - set(TASK_PARAMETERS)
    if bad:
        raise ValueError(f"unknown task parameter(s) {sorted(bad)}")
    pending = sorted(schedule or [], key=lambda e: e[0])
    R, S = float(ramp_cycles), float(strides)
    fwd_end = 3 * R + S
    max_cycles = fwd_end + 2 * R + 2.0 if max_cycles is None else max_cycles
    phi_off = gait.stance_phase_end()
    h = dt / substeps
    stop_c = None                                   # cycle at which the legs stop stepping

    def params(c):
        s_f = float(min(_quintic((c - R) / R), 1.0 - _quintic((c - 2 * R - S) / R)))
        s_p = float(_quintic(c / R)) if stop_c is None else float(1.0 - _quintic((c - stop_c) / R))
        return ramped_parameters(gait, cur, s_f, s_p, lateral_sway), s_f, s_p

    gait.reset_at_rest(params(0.0)[0])
    rec = {k: [] for k in ("left", "right", "cop", "phases", "forward", "in_place", "stepping")}

    def record(s_f, s_p, stepping):
        rec["left"].append(gait.out["left"][0].copy())
        rec["right"].append(gait.out["right"][0].copy())
        rec["cop"].append(gait.rhythmic["cop"].y[:2].copy())
        rec["phases"].append(gait.osc.phases.copy())
        rec["forward"].append(s_f)
        rec["in_place"].append(s_p)
        rec["stepping"].append(stepping)

    record(0.0, 0.0, False)
    while True:
        c = gait.osc.phases[0] / TWO_PI
        while pending and pending[0][0] <= c + 1e-12:
            cur.update({k: v for k, v in pending.pop(0)[1].items() if v is not None})
        pp, s_f, s_p = params(c)
        gait.apply(pp)
        for _ in range(substeps):
            gait.step(h)
        c = gait.osc.phases[0] / TWO_PI
        if stop_c is None and c >= fwd_end and all((p % TWO_PI) < phi_off for p in gait.osc.phases):
            stop_c = c
        record(s_f, s_p, bool(R <= c and stop_c is None))
        if stop_c is not None and c >= stop_c + R + SETTLE_CYCLES:
            break
        if c > max_cycles:
            raise DataError(None, f"rollout: no double support within {max_cycles:.1f} cycles")
    out = {k: np.array(v) for k, v in rec.items()}
    out["t"] = dt * np.arange(len(out["forward"]))
    out.update(task=dict(cur), walk_cycles=fwd_end, foot_off_phase=phi_off)
    return out


# ----------------------------------------------------------------------------------------------- 2. world
@dataclass
class WorldTargets:
    """Targets in the world frame (module docstring, step 2), sampled every ``dt``.

    ``left``/``right`` [N, 3] sole centres, ``pelvis`` [N, 3], ``cop`` [N, 2], ``support`` [N] of
    ``"left"``/``"right"``/``"double"``, ``phases`` [N, 2], ``forward``/``in_place`` [N] the ramp factors.
    """

    t: np.ndarray
    left: np.ndarray
    right: np.ndarray
    pelvis: np.ndarray
    cop: np.ndarray
    support: np.ndarray
    phases: np.ndarray
    forward: np.ndarray
    in_place: np.ndarray


def world_targets(roll: dict, stand_s: float = 1.0) -> WorldTargets:
    """World feet, pelvis and CoP of a :func:`rollout_from_standing` result, with ``stand_s`` [s] of standing
    before and after (module docstring, step 2)."""
    dt = float(roll["t"][1] - roll["t"][0])
    n0 = int(round(stand_s / dt))
    pad = lambda a: np.concatenate([np.repeat(a[:1], n0, axis=0), a, np.repeat(a[-1:], n0, axis=0)])
    rel = {"left": pad(roll["left"]), "right": pad(roll["right"])}
    cop_rel = pad(roll["cop"])
    phases, forward, stepping = pad(roll["phases"]), pad(roll["forward"]), pad(roll["stepping"])
    in_place = pad(roll["in_place"])
    stepping[:n0], stepping[-n0:] = False, False
    n = len(forward)
    phi_off = float(roll["foot_off_phase"])
    stance = np.column_stack([(phases[:, i] % TWO_PI) < phi_off for i in range(2)])   # by phase
    on = stance | ~stepping[:, None]                                                  # on the floor
    sides = list(SIDES)

    # the pelvis follows the feet in the stance part of their phase (also while both stand: the DMP's virtual
    # swing foot moves in the pelvis frame); across a double support by phase, from the trailing foot (lifts at
    # its end) to the leading one (landed at its start)
    weight = stance.astype(float)
    both_ph = stance[:, 0] & stance[:, 1]
    for a, b in run_list(both_ph, inclusive=True):
        lifts = [i for i in range(2) if b + 1 < n and not stance[b + 1, i]]
        landed = [i for i in range(2) if a > 0 and not stance[a - 1, i]]
        lead = landed[0] if landed else (1 - lifts[0] if lifts else 0)
        if lifts:
            u = _quintic((np.arange(a, b + 1) - a) / (b + 1 - a))
        else:                                  # the last one: keep the weights it started with
            u = np.full(b + 1 - a, 0.0 if landed else 0.5)
        weight[a:b + 1, lead], weight[a:b + 1, 1 - lead] = u, 1.0 - u
    both = on[:, 0] & on[:, 1]

    # pass 1: anchors and pelvis, the swing feet raw (pelvis + foot in pelvis)
    pelvis = np.empty((n, 3))
    raw = np.empty((n, 2, 3))
    feet = np.empty((n, 2, 3))
    anchor: list = [None, None]
    for k in range(n):
        r = [rel[s][k] for s in sides]
        w = weight[k]
        est = np.zeros(3)
        tot = 0.0
        for i in range(2):
            if on[k, i] and anchor[i] is not None and w[i] > 0:
                est += w[i] * (anchor[i] - r[i])
                tot += w[i]
        if tot == 0.0:                       # first sample: the pelvis above the origin
            est = np.array([0.0, 0.0, -0.5 * (r[0][2] + r[1][2])])
            tot = 1.0
        pelvis[k] = est / tot
        for i in range(2):
            raw[k, i] = pelvis[k] + r[i]
            if on[k, i]:
                if anchor[i] is None or (k > 0 and not on[k - 1, i]):
                    anchor[i] = np.array([raw[k, i, 0], raw[k, i, 1], 0.0])
                feet[k, i] = anchor[i]
    # pass 2: swing feet leave and reach the floor at rest (fades of the lift-off mismatch and touch-down height)
    for i in range(2):
        for a, b in run_list(~on[:, i], inclusive=True):
            k0, k1 = a - 1, b + 1                  # last sample on the floor, first one back on it
            u = _quintic((np.arange(a, b + 1) - k0) / (k1 - k0))[:, None]
            off_lift = raw[k0, i] - feet[k0, i]
            off_land = np.array([0.0, 0.0, raw[k1, i, 2]])
            feet[a:b + 1, i] = raw[a:b + 1, i] - (1.0 - u) * off_lift - u * off_land
            # at small amplitudes the pelvis' bobbing can exceed the lift: a smooth floor keeps the sole above
            # z = -SOFT_FLOOR_M / 2 without a velocity kink (z = 0 stays 0; z ≫ SOFT_FLOOR_M shifts by half of it)
            z = feet[a:b + 1, i, 2]
            feet[a:b + 1, i, 2] = 0.5 * (z + np.sqrt(z * z + SOFT_FLOOR_M ** 2)) - 0.5 * SOFT_FLOOR_M
    cop = pelvis[:, :2] + cop_rel[:, :2]
    support = np.where(both, "double", np.where(on[:, 0], "left", "right"))
    t = dt * np.arange(n)
    return WorldTargets(t=t, left=feet[:, 0].copy(), right=feet[:, 1].copy(), pelvis=pelvis, cop=cop,
                        support=support, phases=phases, forward=forward, in_place=in_place)


# ----------------------------------------------------------------------------------------------- 3-5. robot
@dataclass
class Walk:
    """A generated walk: joint trajectory and everything it was made from.

    ``t`` [N] s, ``q`` [N, nq] Pinocchio configurations, ``targets`` the IK targets (world feet, the filtered CoG,
    support), ``world`` the :class:`WorldTargets`, ``cog_lipm`` [N, 2] the LIPM CoG of the reference CoP,
    ``zmp`` [N, 2] the multibody ZMP of ``q``, ``zmp_err_rms_m`` the RMS of ``zmp − cop`` before the filter and
    after each pass, ``ik`` the last :class:`IKResult`, ``task`` the walking task parameters, ``strides``.
    """

    t: np.ndarray
    q: np.ndarray
    targets: IKTargets
    world: WorldTargets
    cog_lipm: np.ndarray
    zmp: np.ndarray
    zmp_err_rms_m: list
    ik: IKResult
    task: dict
    strides: int
    notes: list = field(default_factory=list)

    @property
    def cop(self) -> np.ndarray:
        return self.world.cop

    @property
    def support(self) -> np.ndarray:
        return self.world.support

    def summary(self) -> dict:
        """Scalars for a report: duration, distance, speed, strides, foot landings, the dynamics-filter history."""
        d = float(np.linalg.norm(self.q[-1, :2] - self.q[0, :2]))
        T = float(self.t[-1] - self.t[0])
        return {"duration_s": T, "distance_m": d, "mean_speed_mps": d / T if T > 0 else 0.0,
                "strides": int(self.strides), "steps": count_landings(self.support), "frames": int(len(self.t)),
                "zmp_err_rms_m": [float(x) for x in self.zmp_err_rms_m], "task": dict(self.task),
                "ik": self.ik.summary()}


def count_landings(support) -> int:
    """Foot landings in a support sequence (``"left"``/``"right"``/``"double"``): single → double transitions."""
    s = np.asarray(support).astype(str)
    return int(np.sum((s[1:] == "double") & (s[:-1] != "double")))


def _rms(e) -> float:
    e = np.asarray(e, float)
    ok = np.all(np.isfinite(e), axis=1)
    return float(np.sqrt(np.mean(np.sum(e[ok] ** 2, axis=1)))) if ok.any() else float("nan")


def generate_walk(robot: Robot, gait: GaitDMP, *, strides: int = 10, dt: float = 0.01, task: dict | None = None,
                  schedule: list | None = None, ramp_cycles: float = 1.0, lateral_sway: float = 1.0,
                  stand_s: float = 1.0, filter_passes: int = 3, substeps: int = 10,
                  velocity_limits: str = "slow") -> Walk:
    """Joint trajectory of ``strides`` strides of the gait DMP (modulated by ``task`` / ``schedule``) on ``robot``,
    from standing to standing (module docstring). ``dt`` [s] is the output (and IK) step.

    ``velocity_limits``: where a joint would exceed its URDF velocity limit, ``"slow"`` lowers the cadence by the
    excess and regenerates (noted in :attr:`Walk.notes`), ``"fail"`` raises ``ValueError`` (the range sweep:
    the commanded cadence must be the walked one).

    Raises :class:`pipeline.transfer.ik.IKError` (unreachable targets) or ``ValueError`` (e.g. a CoG height the
    LIPM cannot hold) for gaits the robot cannot do.
    """
    if velocity_limits not in ("slow", "fail"):
        raise ValueError(f"velocity_limits must be 'slow' or 'fail', got {velocity_limits!r}")
    notes: list[str] = []
    task = dict(task or {})
    q0 = robot.q_nominal
    # the CoG rides the pelvis: its height is the pelvis height plus the nominal posture's CoM-pelvis offset
    offset = float(robot.com(q0)[2] - robot.frame_placement(q0, robot.root_frame_id).translation[2])
    for attempt in range(2):
        roll = rollout_from_standing(gait, strides=strides, dt=dt, substeps=substeps, ramp_cycles=ramp_cycles,
                                     task=task, schedule=schedule, lateral_sway=lateral_sway)
        w = world_targets(roll, stand_s=stand_s)
        cog_z = w.pelvis[:, 2] + offset
        cog = cog_from_cop(w.t, w.cop, cog_z)
        zero = np.zeros(len(w.t))

        def targets(cog_xy):
            return IKTargets(t=w.t, left_foot=w.left, right_foot=w.right, left_yaw=zero, right_yaw=zero,
                             cog_xy=cog_xy, cog_z=cog_z, support=w.support)

        res = solve_ik(robot, targets(cog.pos), time_scaling=False)
        if res.velocity_ratio > 1.0 and velocity_limits == "fail":
            raise DataError(None, f"{res.limiting_joint} would exceed its velocity limit ({res.velocity_ratio:.2f} ×)")
        if res.velocity_ratio <= 1.0 or attempt == 1 or schedule:
            break
        # a joint would exceed its velocity limit: walk slower (cadence / ratio) rather than stretch the IK's
        # clock, so that the LIPM CoG stays consistent with the timing (thesis ch. 4.4.2 scales time uniformly)
        cad = float(task.get("cadence") or gait.nominal["cadence"])
        task["cadence"] = cad / (res.velocity_ratio * 1.02)
        notes.append(f"{res.limiting_joint} would exceed its velocity limit ({res.velocity_ratio:.2f} ×) at "
                     f"{cad:.1f} steps/min: cadence lowered to {task['cadence']:.1f} steps/min")
    cog_xy = cog.pos.copy()
    tg = targets(cog_xy)
    mb = multibody_zmp(robot.model, res.q, dt)
    hist = [_rms(mb["zmp"] - w.cop)]
    for p in range(filter_passes):
        err = mb["zmp"] - w.cop
        err[~np.isfinite(err)] = 0.0
        cog_xy = cog_xy + cog_from_cop(w.t, -err, cog_z).pos
        tg = targets(cog_xy)
        res = solve_ik(robot, tg, time_scaling=False)
        mb = multibody_zmp(robot.model, res.q, dt)
        hist.append(_rms(mb["zmp"] - w.cop))
        log.debug("dynamics filter pass %d: multibody ZMP − CoP RMS %.2f mm", p + 1, 1e3 * hist[-1])
    return Walk(t=res.t, q=res.q, targets=tg, world=w, cog_lipm=cog.pos, zmp=mb["zmp"], zmp_err_rms_m=hist,
                ik=res, task={**gait.nominal, **roll["task"]}, strides=int(strides), notes=notes + list(res.notes))
