"""control_msgs actions <-> the robot package's plans and gripper positions.

The action classes are passed in (``control_msgs.action.FollowJointTrajectory`` and the
gripper actions), so this module imports no control_msgs itself: the nodes decide whether
control_msgs is installed. Goals carry only a :class:`~tref6_ros.robot.trajectory.ValidatedPlan`
(through :func:`msg_adapters.trajectory.plan_to_joint_trajectory`); goals received by a server
become unvalidated plans for it to check.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from msg_adapters.time import duration_msg
from msg_adapters.trajectory import joint_trajectory_to_plan, plan_to_joint_trajectory
from msg_adapters.types import RCLPY

PARALLEL = "parallel"
GRIPPER_COMMAND = "gripper_command"


def trajectory_goal(action: Any, plan: Any) -> Any:
    """A ``FollowJointTrajectory`` goal executing the validated ``plan``."""
    return action.Goal(trajectory=plan_to_joint_trajectory(plan))


def goal_to_plan(goal: Any) -> Any:
    """The (unvalidated) plan of a ``FollowJointTrajectory`` goal.

    Raises
    ------
    ValueError
        If the goal carries a multi-DOF trajectory (the Gen3 has no such joints) or its
        points disagree on their optional fields.
    """
    if len(goal.multi_dof_trajectory.points) or len(goal.multi_dof_trajectory.joint_names):
        raise ValueError("multi_dof_trajectory must be empty (the arm has no multi-DOF joints)")
    return joint_trajectory_to_plan(goal.trajectory)


def trajectory_feedback(action: Any, names: Sequence[str], desired: tuple[Any, Any],
                        actual: tuple[Any, Any], stamp: Any, elapsed: float) -> Any:
    """A ``FollowJointTrajectory`` feedback: desired and actual (positions, velocities), error.

    ``elapsed`` (s since the goal started) is each point's ``time_from_start``.
    """
    def point(q: Any, qd: Any) -> Any:
        return RCLPY.new("trajectory_msgs/msg/JointTrajectoryPoint",
                         positions=np.asarray(q, dtype=np.float64),
                         velocities=np.asarray(qd, dtype=np.float64),
                         time_from_start=duration_msg(elapsed))

    error = (np.asarray(desired[0]) - actual[0], np.asarray(desired[1]) - actual[1])
    feedback = action.Feedback(joint_names=list(names), desired=point(*desired),
                               actual=point(*actual), error=point(*error))
    feedback.header.stamp = stamp
    return feedback


def gripper_kind(action: Any) -> str:
    """``'parallel'`` (ParallelGripperCommand) or ``'gripper_command'`` (GripperCommand)."""
    command = action.Goal.get_fields_and_field_types()["command"]
    if command == "sensor_msgs/JointState":
        return PARALLEL
    if command == "control_msgs/GripperCommand":
        return GRIPPER_COMMAND
    raise ValueError(f"{action.__name__} is not a gripper action (command is {command})")


def gripper_goal(action: Any, position: float, joint: str, max_effort: float = 0.0) -> Any:
    """A gripper goal moving ``joint`` to ``position`` (rad; 0.0 open .. 0.8 closed).

    ParallelGripperCommand names the joint; GripperCommand carries the position alone (and
    ``max_effort``, N; 0 lets the controller use its own limit).
    """
    goal = action.Goal()
    if gripper_kind(action) == PARALLEL:
        goal.command.name = [joint]
        goal.command.position = [float(position)]
    else:
        goal.command.position = float(position)
        goal.command.max_effort = float(max_effort)
    return goal


def gripper_goal_position(goal: Any, joint: str) -> float:
    """The position a ParallelGripperCommand goal asks of ``joint``.

    Raises
    ------
    ValueError
        If the goal does not name ``joint`` exactly once with one position.
    """
    names = list(goal.command.name)
    positions = list(goal.command.position)
    if names != [joint] or len(positions) != 1:
        raise ValueError(f"the command must name {joint!r} once with one position; got names "
                         f"{names}, positions {positions}")
    return float(positions[0])


def gripper_state(msg: Any, joint: str, position: float, stamp: Any,
                  reached: bool | None = None) -> Any:
    """Fill a ParallelGripperCommand result or feedback ``msg`` with the joint's state."""
    msg.state.header.stamp = stamp
    msg.state.name = [joint]
    msg.state.position = [float(position)]
    if reached is not None:
        msg.reached_goal = bool(reached)
    return msg


def gripper_reached(result: Any) -> tuple[bool, float | None]:
    """``(reached_goal, position)`` of either gripper action's result (position may be None)."""
    state = getattr(result, "state", None)
    if state is not None:  # ParallelGripperCommand
        position = float(state.position[0]) if len(state.position) else None
    else:
        position = float(result.position)
    return bool(result.reached_goal), position
