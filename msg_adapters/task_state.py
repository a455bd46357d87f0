"""The physical world's evaluation topics: a task's :class:`TaskState` as standard messages.

- object joints (the door's hinge angle...): sensor_msgs/JointState, names and positions;
- each body's pose: geometry_msgs/PoseStamped in ``base_link``, one topic per body;
- each sensed force (the sponge's contact force...): geometry_msgs/WrenchStamped in
  ``base_link``, force only, one topic per sensor;
- contacts: std_msgs/String, one JSON object ``{"time": s, "contacts": [{"geom1", "geom2",
  "force"}...]}`` (no standard ROS 2 message holds named contacts).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

import numpy as np

from msg_adapters.header import header_msg
from msg_adapters.joint_state import joint_state_msg
from msg_adapters.path import pose_stamped_msg
from msg_adapters.types import RCLPY, MessageFactory

__all__ = ["TaskStateMessages", "contacts_msg", "task_state_messages", "wrench_stamped_msg"]


@dataclass(frozen=True)
class TaskStateMessages:
    """One TaskState as messages: the joints, a pose and a wrench per name, the contacts."""

    joints: Any
    poses: dict[str, Any]
    forces: dict[str, Any]
    contacts: Any


def wrench_stamped_msg(force: np.ndarray, torque: np.ndarray | None = None, *,
                       frame_id: str = "base_link", stamp_ns: int | None = None,
                       types: MessageFactory = RCLPY) -> Any:
    """A geometry_msgs/WrenchStamped of a force (N) and torque (N m, zero when None)."""
    f = np.asarray(force, dtype=float).reshape(-1)
    t = np.zeros(3) if torque is None else np.asarray(torque, dtype=float).reshape(-1)
    if f.shape != (3,) or t.shape != (3,) or not np.all(np.isfinite(np.r_[f, t])):
        raise ValueError(f"a wrench needs finite force (3,) and torque (3,), got {f} and {t}")
    vector = lambda v: types.new("geometry_msgs/msg/Vector3", x=float(v[0]), y=float(v[1]),  # noqa: E731
                                 z=float(v[2]))
    return types.new("geometry_msgs/msg/WrenchStamped",
                     header=header_msg(frame_id, stamp_ns=stamp_ns, types=types),
                     wrench=types.new("geometry_msgs/msg/Wrench", force=vector(f),
                                      torque=vector(t)))


def contacts_msg(time: float, contacts: Any, *, types: MessageFactory = RCLPY) -> Any:
    """A std_msgs/String of the contacts (each with ``geom1``, ``geom2``, ``force``) as JSON."""
    data = {"time": float(time),
            "contacts": [{"geom1": c.geom1, "geom2": c.geom2, "force": round(float(c.force), 6)}
                         for c in contacts]}
    return types.new("std_msgs/msg/String", data=json.dumps(data))


def task_state_messages(state: Any, *, stamp_ns: int | None = None,
                        types: MessageFactory = RCLPY) -> TaskStateMessages:
    """The messages of a :class:`tref6_ros.sim.physics.fragment.TaskState`."""
    names = sorted(state.joints)
    joints = joint_state_msg(names, np.array([state.joints[n] for n in names], dtype=float),
                             stamp_ns=stamp_ns, types=types)
    poses = {name: pose_stamped_msg(p, q, stamp_ns=stamp_ns, types=types)
             for name, (p, q) in state.poses.items()}
    forces = {name: wrench_stamped_msg(f, stamp_ns=stamp_ns, types=types)
              for name, f in state.forces.items()}
    return TaskStateMessages(joints, poses, forces, contacts_msg(state.time, state.contacts,
                                                                 types=types))
