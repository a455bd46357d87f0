"""The skill's messages: demonstration Path (+ gripper signal) in, features JSON, rollout Path out.

- A demonstration arrives as a nav_msgs/Path of tool poses (per-pose stamps give the times) and,
  optionally, a std_msgs/Float64MultiArray gripper signal with one value per pose (0 open ..
  1 closed). :func:`path_to_demonstration` turns them into the core's ``Demonstration``.
- The demonstration's feature descriptions travel as a std_msgs/String holding one JSON object
  (``{"task_label", "feature", "interaction"}``): :func:`features_to_dict`, :func:`features_msg`.
- A generalised ``PoseTrajectory`` goes out as a nav_msgs/Path: :func:`pose_trajectory_to_path`.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from msg_adapters.path import arrays_to_path, path_to_arrays
from msg_adapters.types import RCLPY, MessageFactory

#: Gripper values may exceed [0, 1] by this much (sensor noise) before they count as wrong.
GRIPPER_SLACK = 0.05


def gripper_signal_to_array(msg: Any) -> np.ndarray:
    """Read a Float64MultiArray gripper signal into (N,) values, 0 open .. 1 closed.

    Raises
    ------
    ValueError
        If the signal is empty, holds NaN/inf, or leaves [0, 1] by more than ``GRIPPER_SLACK``.
    """
    values = np.asarray(msg.data, dtype=np.float64).reshape(-1)
    if values.size == 0:
        raise ValueError("gripper signal is empty")
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        raise ValueError(f"gripper signal has non-finite values at {bad[:10].tolist()}")
    outside = np.flatnonzero((values < -GRIPPER_SLACK) | (values > 1.0 + GRIPPER_SLACK))
    if outside.size:
        raise ValueError(
            f"gripper signal must be 0 (open) .. 1 (closed); values at {outside[:10].tolist()} "
            f"are {values[outside[:3]].round(3).tolist()}"
        )
    return np.clip(values, 0.0, 1.0)


def gripper_signal_msg(values: Any, *, types: MessageFactory = RCLPY) -> Any:
    """Return the std_msgs/Float64MultiArray of a gripper signal (N,) (no layout: one flat row)."""
    data = np.asarray(values, dtype=np.float64).reshape(-1)
    if not np.all(np.isfinite(data)):
        raise ValueError("gripper signal contains NaN/inf")
    return types.new("std_msgs/msg/Float64MultiArray", data=data)


def features_to_dict(msg: Any) -> dict[str, Any]:
    """Read a std_msgs/String holding a JSON object of feature descriptions.

    Raises
    ------
    ValueError
        If the text is not JSON or not a JSON object.
    """
    try:
        value = json.loads(msg.data)
    except json.JSONDecodeError as exc:
        raise ValueError(f"features are not valid JSON: {exc}") from None
    if not isinstance(value, dict):
        raise ValueError(f"features must be a JSON object, got {type(value).__name__}")
    return value


def features_msg(features: dict[str, Any], *, types: MessageFactory = RCLPY) -> Any:
    """Return the std_msgs/String carrying ``features`` as JSON."""
    if not isinstance(features, dict):
        raise ValueError(f"features must be a dict, got {type(features).__name__}")
    return types.new("std_msgs/msg/String", data=json.dumps(features))


def path_to_demonstration(
    msg: Any,
    gripper: np.ndarray | None = None,
    *,
    tool_offset: np.ndarray | None = None,
) -> tuple[Any, str]:
    """Read a demonstration Path into ``(Demonstration, frame_id)``.

    Parameters
    ----------
    msg
        nav_msgs/Path; its per-pose stamps give the sample times.
    gripper
        Optional gripper signal (N,), one value per pose.
    tool_offset
        4x4 tool pose relative to the path's poses (e.g. the tool point when the path is of
        ``end_effector_link``); the demonstration is of the tool. None: the poses are the tool's.

    Raises
    ------
    ValueError
        On NaN poses, unstamped or non-increasing stamps, too few poses, or a gripper signal of
        another length than the path.
    """
    from tref6_ros.skill import Demonstration
    from tref6_ros.skill.trajectory import pose_matrices

    arrays = path_to_arrays(msg)
    n = len(arrays.positions)
    times = arrays.times_from_start()
    if n >= 2 and np.all(times == 0.0):
        raise ValueError(f"the path's {n} poses are unstamped: a demonstration needs their times")
    if gripper is not None and len(gripper) != n:
        raise ValueError(f"gripper signal has {len(gripper)} values for {n} path poses")
    try:
        if tool_offset is None:
            demo = Demonstration(times, arrays.positions, arrays.quaternions, gripper)
        else:
            matrices = pose_matrices(arrays.positions, arrays.quaternions) @ tool_offset
            demo = Demonstration.from_matrices(times, matrices, gripper)
    except ValueError as exc:
        raise ValueError(f"demonstration path of {n} poses: {exc}") from None
    return demo, arrays.frame_id


def pose_trajectory_to_path(
    trajectory: Any,
    times: np.ndarray | None = None,
    *,
    start_ns: int = 0,
    frame_id: str = "base_link",
    types: MessageFactory = RCLPY,
) -> Any:
    """Return the nav_msgs/Path of a ``PoseTrajectory``, pose ``i`` stamped ``start_ns + t_i``.

    ``times`` (N,) s replaces the trajectory's own times (e.g. those of the time-parameterised
    joint plan, so that the stamps say when the arm will be there).
    """
    t = trajectory.times if times is None else np.asarray(times, dtype=np.float64)
    if t.shape != (len(trajectory.positions),):
        raise ValueError(f"times must be ({len(trajectory.positions)},), got shape {t.shape}")
    stamps = int(start_ns) + np.round(t * 1e9).astype(np.int64)
    return arrays_to_path(
        trajectory.positions,
        trajectory.quaternions,
        stamps_ns=stamps,
        frame_id=frame_id,
        types=types,
    )
