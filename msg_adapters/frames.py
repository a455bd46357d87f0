"""The core's TaskFrame <-> geometry_msgs/PoseStamped and geometry_msgs/TransformStamped.

A task frame travels as a PoseStamped (the frame's pose in its parent, header.frame_id = the
parent) and is broadcast as a TransformStamped (header.frame_id = parent, child_frame_id = the
task frame's name), the convention of tf2: the transform maps points of the child frame into the
parent frame, exactly as ``TaskFrame`` does (``p_parent = R @ p_task + origin``).
"""

from __future__ import annotations

from typing import Any

from msg_adapters.header import header_msg
from msg_adapters.path import pose_stamped_msg, pose_stamped_to_arrays
from msg_adapters.types import RCLPY, MessageFactory


def _task_frame_class() -> type:
    from tref6_ros.frames import TaskFrame

    return TaskFrame


def pose_stamped_to_task_frame(msg: Any, default_frame: str = "base_link") -> Any:
    """Read a PoseStamped into a ``TaskFrame`` (a non-unit quaternion is normalised).

    Parameters
    ----------
    msg
        geometry_msgs/PoseStamped (rclpy or rosbags object).
    default_frame
        Parent frame used when ``header.frame_id`` is empty.

    Raises
    ------
    ValueError
        If the position or orientation holds NaN/inf, or the quaternion is zero.
    """
    _, position, quaternion, frame_id = pose_stamped_to_arrays(msg)
    try:
        return _task_frame_class().from_pose(position, quaternion, frame_id or default_frame)
    except ValueError as exc:
        raise ValueError(f"PoseStamped is not a valid frame: {exc}") from None


def task_frame_to_pose_stamped(
    frame: Any,
    *,
    stamp: float | None = None,
    stamp_ns: int | None = None,
    types: MessageFactory = RCLPY,
) -> Any:
    """Return the PoseStamped of a ``TaskFrame`` (header.frame_id = the frame's parent)."""
    position, quaternion = frame.pose()
    return pose_stamped_msg(
        position, quaternion, frame_id=frame.frame_id, stamp=stamp, stamp_ns=stamp_ns, types=types
    )


def task_frame_to_transform_stamped(
    frame: Any,
    child_frame_id: str,
    *,
    stamp: float | None = None,
    stamp_ns: int | None = None,
    types: MessageFactory = RCLPY,
) -> Any:
    """Return the TransformStamped parent -> ``child_frame_id`` of a ``TaskFrame``.

    Raises
    ------
    ValueError
        If ``child_frame_id`` is empty or equal to the parent frame (a frame cannot be its own
        parent in tf2).
    """
    child = str(child_frame_id)
    if not child:
        raise ValueError("child_frame_id must be a non-empty frame name")
    if child == frame.frame_id:
        raise ValueError(f"child frame {child!r} cannot be its own parent frame")
    position, quaternion = frame.pose()
    return types.new(
        "geometry_msgs/msg/TransformStamped",
        header=header_msg(frame.frame_id, stamp, stamp_ns=stamp_ns, types=types),
        child_frame_id=child,
        transform=types.new(
            "geometry_msgs/msg/Transform",
            translation=types.new(
                "geometry_msgs/msg/Vector3",
                x=float(position[0]),
                y=float(position[1]),
                z=float(position[2]),
            ),
            rotation=types.new(
                "geometry_msgs/msg/Quaternion",
                x=float(quaternion[0]),
                y=float(quaternion[1]),
                z=float(quaternion[2]),
                w=float(quaternion[3]),
            ),
        ),
    )


def transform_stamped_to_task_frame(msg: Any) -> tuple[Any, str]:
    """Read a TransformStamped into ``(TaskFrame in header.frame_id, child_frame_id)``.

    Raises
    ------
    ValueError
        If the transform holds NaN/inf or a zero quaternion, or header.frame_id is empty.
    """
    t, r = msg.transform.translation, msg.transform.rotation
    parent = str(msg.header.frame_id)
    if not parent:
        raise ValueError("TransformStamped has an empty header.frame_id (no parent frame)")
    try:
        frame = _task_frame_class().from_pose([t.x, t.y, t.z], [r.x, r.y, r.z, r.w], parent)
    except ValueError as exc:
        raise ValueError(f"TransformStamped is not a valid transform: {exc}") from None
    return frame, str(msg.child_frame_id)
