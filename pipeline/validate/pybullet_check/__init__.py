"""Dynamic check of a joint trajectory in PyBullet (DESIGN §8): does the robot walk it, open loop?

:func:`run_check` replays ``q(t)`` (the IK result, Pinocchio free-flyer configurations) on the robot's URDF in a
PyBullet DIRECT-mode world (a plane at z = 0) with joint position servos, and measures what happens. A robot
that falls is a *result* (``fell: True`` and when), never an exception.

Modelling choices
-----------------
- **URDF copy.** The robot's URDF is rewritten into a temporary folder before loading: mesh file names
  (``package://<pkg>/...`` or relative) become absolute paths, links without ``<inertial>`` or with zero mass
  get a tiny mass (:data:`TINY_MASS_KG`, inertia :data:`TINY_INERTIA`) — PyBullet would otherwise give them
  1 kg each (the default robot has 6 such sensor frames: 6 kg of invented mass) —, a link whose inertia tensor
  is not physical (not positive definite, or its principal moments break the triangle inequality: one
  example-robot-data URDF has 0 for its right leg, wrists and neck) gets that of a solid sphere of its mass at
  the density of water (:func:`sphere_inertia`; PyBullet integrated the zeros into a robot that flew off the
  floor in 50 ms, before a step), and, with ``box_soles``, the
  collision geometry of each foot (the link ``[feet].<side>.frame`` of the robot file and every link welded to it
  by fixed joints, e.g. an ankle link carrying the foot mesh) is replaced by one box: the robot file's
  ``[feet] contact_size_m`` (default its support rectangle ``length_m × width_m``; or ``sole_size``),
  :data:`SOLE_THICKNESS_M` thick, its bottom face on the sole plane, centred on the sole frame.
  Measured on the default robot: its four 5 mm contact spheres let the stance foot yaw; a box of the same extent holds.
  A Collada collision mesh whose up axis is not ``Z_UP`` is handed to PyBullet as an OBJ turned to ``Z_UP``
  beside the copy: PyBullet's importer ignores a Collada file's up axis (:mod:`.urdf`).
  Loaded with ``URDF_USE_INERTIA_FROM_FILE``; self-collision off (PyBullet's default).
- **Control.** Every one-DoF joint (legs and locked joints alike) is a PyBullet ``POSITION_CONTROL`` servo
  tracking ``q(t)`` linearly interpolated at the simulation rate, with the feed-forward velocity of the
  trajectory, ``force`` = the URDF effort limit, ``positionGain`` ``kp`` (default 0.1) and ``velocityGain``
  ``kd`` (default 1.0). PyBullet's servo is a velocity constraint ``v* = kp·e_q/Δt + kd·e_v`` solved with a
  torque bound: ``kp = 0.1`` corrects 10 % of a position error per step (a 10 ms time constant at 1 kHz) — a stiff
  servo limited by the motor's effort, like a well-tuned position-controlled humanoid. Open loop: nothing
  corrects the root's drift: no postural feedback, as in the thesis' experiments.
- **Time.** ``dt`` = 1 ms physics and control step (``numSubSteps`` = ``substeps`` inside it),
  ``solver_iterations`` = 100 (PyBullet's default is 50), gravity 9.81. The first pose is held ``settle_s``
  (0.5 s) before the trajectory starts; every time reported is trajectory time (``t - t[0]``), settling excluded.
- **Contact.** Lateral friction ``friction`` (1.0) on the plane and the robot, no rolling friction; the feet get
  the torsional friction of their loaded sole patch, ``spinningFriction = friction ×`` :func:`patch_radius`
  (PyBullet's few contact points alone let the stance foot yaw). Every link of a foot counts as that foot.
  The world is set up by :func:`sim_world` (also for callers that drive the robot themselves).
- **Fall.** The rule of :mod:`pipeline.validate.fall` (shared with the online controller's runs), with
  :data:`AFTER_FALL_S` = 0.2 s simulated after it.

Modules: ``urdf`` (the simulation copy of the URDF), ``world`` (:class:`SimWorld`, :func:`sim_world`,
:func:`patch_radius`), ``check`` (:func:`run_check`, in steps: trajectory, servos, settling, simulation,
measurements).

Measurements (keys of the returned dict; SI units, angles in degrees where the key says ``_deg``)
-------------------------------------------------------------------------------------------------
``fell``, ``fall_time_s``, ``fall_reason``
    Fall: pelvis height below 50 % of its height after settling, trunk (root frame z axis) tilt above 45°, or a
    link other than the feet touching the plane. ``fall_time_s`` is trajectory time, ``None`` if upright.
``duration_s``, ``simulated_s``
    Length of the trajectory, and how much of it was simulated (up to the fall + :data:`AFTER_FALL_S`).
``distance_m``, ``plan_distance_m``, ``distance_ratio``, ``mean_speed_mps``, ``plan_speed_mps``
    Horizontal root displacement from the trajectory start to its end (or to the fall), the plan's, their ratio,
    and both divided by the time elapsed. ``root_err_rms_m``, ``root_err_final_m``: horizontal distance between
    the simulated and planned root, RMS and at the end.
``pelvis_height_m`` (after settling), ``pelvis_height_min_m``, ``pelvis_height_final_m``, ``tilt_max_deg``
``cop_rms_m``, ``cop_max_m``, ``cop_rms_filtered_m``, ``cop_samples``
    CoP of the foot contact forces with the plane (normal-force weighted contact points, impulses averaged over
    ``cop_window_s``) against ``cop_ref`` (``[N, 2]`` at ``t``, interpolated), over the steps where the feet carry
    ≥ 20 % of the weight; ``cop_rms_filtered_m`` after a :data:`COP_LOWPASS_HZ` zero-lag low-pass of both;
    ``None`` without ``cop_ref``.
``slip``, ``slip_max_m``, ``slip_yaw_max_deg``
    One entry per stance (a foot's contiguous on-floor interval of ``support``, ``[N]`` of ``"left"``, ``"right"``,
    ``"double"``; without it, contiguous intervals where the foot carries ≥ 5 % of the weight): side, start and
    end [s], the largest horizontal displacement [m] and yaw change [deg] of the sole from the interval's start.
``tracking_rms_rad``, ``tracking_max_rad``, ``tracking_leg_rms_rad``
    Joint position error (commanded − simulated), RMS over joints and steps, worst sample, legs only RMS.
``saturation_fraction``, ``saturated_joints``
    Share of (joint, step) samples at ≥ 99 % of the effort limit; the joints that saturate at all (name → share).
``realtime_factor``, ``wall_s``
    Simulated seconds per wall-clock second, and the wall time of the run.
``settings``
    The modelling parameters used (for the report).
``series``
    Time series every ``record_every`` steps: ``t``, ``root``, ``root_plan``, ``root_rpy_deg``, ``cop``,
    ``cop_ref``, ``fz_n``, ``fz_bw`` (left, right), ``sole`` (x, y, yaw per foot), ``support`` (when given),
    ``q`` (the simulated robot as Pinocchio configurations: free flyer of the base link, then the joints).
"""
from __future__ import annotations

from pipeline.validate.fall import FALL_HEIGHT_RATIO, FALL_TILT_DEG
from pipeline.validate.pybullet_check.check import AFTER_FALL_S, COP_LOWPASS_HZ, run_check
from pipeline.validate.pybullet_check.urdf import (SIDES, SOLE_THICKNESS_M, SPHERE_DENSITY, TINY_INERTIA,
                                                   TINY_MASS_KG, _sole_local, sphere_inertia, write_sim_urdf)
from pipeline.validate.pybullet_check.world import SimWorld, _se3, patch_radius, sim_world

__all__ = ["AFTER_FALL_S", "COP_LOWPASS_HZ", "FALL_HEIGHT_RATIO", "FALL_TILT_DEG", "SIDES", "SOLE_THICKNESS_M",
           "SPHERE_DENSITY", "TINY_INERTIA", "TINY_MASS_KG", "SimWorld", "_se3", "_sole_local", "patch_radius",
           "run_check", "sim_world", "sphere_inertia", "write_sim_urdf"]
