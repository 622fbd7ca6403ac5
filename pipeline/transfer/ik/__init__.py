"""Whole-body inverse kinematics with the CoG-Jacobian of embedded motion (DESIGN §6, thesis ch. 6.3, 4.4.2).

Given a walking plan — where each sole is, which feet are on the floor, where the CoG must be (from the LIPM of
ch. 6.2, :func:`pipeline.transfer.lipm.cog_from_cop`) — :func:`solve_ik` finds, frame by frame, the robot
configurations that realise it: the stance foot stays put, the swing foot follows its planned pose, the CoG
follows its trajectory, the trunk stays upright and every locked joint stays at its value. :func:`generic_ik`
solves the same targets with a plain floating-base weighted least-squares IK, as an independent cross-check and
as the benchmark's baseline.

Frames and units
----------------
World frame of DESIGN §3: x forward, y left, z up, floor z = 0; lengths [m], angles [rad], time [s].
Pinocchio conventions (see :mod:`pipeline.transfer.robot`): ``q`` has the free-flyer first (position, then the
unit quaternion x, y, z, w), ``v`` its spatial velocity in the root joint's *local* frame first.

Tasks (the 18 equations per frame, for the 18 active degrees of freedom: free-flyer + 12 leg joints)
--------------------------------------------------------------------------------------------------
- each sole frame (``Robot.sole_frame_ids``): position = the target sole centre, orientation = ``Rz(yaw)``
  (sole flat: roll = pitch = 0, x axis along the heading);
- whole-body CoM: ``(cog_xy, cog_z)`` — the CoG is a 3-D task as in eqs. 6.26-6.29; ``cog_z`` is the CoG height
  of the LIPM plan (``CoGTrajectory.height``), *not* the pelvis height;
- root joint (pelvis) orientation = ``Rz(ψ) R0`` with ``R0`` its orientation in ``Robot.q_nominal`` (upright, a
  pure yaw) and ``ψ`` the circular mean of the two foot yaws ("trunk upright, yaw follows the feet");
- every joint that is not a leg joint is locked at its ``q_nominal`` value: the model is reduced around them
  (``pin.buildReducedModel``), which keeps the whole-body mass and CoM (the locked bodies' inertias are merged
  into their parents).

Parts
-----
- :mod:`.targets`: what the robot must do (:class:`IKTargets`) and the errors (:class:`IKError`,
  :class:`UnreachableError`);
- :mod:`.model`: the reduced 18-DoF model and the helpers both solvers share (base limb, initial guess);
- :mod:`.cog_jacobian`: :func:`solve_ik`, the CoG-Jacobian with embedded motion (thesis eqs. 6.6-6.31; its
  docstring maps the equations to the code);
- :mod:`.generic`: :func:`generic_ik`, the plain weighted least-squares IK (cross-check and benchmark baseline);
- :mod:`.time_scaling`: the uniform slow-down that meets the joint velocity limits (thesis ch. 4.4.2);
- :mod:`.result`: :class:`IKResult`, the failed-frame diagnosis and the assembly of a result;
- :mod:`.example`: :func:`example_walk`, a synthetic plan for tests and benchmarks.

Errors
------
:class:`UnreachableError` (a :class:`PipelineError`) when a frame cannot be solved because a foot target lies
beyond the leg's reach, e.g. ``frame 85 (t = 0.85 s): right foot out of reach: its ankle would be 0.667 m from
the hip, beyond the leg's reach 0.656 m`` (the ankle — the origin of the leg's last joint, fixed in the foot —
at the target sole pose, measured from the hip-pitch joint where the solver gave up; the reach is that distance
with the leg straight); :class:`IKError` for malformed targets or any other frame that does not converge within
:data:`FAIL_POS_M` / :data:`FAIL_ROT_RAD` (the message names the task errors and any joint at a position limit).
Frames that stop short of ``tol`` but within those thresholds are accepted (their errors are in the result).
"""
from pipeline.transfer.ik.cog_jacobian import _embedded_gain, _GainWork, solve_ik
from pipeline.transfer.ik.example import example_walk
from pipeline.transfer.ik.generic import generic_ik
from pipeline.transfer.ik.model import _prepared
from pipeline.transfer.ik.result import IKResult
from pipeline.transfer.ik.targets import (FAIL_POS_M, FAIL_ROT_RAD, STANCE_TOL_M, SUPPORTS, IKError, IKTargets,
                                          UnreachableError)

# the thresholds, and _prepared, _embedded_gain, _GainWork for the tests of the gain, are importable from here too
__all__ = ["FAIL_POS_M", "FAIL_ROT_RAD", "STANCE_TOL_M", "SUPPORTS", "IKError", "IKResult", "IKTargets",
           "UnreachableError", "_GainWork", "_embedded_gain", "_prepared", "example_walk", "generic_ik", "solve_ik"]
