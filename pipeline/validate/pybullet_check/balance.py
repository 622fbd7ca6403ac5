"""A switchable balance layer on top of the open-loop walk (issue 21): capture-point (DCM) feedback that sets the
ZMP to aim at, stance-ankle admittance that moves the measured CoP there, foot force difference control that
shares the load between the feet as the plan's CoP asks, and, under the ch. 7 controller, step adjustment
through the step length. Off by default: the thesis' walks
are open loop, and :func:`pipeline.validate.pybullet_check.run_check` without a layer is unchanged.

Per control step (the physics step, 1 ms), from the simulated robot's measured state:

1. **DCM feedback** (Englsberger et al. 2015; Kajita et al. 2010's stabiliser in its capture-point form). The
   divergent component of motion ξ = c + ċ/ω, ω = √(g / z_c) (the LIPM of thesis eq. 6.2, z_c the plan's mean
   CoM height), obeys ξ̇ = ω (ξ − p) for a ZMP p. Against the plan's ξ_ref (from the planned configurations'
   CoM), the ZMP aimed at is p* = p_ref + k_ξ (ξ − ξ_ref), k_ξ = ``dcm_gain`` > 1, so the error decays at the
   rate ω (k_ξ − 1); its shift from p_ref is bounded by ``zmp_shift_max_m``. The measured ċ is a finite
   difference low-passed at ``velocity_lowpass_s``.
2. **Ankle admittance** (damping control, Kajita et al. 2010). The measured CoP p (every foot contact's normal
   impulse over ``cop_window_s``) is driven to p* by the single-support stance foot's ankle joints: a CoP shift
   (Δx, Δy) is an ankle torque on the foot of f·(−Δy, Δx) about (x, y) (statics of a foot under a normal force
   f), so a joint of world axis a gets Δq̇ = g (a_y e_x − a_x e_y) − Δq / ``ankle_leak_s``, e = p* − p low-passed
   at ``error_lowpass_s``, g = ``ankle_pitch_gain`` or ``ankle_roll_gain`` by the axis, each offset bounded by
   ``ankle_max_rad``; in double support and swing the offsets leak back to the plan. The offsets are added to
   the planned joint positions the servos track.
3. **Foot force difference control** (Kajita et al. 2010, "Biped walking stabilization based on linear inverted
   pendulum tracking", IROS, sec. III-C). The feet's height difference z (left minus right sole, relative to
   the pelvis) obeys ż = K [(f_L − f_R) − (2α − 1)(f_L + f_R)] / (m g) − z / ``foot_force_leak_s``, K =
   ``foot_force_gain``, f the feet's measured normal forces (mean over ``cop_window_s``), α the planned share
   on the left foot: 1 or 0 in single support (so a swing foot that lands early is lifted: touchdown
   compliance), in double support the CoP aimed at projected on the segment between the measured soles. Errors
   under ``foot_force_deadband`` (body weights) count as zero (PyBullet's rigid feet under stiff servos make
   the split a relay: without it the loop hops the standing robot from foot to foot at ~40 Hz); |z| ≤
   ``foot_lift_max_m``. Each sole is moved by ±z/2 through its leg's joints, J_leg⁻¹ e_z (Pinocchio's sole
   frame Jacobian at the planned configuration, world-aligned, the pelvis held).

4. **Step adjustment** (under the ch. 7 controller only, :meth:`OnlineBalanceState.step_offsets`: a walk
   generated ahead, as the PyBullet check replays, has no steps left to change). Every control step (10 ms) the
   measured DCM's error along the heading, e_x (measured minus planned, carried with the stance feet as in 1.),
   changes both legs' step length, a DMP task parameter of thesis ch. 7.2, by ``step_gain`` × e_x, bounded by
   ``step_max_m``: a push forward lengthens the steps and one backward shortens them, so the next landings
   move towards the capture point (ξ is where the LIPM comes to rest over a point foot), and back as the
   error decays. The offset changes every control step; the feet's DMPs, second order, keep their positions and
   velocities continuous through it. It adds to a planner's step length too (a foothold on terrain), and no
   step becomes shorter than zero.

Open loop the soles slip and the walk drifts from the plan; the plan's CoP and DCM are carried with the stance
feet (their measured minus planned position), which is where the ankles can put the CoP.

Frames and units: world x forward, y left, z up; metres, seconds, radians.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import asdict, dataclass

import numpy as np
import pinocchio as pin

GRAVITY = 9.81
_NO_AXIS = np.zeros(3)


@dataclass(frozen=True)
class Balance:
    """The layer's settings (module docstring). The defaults are what measured best on the default robot's
    nominal walk (docs/decisions.md): the foot force difference control alone (CoP RMS 34.8 mm against 74.7 open
    loop); the ankle admittance and the DCM feedback are there, off, because on a stiff position-servoed robot
    they fed the sole's 7 Hz rocking after each landing instead of damping it (the roll admittance alone,
    50.8 mm, was the default before; with the foot force control on it costs 5 mm). Under the controller the
    step adjustment is on: without it the foot force control alone lowered the backward pushes survived late
    in the step (it holds the CoP on the plan's feet against the push); with it the layer and phase reset
    raised all 16 instants of the default robot's push, forward and backward."""

    ankle_roll_gain: float = 0.0       # [rad / (m s)]: roll joints' speed per metre of lateral CoP error
    ankle_pitch_gain: float = 0.0      # [rad / (m s)]: pitch joints' speed per metre of forward CoP error
    ankle_leak_s: float = 0.5          # the offsets' return to the plan [s]
    ankle_max_rad: float = 0.15        # bound on each ankle offset [rad]
    error_lowpass_s: float = 0.05      # the CoP error's low-pass time constant [s]
    dcm_gain: float = 0.0              # k_ξ (> 1 to act; 0: off): the ZMP aimed at moves by k_ξ × the DCM error
    zmp_shift_max_m: float = 0.05      # bound on |p* − p_ref| [m]
    cop_window_s: float = 0.01         # the measured CoP's averaging window [s]
    velocity_lowpass_s: float = 0.01   # the CoM velocity's low-pass time constant [s]
    foot_force_gain: float = 0.1       # [m / (s · body weight)] (0: off): the feet's height difference per load
    #                                    split error (foot force difference control, module docstring, 3.)
    foot_force_leak_s: float = 0.1     # its return to the plan [s]
    foot_lift_max_m: float = 0.02      # bound on the feet's height difference [m]
    foot_force_lowpass_s: float = 0.0  # the load split error's low-pass time constant [s] (0: none)
    foot_force_deadband: float = 0.15  # load split errors below this [body weight] are taken as zero
    step_gain: float = 1.0             # (0: off) under the ch. 7 controller only: the step length's change per
    #                                    metre of forward DCM error (step adjustment, module docstring, 4.)
    step_max_m: float = 0.1            # bound on the step length's change [m]

    @property
    def measures_dcm(self) -> bool:
        """Whether the layer needs the measured CoM (the DCM feedback or the step adjustment)."""
        return self.dcm_gain > 0 or self.step_gain > 0

    def as_dict(self) -> dict:
        return asdict(self)


def _sole_lift(robot, data, side: str) -> np.ndarray:
    """The leg's joint offsets [rad/m] that raise its sole by 1 m towards the pelvis, orientation kept: J_leg⁻¹ e_z,
    J_leg the sole frame's Jacobian (world-aligned) in the leg's joints, the pelvis held; ``data`` holds the
    joint Jacobians and frame placements of the configuration (Pinocchio's computeJointJacobians,
    updateFramePlacements)."""
    model = robot.model
    vidx = [model.joints[model.getJointId(n)].idx_v for n in robot.leg_joints[side]]
    J = pin.getFrameJacobian(model, data, robot.sole_frame_ids[side], pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    return np.linalg.lstsq(J[:, vidx], np.array([0, 0, 1.0, 0, 0, 0]), rcond=None)[0]


class BalanceState:
    """The layer running in one simulation: built from the robot, the planned trajectory (``t_rel`` [N] s, ``q``
    [N, nq]) and the check's joints (names, in the servos' order); :meth:`offsets` gives the joint offsets [rad]
    for the next command."""

    def __init__(self, layer: Balance, robot, t_rel, q, joints, sides, dt: float):
        self._setup(layer, robot, joints, sides, dt)
        model = robot.model
        self.t_rel = np.asarray(t_rel, dtype=float)
        com = np.array([pin.centerOfMass(model, self.data, qk) for qk in q])
        self.com_ref = com
        self.comd_ref = np.gradient(com, self.t_rel, axis=0)
        self.omega = float(np.sqrt(GRAVITY / max(float(np.mean(com[:, 2])), 1e-3)))
        self.axes = self._axes(q, self.ankle_ids)
        self.sole_ref = {s: np.empty((len(q), 2)) for s in sides}   # the planned soles (x, y) [m]
        for k, qk in enumerate(q):
            pin.framesForwardKinematics(model, self.data, qk)
            for s in sides:
                self.sole_ref[s][k] = self.data.oMf[robot.sole_frame_ids[s]].translation[:2]
        if layer.foot_force_gain > 0:
            self.lift = self._lift(q, self.legs)

    def _setup(self, layer: Balance, robot, joints, sides, dt: float) -> None:
        """The state that does not depend on the plan: the ankles' and legs' columns in the servos' order, the
        measurement windows, the offsets at zero."""
        self.layer, self.robot, self.dt = layer, robot, dt
        model = robot.model
        self.data = model.createData()
        ankle = [i for i, r in enumerate(robot.leg_roles) if r.startswith("ankle")]
        self.ankles = {s: [joints.index(robot.leg_joints[s][i]) for i in ankle] for s in sides}
        self.ankle_ids = {c: model.getJointId(joints[c]) for cols in self.ankles.values() for c in cols}
        self.legs = {s: [joints.index(n) for n in robot.leg_joints[s]] for s in sides}
        self.sides = list(sides)
        self.sole = {s: None for s in sides}
        self.delta = np.zeros(len(joints))
        w = max(int(round(layer.cop_window_s / dt)), 1)
        self.mom, self.fz = deque(maxlen=w), deque(maxlen=w)
        self.prev_c, self.cd = None, np.zeros(3)
        self.e = np.zeros(2)
        self.fz_feet = deque(maxlen=w)
        self.z_diff = self.f_err = 0.0

    # the plan at trajectory time t [s] (sample k): the planned soles (x, y), the DCM, each ankle joint's axis and
    # each leg's lift, all in the world; and the CoP error turned into the frame of the axes
    def _index(self, t: float) -> int:
        return int(np.clip(np.searchsorted(self.t_rel, t), 0, len(self.t_rel) - 1))

    def _sole_ref(self, s: str, t: float) -> np.ndarray:
        return np.array([np.interp(t, self.t_rel, self.sole_ref[s][:, i]) for i in range(2)])

    def _xi_ref(self, t: float) -> np.ndarray:
        return np.array([np.interp(t, self.t_rel, self.com_ref[:, i]) + np.interp(t, self.t_rel, self.comd_ref[:, i])
                         / self.omega for i in range(2)])

    def _axis(self, c: int, k: int) -> np.ndarray:
        return self.axes[c][k]

    def _lift_at(self, s: str, k: int) -> np.ndarray:
        return self.lift[s][k]

    def _in_plan(self, e: np.ndarray) -> np.ndarray:
        return e

    def _lift(self, q, legs: dict) -> dict:
        """Each leg's joint offsets [N, 6] [rad/m] that raise its sole by 1 m towards the pelvis, orientation
        kept, at every planned configuration: J_leg⁻¹ e_z, J_leg the sole frame's Jacobian (world-aligned) in the
        leg's joints, the pelvis held (Pinocchio's frame Jacobian)."""
        model, data = self.robot.model, self.data
        out = {s: np.empty((len(q), len(c))) for s, c in legs.items()}
        for k, qk in enumerate(q):
            pin.computeJointJacobians(model, data, qk)
            pin.updateFramePlacements(model, data)
            for s in legs:
                out[s][k] = _sole_lift(self.robot, data, s)
        return out

    def _axes(self, q, jids: dict) -> dict:
        """Each joint's world axis [N, 3] at every planned configuration (the angular part of its Jacobian
        column), by column of the servos' order."""
        model, data = self.robot.model, self.data
        out = {c: np.empty((len(q), 3)) for c in jids}
        for k, qk in enumerate(q):
            pin.computeJointJacobians(model, data, qk)
            for c, jid in jids.items():
                J = pin.getJointJacobian(model, data, jid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
                out[c][k] = J[3:6, model.joints[jid].idx_v]
        return out

    def measure(self, mom_xy, fz: float, q_sim, soles, fz_feet=None) -> None:
        """Record one step's measurement: the feet's Σ f_n·(x, y) and Σ f_n [N], the simulated robot as a
        Pinocchio configuration ``q_sim`` (the check's own, its series' ``q``; None: not measured, which only
        the DCM feedback needs), the soles' (x, y) [2, 2] and each foot's Σ f_n [N] ``fz_feet`` [2] (``sides``'
        order)."""
        if fz_feet is not None:
            self.fz_feet.append(np.asarray(fz_feet, dtype=float).copy())
        for i, s in enumerate(self.sides):
            self.sole[s] = np.asarray(soles[i], dtype=float)
        self.mom.append(np.asarray(mom_xy, dtype=float))
        self.fz.append(float(fz))
        if q_sim is None:
            return
        c = pin.centerOfMass(self.robot.model, self.data, np.asarray(q_sim, dtype=float))
        if self.prev_c is not None:
            a = self.dt / (self.dt + self.layer.velocity_lowpass_s)
            self.cd = (1 - a) * self.cd + a * (c - self.prev_c) / self.dt
        self.prev_c = c

    def _drift(self, t: float, on_floor: dict) -> np.ndarray:
        """The stance feet's measured minus planned (x, y) [m], their mean (zero before a measurement)."""
        drift = [self.sole[s] - self._sole_ref(s, t) for s in self.sides if on_floor[s] and self.sole[s] is not None]
        return np.mean(drift, axis=0) if drift else np.zeros(2)

    def _dcm_error(self, t: float, drift: np.ndarray) -> np.ndarray:
        """The measured DCM ξ = c + ċ/ω minus the plan's, carried with the stance feet (world x, y) [m]."""
        xi = self.prev_c[:2] + self.cd[:2] / self.omega
        return xi - self._xi_ref(t) - drift

    def offsets(self, t: float, cop_ref_xy, on_floor: dict, weight: float) -> np.ndarray:
        """Joint offsets [rad] (the servos' order) at trajectory time ``t`` [s]: ``cop_ref_xy`` the plan's CoP,
        ``on_floor`` side → the plan has that foot on the floor."""
        L = self.layer
        k = self._index(t)
        # the feet's drift from the plan (open loop, the soles slip and the walk drifts): the plan's CoP and
        # DCM are carried with the stance feet, which is where the ankles can put the CoP
        drift = self._drift(t, on_floor)
        target = np.asarray(cop_ref_xy, dtype=float) + drift
        if L.dcm_gain > 0 and self.prev_c is not None:
            shift = L.dcm_gain * self._dcm_error(t, drift)
            n = float(np.linalg.norm(shift))
            if n > L.zmp_shift_max_m:
                shift *= L.zmp_shift_max_m / n
            target = target + shift
        fz = sum(self.fz)
        loaded = fz / max(len(self.fz), 1) > 0.2 * weight
        e = target - sum(self.mom) / fz if loaded else np.zeros(2)
        if L.error_lowpass_s > 0:
            a = self.dt / (self.dt + L.error_lowpass_s)
            self.e = (1 - a) * self.e + a * e
            e = self.e
        e = self._in_plan(e)
        single = sum(bool(v) for v in on_floor.values()) == 1   # in double support the load jumps between the
        # feet at each landing (the measured CoP crosses from sole to sole): no correction, the offsets leak
        for s, cols in self.ankles.items():
            for c in cols:
                rate = -self.delta[c] / L.ankle_leak_s
                if on_floor[s] and loaded and single:
                    a = self._axis(c, k)
                    gain = L.ankle_pitch_gain if abs(a[1]) >= abs(a[0]) else L.ankle_roll_gain
                    rate += gain * (a[1] * e[0] - a[0] * e[1])
                self.delta[c] = float(np.clip(self.delta[c] + self.dt * rate, -L.ankle_max_rad, L.ankle_max_rad))
        if L.foot_force_gain <= 0:
            return self.delta
        return self.delta + self._foot_force(k, target, on_floor, weight, loaded)

    def _foot_force(self, k: int, target, on_floor: dict, weight: float, loaded: bool) -> np.ndarray:
        """The foot force difference control's joint offsets [rad] (module docstring, 3.): the planned load
        split from the CoP aimed at (single support: all on the stance foot; double: its position along the
        measured soles' segment), against the measured one."""
        L, (a, b) = self.layer, self.sides
        if loaded and len(self.fz_feet) and all(self.sole[s] is not None for s in self.sides):
            f = sum(self.fz_feet) / len(self.fz_feet)
            if on_floor[a] and on_floor[b]:
                d = self.sole[a] - self.sole[b]
                share = float(np.clip(np.dot(np.asarray(target) - self.sole[b], d) / max(float(d @ d), 1e-9), 0, 1))
            else:
                share = 1.0 if on_floor[a] else 0.0
            err = ((f[0] - f[1]) - (2 * share - 1) * (f[0] + f[1])) / weight
            if L.foot_force_lowpass_s > 0:
                a_ = self.dt / (self.dt + L.foot_force_lowpass_s)
                self.f_err = err = (1 - a_) * self.f_err + a_ * err
            err = float(np.sign(err) * max(abs(err) - L.foot_force_deadband, 0.0))
            rate = L.foot_force_gain * err - self.z_diff / L.foot_force_leak_s
        else:
            rate = -self.z_diff / L.foot_force_leak_s
        self.z_diff = float(np.clip(self.z_diff + self.dt * rate, -L.foot_lift_max_m, L.foot_lift_max_m))
        out = np.zeros_like(self.delta)
        for s, sign in ((a, 0.5), (b, -0.5)):
            out[self.legs[s]] = sign * self.z_diff * self._lift_at(s, k)
        return out


class OnlineBalanceState(BalanceState):
    """The layer under the online controller of thesis ch. 7 (:func:`pipeline.control.sim.simulate`), where no
    trajectory is planned ahead: each control step's command is the plan, given by :meth:`plan` before the
    step's physics steps call :meth:`offsets` (whose ``t`` is then unused).

    The command is a configuration with the pelvis' heading frame at the origin (x forward, y left); its soles
    and CoM, and the caller's planned CoP, are in that frame. They are placed in the world by the measured pelvis
    (its position and heading yaw): the CoP aimed at and the DCM reference are then carried to the measured stance feet by the
    layer's drift (module docstring), so the pelvis' own error cancels out of them. The planned CoM velocity is
    taken relative to the planned stance feet (finite differences across control steps of one support phase),
    which is the CoM's velocity over the floor when the stance feet hold. The ankle axes and the legs' lifts are
    the Jacobians' at the commanded configuration; the CoP error is turned by the yaw into their frame. Units and
    frames as the module's."""

    def __init__(self, layer: Balance, robot, joints, sides, dt: float):
        self._setup(layer, robot, joints, sides, dt)
        self.omega = None
        self._ref_sole: dict = {}
        self._ref_axes: dict = {}
        self._ref_lift: dict = {}
        self._xi = np.zeros(2)
        self._yaw_t = np.eye(2)            # world → heading (the plan's frame)
        self._com_rel = self._stance = None
        self._comd = np.zeros(2)

    def plan(self, q, origin_xy, yaw: float, on_floor: dict, dt_plan: float, cop=None) -> None:
        """This control step's plan: ``q`` the commanded configuration (heading frame at the origin; its soles and
        CoM are the planned ones), ``origin_xy`` [m] and ``yaw`` [rad] the measured pelvis' heading frame in the
        world, ``on_floor`` side → the plan has that foot on the floor, ``dt_plan`` the control period [s];
        ``cop`` the planned CoP (x, y) in the heading frame, placed in the world as :attr:`cop_ref` for
        :meth:`offsets`."""
        model, data, L = self.robot.model, self.data, self.layer
        com = np.array(pin.centerOfMass(model, data, q))   # forward kinematics too: the soles' frames below
        pin.updateFramePlacements(model, data)
        soles = {s: data.oMf[self.robot.sole_frame_ids[s]].translation.copy() for s in self.sides}
        c, sn = math.cos(yaw), math.sin(yaw)
        R = np.array([[c, -sn], [sn, c]])
        self._yaw_t = R.T
        o = np.asarray(origin_xy, dtype=float)[:2]
        self._ref_sole = {s: o + R @ soles[s][:2] for s in self.sides}
        if cop is not None:   # written out, not R @ cop: the bytes of the runs measured before this was moved here
            x, y = float(cop[0]), float(cop[1])
            self.cop_ref = o + np.array([c * x - sn * y, sn * x + c * y])
        if self.omega is None:   # the plan's CoM height over its soles, fixed at the first step
            z = com[2] - float(np.mean([soles[s][2] for s in self.sides]))
            self.omega = float(np.sqrt(GRAVITY / max(z, 1e-3)))
        stance = tuple(s for s in self.sides if on_floor[s]) or tuple(self.sides)
        rel = com[:2] - np.mean([soles[s][:2] for s in stance], axis=0)
        if self._stance == stance and self._com_rel is not None:
            self._comd = (rel - self._com_rel) / dt_plan
        self._com_rel, self._stance = rel, stance
        self._xi = o + R @ (com[:2] + self._comd / self.omega)
        needs_axes = L.ankle_pitch_gain > 0 or L.ankle_roll_gain > 0
        if needs_axes or L.foot_force_gain > 0:
            pin.computeJointJacobians(model, data, q)
        if needs_axes:
            self._ref_axes = {c_: pin.getJointJacobian(model, data, jid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
                              [3:6, model.joints[jid].idx_v] for c_, jid in self.ankle_ids.items()}
        if L.foot_force_gain > 0:
            pin.updateFramePlacements(model, data)
            self._ref_lift = {s: _sole_lift(self.robot, data, s) for s in self.sides}

    def step_offsets(self, controller) -> dict:
        """The step adjustment (module docstring, 4.): per leg, the addition to the controller's step length
        [m] from the measured DCM's error along the heading, ``step_gain`` × the error, bounded by
        ``step_max_m``; both legs alike, so the whole gait lengthens (a forward push) or shortens its steps
        (backward) until the error is gone, on top of a planner's step length too (a foothold moved towards
        the capture point); a step never becomes shorter than zero. Nothing before the first measurement."""
        L = self.layer
        if self.prev_c is None or self.omega is None:
            return {s: {} for s in self.sides}
        on = {s: controller.in_stance(s) for s in self.sides}
        ex = float((self._yaw_t @ self._dcm_error(0.0, self._drift(0.0, on)))[0])
        d = float(np.clip(L.step_gain * ex, -L.step_max_m, L.step_max_m))
        return {s: {"step_length": max(d, -float(controller.task[s]["step_length"]))} for s in self.sides}

    def _index(self, t: float) -> int:
        return 0

    def _sole_ref(self, s: str, t: float) -> np.ndarray:
        return self._ref_sole[s]

    def _xi_ref(self, t: float) -> np.ndarray:
        return self._xi

    def _axis(self, c: int, k: int) -> np.ndarray:
        return self._ref_axes.get(c, _NO_AXIS)   # not computed while both ankle gains are zero

    def _lift_at(self, s: str, k: int) -> np.ndarray:
        return self._ref_lift[s]

    def _in_plan(self, e: np.ndarray) -> np.ndarray:
        return self._yaw_t @ e
