"""PyBullet world for the online controller (thesis ch. 7): the robot, boxes (terrain it may stand on,
obstacles it must not touch), pushes, and the control loop.

:func:`simulate` runs a :class:`~pipeline.control.controller.GaitController` closed on the feet's contact forces
only (the force sensors of ch. 7.1.1): every control step it passes the two feet's normal forces to the
controller, lets an experiment's *planner* (``planner(obs, controller)``) issue directives, steps the
controller and tracks its joint targets with PyBullet's position servos for ``dt / 1 ms`` physics steps (the
targets interpolated linearly across them; the velocity targets too, between the velocities of consecutive
steps, so that they are continuous, as in the replay check). The world is the one of the
kinematic-replay check (:func:`pipeline.validate.pybullet_check.sim_world`: box soles, 1 ms step, 100 solver
iterations, spinning friction of the loaded sole patch, servos ``kp`` 0.1 / ``kd`` 1.0 at the URDF effort).

A fall (:mod:`pipeline.validate.fall`: pelvis below half its standing height, trunk tilt over 45°, a link other
than a foot on the floor or on a terrain box) ends the run :data:`AFTER_FALL_S` (0.3 s) later; touching an
obstacle box is recorded, not a fall. Frames: world (x forward, y left, z up, floor z = 0); SI units; the time is
the controller's (settling excluded).

Every run starts the same way: the robot settles standing, then the validated walk's start (the lead-in) is
played before the controller takes over. That part, half of a 6 s run's physics steps, is simulated once and kept
(:class:`Prelude`, PyBullet's in-memory ``saveState``/``restoreState``); each run restores it and adds its boxes.
Restoring is exact: the runs give the same bytes as worlds built afresh with the boxes in them from the start
(measured on a block walk, a block the robot fails on and a push).
"""
from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from pipeline.control.controller import GaitController
from pipeline.validate.fall import CONTROLLER_AFTER_FALL_S, fall_reason, trunk_tilt_deg
from pipeline.validate.pybullet_check.balance import Balance, OnlineBalanceState
from pipeline.validate.pybullet_check.urdf import _sole_local
from pipeline.validate.pybullet_check.world import _se3, patch_radius, sim_world

log = logging.getLogger(__name__)
SIDES = ("left", "right")
AFTER_FALL_S = CONTROLLER_AFTER_FALL_S   # the fall rule: pipeline.validate.fall
SETTLE_S, KP, KD, FRICTION = 0.5, 0.1, 1.0, 1.0   # standing before the run [s]; servo gains; friction coefficient
PHYSICS = {"settle_s": SETTLE_S, "kp": KP, "kd": KD, "friction": FRICTION}   # simulate's defaults, as a Prelude's


@dataclass(frozen=True)
class Box:
    """A static box: ``centre`` and ``size`` (full extents) [m] in the world; ``terrain`` boxes may be stood
    on, the others are obstacles."""

    name: str
    centre: tuple
    size: tuple
    terrain: bool = True

    @property
    def top(self) -> float:
        return float(self.centre[2] + 0.5 * self.size[2])

    def x_range(self) -> tuple[float, float]:
        return float(self.centre[0] - 0.5 * self.size[0]), float(self.centre[0] + 0.5 * self.size[0])

    def y_range(self) -> tuple[float, float]:
        return float(self.centre[1] - 0.5 * self.size[1]), float(self.centre[1] + 0.5 * self.size[1])

    def as_dict(self) -> dict:
        return {"name": self.name, "centre_m": [float(v) for v in self.centre],
                "size_m": [float(v) for v in self.size], "terrain": bool(self.terrain)}


def block(name: str, x0: float, length: float, y: float, width: float, height: float, terrain: bool = True) -> Box:
    """A box on the floor from ``x0`` to ``x0 + length`` along x, centred on ``y``."""
    return Box(name, (x0 + 0.5 * length, y, 0.5 * height), (length, width, height), terrain)


@dataclass(frozen=True)
class Push:
    """A horizontal force ``force_n`` (x, y) [N] at the whole-body CoM from ``start_s`` for ``duration_s``."""

    start_s: float
    force_n: tuple
    duration_s: float = 0.1


@dataclass
class Observation:
    """What a planner sees each control step (world frame): time [s], root position, the yaw of the pelvis'
    heading frame (:mod:`pipeline.transfer.robot`; 0 facing world +x) [rad], sole centres (x, y, z) and yaws, foot
    normal forces [N], CoM [m]."""

    t: float
    root: np.ndarray
    yaw: float
    soles: dict
    sole_yaw: dict
    fz: np.ndarray
    com: np.ndarray


@dataclass
class SimResult:
    fell: bool
    fall_time_s: float | None
    fall_reason: str | None
    touched: list
    series: dict
    contacts: list
    wall_s: float
    notes: list = field(default_factory=list)
    checkpoints: dict = field(default_factory=dict, repr=False)   # time [s] → Checkpoint (simulate's)

    def summary(self) -> dict:
        s = self.series
        return {"fell": self.fell, "fall_time_s": self.fall_time_s, "fall_reason": self.fall_reason,
                "touched": self.touched[:20], "touches": len(self.touched),
                "final_root_m": [float(v) for v in s["root"][-1]],
                "duration_s": float(s["t"][-1])}   # wall_s stays out: artifacts hold no wall-clock figure


def _shared(robot, layer=None) -> dict:
    """A deepcopy memo that shares the robot and its model (a checkpoint copies the controller, not the model it
    reads: copying a Pinocchio model costs more than the walk it saves), and the balance layer's Pinocchio
    workspace (its ``data``: scratch, rewritten by every use)."""
    shared = (robot, robot.model, robot.data, *(() if layer is None else (layer.robot, layer.data)))
    return {id(x): x for x in shared}


@dataclass
class Checkpoint:
    """A run of :func:`simulate` paused at the start of control step ``k`` (controller time ``t`` [s]): the
    PyBullet state (``saveState`` in the prelude's world), a copy of the controller, and the loop's own state.
    :func:`simulate` with ``resume`` continues from it exactly as the run would have: the trials of one push
    instant share their unperturbed walk up to it (see ``checkpoints``)."""

    k: int
    t: float
    prelude: "Prelude"
    state: int
    controller: GaitController
    loop: dict

    def release(self) -> None:
        """Free the saved PyBullet state."""
        import pybullet as p

        p.removeState(self.state, physicsClientId=self.prelude.world.cid)


@dataclass
class LeadIn:
    """The start of a validated walk (``q`` [N, nq] every ``dt`` [s], world frame) played before the controller
    takes over at its last sample, a left strike of steady walking (:func:`lead_in`); ``past_strike_s`` [s]: how
    long after that strike the last sample is (the strike falls between samples)."""

    q: np.ndarray
    dt: float
    root_x_m: float
    past_strike_s: float = 0.0


def _ramp(q0, q1, v0, v1, n: int):
    """The ``n`` servo targets (position, velocity) of one sample interval, both linear from the interval's start
    (excluded) to its end (included)."""
    for i in range(1, n + 1):
        a = i / n
        yield q0 + a * (q1 - q0), v0 + a * (v1 - v0)


def lead_in(walk: dict, cycles: float = 2.0) -> LeadIn:
    """The part of a ``walk/1`` artifact's arrays (``t``, ``q``, ``phases``) up to the first left strike at
    or after ``cycles`` cycles of its left leg (its start ramps last two cycles)."""
    t, q, ph = (np.asarray(walk[k], float) for k in ("t", "q", "phases"))
    c = ph[:, 0] / (2 * math.pi)
    target = math.ceil(cycles - 1e-9)
    k = int(np.nonzero(c >= target - 1e-9)[0][0])
    rate = (c[k] - c[k - 1]) / (t[k] - t[k - 1])               # left cycles per second there
    return LeadIn(q=q[:k + 1].copy(), dt=float(t[1] - t[0]), root_x_m=float(q[k, 0]),
                  past_strike_s=float((c[k] - target) / rate))


class Prelude:
    """The world of :func:`simulate` up to the controller's hand-over, kept open for many runs: the robot loaded
    standing, settled for ``settle_s`` [s], then the lead-in walk ``start`` played (when given), its state saved in
    PyBullet's memory (``saveState``). Each run restores that state (``restoreState``, exact to the bit: measured,
    and the same bytes as a world built for the run), adds its boxes, runs, and removes them; so the settling and
    the lead-in, which no run's setting changes, are simulated once per process instead of once per run.

    ``dt`` [s] is the physics step (the controller's step over its substeps), ``kp``/``kd``/``friction`` the
    servos' gains and the friction, as :func:`simulate`'s. Close it (:meth:`close`) when done; a :class:`Lab`
    keeps one per process (forked workers inherit a copy, which they may restore on their own).
    """

    def __init__(self, robot, q0, start: LeadIn | None, *, dt: float, settle_s: float, kp: float, kd: float,
                 friction: float):
        import contextlib
        import pybullet as p

        self.key = (dt, settle_s, kp, kd, friction, id(start))
        self.robot, self.q0, self.start, self.dt = robot, q0, start, dt
        self.kp, self.kd, self.friction = kp, kd, friction
        model = robot.model
        self.joints = [model.names[j] for j in range(2, model.njoints) if model.joints[j].nq == 1]
        self.qidx = np.array([model.joints[model.getJointId(n)].idx_q for n in self.joints])
        self._stack = contextlib.ExitStack()
        self.world = world = self._stack.enter_context(sim_world(robot, q0, dt=dt))
        cid, body, plane = world.cid, world.body, world.plane
        self.pb_idx = [world.joints[n] for n in self.joints]
        self.forces = [world.effort[n] if world.effort[n] > 0 else 1e3 for n in self.joints]
        self.foot_idx = {s: world.links[robot.config["feet"][s]["frame"]] for s in SIDES}
        for j in range(-1, p.getNumJoints(body, physicsClientId=cid)):
            p.changeDynamics(body, j, lateralFriction=friction, rollingFriction=0.0, spinningFriction=0.0,
                             physicsClientId=cid)
        spin = friction * patch_radius(*robot.contact_size_m)
        for s in SIDES:
            p.changeDynamics(body, self.foot_idx[s], spinningFriction=spin, physicsClientId=cid)
        p.changeDynamics(plane, -1, lateralFriction=friction, physicsClientId=cid)
        zero = np.zeros(len(self.joints))
        for _ in range(int(round(settle_s / dt))):
            self.command(q0[self.qidx], zero)
            p.stepSimulation(physicsClientId=cid)
        self.h0 = float(world.root_pose().translation[2])
        self.q_end, self.v_end = q0[self.qidx].copy(), zero
        # velocity targets are continuous (linear between the samples' velocities): a target velocity that jumps
        # every control step makes the kd-dominated servos jerk, enough to topple a marginal open-loop walk
        if start is not None:
            # the validated walk's start, tracked exactly as its dynamic check does; then the controller
            n_l = max(int(round(start.dt / dt)), 1)
            V = np.gradient(start.q[:, self.qidx], start.dt, axis=0)
            q_prev = self.q_end
            for k in range(1, len(start.q)):
                q_next = start.q[k][self.qidx]
                for qt, vt in _ramp(q_prev, q_next, V[k - 1], V[k], n_l):
                    self.command(qt, vt)
                    p.stepSimulation(physicsClientId=cid)
                q_prev = q_next
            self.q_end, self.v_end = q_prev, V[-1]
        self.state = p.saveState(physicsClientId=cid)

    def command(self, qt, vt) -> None:
        """The servos' targets (positions [rad], velocities [rad/s]) of the robot's movable joints."""
        p = self.world.p
        p.setJointMotorControlArray(self.world.body, self.pb_idx, p.POSITION_CONTROL, targetPositions=qt.tolist(),
                                    targetVelocities=vt.tolist(), forces=self.forces,
                                    positionGains=[self.kp] * len(self.pb_idx),
                                    velocityGains=[self.kd] * len(self.pb_idx), physicsClientId=self.world.cid)

    def matches(self, robot, start, *, dt, settle_s, kp, kd, friction) -> bool:
        return robot is self.robot and self.key == (dt, settle_s, kp, kd, friction, id(start))

    def close(self) -> None:
        self._stack.close()


def simulate(robot, controller: GaitController, *, duration_s: float, boxes=(), planner=None, pushes=(),
             start: LeadIn | None = None, settle_s: float = SETTLE_S, kp: float = KP, kd: float = KD,
             friction: float = FRICTION, stop_on_fall: bool = True, stop=None, progress: str | None = None,
             prelude: Prelude | None = None, checkpoints=(), resume: Checkpoint | None = None,
             balance: Balance | None = None) -> SimResult:
    """Run ``controller`` (not yet started) for ``duration_s`` [s] in PyBullet (module docstring).

    ``start``: a lead-in walk played first (the controller then starts at its last sample, in steady walking);
    without it the controller starts from standing with its own ramps.

    ``prelude``: the world up to the hand-over (:class:`Prelude`) for the same robot, ``start`` and physics
    settings, restored instead of simulated again; without it (or when it does not match) one is made for this run.
    ``planner(obs, controller)``: called every control step before the controller steps; ``stop(obs)``: ends
    the run early when true. Returns the outcome and series (one sample per control step): ``t``, ``root``
    (x, y, z), ``rpy`` [rad] (of the pelvis' heading frame), ``com``, ``com_vel`` (finite differences), ``fz`` (left, right) [N], ``soles``
    (2, 3), ``phases`` (2,) unwrapped, ``feet_cmd`` (2, 3) heading frame, ``push`` (2,) [N], ``q`` (nq,): the
    simulated robot as a Pinocchio configuration (free flyer from PyBullet's root pose, world frame; the measured
    angles of the one-DoF joints), what its mesh renders draw.

    ``checkpoints``: controller times [s]; the run pauses a copy of itself (:class:`Checkpoint`, in the result's
    ``checkpoints``, keyed by the time) at the start of the control step whose physics steps reach each time,
    while it has not fallen (in a run without boxes); ``resume``: a checkpoint of a run with the same prelude and
    settings, to continue from (``controller`` then only supplies the settings, which must be the checkpoint's).
    A resumed run may add ``boxes`` and a ``planner``: the boxes enter the world at the checkpoint, and the planner
    takes over the checkpoint run's planner's record of the phases and contacts it has seen
    (:class:`~pipeline.control.lab.Planner`). It is the run with those boxes and that planner from the hand-over
    only when neither acts before the checkpoint: nothing touches the boxes, and the planner issues nothing or what
    leaves the controller as it is (the terrain experiments' shared approach to their obstacle: test).

    ``balance``: the switchable balance layer (:class:`~pipeline.validate.pybullet_check.balance.Balance`, issue
    21) on the servos' targets, as in the PyBullet check, every physics step from the feet's measured contacts;
    its plan is the controller's command of each control step, with the CoP primitive's output as the planned
    CoP and the legs' stance phases as the planned support
    (:class:`~pipeline.validate.pybullet_check.balance.OnlineBalanceState`). None (the default): the thesis'
    open loop, unchanged.
    """
    import copy
    import pybullet as p

    st = controller.settings
    n_sub = max(int(round(st.dt / 1e-3)), 1)
    h = st.dt / n_sub
    phys = dict(dt=h, settle_s=settle_s, kp=kp, kd=kd, friction=friction)
    own = prelude is None or start is None or not prelude.matches(robot, start, **phys)
    if own and (checkpoints or resume is not None):
        raise ValueError("simulate: checkpoints need a kept prelude of the same robot, start and physics")
    if own:
        prelude = Prelude(robot, controller.start() if start is None else start.q[0], start, **phys)
    model = robot.model
    data = model.createData()
    q0, qidx, command = prelude.q0, prelude.qidx, prelude.command
    sole_local = {s: _sole_local(robot, s) for s in SIDES}
    wall0 = time.perf_counter()
    world = prelude.world
    cid, body, plane = world.cid, world.body, world.plane
    foot_side, foot_idx = world.foot_side, prelude.foot_idx
    if resume is not None:
        if resume.prelude is not prelude or resume.controller.settings != controller.settings:
            raise ValueError("simulate: a checkpoint resumes only in its own prelude, with its settings")
    elif checkpoints and boxes:
        raise ValueError("simulate: checkpoints are for runs without boxes")
    p.restoreState(prelude.state if resume is None else resume.state, physicsClientId=cid)
    ground, obstacles = {plane: "floor"}, {}
    try:
        for b in boxes:
            col = p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.5 * v for v in b.size], physicsClientId=cid)
            bid = p.createMultiBody(0.0, col, -1, list(b.centre), physicsClientId=cid)
            p.changeDynamics(bid, -1, lateralFriction=friction, physicsClientId=cid)
            (ground if b.terrain else obstacles)[bid] = b.name

        def configuration(Mr):
            """The simulated robot as a Pinocchio configuration, ``Mr`` its root frame's placement."""
            js = p.getJointStates(body, prelude.pb_idx, physicsClientId=cid)
            qs = q0.copy()
            M_ff = Mr * robot.model.frames[robot.root_frame_id].placement.inverse()
            qs[:7] = pin.SE3ToXYZQUAT(M_ff)
            qs[qidx] = [j[0] for j in js]
            return qs

        def feet_now():
            """The balance layer's measurement: the foot contacts' Σ f_n·(x, y) and Σ f_n [N], the soles' (x, y)
            [2, 2], each foot's Σ f_n [N] (left, right)."""
            mom, fz = np.zeros(2), np.zeros(2)
            for c in p.getContactPoints(bodyA=body, physicsClientId=cid):
                if c[2] in ground and c[3] in foot_side:
                    mom += c[9] * np.asarray(c[6][:2])
                    fz[foot_side[c[3]]] += c[9]
            xy = np.empty((2, 2))
            for i, s in enumerate(SIDES):
                ls = p.getLinkState(body, foot_idx[s], computeForwardKinematics=True, physicsClientId=cid)
                xy[i] = (_se3(ls[4], ls[5]) * sole_local[s]).translation[:2]
            return mom, float(fz.sum()), xy, fz

        def observe(t):
            Mr = world.root_pose()
            qs = configuration(Mr)
            com = np.array(pin.centerOfMass(model, data, qs, False))
            soles, yaws = {}, {}
            for s in SIDES:
                ls = p.getLinkState(body, foot_idx[s], computeForwardKinematics=True, physicsClientId=cid)
                Ms = _se3(ls[4], ls[5]) * sole_local[s]
                soles[s] = Ms.translation.copy()
                yaws[s] = math.atan2(Ms.rotation[1, 0], Ms.rotation[0, 0])
            fz = np.zeros(2)
            non_foot = touched = None
            for c in p.getContactPoints(bodyA=body, physicsClientId=cid):
                other, link, fn = c[2], c[3], c[9]
                if other in obstacles:
                    touched = (obstacles[other], link)
                elif other in ground:
                    if link in foot_side:
                        fz[foot_side[link]] += fn
                    elif fn > 0.0 or c[8] < 0.0:
                        non_foot = link
            R = robot.heading_placement(Mr).rotation   # the pelvis' heading frame (x forward): yaw, rpy, tilt
            return Observation(t, Mr.translation.copy(), math.atan2(R[1, 0], R[0, 0]), soles, yaws, fz, com), \
                R, non_foot, touched, qs

        h0 = prelude.h0
        fell, fall_t, reason, end_t = False, None, None, duration_s
        n_ticks = int(round(duration_s / st.dt))
        pushes = sorted(pushes, key=lambda e: e.start_s)
        keep = copy.deepcopy   # what a checkpoint holds is copied, the robot shared
        if resume is None:
            k0, next_log = 0, 0.0
            q_prev, v_prev = prelude.q_end, prelude.v_end
            if start is not None:
                controller.start_walking(start.past_strike_s)
            obs, R, _, _, _ = observe(0.0)
            rec = {k: [] for k in ("t", "root", "rpy", "com", "fz", "soles", "phases", "feet_cmd", "push", "q")}
            touched: list = []
            layer = None if balance is None else OnlineBalanceState(balance, robot, prelude.joints, SIDES, h)
        else:
            memo = _shared(robot)
            controller = keep(resume.controller, memo)
            if (resume.loop.get("layer") is None) != (balance is None) or (
                    balance is not None and resume.loop["layer"].layer != balance):
                raise ValueError("simulate: a checkpoint resumes with its own balance layer (or none)")
            layer = keep(resume.loop.get("layer"), _shared(robot, resume.loop.get("layer")))
            k0, next_log, q_prev, v_prev, obs, R = keep([resume.loop[x] for x in ("k", "next_log", "q_prev",
                                                                                  "v_prev", "obs", "R")])
            rec = {x: list(v) for x, v in resume.loop["rec"].items()}
            touched = list(resume.loop["touched"])
            if planner is not None and resume.loop.get("planner") is not None:
                planner.prev, planner.n_contacts = keep(resume.loop["planner"])
        # the control step at whose start each checkpoint is taken: its physics steps reach the time
        pause = {max(int(math.floor((tc - 0.5 * h) / st.dt)), 0): tc for tc in checkpoints}
        saved = {}
        for k in range(k0, n_ticks):
            t = k * st.dt
            if k in pause and not fell and resume is None:
                saved[pause[k]] = Checkpoint(k, t, prelude, p.saveState(physicsClientId=cid),
                                             keep(controller, _shared(robot)),
                                             keep({"k": k, "next_log": next_log, "q_prev": q_prev, "v_prev": v_prev,
                                                   "obs": obs, "R": R, "rec": rec, "touched": touched,
                                                   "planner": None if planner is None else
                                                   (planner.prev, planner.n_contacts), "layer": layer},
                                                  _shared(robot, layer)))
            controller.sense(obs.fz)
            if planner is not None:
                planner(obs, controller)
            if layer is not None and balance.step_gain > 0:
                controller.task_offsets = layer.step_offsets(controller)
            q_next = controller.step()[qidx]
            v = (q_next - q_prev) / st.dt
            push_now = np.zeros(2)
            if layer is not None:
                on = {s: controller.in_stance(s) for s in SIDES}
                layer.plan(controller.q, obs.root[:2], obs.yaw, on, st.dt, cop=controller.gait.rhythmic["cop"].y)
            for i, (qt, vt) in enumerate(_ramp(q_prev, q_next, v_prev, v, n_sub)):
                ts = t + (i + 1) * h
                if layer is not None:
                    qt = qt + layer.offsets(ts, layer.cop_ref, on, controller.weight_n)
                command(qt, vt)
                f = np.zeros(2)
                for pu in pushes:
                    if pu.start_s <= ts < pu.start_s + pu.duration_s:
                        f += np.asarray(pu.force_n, float)
                if f.any():
                    push_now = f
                    p.applyExternalForce(body, -1, [f[0], f[1], 0.0], obs.com.tolist(), p.WORLD_FRAME,
                                         physicsClientId=cid)
                p.stepSimulation(physicsClientId=cid)
                if layer is not None:
                    mom, fz_all, soles_xy, fz_feet = feet_now()
                    q_meas = configuration(world.root_pose()) if balance.measures_dcm else None
                    layer.measure(mom, fz_all, q_meas, soles_xy, fz_feet)
            q_prev, v_prev = q_next, v
            obs, R, non_foot, touch, q_sim = observe(t + st.dt)
            if touch is not None:
                touched.append({"t_s": round(t + st.dt, 3), "obstacle": touch[0], "link": int(touch[1])})
            rec["t"].append(obs.t); rec["root"].append(obs.root); rec["com"].append(obs.com); rec["fz"].append(obs.fz)
            rec["rpy"].append(pin.rpy.matrixToRpy(R)); rec["soles"].append(np.array([obs.soles[s] for s in SIDES]))
            rec["phases"].append(controller.phases); rec["push"].append(push_now)
            rec["feet_cmd"].append(np.array([controller.out[s] for s in SIDES]))
            rec["q"].append(q_sim)
            if not fell:
                why = fall_reason(obs.root[2], h0, trunk_tilt_deg(R), non_foot is not None)
                if why:
                    fell, fall_t, reason = True, obs.t, why
                    end_t = min(duration_s, obs.t + AFTER_FALL_S) if stop_on_fall else duration_s
            if obs.t >= end_t - 1e-9 or (stop is not None and not fell and stop(obs)):
                break
            if progress and obs.t >= next_log:
                log.info("%s: t = %.1f / %.1f s", progress, obs.t, duration_s)
                next_log += 5.0
    finally:
        if own:
            prelude.close()
        else:
            for bid in (*ground, *obstacles):
                if bid != plane:
                    p.removeBody(bid, physicsClientId=cid)
    series = {k: np.array(v) for k, v in rec.items()}
    t_s = series["t"]
    series["com_vel"] = np.gradient(series["com"], t_s, axis=0) if t_s.size > 1 else np.zeros_like(series["com"])
    contacts = [{"t_s": c.t, "leg": c.leg, "phase_rad": c.phase, "reset": c.reset, "early": c.early}
                for c in controller.contacts]
    return SimResult(fell, fall_t, reason, touched, series, contacts, time.perf_counter() - wall0,
                     checkpoints=saved)
