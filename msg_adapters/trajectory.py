"""The robot package's validated joint plan <-> trajectory_msgs/JointTrajectory.

Only a :class:`tref6_ros.robot.trajectory.ValidatedPlan` (the output of the robot package's
validator, which runs the joint_trajectory_controller's acceptance rules and the joint limits)
becomes a message: anything else is refused, so nothing reaches the arm unchecked. The reverse
conversion gives an *unvalidated* :class:`JointTrajectoryPlan`, e.g. for a stand-in arm that
checks what it receives.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from msg_adapters.header import header_msg
from msg_adapters.time import duration_msg, to_seconds
from msg_adapters.types import RCLPY, MessageFactory


def plan_to_joint_trajectory(
    plan: Any, *, frame_id: str = "", types: MessageFactory = RCLPY
) -> Any:
    """Return the JointTrajectory of a validated plan.

    Parameters
    ----------
    plan
        A ``ValidatedPlan`` from ``JointTrajectoryPlan.validated()``.
    frame_id
        Header frame (the controller ignores it).
    types
        Message factory (rclpy by default).

    Raises
    ------
    TypeError
        If ``plan`` is not a ``ValidatedPlan`` (validate it first).
    """
    from tref6_ros.robot.trajectory import ValidatedPlan

    if not isinstance(plan, ValidatedPlan):
        raise TypeError(
            f"refusing to convert a {type(plan).__name__}: only a ValidatedPlan (from "
            "JointTrajectoryPlan.validated()) becomes a JointTrajectory"
        )
    empty = np.zeros(0)
    points = []
    for i in range(len(plan.times)):
        points.append(
            types.new(
                "trajectory_msgs/msg/JointTrajectoryPoint",
                positions=np.asarray(plan.positions[i], dtype=np.float64),
                velocities=empty if plan.velocities is None else np.asarray(plan.velocities[i]),
                accelerations=empty
                if plan.accelerations is None
                else np.asarray(plan.accelerations[i]),
                effort=empty,
                time_from_start=duration_msg(float(plan.times[i]), types=types),
            )
        )
    return types.new(
        "trajectory_msgs/msg/JointTrajectory",
        header=header_msg(frame_id, float(plan.stamp), types=types),
        joint_names=list(plan.joint_names),
        points=points,
    )


def joint_trajectory_to_plan(msg: Any) -> Any:
    """Read a JointTrajectory into an (unvalidated) ``JointTrajectoryPlan``.

    Velocities/accelerations become None when every point leaves them empty.

    Raises
    ------
    ValueError
        If points disagree on which optional fields they carry or on their sizes.
    """
    from tref6_ros.robot.trajectory import JointTrajectoryPlan

    names = [str(n) for n in msg.joint_names]
    points = list(msg.points)

    def stack(field: str, optional: bool) -> np.ndarray | None:
        rows = [np.asarray(getattr(p, field), dtype=np.float64) for p in points]
        sizes = {len(r) for r in rows}
        if optional and sizes <= {0}:
            return None
        if len(sizes) > 1:
            raise ValueError(
                f"JointTrajectory points carry {field} of different sizes {sorted(sizes)}"
            )
        return np.vstack(rows) if rows else np.zeros((0, len(names)))

    return JointTrajectoryPlan(
        joint_names=tuple(names),
        positions=stack("positions", optional=False),
        velocities=stack("velocities", optional=True),
        accelerations=stack("accelerations", optional=True),
        times=np.array([to_seconds(p.time_from_start) for p in points], dtype=np.float64),
        stamp=to_seconds(msg.header.stamp),
    )
