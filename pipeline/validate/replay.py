"""Kinematic replay of a joint trajectory on the robot model (DESIGN §8, thesis ch. 6.4, Figs. 6.7/6.9).

:func:`replay_metrics` takes the configurations the IK produced (``processed/robots/<robot>/joints.csv``, read
with :func:`read_joints_csv`, or ``IKResult.q``) and measures, by forward kinematics of the *full* Pinocchio
model, what a robot executing them would do: foot position error against the plan, stance-foot slip, ground
penetration of the sole corners, joint position and velocity limit violations, the ZMP of the multibody model
and its margin to the support polygon, swing-foot clearance. :func:`draw_snapshots` draws stick-figure snapshots
side by side, like the thesis' Figs. 6.7 and 6.9.

Notation and units
------------------
World frame of DESIGN §3 (x forward, y left, z up, floor z = 0); lengths [m], angles [rad], time [s]. ``q``
``[N, nq]`` are Pinocchio configurations (free-flyer first: position, quaternion x, y, z, w). ``m`` the total
mass [kg], ``g`` = 9.81 m/s² (``model.gravity``), ``c`` the whole-body CoM, ``L_G`` the angular momentum about
the CoM (world axes).

Velocities and accelerations (finite differences on the configuration manifold)
-------------------------------------------------------------------------------
With ``d⁺_k = pin.difference(q_k, q_k+1)`` and ``d⁻_k = pin.difference(q_k, q_k-1)`` (both tangent vectors at
``q_k``, so the free-flyer part is the SE(3) log in the root's local frame, Pinocchio's ``v`` convention):
``v_k = (d⁺_k − d⁻_k) / 2Δt`` and ``a_k = (d⁺_k + d⁻_k) / Δt²`` (second-order accurate; with
``log(exp(φ))`` the Lie-bracket term of the second derivative vanishes). At the two ends, ``v`` is the one-sided
difference and ``a`` is copied from the neighbouring sample.

Multibody ZMP
-------------
Newton-Euler for the whole robot, with ``f`` the sum of the contact forces and ``n_O`` their moment about the
world origin O: ``ḣ = m c̈ = f + m g⃗`` (``g⃗ = (0, 0, −g)``) and ``L̇_O = n_O + c × m g⃗``, where
``L_O = L_G + c × m ċ`` so ``L̇_O = L̇_G + c × m c̈``. The ZMP ``p`` is the point of the floor (``p_z = 0``) where
the contact wrench has no horizontal moment: ``n_O = p × f + τ_z e_z``. Its x and y components give

    p_x = −n_O,y / f_z,   p_y = n_O,x / f_z,   with  f = m (c̈ + g e_z),  n_O = L̇_G + c × f,

that is ``p_x = c_x − c_z c̈_x / (c̈_z + g) − L̇_G,y / (m (c̈_z + g))`` and
``p_y = c_y − c_z c̈_y / (c̈_z + g) + L̇_G,x / (m (c̈_z + g))`` (e.g. Kajita et al., *Introduction to Humanoid
Robotics*, 2014, eq. 3.48 / Sugihara 2009). ``m c̈`` and ``L̇_G`` are the linear and angular parts of
``pin.computeCentroidalMomentumTimeVariation(model, data, q, v, a)`` (``data.dhg``, the rate of the centroidal
momentum, world axes at the CoM). For a static posture (``v = a = 0``) ``p`` is exactly the CoM's ground
projection. ``f_z ≤ 0`` (the robot would be in free fall) gives NaN.

Support polygon margin: the signed distance from the ZMP to the convex hull of the rectangles of the feet on the
floor (their current placements), positive inside (distance to the nearest edge), negative outside (distance to
the polygon).

Pitfall: Pinocchio's dynamics algorithms do not refresh ``data.oMf`` (nor ``data.oMi``, in their forms without
``q``); here every sample runs ``pin.computeCentroidalMomentumTimeVariation(model, data, q, v, a)``, which runs the
forward kinematics of (q, v, a) itself, then ``pin.updateFramePlacement`` of the two soles, on a private
``model.createData()``, in one pass over the samples (:func:`pipeline.transfer.multibody.multibody_zmp`).
The support polygons and their margins are computed for all samples at once (:func:`support_margins`).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin

from pipeline.io.robot_files import read_joints_csv  # noqa: F401  (the joints CSV lives with its writer)
from pipeline.errors import PipelineError
from pipeline.runs import run_list
from pipeline.transfer.ik import IKTargets
from pipeline.transfer.torque import feet_on_floor
from pipeline.transfer.multibody import joint_velocities, multibody_zmp
from pipeline.transfer.robot import SIDES, Robot

__all__ = ["ReplayError", "replay_metrics", "read_joints_csv", "support_margin", "support_margins", "joint_velocities",
           "draw_snapshots", "summary", "CONTACT_TOL_M"]

FLOOR_BAND_M = 5e-5   # a sole this close to the floor (its lowest corner) must be at rest: it touches it
CONTACT_TOL_M = 1e-3  # a foot counts as on the floor (when no support is given) if all its corners are below this
_LIMIT_TOL = 1e-9     # [rad] slack on position limits (a value written exactly at a limit is no violation)


class ReplayError(PipelineError):
    """The trajectory handed to the replay is malformed (shapes, times, support labels)."""

    def __init__(self, problem: str):
        super().__init__(None, problem)


def walk_targets(w: dict) -> IKTargets:
    """The walk's IK targets (world feet, flat soles heading +x, the filtered CoG, the support)."""
    zero = np.zeros(len(w["t"]))
    return IKTargets(t=w["t"], left_foot=w["left"], right_foot=w["right"], left_yaw=zero, right_yaw=zero,
                     cog_xy=w["cog_xy"], cog_z=w["cog_z"], support=w["support"])


def support_margin(point: np.ndarray, polygon: np.ndarray) -> float:
    """Signed distance [m] of a 2-D point to a convex counter-clockwise polygon: positive inside, negative outside."""
    p = np.asarray(point, dtype=float)[:2]
    P = np.asarray(polygon, dtype=float)
    if not np.all(np.isfinite(p)) or len(P) < 3:
        return float("nan")
    A, B = P, np.roll(P, -1, axis=0)
    E = B - A
    L = np.linalg.norm(E, axis=1)
    inward = np.column_stack([-E[:, 1], E[:, 0]]) / L[:, None]  # left normal of a CCW edge
    d_line = np.einsum("ij,ij->i", p - A, inward)
    if np.all(d_line >= 0):
        return float(d_line.min())
    tt = np.clip(np.einsum("ij,ij->i", p - A, E) / L**2, 0.0, 1.0)
    return -float(np.min(np.linalg.norm(A + tt[:, None] * E - p, axis=1)))


def support_margins(points: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """:func:`support_margin` of many points at once: ``[N]`` signed distances [m] of ``points`` ``[N, 2]`` to the
    convex hulls of ``corners`` ``[N, P, 2]`` (one point set per row), positive inside.

    The hull's edges are the ordered pairs of corners (i, j) with every corner on the left of i → j or on its
    line (cross product ≥ −1e-12 · |ij|², which keeps collinear corners on an edge: they give the same line and
    the same segments). Inside, the distance is the smallest distance to an edge's line, outside the smallest
    distance to an edge's segment, computed as :func:`support_margin` does on the hull of
    :func:`pipeline.transfer.robot._convex_hull`. NaN where fewer than three corners span a polygon or the point
    is not finite.
    """
    points = np.asarray(points, dtype=float)
    corners = np.asarray(corners, dtype=float)
    n, P = corners.shape[:2]
    out = np.empty(n)
    chunk = min(n, _CHUNK)
    work = (np.empty((P, P, P, chunk)), np.empty((P, P, P, chunk)), np.empty((P, P, P, chunk), dtype=bool))
    for k in range(0, n, chunk):      # work arrays [P, P, P, chunk], reused: bounded memory, no page faults
        out[k:k + chunk] = _margins(points[k:k + chunk, :2], corners[k:k + chunk], work)
    return out


_CHUNK = 128


def _margins(p, C, work):
    # every array has the frames last (long contiguous inner loops): x[i, n], E[i, j, n], side[i, j, k, n]
    n = len(p)
    M, side, ok3 = (w[..., :n] for w in work)
    Cx, Cy = np.ascontiguousarray(C[:, :, 0].T), np.ascontiguousarray(C[:, :, 1].T)   # [P, N]
    px, py = p[:, 0], p[:, 1]
    Ex, Ey = Cx[None, :, :] - Cx[:, None, :], Cy[None, :, :] - Cy[:, None, :]        # edge i → j: C_j - C_i
    L2 = Ex * Ex + Ey * Ey
    # corner k against edge i → j: cross(C_j - C_i, C_k - C_i) = M[i, j, k] - M[i, k, j], M = E_x,ij E_y,ik
    np.multiply(Ex[:, :, None, :], Ey[:, None, :, :], out=M)
    np.subtract(M, M.transpose(0, 2, 1, 3), out=side)
    np.greater_equal(side, -1e-12 * L2[:, :, None, :], out=ok3)
    edge = ok3.all(axis=2) & (L2 > 0)                                                   # [P, P, N]
    ax, ay = px - Cx[:, None, :], py - Cy[:, None, :]                                   # point from C_i
    with np.errstate(divide="ignore", invalid="ignore"):
        L = np.sqrt(L2)
        d_line = ax * (-Ey / L) + ay * (Ex / L)
        tt = np.clip((ax * Ex + ay * Ey) / L**2, 0.0, 1.0)
        sx, sy = Cx[:, None, :] + tt * Ex - px, Cy[:, None, :] + tt * Ey - py
        d_seg = np.sqrt(sx * sx + sy * sy)
    inside = np.all(~edge | (d_line >= 0), axis=(0, 1))
    m_in = np.where(edge, d_line, np.inf).min(axis=(0, 1))
    m_out = -np.where(edge, d_seg, np.inf).min(axis=(0, 1))
    ok = (edge.sum(axis=(0, 1)) >= 3) & np.isfinite(px) & np.isfinite(py)
    return np.where(ok, np.where(inside, m_in, m_out), np.nan)


# ------------------------------------------------------------------------------------------------ metrics
def replay_metrics(robot: Robot, t: np.ndarray, q: np.ndarray, targets=None, support=None) -> dict:
    """Replay a joint trajectory on the robot model and measure it (DESIGN §8).

    Parameters
    ----------
    robot
        The robot (:func:`pipeline.transfer.robot.load_robot`).
    t, q
        Sample times [s] ``[N]`` (uniform step) and full-model configurations ``[N, nq]``.
    targets
        Optional :class:`pipeline.transfer.ik.IKTargets` with the same ``N``: the planned sole centres and yaws
        (foot error) and, unless ``support`` is given, the support phases.
    support
        Optional ``[N]`` ``"left"``/``"right"``/``"double"``: which feet are on the floor. Without it (and without
        targets) a foot is on the floor where all its sole corners are below :data:`CONTACT_TOL_M`; the slip
        then includes the first/last millimetre of each swing (a planned swing foot already moves there), so
        pass the plan's support for a strict slip check.

    Returns
    -------
    dict
        Scalars (worst over the trajectory) and per-sample arrays:

        - ``foot_pos_err_m`` / ``foot_ori_err_deg``: largest sole-centre distance / rotation to the target
          (NaN without targets); ``foot_pos_err`` ``[N, 2]`` per frame (left, right).
        - ``slip_m``: largest displacement of a foot from where its contact began, over all contacts;
          ``contacts``: one dict per contact (``side``, ``start``, ``stop`` frame indices, ``t0``, ``t1``,
          ``slip_m``, ``yaw_slip_deg``).
        - ``min_corner_z_m``, ``penetration_m`` (= max(0, −min z)): lowest sole corner over all frames.
        - ``position_limit_violations`` (count of (frame, joint) pairs outside ``[lower, upper]``),
          ``position_limit_margin_rad`` (smallest distance to a limit, negative = violation) and
          ``position_limit_joint``; the same for velocity (``velocity_limit_*``, margin in rad/s, ``|v|`` against
          ``model.velocityLimit``).
        - ``zmp`` ``[N, 2]``, ``com`` ``[N, 3]``, ``zmp_margin`` ``[N]`` (signed distance to the support polygon,
          positive inside), ``zmp_margin_min_m`` and ``zmp_outside_frames``.
        - ``sole_floor_speed`` ``[N, 2]``: each sole's speed where its lowest corner is within
          :data:`FLOOR_BAND_M` of the floor (0 elsewhere), the larger of the two one-sided differences;
          ``sole_floor_speed_max_mps`` its largest, with ``sole_floor_speed_side`` and ``_t_s``.
        - ``swing_clearance``: one dict per swing (``side``, ``start``, ``stop``, ``max_sole_z_m``);
          ``swing_clearance_min_m``: the lowest of those maxima (NaN without swings).
        - ``on_floor`` ``[N, 2]`` bool, ``t``, ``n_frames``; ``v``, ``a`` ``[N, nv]`` the joint velocities and
          accelerations (central differences, :func:`pipeline.transfer.multibody.joint_velocities`).
    """
    model = robot.model
    t = np.asarray(t, dtype=float)
    q = np.asarray(q, dtype=float)
    n = t.size
    if t.ndim != 1 or n < 2 or q.shape != (n, model.nq):
        raise ReplayError(f"replay: t must be [N ≥ 2] and q [N, {model.nq}], got {t.shape} and {q.shape}")
    dt = float((t[-1] - t[0]) / (n - 1))
    if not dt > 0 or np.max(np.abs(np.diff(t) - dt)) > 1e-6 * max(dt, 1e-12) + 1e-9:
        raise ReplayError("replay: t must be increasing with a uniform step")
    if targets is not None and targets.n != n:
        raise ReplayError(f"replay: targets have {targets.n} frames, the trajectory {n}")
    if support is None and targets is not None:
        support = targets.support
    fids = [robot.sole_frame_ids[s] for s in SIDES]
    local = np.column_stack([robot.foot_polygon, np.zeros(4)])  # corners in the sole frame
    mb = multibody_zmp(model, q, dt, frames=fids)
    v, com, zmp = mb["v"], mb["com"], mb["zmp"]
    sole_p = mb["frames"][:, :, :3, 3]          # [N, 2, 3] sole centres (left, right)
    sole_R = mb["frames"][:, :, :3, :3]         # [N, 2, 3, 3] sole orientations

    corners = np.einsum("nsij,cj->nsci", sole_R, local) + sole_p[:, :, None, :]  # [N, 2, 4, 3]
    if support is None:
        on = np.all(corners[..., 2] < CONTACT_TOL_M, axis=2)
        # both feet up would leave no polygon: keep whichever foot is lower
        up = ~on.any(axis=1)
        on[up, np.argmin(corners[up, :, :, 2].min(axis=2), axis=1)] = True
        support_arr = np.where(on[:, 0] & on[:, 1], "double", np.where(on[:, 0], "left", "right"))
    else:
        support_arr = np.asarray(support).astype(str)
        if support_arr.shape != (n,) or not np.all(np.isin(support_arr, ("left", "right", "double"))):
            raise ReplayError("replay: support must be [N] of 'left', 'right', 'double'")
        on = feet_on_floor(support_arr)

    out: dict = {"t": t, "n_frames": n, "dt_s": dt, "on_floor": on, "support": support_arr,
                 "sole_pos": sole_p, "com": com, "zmp": zmp}
    out.update(gait_orientation(sole_p, sole_R))

    # --- foot error against the plan
    if targets is not None:
        tgt = np.stack([targets.left_foot, targets.right_foot], axis=1)
        yaw = np.stack([targets.left_yaw, targets.right_yaw], axis=1)
        pos_err = np.linalg.norm(sole_p - tgt, axis=2)
        cy, sy = np.cos(yaw), np.sin(yaw)
        Rd = np.zeros((n, 2, 3, 3))
        Rd[..., 0, 0], Rd[..., 0, 1], Rd[..., 1, 0], Rd[..., 1, 1], Rd[..., 2, 2] = cy, -sy, sy, cy, 1.0
        tr = np.einsum("nsij,nsij->ns", Rd, sole_R)  # trace(Rdᵀ R)
        ori_err = np.arccos(np.clip((tr - 1) / 2, -1.0, 1.0))
        out.update(foot_pos_err=pos_err, foot_ori_err=ori_err, foot_pos_err_m=float(pos_err.max()),
                   foot_ori_err_deg=float(np.degrees(ori_err.max())))
    else:
        out.update(foot_pos_err=None, foot_ori_err=None, foot_pos_err_m=float("nan"),
                   foot_ori_err_deg=float("nan"))

    # --- stance slip and swing clearance
    heading = np.arctan2(sole_R[..., 1, 0], sole_R[..., 0, 0])
    contacts, swings = [], []
    for i, s in enumerate(SIDES):
        for k0, k1 in run_list(on[:, i]):
            d = np.linalg.norm(sole_p[k0:k1, i] - sole_p[k0, i], axis=1)
            dy = np.abs(np.angle(np.exp(1j * (heading[k0:k1, i] - heading[k0, i]))))
            contacts.append({"side": s, "start": k0, "stop": k1, "t0": float(t[k0]), "t1": float(t[k1 - 1]),
                             "slip_m": float(d.max()), "yaw_slip_deg": float(np.degrees(dy.max()))})
        for k0, k1 in run_list(~on[:, i]):
            swings.append({"side": s, "start": k0, "stop": k1, "t0": float(t[k0]), "t1": float(t[k1 - 1]),
                           "max_sole_z_m": float(sole_p[k0:k1, i, 2].max())})
    contacts.sort(key=lambda c: c["start"])
    swings.sort(key=lambda c: c["start"])
    out.update(contacts=contacts, slip_m=max((c["slip_m"] for c in contacts), default=0.0),
               swing_clearance=swings,
               swing_clearance_min_m=min((s["max_sole_z_m"] for s in swings), default=float("nan")))

    # --- the soles at the floor: at rest wherever they are within FLOOR_BAND_M of it (a swing leaves and
    # reaches the floor at rest); the speed of a frame is the larger of its two one-sided differences
    step = np.linalg.norm(np.diff(sole_p, axis=0), axis=2) / dt          # [N-1, 2]
    speed = np.maximum(np.vstack([step[:1], step]), np.vstack([step, step[-1:]]))
    near = corners[..., 2].min(axis=2) <= FLOOR_BAND_M
    at_floor = np.where(near, speed, 0.0)
    kf, sf = np.unravel_index(int(np.argmax(at_floor)), at_floor.shape)
    out.update(sole_floor_speed=at_floor, sole_floor_speed_max_mps=float(at_floor[kf, sf]),
               sole_floor_speed_side=SIDES[sf], sole_floor_speed_t_s=float(t[kf]))

    # --- ground penetration
    zmin = float(corners[..., 2].min())
    out.update(min_corner_z_m=zmin, penetration_m=max(0.0, -zmin))

    # --- joint limits (1-DoF joints with finite limits; the free-flyer has none)
    qi, vi, names = [], [], []
    for j in range(2, model.njoints):
        jm = model.joints[j]
        if jm.nq == 1:
            qi.append(jm.idx_q), vi.append(jm.idx_v), names.append(model.names[j])
    qi, vi = np.array(qi, dtype=int), np.array(vi, dtype=int)
    lo, hi = model.lowerPositionLimit[qi], model.upperPositionLimit[qi]
    bounded = np.isfinite(lo) & np.isfinite(hi) & (lo <= hi)
    pm = np.minimum(q[:, qi] - lo, hi - q[:, qi])[:, bounded]
    pj = np.array(names)[bounded]
    vl = model.velocityLimit[vi]
    vb = np.isfinite(vl) & (vl > 0)
    vm = (vl - np.abs(v[:, vi]))[:, vb]
    vj = np.array(names)[vb]
    for key, M, J, tol in (("position", pm, pj, _LIMIT_TOL), ("velocity", vm, vj, 0.0)):
        if M.size:
            k, jj = np.unravel_index(int(np.argmin(M)), M.shape)
            out.update({f"{key}_limit_violations": int((M < -tol).sum()),
                        f"{key}_limit_margin": float(M[k, jj]), f"{key}_limit_joint": str(J[jj]),
                        f"{key}_limit_frame": int(k)})
        else:
            out.update({f"{key}_limit_violations": 0, f"{key}_limit_margin": float("inf"),
                        f"{key}_limit_joint": "", f"{key}_limit_frame": -1})
    out["position_limit_margin_rad"] = out.pop("position_limit_margin")
    out["velocity_limit_margin_rad_s"] = out.pop("velocity_limit_margin")
    out["v"], out["a"] = v, mb["a"]

    # --- ZMP margin to the support polygon of the feet on the floor
    margin = np.full(n, np.nan)
    xy = corners[..., :2]                          # [N, 2, 4, 2]
    for feet in ([True, False], [False, True], [True, True]):   # frames on the left, right, both feet
        rows = np.flatnonzero(np.all(on == feet, axis=1))
        if rows.size:
            margin[rows] = support_margins(zmp[rows], xy[rows][:, feet].reshape(rows.size, -1, 2))
    out.update(zmp_margin=margin, zmp_margin_min_m=float(np.nanmin(margin)) if np.isfinite(margin).any() else
               float("nan"), zmp_outside_frames=int(np.sum(~(margin > 0))))
    return out


def gait_orientation(sole_p: np.ndarray, sole_R: np.ndarray) -> dict:
    """Whether a walk goes where its feet point, with the left foot on the left: ``forward_progress_m``, the soles'
    midpoint's travel from the first frame to the last along the feet's mean forward axis (sole frames' x) at the
    first frame [m], and ``feet_lateral_gap_min_m``, the least lateral distance of the left sole's centre from
    the right's along the feet's mean left axis (sole frames' y) over the frames [m], with
    ``feet_crossed_frames``, the frames where it is not positive. A robot whose root frame is read with the wrong
    axes turns its whole gait (a walk backward on crossed legs), which the ZMP criterion alone does not see.
    ``sole_p`` [N, 2, 3] and ``sole_R`` [N, 2, 3, 3]: the soles' world placements (left, right)."""
    fwd = sole_R[:, :, :2, 0].sum(axis=1)              # [N, 2] the two feet's forward axes, in the floor plane
    lat = sole_R[:, :, :2, 1].sum(axis=1)
    f0 = fwd[0] / max(float(np.linalg.norm(fwd[0])), 1e-12)
    lat = lat / np.maximum(np.linalg.norm(lat, axis=1, keepdims=True), 1e-12)
    mid = sole_p[:, :, :2].mean(axis=1)
    gap = np.einsum("ni,ni->n", sole_p[:, 0, :2] - sole_p[:, 1, :2], lat)
    return {"forward_progress_m": float((mid[-1] - mid[0]) @ f0), "feet_lateral_gap_min_m": float(gap.min()),
            "feet_crossed_frames": int(np.sum(~(gap > 0)))}


def summary(metrics: dict) -> dict:
    """The scalar entries of :func:`replay_metrics`' result (for a JSON report)."""
    keep = (int, float, str)
    return {k: v for k, v in metrics.items() if isinstance(v, keep) and not isinstance(v, bool)}



# ------------------------------------------------------------------------------------------------ snapshots
def _skeleton(robot: Robot, data: pin.Data, q: np.ndarray) -> tuple[list, dict]:
    """Segments ``[(p_parent, p_child, side)]`` between joint origins (and ankle → sole), and the foot corners."""
    model = robot.model
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    leg_ids = {s: {model.getJointId(n) for n in robot.leg_joints[s]} for s in SIDES}
    segs = []
    for j in range(2, model.njoints):
        p = model.parents[j]
        side = next((s for s in SIDES if j in leg_ids[s]), None)
        segs.append((data.oMi[p].translation.copy(), data.oMi[j].translation.copy(), side))
    local = np.column_stack([robot.foot_polygon, np.zeros(4)])
    feet = {}
    for s in SIDES:
        fid = robot.sole_frame_ids[s]
        M = data.oMf[fid]
        ankle = data.oMi[model.frames[fid].parentJoint].translation.copy()
        segs.append((ankle, M.translation.copy(), s))
        feet[s] = local @ M.rotation.T + M.translation
    return segs, feet


VIEWS = ("side", "front", "oblique")
SIDE_COLOUR = {"left": "tab:blue", "right": "tab:red", None: "0.35"}   # limb colours of the stick figures


def bare_axes(ax, xlim, ylim) -> None:
    """A drawing panel: fixed limits [m], equal scale, no ticks, no frame."""
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    for sp in ax.spines.values():
        sp.set_visible(False)


def view_projection(view: str):
    """World points ``[K, 3]`` → image-plane points ``[K, 2]`` [m]: ``side`` (x, z), ``front`` (−y, z),
    ``oblique`` orthographic from the front-right (azimuth 25°, elevation 15°)."""
    az, el = math.radians(25.0), math.radians(15.0)
    u = np.array([math.sin(az) * math.cos(el), -math.cos(az) * math.cos(el), math.sin(el)])  # toward the camera
    e1 = np.cross([0.0, 0.0, 1.0], u)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(u, e1)
    proj = {"side": lambda P: np.column_stack([P[:, 0], P[:, 2]]),
            "front": lambda P: np.column_stack([-P[:, 1], P[:, 2]]),
            "oblique": lambda P: np.column_stack([P @ e1, P @ e2])}
    if view not in proj:
        raise ValueError(f"view must be one of {', '.join(VIEWS)}")
    return proj[view]


def draw_snapshots(robot: Robot, q_samples, path_png: str | Path, *, times=None, view: str = "oblique",
                   title: str | None = None, dpi: int = 110) -> Path:
    """Stick-figure snapshots of the robot at several configurations, side by side (thesis Figs. 6.7/6.9).

    Each panel shows the segments between the joint origins from forward kinematics (left leg blue, right leg
    red, the rest grey), the feet as their support rectangles (filled) and the floor line. ``view="side"`` is
    the sagittal plane (x, z); ``"oblique"`` (default) is an orthographic view from the front-right (azimuth 25°,
    elevation 15°) above a patch of floor, so that the feet appear as rectangles; ``"front"`` the frontal plane. All panels share one scale; each is
    centred on the robot's root. Written with matplotlib's Agg canvas. Returns the path.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Polygon

    Q = np.atleast_2d(np.asarray(q_samples, dtype=float))
    pr = view_projection(view)
    data = robot.model.createData()
    frames = [_skeleton(robot, data, qk) for qk in Q]
    allpts = np.vstack([np.vstack([pr(np.array([a, b])) for a, b, _ in segs] + [pr(f) for f in feet.values()])
                        for segs, feet in frames])
    centres = [pr(qk[None, :3])[0, 0] for qk in Q]
    if view == "oblique":
        w = robot.foot_length_m * 2.5
        allpts = np.vstack([allpts] + [pr(np.array([[qk[0] + a, qk[1] + b, 0.0] for a in (-w, w) for b in (-w, w)]))
                                       for qk in Q])
    half_w = max(0.6 * robot.height_m * 0.45, max(np.max(np.abs(pr(np.vstack(
        [np.array([a, b]) for a, b, _ in segs] + list(feet.values())))[:, 0] - c)) for (segs, feet), c in
        zip(frames, centres)) * 1.1)
    zlo, zhi = min(-0.02, allpts[:, 1].min() - 0.02), allpts[:, 1].max() + 0.05
    n = len(Q)
    panel_h = 3.2
    panel_w = panel_h * (2 * half_w) / (zhi - zlo)
    fig = Figure(figsize=(max(2.0, panel_w * n + 0.4), panel_h + 0.5))
    FigureCanvasAgg(fig)
    colour = SIDE_COLOUR
    axes = fig.subplots(1, n, squeeze=False)[0]
    for i, (ax, (segs, feet), c) in enumerate(zip(axes, frames, centres)):
        if view == "oblique":  # a patch of floor under the robot
            x0, y0 = Q[i, 0], Q[i, 1]
            w = robot.foot_length_m * 2.5
            ax.add_patch(Polygon(pr(np.array([[x0 - w, y0 - w, 0], [x0 + w, y0 - w, 0], [x0 + w, y0 + w, 0],
                                              [x0 - w, y0 + w, 0]])), closed=True, fc="0.93", ec="0.75", lw=0.6))
        else:
            ax.axhline(0.0, color="0.6", lw=0.8)
        for s in SIDES:
            ax.add_patch(Polygon(pr(feet[s]), closed=True, fc=colour[s], ec="k", lw=0.6, alpha=0.35))
        for a, b, side in segs:
            P = pr(np.array([a, b]))
            ax.plot(P[:, 0], P[:, 1], "-", color=colour[side], lw=1.6, solid_capstyle="round")
            ax.plot(P[1:, 0], P[1:, 1], "o", color=colour[side], ms=2.2)
        bare_axes(ax, (c - half_w, c + half_w), (zlo, zhi))
        if times is not None:
            ax.set_title(f"t = {float(times[i]):.2f} s", fontsize=8)
    if title:
        fig.suptitle(title, fontsize=9)
    fig.subplots_adjust(left=0.01, right=0.99, bottom=0.02, top=0.86 if title else 0.9, wspace=0.02)
    path = Path(path_png)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, format="png", dpi=dpi)
    return path
