"""Gait pattern generator from the robot's single demonstration (thesis ch. 6.4, 7.2.2, 7.2.3; modulation 4.2.5).

Frames and units. Every position is in the pelvis' heading frame of ``feet.npz`` [m] (the root frame turned by
``Robot.heading_rotation``, the root frame itself when it faces forward): x forward, y to the
left, z up (the thesis' hip frame has y forward and z down; only the axis names differ). Time [s], phase [rad].

Primitives (one canonical system per leg, ch. 7.2.3):

- ``left_foot``: :class:`RhythmicDMP` of the left sole (x, y, z), trained on one steady stride (left strike to
  the next left strike, averaged over the steady strides, made periodic) with tau = the cycle time. Phase 0 is
  the left foot strike (start of the double support that follows the left swing).
- ``right_foot``: the left primitive with the half-cycle offset (phi_R = phi_L - pi) and the lateral mirror
  (y -> -y), as in the thesis ("the right foot signal can be defined from the left foot signal by defining a
  phase difference of 180 degree"); its weights are the left ones with the y column negated.
- ``cop``: :class:`RhythmicDMP` of the CoP (x, y) over the same stride, clocked by the left leg's phase.
- The two legs' phases come from :class:`PhaseOscillators` (eq. 7.1, offset pi, coupling ``K_phi``).
- Discrete DMPs (ch. 7.2.2) of the left foot, trained on the same periodic signal, cut at leg phases:
  x and y from the start of one double support to the start of the next, i.e. ``to_strike`` over
  [pi, 2 pi) (other foot's strike -> own strike: the foot placement) and ``from_strike`` over [0, pi);
  z split in two at the swing apex phi_apex: ``lift`` [0, phi_apex) and ``lower`` [phi_apex, 2 pi). Their
  clock x = exp(-alpha_x (phi - a) / (b - a)) is computed from the leg's phase, which keeps them in phase with
  the rhythmic primitives; switching happens only at these segment boundaries, and the state (y, ydot) is
  handed over, so position and velocity are continuous.

Task parameters <-> primitive parameters (:meth:`GaitDMP.task_parameters`, :meth:`GaitDMP.primitive_parameters`),
with coefficients c_* calibrated on the model's own steady rollout (:attr:`GaitDMP.mapping`):

====================  ==========================================  ===========================================
task parameter        measured on a rollout (whole cycles)        primitive parameter
====================  ==========================================  ===========================================
step_length [m]       max(x_L - x_R)                               r_x = step_length / c_step
foot_clearance [m]    max(z) - min(z) of a foot                    r_z = foot_clearance / c_clear
hip_height [m]        -min(z) of a foot                            g_z = -hip_height - c_hip r_z
lateral_offset [m]    mean((y_L - y_R) / 2)                        g_y = lateral_offset - c_lat r_y
cadence [steps/min]   120 / period of z_L                          tau = period = 120 / cadence
====================  ==========================================  ===========================================

The CoP follows: its x amplitude scales with step_length / nominal, its y amplitude and baseline with
lateral_offset / nominal (the CoP sways between the feet).
"""
from __future__ import annotations

import copy
import math

import numpy as np
from scipy.interpolate import CubicSpline

from pipeline.errors import DataError
from pipeline.dmp import fit as _fit
from pipeline.dmp.canonical import TWO_PI
from pipeline.dmp.oscillators import PhaseOscillators
from pipeline.dmp.transformation import DiscreteDMP, RhythmicDMP

AXES = ("x", "y", "z")
LEG_NAMES = ("left", "right")
MIRROR = np.array([1.0, -1.0, 1.0])          # right = mirror(left): y -> -y
TASK_PARAMETERS = ("step_length", "foot_clearance", "hip_height", "lateral_offset", "cadence")


# -- the demonstration ---------------------------------------------------------------------------------------
def strike_times(t, support, side: str = "left") -> np.ndarray:
    """Foot strikes of ``side``: the first double-support sample after the other foot's single support.

    The strike lies between that sample and the one before; the midpoint is returned [s].
    """
    other = "right" if side == "left" else "left"
    s = np.asarray(support).astype(str)
    i = np.nonzero((s[1:] == "double") & (s[:-1] == other))[0] + 1
    t = np.asarray(t, float)
    return 0.5 * (t[i] + t[i - 1])


def steady_stride(t, signals: dict, strikes, cycle_time: float, samples: int = 200, trim: int = 2,
                  other_strikes=None) -> dict:
    """One periodic stride, averaged over the steady strides.

    Each stride [s_k, s_k + cycle_time] (s_k a left strike) is resampled at ``samples`` phases 2 pi j / samples
    (cubic spline of the signal); the first and last ``trim`` strides (start from standing, stop) are dropped;
    the average gets its end-minus-start drift removed linearly (periodic closure).

    Returns ``{"t": (P,), name: (P, D) for each signal, "strides": used start times, "spread": {name: max RMS
    of a stride about the mean [u]}, "other_strike_phase": mean phase of the other foot's strike [rad] or nan}``.
    """
    t = np.asarray(t, float)
    strikes = np.asarray(strikes, float)
    starts = strikes[(strikes >= t[0]) & (strikes + cycle_time <= t[-1] + 1e-9)]
    if starts.size == 0:
        raise DataError(None, "cannot cut a steady stride: no complete stride in the signal")
    k = min(trim, (starts.size - 1) // 2)
    used = starts[k:starts.size - k]
    grid = cycle_time * np.arange(samples + 1) / samples
    out = {"t": grid[:-1], "strides": used, "spread": {}}
    for name, y in signals.items():
        sp = CubicSpline(t, np.asarray(y, float), axis=0)
        st = np.stack([sp(s + grid) for s in used])                 # (K, P + 1, D)
        mean = st.mean(axis=0)
        drift = mean[-1] - mean[0]
        mean = mean - np.outer(np.arange(samples + 1) / samples, drift)
        out[name] = mean[:-1]
        out["spread"][name] = float(np.sqrt(((st - mean) ** 2).mean(axis=(1, 2))).max())
    phase = np.nan
    if other_strikes is not None:
        o = np.asarray(other_strikes, float)
        ph = [TWO_PI * (o[(o > s) & (o < s + cycle_time)][0] - s) / cycle_time for s in used
              if np.any((o > s) & (o < s + cycle_time))]
        phase = float(np.mean(ph)) if ph else np.nan
    out["other_strike_phase"] = phase
    return out


# -- the model -----------------------------------------------------------------------------------------------
def _mirror_rhythmic(d: RhythmicDMP, phase_offset: float) -> RhythmicDMP:
    """The right leg: weights with the y column negated, baseline mirrored, same amplitude and tau."""
    m = copy.deepcopy(d)
    m.weights_ = d.weights_ * MIRROR
    m.g_ = d.g_ * MIRROR
    m.r_ = d.r_.copy()
    return m


class GaitDMP:
    """Both feet and the CoP as rhythmic DMPs with coupled leg phases, plus the discrete foot primitives.

    Build with :meth:`fit`; run with :meth:`reset` then :meth:`step` / :meth:`run`; change task parameters
    online with :meth:`modulate`; switch a leg to discrete primitives with :meth:`request_discrete`.

    Attributes
    ----------
    rhythmic : dict name -> RhythmicDMP ("left_foot", "right_foot", "cop"), the running instances.
    discrete : dict axis -> list of segments ``{"name", "a", "b", "dmp"}`` (left leg, phases [rad]).
    period : float, cycle time [s]; K_phi : coupling gain; phase_offset : phi_L - phi_R target [rad].
    demo : dict, the periodic training stride (t, left, right, cop), phases 2 pi t / period.
    foot_off_phase : float, the leg phase at which the demonstrated foot leaves the floor [rad] (stance is
        [0, foot_off_phase), swing [foot_off_phase, 2 pi)); NaN when unknown (:meth:`stance_phase_end` estimates).
    mapping : dict, the task <-> primitive coefficients (see module docstring).
    """

    def __init__(self):
        self.rhythmic: dict[str, RhythmicDMP] = {}
        self.discrete: dict[str, list[dict]] = {}
        self.period = 1.0
        self.K_phi = 1.0
        self.phase_offset = math.pi
        self.demo: dict = {}
        self.mapping: dict = {}
        self.nominal: dict = {}
        self.init_state: dict = {}
        self.foot_off_phase = float("nan")

    # -- learning ---------------------------------------------------------------------------------------------
    @classmethod
    def fit(cls, stride: dict, period: float, n_basis: int = 100, n_basis_discrete: int = 80,
            alpha_z: float = 25.0, K_phi: float = 1.0, alpha_x: float = 4.0) -> "GaitDMP":
        """Fit all primitives on a periodic stride from :func:`steady_stride` (``t``, ``left`` (P, 3), ``cop``
        (P, 2 or 3)) of duration ``period`` [s]; P must be even (phase pi on a sample)."""
        self = cls()
        t = np.asarray(stride["t"], float)
        p = t.size
        if p % 2:
            raise ValueError("the stride needs an even number of samples")
        left = np.asarray(stride["left"], float)[:, :3]
        cop = np.asarray(stride["cop"], float)[:, :2]
        self.period, self.K_phi, self.phase_offset = float(period), float(K_phi), math.pi
        lf = RhythmicDMP(n_basis, alpha_z=alpha_z).fit(t, left, period)
        cp = RhythmicDMP(n_basis, alpha_z=alpha_z).fit(t, cop, period)
        right = _mirror_rhythmic(lf, math.pi)
        h = p // 2                                                 # phase pi: the model's right strike
        yd, ydd = _fit.derivatives(t, left, periodic=True)
        self.init_state = {"left_foot": (left[0].copy(), yd[0].copy()),
                           "right_foot": (MIRROR * left[h], MIRROR * yd[h]),
                           "cop": (cop[0].copy(), cp.yd0_.copy())}
        right.y0_, right.yd0_ = self.init_state["right_foot"]
        self.rhythmic = {"left_foot": lf, "right_foot": right, "cop": cp}
        self.demo = {"t": t, "left": left, "cop": cop}
        # discrete segments (thesis 7.2.2), on the same periodic signal
        apex = int(np.argmax(left[:, 2]))
        cuts = {"x": [("from_strike", 0, h), ("to_strike", h, p)], "y": [("from_strike", 0, h), ("to_strike", h, p)],
                "z": [("lift", 0, apex), ("lower", apex, p)]}
        ext = np.vstack([left, left[:1]])
        ext_d, ext_dd = np.vstack([yd, yd[:1]]), np.vstack([ydd, ydd[:1]])
        dt = period / p
        for i, ax in enumerate(AXES):
            segs = []
            for name, ja, jb in cuts[ax]:
                d = DiscreteDMP(n_basis_discrete, alpha_z=alpha_z, alpha_x=alpha_x)
                sl = slice(ja, jb + 1)
                d.fit(dt * np.arange(ja, jb + 1), ext[sl, i], ext_d[sl, i], ext_dd[sl, i])
                s_end = (ext[jb, i] - lf.g_[i]) / lf.r_[i]        # end point, normalised by the rhythmic g, r
                segs.append({"name": name, "a": TWO_PI * ja / p, "b": TWO_PI * jb / p, "dmp": d, "s_end": s_end})
            self.discrete[ax] = segs
        self._calibrate()
        self.reset()
        return self

    def _calibrate(self) -> None:
        """Coefficients of the task mapping, from a steady rollout of the nominal model."""
        self.reset()
        self.run(3 * self.period, self.period / 500)
        res = self.run(2 * self.period, self.period / 500)
        m = measure(res)
        lf = self.rhythmic["left_foot"]
        g, r = lf.g_, lf.r_
        self.mapping = {"c_step": m["step_length"] / r[0], "c_clear": m["foot_clearance"] / r[2],
                        "c_hip": (-m["hip_height"] - g[2]) / r[2], "c_lat": (m["lateral_offset"] - g[1]) / r[1]}
        self.nominal = {k: m[k] for k in TASK_PARAMETERS}
        self.nominal["cadence"] = 120.0 / self.period

    # -- the mapping ------------------------------------------------------------------------------------------
    def primitive_parameters(self, **task) -> dict:
        """Task parameters (any subset of :data:`TASK_PARAMETERS`, the rest nominal) -> left-foot baseline g (3,),
        amplitude r (3,), period [s], and the CoP baseline/amplitude (2,)."""
        unknown = set(task) - set(TASK_PARAMETERS)
        if unknown:
            raise ValueError(f"unknown task parameter(s) {sorted(unknown)}")
        v = {k: (self.nominal[k] if task.get(k) is None else float(task[k])) for k in TASK_PARAMETERS}
        lf, cp, c = self.rhythmic["left_foot"], self.rhythmic["cop"], self.mapping
        g, r = lf.g_.copy(), lf.r_.copy()
        r[0] = v["step_length"] / c["c_step"]
        r[2] = v["foot_clearance"] / c["c_clear"]
        g[2] = -v["hip_height"] - c["c_hip"] * r[2]
        g[1] = v["lateral_offset"] - c["c_lat"] * r[1]
        ks, kl = v["step_length"] / self.nominal["step_length"], v["lateral_offset"] / self.nominal["lateral_offset"]
        return {"foot_baseline": g, "foot_amplitude": r, "period": 120.0 / v["cadence"],
                "cop_baseline": cp.g_ * np.array([1.0, kl]), "cop_amplitude": cp.r_ * np.array([ks, kl])}

    def task_parameters(self, foot_baseline=None, foot_amplitude=None, period=None) -> dict:
        """Primitive parameters (default: the current ones of the left foot) -> task parameters."""
        lf, c = self.rhythmic["left_foot"], self.mapping
        g = np.asarray(lf.baseline if foot_baseline is None else foot_baseline, float)
        r = np.asarray(lf.amplitude if foot_amplitude is None else foot_amplitude, float)
        period = lf.period if period is None else float(period)
        return {"step_length": c["c_step"] * r[0], "foot_clearance": c["c_clear"] * r[2],
                "hip_height": -(g[2] + c["c_hip"] * r[2]), "lateral_offset": g[1] + c["c_lat"] * r[1],
                "cadence": 120.0 / period}

    def modulate(self, **task) -> dict:
        """Change task parameters online (unspecified ones keep their current value); acts on the next step.

        Returns the primitive parameters applied.
        """
        current = self.task_parameters()
        current.update({k: v for k, v in task.items() if v is not None})
        pp = self.primitive_parameters(**current)
        self.apply(pp)
        return pp

    def apply(self, pp: dict) -> None:
        """Set primitive parameters (the dict of :meth:`primitive_parameters`: foot baseline/amplitude of the left
        foot, period, CoP baseline/amplitude) on both feet (right = mirror) and the CoP; filtered online."""
        lf, rf, cp = (self.rhythmic[k] for k in ("left_foot", "right_foot", "cop"))
        lf.baseline, lf.amplitude = pp["foot_baseline"], pp["foot_amplitude"]
        rf.baseline, rf.amplitude = MIRROR * pp["foot_baseline"], pp["foot_amplitude"]
        cp.baseline, cp.amplitude = pp["cop_baseline"], pp["cop_amplitude"]
        for d in (lf, rf, cp):
            d.period = pp["period"]
        self.osc.period = pp["period"]

    # -- running ----------------------------------------------------------------------------------------------
    def reset(self, K_phi: float | None = None) -> None:
        """Start at the left strike (phi_L = 0, phi_R = -pi) in the demonstration's state, nominal parameters."""
        if K_phi is not None:
            self.K_phi = float(K_phi)
        for k, d in self.rhythmic.items():
            y0, yd0 = self.init_state[k]
            d.reset(0.0 if k != "right_foot" else -math.pi, y0, yd0)
        self.osc = PhaseOscillators(self.K_phi, self.phase_offset, tau=self.period, phases=(0.0, -self.phase_offset))
        self.t = 0.0
        self._legs = {leg: {"want": False, "goals": {}, "active": {ax: None for ax in AXES},
                            "dmps": {ax: [copy.deepcopy(s["dmp"]) for s in self.discrete[ax]] for ax in AXES}}
                      for leg in LEG_NAMES}
        self.out = {leg: (self.rhythmic[f"{leg}_foot"].y.copy(), self.rhythmic[f"{leg}_foot"].yd.copy())
                    for leg in LEG_NAMES}

    def reset_at_rest(self, pp: dict) -> None:
        """Start at the left strike phases (phi_L = 0, phi_R = -pi) with the primitive parameters ``pp`` (of
        :meth:`primitive_parameters`) set at once and every primitive at rest on its baseline. With zero
        amplitudes the feet and the CoP stand still; raising them (:meth:`apply`) starts the walk from standing.
        """
        self.reset()
        keep = {k: d.smoothing for k, d in self.rhythmic.items()}
        for d in self.rhythmic.values():
            d.smoothing = 0.0                            # set at once (then filtered as usual)
        try:
            self.apply(pp)
        finally:
            for k, d in self.rhythmic.items():
                d.smoothing = keep[k]
        for d in self.rhythmic.values():
            d.y, d.yd = np.array(d.baseline, dtype=float), np.zeros_like(d.y)
        self.out = {leg: (self.rhythmic[f"{leg}_foot"].y.copy(), self.rhythmic[f"{leg}_foot"].yd.copy())
                    for leg in LEG_NAMES}

    def stance_phase_end(self) -> float:
        """Leg phase at foot off [rad]: :attr:`foot_off_phase`, or, when unknown, where the demonstrated left foot
        starts moving forward relative to the pelvis (the sign change of its x velocity after the strike)."""
        if np.isfinite(self.foot_off_phase):
            return float(self.foot_off_phase)
        x = self.demo["left"][:, 0]
        v = np.gradient(np.concatenate([x[-1:], x, x[:1]]))[1:-1]
        p = x.size
        k = next((j for j in range(p // 4, p) if v[j] > 0), p // 2)
        return TWO_PI * k / p

    def request_discrete(self, leg: str, on: bool = True, goals: dict | None = None) -> None:
        """Ask ``leg`` to use (``on``) or leave its discrete primitives at the next segment boundaries.

        ``goals``: {(axis, segment name): end position [m] in the root frame} for the next run of that segment
        (e.g. ``{("x", "to_strike"): 0.12}`` places the next strike 12 cm ahead of the pelvis); default the
        leg's modulated rhythmic value at the segment's end, followed while the segment runs.
        """
        st = self._legs[leg]
        st["want"] = bool(on)
        if goals:
            st["goals"].update(goals)

    def contact(self, leg: str, delay: float = 0.0) -> None:
        """Foot contact of ``leg``: phase reset to its strike phase 0 after ``delay`` [s] (eq. 7.1)."""
        self.osc.reset(leg, 0.0, delay)

    def _segment_goal(self, leg: str, ax: int, seg: dict) -> float:
        """The leg's modulated rhythmic value at the segment's end [m, root frame]: its own baseline and
        amplitude (the right leg's are stored mirrored, its normalised end point is the left's mirrored)."""
        d = self.rhythmic[f"{leg}_foot"]
        m = MIRROR[ax] if leg == "right" else 1.0
        return float(d.baseline[ax] + d.amplitude[ax] * m * seg["s_end"])

    def step(self, dt: float) -> dict:
        """Advance by ``dt`` [s]; returns ``{"left": y (3,), "right": y (3,), "cop": (2,), ...}``."""
        prev = self.osc.phases.copy()
        ph = self.osc.step(dt).copy()
        switched = []
        for i, leg in enumerate(LEG_NAMES):
            d = self.rhythmic[f"{leg}_foot"]
            d.step(dt, phase=ph[i])
            y_rh, yd_rh = d.y.copy(), d.yd.copy()
            y, yd = self.out[leg]
            y_new, yd_new = y_rh.copy(), yd_rh.copy()
            st = self._legs[leg]
            p0, p1 = prev[i], ph[i]
            for ax_i, ax in enumerate(AXES):
                act = st["active"][ax]
                segs = self.discrete[ax]
                if act is None and st["want"]:
                    for k, s in enumerate(segs):          # a segment start crossed during this step?
                        n = math.floor((p1 - s["a"]) / TWO_PI)
                        a_unw = s["a"] + TWO_PI * n
                        if p0 < a_unw <= p1:
                            act = self._start(leg, ax_i, k, a_unw, y[ax_i], yd[ax_i])
                            switched.append((leg, ax, "discrete"))
                            break
                if act is not None:
                    k, a_unw = act["k"], act["a"]
                    span = segs[k]["b"] - segs[k]["a"]
                    dm = st["dmps"][ax][k]
                    if not act["fixed"]:
                        # no goal was given: it follows the leg's parameters as they are modulated (a clearance
                        # set at foot-off moves the apex of the lift segment that began at the strike)
                        dm.goal = self._segment_goal(leg, ax_i, segs[k])
                    rate = max((p1 - p0) / dt, 1e-9)
                    dm.canonical.x = math.exp(-dm.canonical.alpha_x * max(p0 - a_unw, 0.0) / span)
                    dm.tau = span / rate
                    dm.step(dt)
                    y_new[ax_i], yd_new[ax_i] = dm.y[0], dm.yd[0]
                    if p1 - a_unw >= span - 1e-12:         # segment over
                        if st["want"]:
                            k2 = (k + 1) % len(segs)
                            act = self._start(leg, ax_i, k2, a_unw + span, y_new[ax_i], yd_new[ax_i])
                        else:
                            act = None
                            d.y[ax_i], d.yd[ax_i] = y_new[ax_i], yd_new[ax_i]      # hand back to rhythmic
                            switched.append((leg, ax, "rhythmic"))
                    st["active"][ax] = act
            self.out[leg] = (y_new, yd_new)
        cp = self.rhythmic["cop"]
        cp.step(dt, phase=ph[0])
        self.t += dt
        return {"left": self.out["left"][0], "right": self.out["right"][0], "cop": cp.y.copy(),
                "left_d": self.out["left"][1], "right_d": self.out["right"][1], "phases": ph, "switched": switched,
                "rhythmic": {leg: self.rhythmic[f"{leg}_foot"].y.copy() for leg in LEG_NAMES}}

    def _start(self, leg, ax_i, k, a_unw, y0, yd0) -> dict:
        st = self._legs[leg]
        ax = AXES[ax_i]
        seg = self.discrete[ax][k]
        g = st["goals"].pop((ax, seg["name"]), None)
        fixed = g is not None
        g = float(g) if fixed else self._segment_goal(leg, ax_i, seg)
        dm = st["dmps"][ax][k]
        dm.reset(y0=y0, g=g, yd0=yd0)
        st["active"][ax] = {"k": k, "a": a_unw, "fixed": fixed}
        return st["active"][ax]

    def run(self, duration: float, dt: float, events=None) -> dict:
        """Step for ``duration`` [s]; ``events`` {time [s] from now: callable(self)} run before the step after it.

        Returns arrays: t (S+1,), left/right (S+1, 3), left_d/right_d (S+1, 3), cop (S+1, 2), phases (S+1, 2),
        rhythmic_left/right (the rhythmic outputs running in parallel), switches [(step, leg, axis, mode)].
        """
        n = int(round(duration / dt))
        events = sorted((events or {}).items())
        t0 = self.t
        rec = {k: [] for k in ("left", "right", "left_d", "right_d", "cop", "phases", "rhythmic_left",
                               "rhythmic_right")}
        rec["left"].append(self.out["left"][0].copy()); rec["right"].append(self.out["right"][0].copy())
        rec["left_d"].append(self.out["left"][1].copy()); rec["right_d"].append(self.out["right"][1].copy())
        rec["cop"].append(self.rhythmic["cop"].y.copy()); rec["phases"].append(self.osc.phases.copy())
        rec["rhythmic_left"].append(self.rhythmic["left_foot"].y.copy())
        rec["rhythmic_right"].append(self.rhythmic["right_foot"].y.copy())
        switches = []
        for k in range(n):
            while events and events[0][0] <= k * dt + 1e-12:
                events.pop(0)[1](self)
            o = self.step(dt)
            for key in ("left", "right", "left_d", "right_d", "cop", "phases"):
                rec[key].append(np.array(o[key], copy=True))
            rec["rhythmic_left"].append(o["rhythmic"]["left"]); rec["rhythmic_right"].append(o["rhythmic"]["right"])
            switches += [(k + 1, *s) for s in o["switched"]]
        res = {k: np.array(v) for k, v in rec.items()}
        res["t"] = t0 + dt * np.arange(n + 1)
        res["switches"] = switches
        res["dt"] = dt
        return res

    # -- checks -----------------------------------------------------------------------------------------------
    def fit_rms(self, cycles: int = 3) -> dict:
        """RMS [m] per axis of the rhythmic rollout (from the demo's first state) against the training stride."""
        out = {}
        p = self.demo["t"].size
        dt = self.period / p
        for name, demo in (("left_foot", self.demo["left"]), ("cop", self.demo["cop"])):
            d = copy.deepcopy(self.rhythmic[name])
            d.reset(0.0, *self.init_state[name])
            _, y, *_ = d.rollout(dt, cycles * self.period)
            ref = np.vstack([demo] * cycles + [demo[:1]])
            err = np.sqrt(np.mean((y - ref) ** 2, axis=0))
            for a, e in zip(AXES, err):
                out[f"{name}.{a}"] = float(e)
        return out


def measure(res: dict, start: float | None = None, cycles: float | None = None) -> dict:
    """Task parameters measured on a rollout of :meth:`GaitDMP.run` (samples with t >= ``start``, whole cycles).

    step_length = max(x_L - x_R), foot_clearance = mean over feet of max z - min z, hip_height = -mean over feet
    of min z, lateral_offset = mean (y_L - y_R) / 2, cadence = 120 / period of the left z (upward crossings of
    its mean level, linearly interpolated) [steps/min].
    """
    t = res["t"]
    sel = slice(None) if start is None else t >= start - 1e-12
    t, L, R = t[sel], res["left"][sel], res["right"][sel]
    z = L[:, 2]
    lvl = 0.5 * (z.max() + z.min())
    k = np.nonzero((z[:-1] < lvl) & (z[1:] >= lvl))[0]
    tc = t[k] + (lvl - z[k]) / (z[k + 1] - z[k]) * (t[k + 1] - t[k])
    period = float(np.mean(np.diff(tc))) if tc.size >= 2 else np.nan
    if cycles is not None and np.isfinite(period):
        m = t <= t[0] + cycles * period + 1e-12
        t, L, R = t[m], L[m], R[m]
    n = t.size - 1 if t.size > 1 else 1                 # drop the closing sample of the last cycle for means
    return {"step_length": float(np.max(L[:, 0] - R[:, 0])),
            "foot_clearance": float(0.5 * (np.ptp(L[:, 2]) + np.ptp(R[:, 2]))),
            "hip_height": float(-0.5 * (L[:, 2].min() + R[:, 2].min())),
            "lateral_offset": float(np.mean(0.5 * (L[:n, 1] - R[:n, 1]))),
            "cadence": 120.0 / period if np.isfinite(period) else np.nan, "period": period}


def on_ik_clock(cycle_time: float, strikes: np.ndarray, t0: float, time_scale: float) -> tuple[float, np.ndarray]:
    """The plan's cycle time [s] and strike times [s] on the IK's clock: the IK stretches the plan's time
    uniformly where a joint would exceed its velocity limit (``ik.json`` time_scale ``s``,
    ``t = t0 + s (t_plan - t0)``), and feet.npz is sampled on the stretched clock."""
    return cycle_time * time_scale, t0 + time_scale * (np.asarray(strikes, float) - t0)


def fit_from_feet(feet: dict, cycle_time: float, left_strikes=None, samples: int = 200, **kw) -> tuple:
    """Fit a :class:`GaitDMP` from a ``feet/1`` artifact's arrays; returns (model, stride)."""
    t = np.asarray(feet["t"], float)
    sup = np.asarray(feet["support"]).astype(str)
    ls = strike_times(t, sup, "left") if left_strikes is None else np.asarray(left_strikes, float)
    rs = strike_times(t, sup, "right")
    stride = steady_stride(t, {"left": feet["left"], "right": feet["right"], "cop": feet["cop"]}, ls, cycle_time,
                           samples=samples, other_strikes=rs)
    model = GaitDMP.fit(stride, cycle_time, **kw)
    # left foot off: the first right-single-support sample after a double support, as a phase after the strike
    i = np.nonzero((sup[1:] == "right") & (sup[:-1] == "double"))[0] + 1
    offs = 0.5 * (t[i] + t[i - 1])
    ph = [TWO_PI * (offs[(offs > s) & (offs < s + cycle_time)][0] - s) / cycle_time for s in stride["strides"]
          if np.any((offs > s) & (offs < s + cycle_time))]
    if ph:
        model.foot_off_phase = float(np.mean(ph))
    return model, stride
