"""Synthetic kinesthetic demonstrations of the paper's three tasks on the Gen3 (ROS-free).

``make_demo(task, variation="demo", seed=0)`` returns a :class:`DemoRecording`: the tool's
Cartesian :class:`tref6_ros.skill.Demonstration` (``tool_frame`` in ``base_link``, gripper 0
open to 1 closed) and the joint states behind it (every waypoint solved by
``tref6_ros.robot.cartesian_to_joint``), with its phases and the geometry it was built on.
``start_joint_state(task, variation, camera)`` is the arm's joint state at the start of a bag.
Settings are in ``config/demos.yaml``; how each task is shaped is in
:mod:`tref6_ros.sim.demos.tasks`.
"""

from tref6_ros.sim.demos.config import load_demo_config
from tref6_ros.sim.demos.recording import (
    CAMERAS,
    DemoRecording,
    make_demo,
    start_joint_state,
    wrap_joints,
)

__all__ = [
    "CAMERAS",
    "DemoRecording",
    "load_demo_config",
    "make_demo",
    "start_joint_state",
    "wrap_joints",
]
