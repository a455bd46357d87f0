"""sensor_msgs/JointState <-> name-mapped arrays (joints are mapped by name, never by order).

The arm's joint names are the robot model's (:data:`tref6_ros.robot.ARM_JOINTS`), also
available here as ``ARM_JOINTS``; they are looked up only when needed, so reading a joint
state does not load the robot model's kinematics.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any, NamedTuple

import numpy as np

from msg_adapters.header import header_msg
from msg_adapters.time import to_seconds
from msg_adapters.types import RCLPY, MessageFactory

GRIPPER_JOINT = "robotiq_85_left_knuckle_joint"
GRIPPER_CLOSED_POSITION = 0.8
"""Robotiq 2F-85 knuckle joint position when closed (0.0 is open)."""
"""The Robotiq 2F-85 joint on ``/joint_states`` (0.0 open, 0.8 closed)."""


def __getattr__(name: str) -> Any:
    if name == "ARM_JOINTS":
        return _arm_joints()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _arm_joints() -> tuple[str, ...]:
    from tref6_ros.robot.model import ARM_JOINTS

    return ARM_JOINTS


class JointSample(NamedTuple):
    """One JointState mapped to the arm's joint order."""

    stamp: float  # s
    positions: np.ndarray  # (n,) rad
    velocities: np.ndarray | None  # (n,) rad/s, None when the message has none
    gripper: float | None  # gripper joint position, None when absent


class JointSeries(NamedTuple):
    """Many JointStates as arrays (messages without the arm joints skipped)."""

    times: np.ndarray  # (N,) s
    positions: np.ndarray  # (N, n) rad
    gripper: np.ndarray  # (N,), NaN where the message has no gripper joint
    skipped: int  # messages that carried none of the arm joints


def joint_state_to_arrays(
    msg: Any,
    joint_names: Sequence[str] | None = None,
    gripper_joint: str | None = GRIPPER_JOINT,
) -> JointSample:
    """Map a JointState onto ``joint_names`` by name.

    Raises
    ------
    ValueError
        If a joint of ``joint_names`` is missing, names and positions differ in length, or a
        mapped position is NaN/inf.
    """
    joint_names = _arm_joints() if joint_names is None else joint_names
    names = [str(n) for n in msg.name]
    position = np.asarray(msg.position, dtype=np.float64)
    if len(position) != len(names):
        raise ValueError(f"JointState has {len(names)} names but {len(position)} positions")
    index = {n: i for i, n in enumerate(names)}
    missing = [j for j in joint_names if j not in index]
    if missing:
        raise ValueError(f"JointState lacks joint(s) {missing} (has {names})")
    order = np.array([index[j] for j in joint_names], dtype=int)
    q = position[order]
    if not np.all(np.isfinite(q)):
        bad = [joint_names[i] for i in np.flatnonzero(~np.isfinite(q))]
        raise ValueError(f"JointState has non-finite position(s) for {bad}")
    velocity = np.asarray(msg.velocity, dtype=np.float64)
    dq = velocity[order] if len(velocity) == len(names) else None
    gripper = None
    if gripper_joint is not None and gripper_joint in index:
        gripper = float(position[index[gripper_joint]])
    return JointSample(to_seconds(msg.header.stamp), q, dq, gripper)


def joint_states_to_arrays(
    msgs: Iterable[Any],
    joint_names: Sequence[str] | None = None,
    gripper_joint: str | None = GRIPPER_JOINT,
) -> JointSeries:
    """Stack JointStates into arrays; messages carrying none of the arm joints are skipped.

    A message with only some of the arm joints, or with NaN, raises ValueError (a partial arm
    state is a fault, a gripper-only message is not).
    """
    joint_names = _arm_joints() if joint_names is None else joint_names
    times, rows, grip, skipped = [], [], [], 0
    wanted = set(joint_names)
    for i, msg in enumerate(msgs):
        if wanted.isdisjoint(str(n) for n in msg.name):
            skipped += 1
            continue
        try:
            sample = joint_state_to_arrays(msg, joint_names, gripper_joint)
        except ValueError as exc:
            raise ValueError(f"JointState message {i}: {exc}") from None
        times.append(sample.stamp)
        rows.append(sample.positions)
        grip.append(np.nan if sample.gripper is None else sample.gripper)
    n = len(joint_names)
    return JointSeries(
        np.asarray(times, dtype=np.float64),
        np.asarray(rows, dtype=np.float64).reshape(-1, n),
        np.asarray(grip, dtype=np.float64),
        skipped,
    )


def joint_state_msg(
    names: Sequence[str],
    positions: np.ndarray,
    velocities: np.ndarray | None = None,
    *,
    stamp: float | None = None,
    stamp_ns: int | None = None,
    frame_id: str = "",
    types: MessageFactory = RCLPY,
) -> Any:
    """Return a sensor_msgs/JointState with ``names`` and positions (rad), optional velocities."""
    q = np.asarray(positions, dtype=np.float64).reshape(-1)
    if len(q) != len(names):
        raise ValueError(f"{len(names)} joint names but {len(q)} positions")
    if not np.all(np.isfinite(q)):
        raise ValueError(f"joint positions contain NaN/inf: {q.tolist()}")
    dq = np.zeros(0) if velocities is None else np.asarray(velocities, dtype=np.float64).reshape(-1)
    if velocities is not None and len(dq) != len(names):
        raise ValueError(f"{len(names)} joint names but {len(dq)} velocities")
    return types.new(
        "sensor_msgs/msg/JointState",
        header=header_msg(frame_id, stamp, stamp_ns=stamp_ns, types=types),
        name=[str(n) for n in names],
        position=q,
        velocity=dq,
        effort=np.zeros(0),
    )


def gripper_closure(positions: Any) -> np.ndarray:
    """Gripper closure 0 (open) .. 1 (closed) from knuckle joint positions (rad).

    NaN entries (messages without the gripper joint) take the previous sample's value, or 0
    before the first reading, so the signal has one finite value per joint state.
    """
    raw = np.asarray(positions, dtype=np.float64).reshape(-1) / GRIPPER_CLOSED_POSITION
    filled = np.zeros_like(raw)
    last = 0.0
    for i, value in enumerate(raw):
        last = value if np.isfinite(value) else last
        filled[i] = last
    return np.clip(filled, 0.0, 1.0)
