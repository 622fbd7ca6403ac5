"""The dynamic check itself: :func:`run_check` replays ``q(t)`` open loop on the robot in the world of
:mod:`.world` and measures the run (the model and every returned key: :mod:`pipeline.validate.pybullet_check`).

The steps, one function each: the trajectory at the check's joints (:func:`_trajectory`), the servos and the feet's
friction (:func:`_servos`), settling in the first pose (:func:`_settle`), the simulation with the fall rule of
:mod:`pipeline.validate.fall` (:func:`_simulate`), and the measurements of the record (:func:`_measure`).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from pipeline.filters import lowpass_runs
from pipeline.runs import run_list
from pipeline.validate.pybullet_check.balance import Balance, BalanceState
from pipeline.validate.fall import REPLAY_AFTER_FALL_S, fall_reason, trunk_tilt_deg
from pipeline.validate.pybullet_check.urdf import SIDES, _sole_local
from pipeline.validate.pybullet_check.world import SimWorld, _se3, patch_radius, sim_world

AFTER_FALL_S = REPLAY_AFTER_FALL_S   # how long the simulation goes on after a fall (pipeline.validate.fall)
COP_LOWPASS_HZ = 10.0       # zero-lag low-pass applied to measured and reference CoP for cop_rms_filtered_m


def _rms(x) -> float | None:
    x = np.asarray(x, dtype=float)
    return float(np.sqrt(np.mean(x ** 2))) if x.size else None


def _windowed_cop(mom, fz, w: int, fz_min: float) -> np.ndarray:
    """CoP [N, 2] of the contact impulses over a centred window of ``w`` steps (NaN where the mean normal force is
    below ``fz_min``). PyBullet's rigid contacts shift the load between a sole's corners (and between the feet
    in double support) from one step to the next, so the instantaneous CoP jumps across the foot while the
    robot is steady; the impulse-weighted mean over a few milliseconds is the physical CoP."""
    k = np.ones(w) / w
    m = np.column_stack([np.convolve(mom[:, i], k, mode="same") for i in range(2)])
    f = np.convolve(fz, k, mode="same")
    out = np.full_like(m, np.nan)
    ok = f > fz_min
    out[ok] = m[ok] / f[ok, None]
    return out


def _series(ts, every, root, rpy, cop, fz, sole, root_plan, cop_ref, weight, support=None, q=None) -> dict:
    """Time series of the run, one sample every ``every`` steps (for plots, renders and ``dynamics.npz``)."""
    k = np.arange(0, len(ts), max(int(every), 1))
    out = {"t": ts[k], "root": root[k], "root_rpy_deg": np.degrees(rpy[k]), "cop": cop[k], "fz_n": fz[k],
           "fz_bw": fz[k] / weight, "sole": sole[k], "root_plan": root_plan[k]}
    if q is not None:
        out["q"] = q[k]
    if cop_ref is not None:
        out["cop_ref"] = cop_ref[k]
    if support is not None:
        out["support"] = support[k]
    return out


@dataclass
class _Trajectory:
    """The planned trajectory at the check's joints: ``t`` [N] (``t_rel`` from 0, ``T`` its length [s]), ``q``
    [N, nq]; the one-DoF ``joints`` with their positions ``Qj`` and velocities ``Vj`` [N, n]; the planned
    ``support`` [N] and CoP ``cop_ref`` [N, 2] (or None)."""

    t: np.ndarray
    q: np.ndarray
    t_rel: np.ndarray
    T: float
    joints: list
    Qj: np.ndarray
    Vj: np.ndarray
    support: np.ndarray | None
    cop_ref: np.ndarray | None


def _trajectory(robot, t, q, support, cop_ref) -> _Trajectory:
    """Check the arrays' shapes and take the trajectory at every one-DoF joint of the model."""
    t = np.asarray(t, dtype=float)
    q = np.asarray(q, dtype=float)
    if t.ndim != 1 or q.ndim != 2 or q.shape != (t.size, robot.model.nq) or t.size < 2:
        raise ValueError(f"run_check: t must be [N] and q [N, {robot.model.nq}], got {t.shape} and {q.shape}")
    model = robot.model
    t_rel = t - t[0]
    joints = [model.names[j] for j in range(2, model.njoints) if model.joints[j].nq == 1]
    qidx = np.array([model.joints[model.getJointId(n)].idx_q for n in joints])
    Qj = q[:, qidx]
    Vj = np.gradient(Qj, t_rel, axis=0)
    sup = None if support is None else np.asarray(support).astype(str)
    if sup is not None and sup.shape != t.shape:
        raise ValueError(f"run_check: support must be [N] = {t.shape}, got {sup.shape}")
    cref = None if cop_ref is None else np.asarray(cop_ref, dtype=float)[:, :2]
    return _Trajectory(t, q, t_rel, float(t_rel[-1]), joints, Qj, Vj, sup, cref)


@dataclass
class _Servos:
    """The world's side of the check: the PyBullet indices of the servoed joints (``pb_idx``) and their force
    limits [N·m or N], each foot's link, and the robot's weight [N]; :meth:`command` sets every servo."""

    world: SimWorld
    pb_idx: list
    forces: np.ndarray
    foot_idx: dict
    weight: float
    kp: float
    kd: float
    spinning_friction: float

    def __post_init__(self):
        # the arguments of every command that do not change (lists, as PyBullet takes them)
        n = len(self.pb_idx)
        self._fixed = dict(forces=self.forces.tolist(), positionGains=[self.kp] * n, velocityGains=[self.kd] * n,
                           physicsClientId=self.world.cid)

    def command(self, qt, vt) -> None:
        p, w = self.world.p, self.world
        p.setJointMotorControlArray(w.body, self.pb_idx, p.POSITION_CONTROL, targetPositions=qt.tolist(),
                                    targetVelocities=vt.tolist(), **self._fixed)

    def sole_pose(self, side, sole_local) -> pin.SE3:
        p, w = self.world.p, self.world
        st = p.getLinkState(w.body, self.foot_idx[side], computeForwardKinematics=True, physicsClientId=w.cid)
        return _se3(st[4], st[5]) * sole_local[side]

    def sole_poses(self, sole_local) -> list:
        """Both soles' world poses (left, right), as :meth:`sole_pose` gives them, from one PyBullet query."""
        p, w = self.world.p, self.world
        sts = p.getLinkStates(w.body, [self.foot_idx[s] for s in SIDES], computeForwardKinematics=True,
                              physicsClientId=w.cid)
        return [_se3(st[4], st[5]) * sole_local[s] for st, s in zip(sts, SIDES)]


def _servos(world: SimWorld, robot, joints, *, friction, spinning_friction, sole_size, kp, kd) -> _Servos:
    """Map the joints to the world's, set the friction of the plane and the robot (the feet's torsional friction:
    ``spinning_friction``, default ``friction`` × :func:`patch_radius` of the sole)."""
    p, cid, plane, body = world.p, world.cid, world.plane, world.body
    missing = [n for n in joints if n not in world.joints]
    if missing:
        raise ValueError(f"run_check: joints {missing} of the model are not movable joints of the URDF")
    pb_idx = [world.joints[n] for n in joints]
    forces = np.array([world.effort[n] if world.effort[n] > 0 else 1e3 for n in joints])
    foot_idx = {s: world.links[robot.config["feet"][s]["frame"]] for s in SIDES}
    for j in range(-1, p.getNumJoints(body, physicsClientId=cid)):
        p.changeDynamics(body, j, lateralFriction=friction, rollingFriction=0.0, spinningFriction=0.0,
                         physicsClientId=cid)
    p.changeDynamics(plane, -1, lateralFriction=friction, physicsClientId=cid)
    if spinning_friction is None:
        spinning_friction = friction * patch_radius(*(sole_size if sole_size is not None else
                                                     robot.contact_size_m))
    for s_ in SIDES:
        p.changeDynamics(body, foot_idx[s_], spinningFriction=spinning_friction, physicsClientId=cid)
    return _Servos(world, pb_idx, forces, foot_idx, world.mass_kg * 9.81, kp, kd, spinning_friction)


def _settle(servos: _Servos, traj: _Trajectory, settle_s: float, dt: float) -> float:
    """Hold the first pose for ``settle_s`` [s]; the pelvis (root) height after it [m]."""
    p, cid = servos.world.p, servos.world.cid
    servos.command(traj.Qj[0], np.zeros(len(traj.joints)))   # the servos keep their targets from step to step
    for _ in range(int(round(settle_s / dt))):
        p.stepSimulation(physicsClientId=cid)
    return float(servos.world.root_pose().translation[2])


@dataclass
class _Record:
    """What the simulation recorded per step ``k`` of ``ts`` (trajectory time [s]) up to ``last``: root position
    and rpy, trunk tilt [deg], joint error and torque, the foot contacts' Σ f_n·(x, y) and Σ f_n, each foot's
    normal force and sole (x, y, yaw); the plan interpolated at the steps (``root_plan``, ``sup_k``); the fall
    (step and reason)."""

    ts: np.ndarray
    root_plan: np.ndarray
    sup_k: np.ndarray | None
    root: np.ndarray
    tilt: np.ndarray
    qerr: np.ndarray
    tau: np.ndarray
    mom: np.ndarray
    fzt: np.ndarray
    fz: np.ndarray
    sole: np.ndarray
    rpy: np.ndarray
    qsim: np.ndarray                  # [N, nq] the simulated robot as a Pinocchio configuration (base link, joints)
    cop: np.ndarray | None = None     # [N, 2] the windowed CoP (:func:`_windowed_cop`), set by :func:`_measure`
    fell: bool = False
    fall_k: int | None = None
    reason: str | None = None
    last: int = 0


def _simulate(servos: _Servos, traj: _Trajectory, robot, h0: float, dt: float, stop_on_fall: bool,
              progress=None, balance: Balance | None = None) -> _Record:
    """Servo the joints along the plan, one ``dt`` step at a time, recording every step; stop
    :data:`AFTER_FALL_S` after a fall (:func:`pipeline.validate.fall.fall_reason`) when ``stop_on_fall``.
    ``progress`` (:class:`pipeline.progress.Progress`) counts the simulated seconds."""
    world = servos.world
    p, cid, plane, body = world.p, world.cid, world.plane, world.body
    foot_side = world.foot_side
    foot_set = set(foot_side)
    sole_local = {s: _sole_local(robot, s) for s in SIDES}
    t_rel, q, n_j = traj.t_rel, traj.q, len(traj.joints)
    n_steps = int(math.floor(traj.T / dt + 1e-9)) + 1
    ts = np.arange(n_steps) * dt
    Qc = np.column_stack([np.interp(ts, t_rel, traj.Qj[:, i]) for i in range(n_j)])
    Vc = np.column_stack([np.interp(ts, t_rel, traj.Vj[:, i]) for i in range(n_j)])
    root_plan = np.column_stack([np.interp(ts, t_rel, q[:, i]) for i in range(3)])
    sup_k = None
    if traj.support is not None:
        sup_k = traj.support[np.clip(np.searchsorted(t_rel, ts + 1e-12, side="right") - 1, 0, traj.t.size - 1)]
    rec = _Record(ts, root_plan, sup_k,
                  root=np.full((n_steps, 3), np.nan), tilt=np.full(n_steps, np.nan),
                  qerr=np.full((n_steps, n_j), np.nan), tau=np.full((n_steps, n_j), np.nan),
                  mom=np.zeros((n_steps, 2)), fzt=np.zeros(n_steps), fz=np.zeros((n_steps, 2)),
                  sole=np.full((n_steps, 2, 3), np.nan), rpy=np.full((n_steps, 3), np.nan),
                  qsim=np.tile(q[0], (n_steps, 1)), last=n_steps - 1)
    qidx = np.array([robot.model.joints[robot.model.getJointId(n)].idx_q for n in traj.joints], dtype=int)
    base_from_root = world.root_local.inverse()
    per_s = max(int(round(1.0 / dt)), 1)
    pb_idx, matrixToRpy, toXYZQUAT = servos.pb_idx, pin.rpy.matrixToRpy, pin.SE3ToXYZQUAT
    layer = None
    if balance is not None:
        layer = BalanceState(balance, robot, t_rel, q, traj.joints, SIDES, dt)
        cop_k = np.column_stack([np.interp(ts, t_rel, traj.cop_ref[:, i]) for i in range(2)])
    for k in range(n_steps):
        if layer is None:
            servos.command(Qc[k], Vc[k])
        else:
            on = {s: sup_k is None or sup_k[k] != ("right" if s == "left" else "left") for s in SIDES}
            servos.command(Qc[k] + layer.offsets(ts[k], cop_k[k], on, servos.weight), Vc[k])
        p.stepSimulation(physicsClientId=cid)
        if progress is not None and k % per_s == per_s - 1:
            progress.update()

        Mr = world.root_pose()
        R = Mr.rotation
        rec.root[k] = Mr.translation
        # the trunk's roll, pitch and yaw in its heading frame (x forward, y left whatever the root's axes)
        rec.rpy[k] = matrixToRpy(robot.heading_placement(Mr).rotation)
        rec.tilt[k] = tilt = trunk_tilt_deg(R)
        js = tuple(zip(*p.getJointStates(body, pb_idx, physicsClientId=cid)))   # positions, ..., torques
        qj = np.array(js[0])
        rec.qerr[k] = Qc[k] - qj
        rec.tau[k] = js[3]
        qsim_k = rec.qsim[k]
        qsim_k[:7] = toXYZQUAT(Mr * base_from_root)   # the free flyer is the base link's frame
        qsim_k[qidx] = qj
        # the foot contacts' Σ f_n·(x, y) (added per contact as a pair, in the same order), Σ f_n, per foot f_n
        mx = my = fz_tot = 0.0
        non_foot = False
        fz_k = rec.fz[k]
        for c in p.getContactPoints(bodyA=body, bodyB=plane, physicsClientId=cid):
            link, fn, pos = c[3], c[9], c[6]
            if link in foot_set:
                mx += fn * pos[0]
                my += fn * pos[1]
                fz_tot += fn
                fz_k[foot_side[link]] += fn
            elif fn > 0.0 or c[8] < 0.0:
                non_foot = True
        num = np.array((mx, my))
        rec.mom[k], rec.fzt[k] = num, fz_tot
        for i, Ms in enumerate(servos.sole_poses(sole_local)):
            pt, Rs = Ms.translation, Ms.rotation
            rec.sole[k, i] = (pt[0], pt[1], math.atan2(Rs[1, 0], Rs[0, 0]))   # x, y, yaw (_yaw)
        if layer is not None:
            layer.measure(num, fz_tot, rec.qsim[k], rec.sole[k, :, :2], fz_k)
        if not rec.fell:
            why = fall_reason(Mr.translation[2], h0, tilt, non_foot)
            if why:
                rec.fell, rec.fall_k, rec.reason = True, k, why
                if stop_on_fall:
                    rec.last = min(n_steps - 1, k + int(round(AFTER_FALL_S / dt)))
        if k >= rec.last:
            break
    return rec


def _cop_errors(rec: _Record, traj: _Trajectory, end_k: int, dt: float) -> tuple:
    """CoP against the reference over the steps to ``end_k``: (RMS, max, RMS after the low-pass) [m], None
    without a reference."""
    if traj.cop_ref is None:
        return None, None, None
    cop = rec.cop[:end_k + 1]
    ref = np.column_stack([np.interp(rec.ts[:end_k + 1], traj.t_rel, traj.cop_ref[:, i]) for i in range(2)])
    ok = ~np.isnan(cop[:, 0])
    e = np.linalg.norm(cop[ok] - ref[ok], axis=1)
    ef = np.linalg.norm(lowpass_runs(cop, 1.0 / dt, COP_LOWPASS_HZ, what="CoP")
                        - lowpass_runs(ref, 1.0 / dt, COP_LOWPASS_HZ, what="CoP"), axis=1)
    return _rms(e), (float(e.max()) if e.size else None), _rms(ef[np.isfinite(ef)])


def _slips(rec: _Record, end_k: int, weight: float) -> list[dict]:
    """One entry per stance of each foot up to ``end_k``: its sole's largest displacement [m] and yaw [deg]."""
    slips = []
    for i, s in enumerate(SIDES):
        if rec.sup_k is not None:
            on = rec.sup_k[:end_k + 1] != ("right" if s == "left" else "left")
        else:
            on = rec.fz[:end_k + 1, i] > 0.05 * weight
        for a, b in run_list(on, inclusive=True):
            xy = rec.sole[a:b + 1, i, :2] - rec.sole[a, i, :2]
            dyaw = np.angle(np.exp(1j * (rec.sole[a:b + 1, i, 2] - rec.sole[a, i, 2])))
            slips.append({"side": s, "start_s": float(rec.ts[a]), "end_s": float(rec.ts[b]),
                          "slip_m": float(np.linalg.norm(xy, axis=1).max()),
                          "yaw_deg": float(np.degrees(np.abs(dyaw).max()))})
    return slips


def run_check(robot, t, q, *, support=None, cop_ref=None, dt: float = 1e-3, substeps: int = 1,
              box_soles: bool = True, sole_size: tuple[float, float] | None = None,
              kp: float = 0.1, kd: float = 1.0, friction: float = 1.0, solver_iterations: int = 100,
              settle_s: float = 0.5, stop_on_fall: bool = True, record_every: int = 10,
              spinning_friction: float | None = None, cop_window_s: float = 0.01, progress=None,
              balance: Balance | None = None) -> dict:
    """Replay ``q(t)`` in PyBullet and measure it (:mod:`pipeline.validate.pybullet_check` for the model and every
    returned key).

    Parameters
    ----------
    robot
        From :func:`pipeline.transfer.robot.load_robot`.
    t, q
        ``[N]`` times [s] (increasing) and ``[N, nq]`` Pinocchio configurations (free flyer first, x y z qx qy qz
        qw); the root pose of ``q[0]`` places the robot, the root of later frames is only the plan compared to.
    support
        Optional ``[N]`` ``"left"``/``"right"``/``"double"``: which foot the plan has on the floor (for slip).
    cop_ref
        Optional ``[N, 2]`` (or ``[N, 3]``) planned CoP [m], world frame.
    dt, substeps, solver_iterations
        Physics/control step [s], PyBullet sub-steps per step, constraint-solver iterations.
    box_soles, sole_size
        Replace the foot collision by a box (default size: the robot file's support rectangle).
    kp, kd
        PyBullet ``positionGain``/``velocityGain`` of every joint servo; forces are the URDF effort limits.
    friction
        Lateral friction coefficient of the plane and the robot's links.
    spinning_friction
        Torsional friction of the feet (default ``friction`` × :func:`patch_radius` of the sole rectangle).
    cop_window_s, record_every
        Averaging window [s] of the measured CoP; the time series keeps one step in ``record_every``.
    progress
        A :class:`pipeline.progress.Progress` that counts the simulated seconds (None: no progress shown).
    settle_s
        How long the first pose is held before the trajectory starts.
    stop_on_fall
        Stop :data:`AFTER_FALL_S` after a fall (otherwise simulate the whole trajectory).
    balance
        A :class:`~pipeline.validate.pybullet_check.balance.Balance` layer on the servos' targets (DCM feedback
        and ankle admittance; needs ``cop_ref``); None (default): open loop, the thesis' method.
    """
    if balance is not None and cop_ref is None:
        raise ValueError("run_check: the balance layer needs the planned CoP (cop_ref)")
    traj = _trajectory(robot, t, q, support, cop_ref)
    wall0 = time.perf_counter()
    with sim_world(robot, traj.q[0], dt=dt, substeps=substeps, solver_iterations=solver_iterations,
                   box_soles=box_soles, sole_size=sole_size) as world:
        servos = _servos(world, robot, traj.joints, friction=friction, spinning_friction=spinning_friction,
                         sole_size=sole_size, kp=kp, kd=kd)
        h0 = _settle(servos, traj, settle_s, dt)
        rec = _simulate(servos, traj, robot, h0, dt, stop_on_fall, progress, balance)
        wall = time.perf_counter() - wall0
    settings = {"dt": dt, "substeps": int(substeps), "solver_iterations": int(solver_iterations),
                "kp": kp, "kd": kd, "friction": friction, "spinning_friction": float(servos.spinning_friction),
                "cop_window_s": cop_window_s, "cop_lowpass_hz": COP_LOWPASS_HZ, "box_soles": bool(box_soles),
                "sole_size_m": list(sole_size) if sole_size is not None else list(robot.contact_size_m),
                "settle_s": settle_s, "tiny_mass_links": world.tiny_links, "sphere_inertia_links": world.sphere_links,
                "mass_kg": float(world.mass_kg)}
    if balance is not None:
        settings["balance"] = balance.as_dict()
    return _measure(robot, traj, rec, servos, h0, dt=dt, settle_s=settle_s, wall=wall, cop_window_s=cop_window_s,
                    record_every=record_every, settings=settings)


def _measure(robot, traj: _Trajectory, rec: _Record, servos: _Servos, h0: float, *, dt, settle_s, wall,
             cop_window_s, record_every, settings) -> dict:
    """The returned dict of :func:`run_check` from the record (every key: :mod:`pipeline.validate.pybullet_check`)."""
    q, T, ts, weight = traj.q, traj.T, rec.ts, servos.weight
    n_sim = rec.last + 1
    rec.cop = _windowed_cop(rec.mom, rec.fzt, max(int(round(cop_window_s / dt)), 1), 0.2 * weight)
    sl = slice(0, n_sim)
    end_k = rec.fall_k if rec.fell else n_sim - 1   # travel measured to the fall (or the end)
    disp = rec.root[end_k, :2] - rec.root[0, :2]
    plan_disp = q[-1, :2] - q[0, :2]
    t_end = max(ts[end_k], 1e-9)
    dist, plan_dist = float(np.linalg.norm(disp)), float(np.linalg.norm(plan_disp))
    root_err = np.linalg.norm(rec.root[:end_k + 1, :2] - rec.root_plan[:end_k + 1, :2], axis=1)
    cop_n = int(np.sum(~np.isnan(rec.cop[:end_k + 1, 0])))
    cop_rms, cop_max, cop_rms_f = _cop_errors(rec, traj, end_k, dt)
    slips = _slips(rec, end_k, weight)
    leg_set = set(robot.leg_joints["left"]) | set(robot.leg_joints["right"])
    qerr = rec.qerr[:end_k + 1]
    leg_cols = [i for i, n in enumerate(traj.joints) if n in leg_set]
    sat = np.abs(rec.tau[sl]) >= 0.99 * servos.forces[None, :]
    sat_share = sat.mean(axis=0)
    cref = traj.cop_ref
    return {
        "fell": bool(rec.fell),
        "fall_time_s": None if not rec.fell else float(ts[rec.fall_k]),
        "fall_reason": rec.reason,
        "duration_s": T,
        "simulated_s": float(ts[n_sim - 1]),
        "distance_m": dist,
        "plan_distance_m": plan_dist,
        "distance_ratio": dist / plan_dist if plan_dist > 1e-9 else None,
        "mean_speed_mps": float(dist / t_end),
        "plan_speed_mps": plan_dist / T if T > 0 else 0.0,
        "root_err_rms_m": _rms(root_err),
        "root_err_final_m": float(root_err[-1]),
        "pelvis_height_m": h0,
        "pelvis_height_min_m": float(np.nanmin(rec.root[sl, 2])),
        "pelvis_height_final_m": float(rec.root[n_sim - 1, 2]),
        "tilt_max_deg": float(np.nanmax(rec.tilt[sl])),
        "cop_rms_m": cop_rms,
        "cop_max_m": cop_max,
        "cop_rms_filtered_m": cop_rms_f,
        "cop_samples": cop_n,
        "slip": slips,
        "slip_max_m": max((s_["slip_m"] for s_ in slips), default=0.0),
        "slip_yaw_max_deg": max((s_["yaw_deg"] for s_ in slips), default=0.0),
        "tracking_rms_rad": _rms(qerr),
        "tracking_max_rad": float(np.abs(qerr).max()),
        "tracking_leg_rms_rad": _rms(qerr[:, leg_cols]),
        "saturation_fraction": float(sat.mean()),
        "saturated_joints": {n: float(v) for n, v in zip(traj.joints, sat_share) if v > 0},
        "realtime_factor": float((n_sim * dt + settle_s) / wall) if wall > 0 else None,
        "wall_s": float(wall),
        "series": _series(ts[:n_sim], record_every, rec.root[sl], rec.rpy[sl], rec.cop[sl], rec.fz[sl],
                          rec.sole[sl], rec.root_plan[sl], None if cref is None else np.column_stack(
                              [np.interp(ts[:n_sim], traj.t_rel, cref[:, i]) for i in range(2)]), weight,
                          None if rec.sup_k is None else rec.sup_k[sl], rec.qsim[sl]),
        "settings": settings,
    }
