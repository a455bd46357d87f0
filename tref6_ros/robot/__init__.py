"""Kinova Gen3 model, IK and controller-ready joint trajectories (ROS-free core).

The chain for the arm: :func:`cartesian_to_joint` (warm-started IK along a pose trajectory),
:func:`time_parameterize` (timing inside the velocity and acceleration limits), then
``plan.validated()`` (every joint_trajectory_controller acceptance rule plus the joint limits).
Only a :class:`ValidatedPlan` may leave the package for the arm: ``msg_adapters`` converts
those and nothing else into ``trajectory_msgs/JointTrajectory``.
"""

from tref6_ros.robot.cartesian import (
    CartesianReport,
    PlanningStopped,
    cartesian_to_joint,
    check_stop,
)
from tref6_ros.robot.config import RobotConfig, load_robot_config
from tref6_ros.robot.ik import IKResult, UnreachableError
from tref6_ros.robot.limits import JointLimits, default_limits
from tref6_ros.robot.model import (
    ARM_JOINTS,
    BASE_FRAME,
    EE_FRAME,
    NAMED_POSES,
    TOOL_FRAME,
    Gen3,
)
from tref6_ros.robot.timing import time_parameterize
from tref6_ros.robot.trajectory import JointTrajectoryPlan, ValidatedPlan
from tref6_ros.robot.validator import (
    RULES,
    TrajectoryRejected,
    Violation,
    find_violations,
    validate_trajectory,
)

__all__ = [
    "ARM_JOINTS",
    "BASE_FRAME",
    "EE_FRAME",
    "NAMED_POSES",
    "RULES",
    "TOOL_FRAME",
    "CartesianReport",
    "Gen3",
    "IKResult",
    "JointLimits",
    "JointTrajectoryPlan",
    "PlanningStopped",
    "RobotConfig",
    "TrajectoryRejected",
    "UnreachableError",
    "ValidatedPlan",
    "Violation",
    "cartesian_to_joint",
    "check_stop",
    "default_limits",
    "find_violations",
    "load_robot_config",
    "time_parameterize",
    "validate_trajectory",
]
