"""Checking the robot (DESIGN §8): kinematic replay of a joint trajectory — foot error, slip, penetration, joint
limits, multibody ZMP against the support polygon — and snapshot figures (thesis ch. 6.4, Figs. 6.7/6.9).

Units SI throughout (lengths [m], angles [rad], time [s]); world frame x forward, y left, z up, floor z = 0.
"""
from pipeline.validate.replay import (CONTACT_TOL_M, ReplayError, draw_snapshots, joint_velocities,
                                      read_joints_csv, replay_metrics, summary, support_margin)

__all__ = ["CONTACT_TOL_M", "ReplayError", "draw_snapshots", "joint_velocities", "read_joints_csv",
           "replay_metrics", "summary", "support_margin"]
