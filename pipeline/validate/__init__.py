"""Checking the robot (DESIGN §8): kinematic replay of a joint trajectory — foot error, slip, penetration, joint
limits, multibody ZMP against the support polygon — and snapshot figures (thesis ch. 6.4, Figs. 6.7/6.9).

Modules: ``generate`` (DMP rollout → world targets → LIPM → IK, ch. 6.1.2), ``multibody`` (the full model's
ZMP), ``replay``, ``animation`` (GIF), ``pybullet_check`` (the dynamic check and its world), ``sweep``
(Table 6-1).

Units SI throughout (lengths [m], angles [rad], time [s]); world frame x forward, y left, z up, floor z = 0.
"""
from pipeline.validate.replay import (CONTACT_TOL_M, ReplayError, draw_snapshots, joint_velocities,
                                      read_joints_csv, replay_metrics, summary, support_margin)

__all__ = ["CONTACT_TOL_M", "ReplayError", "draw_snapshots", "joint_velocities", "read_joints_csv",
           "replay_metrics", "summary", "support_margin"]
