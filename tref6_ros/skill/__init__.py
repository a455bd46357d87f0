"""Skills: learn DMPs of one demonstration in its task frame and replay them in new scenes.

``Skill.learn(demo, frame)`` and ``skill.generalize(new_frame, start_pose)`` are the public API
(other tools call them); ``skill.baseline(start_pose, task_start)`` is the paper's baseline DMP.
"""

from tref6_ros.skill.skill import Skill
from tref6_ros.skill.trajectory import Demonstration, PoseTrajectory

__all__ = ["Demonstration", "PoseTrajectory", "Skill"]
