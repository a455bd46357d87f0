"""nav_msgs/Path, PoseStamped, PointStamped and Pose <-> numpy arrays.

Quaternions are in ROS order (x, y, z, w) everywhere; times are float seconds from the stamps.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from scipy.spatial.transform import Rotation

from msg_adapters.header import header_fields, header_msg
from msg_adapters.time import seconds_to_nanoseconds, to_nanoseconds, to_seconds
from msg_adapters.types import RCLPY, MessageFactory

_IDENTITY_XYZW = np.array([0.0, 0.0, 0.0, 1.0])


class PathArrays(NamedTuple):
    """A path as arrays: per-pose stamps (T,) s, positions (T, 3) m, quaternions (T, 4) xyzw.

    ``stamps_ns`` holds the exact integer stamps: float seconds since the epoch keep only
    about 0.2 us, so differences of stamps should be taken from ``stamps_ns``
    (see :meth:`times_from_start`).
    """

    times: np.ndarray
    positions: np.ndarray
    quaternions: np.ndarray
    frame_id: str
    stamps_ns: np.ndarray

    def times_from_start(self) -> np.ndarray:
        """Seconds since the first pose's stamp, exact to the nanosecond."""
        if len(self.stamps_ns) == 0:
            return np.zeros(0)
        return (self.stamps_ns - self.stamps_ns[0]).astype(np.float64) * 1e-9


def pose_to_arrays(pose: Any) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(position (3,), quaternion (4,) xyzw)`` of a geometry_msgs/Pose."""
    p, q = pose.position, pose.orientation
    return (
        np.array([p.x, p.y, p.z], dtype=np.float64),
        np.array([q.x, q.y, q.z, q.w], dtype=np.float64),
    )


def pose_to_matrix(pose: Any) -> np.ndarray:
    """Return a geometry_msgs/Pose as a 4x4 homogeneous transform (quaternion normalised)."""
    position, quat = pose_to_arrays(pose)
    _check_finite(position, quat, "pose")
    if np.linalg.norm(quat) < 1e-9:
        raise ValueError("pose orientation is the zero quaternion")
    T = np.eye(4)
    T[:3, :3] = Rotation.from_quat(quat).as_matrix()
    T[:3, 3] = position
    return T


def _check_finite(position: np.ndarray, quat: np.ndarray, what: str) -> None:
    if not np.all(np.isfinite(position)):
        raise ValueError(f"{what} has a non-finite position {position.tolist()}")
    if not np.all(np.isfinite(quat)):
        raise ValueError(f"{what} has a non-finite orientation {quat.tolist()}")


def path_to_arrays(msg: Any) -> PathArrays:
    """Read a nav_msgs/Path into :class:`PathArrays` (an empty path gives (0, ...) arrays).

    Raises
    ------
    ValueError
        If any pose holds NaN/inf, naming the pose's index.
    """
    poses = list(msg.poses)
    stamps = np.empty(len(poses), dtype=np.int64)
    positions = np.empty((len(poses), 3))
    quats = np.empty((len(poses), 4))
    for i, ps in enumerate(poses):
        stamps[i] = to_nanoseconds(ps.header.stamp)
        positions[i], quats[i] = pose_to_arrays(ps.pose)
        _check_finite(positions[i], quats[i], f"path pose {i} of {len(poses)}")
    _, frame_id = header_fields(msg.header)
    times = np.array([to_seconds(ps.header.stamp) for ps in poses], dtype=np.float64)
    return PathArrays(times, positions, quats, frame_id, stamps)


def pose_msg(
    position: np.ndarray, quaternion: np.ndarray | None = None, *, types: MessageFactory = RCLPY
) -> Any:
    """Return a geometry_msgs/Pose from position (3,) and quaternion (4,) xyzw (None: identity)."""
    p = np.asarray(position, dtype=np.float64).reshape(-1)
    q = (
        _IDENTITY_XYZW
        if quaternion is None
        else np.asarray(quaternion, dtype=np.float64).reshape(-1)
    )
    if p.shape != (3,) or q.shape != (4,):
        raise ValueError(
            f"pose needs position (3,) and quaternion (4,), got {p.shape} and {q.shape}"
        )
    _check_finite(p, q, "pose")
    return types.new(
        "geometry_msgs/msg/Pose",
        position=types.new("geometry_msgs/msg/Point", x=float(p[0]), y=float(p[1]), z=float(p[2])),
        orientation=types.new(
            "geometry_msgs/msg/Quaternion",
            x=float(q[0]),
            y=float(q[1]),
            z=float(q[2]),
            w=float(q[3]),
        ),
    )


def matrix_to_pose(T: np.ndarray, *, types: MessageFactory = RCLPY) -> Any:
    """Return a geometry_msgs/Pose for a 4x4 homogeneous transform."""
    T = np.asarray(T, dtype=np.float64)
    if T.shape != (4, 4):
        raise ValueError(f"transform must be 4x4, got {T.shape}")
    return pose_msg(T[:3, 3], Rotation.from_matrix(T[:3, :3]).as_quat(), types=types)


def pose_stamped_msg(
    position: np.ndarray,
    quaternion: np.ndarray | None = None,
    *,
    frame_id: str = "base_link",
    stamp: float | None = None,
    stamp_ns: int | None = None,
    types: MessageFactory = RCLPY,
) -> Any:
    """Return a geometry_msgs/PoseStamped."""
    return types.new(
        "geometry_msgs/msg/PoseStamped",
        header=header_msg(frame_id, stamp, stamp_ns=stamp_ns, types=types),
        pose=pose_msg(position, quaternion, types=types),
    )


def pose_stamped_to_arrays(msg: Any) -> tuple[float, np.ndarray, np.ndarray, str]:
    """Return ``(stamp s, position (3,), quaternion (4,) xyzw, frame_id)`` of a PoseStamped."""
    stamp, frame_id = header_fields(msg.header)
    position, quat = pose_to_arrays(msg.pose)
    _check_finite(position, quat, "PoseStamped")
    return stamp, position, quat, frame_id


def arrays_to_path(
    positions: np.ndarray,
    quaternions: np.ndarray | None = None,
    times: np.ndarray | None = None,
    *,
    stamps_ns: np.ndarray | None = None,
    frame_id: str = "base_link",
    stamp: float | None = None,
    types: MessageFactory = RCLPY,
) -> Any:
    """Return a nav_msgs/Path from positions (T, 3), quaternions (T, 4) xyzw and stamps.

    Stamps come from ``stamps_ns`` (exact integer ns) or ``times`` (float s); neither gives
    zero stamps. Missing quaternions are identity. The Path's own stamp is ``stamp`` (s) if
    given, else the last pose's stamp.
    """
    positions = np.asarray(positions, dtype=np.float64)
    if positions.ndim != 2 or positions.shape[1] != 3:
        raise ValueError(f"positions must be (T, 3), got shape {positions.shape}")
    n = len(positions)
    quats = (
        np.tile(_IDENTITY_XYZW, (n, 1))
        if quaternions is None
        else np.asarray(quaternions, dtype=np.float64)
    )
    if quats.shape != (n, 4):
        raise ValueError(f"quaternions must be ({n}, 4), got shape {quats.shape}")
    if stamps_ns is None:
        seconds = np.zeros(n) if times is None else np.asarray(times, dtype=np.float64)
        if seconds.shape != (n,):
            raise ValueError(f"times must be ({n},), got shape {seconds.shape}")
        ns = [seconds_to_nanoseconds(float(t)) for t in seconds]
    else:
        ns = [int(t) for t in np.asarray(stamps_ns).reshape(-1)]
        if len(ns) != n:
            raise ValueError(f"stamps_ns must have {n} entries, got {len(ns)}")
    poses = [
        pose_stamped_msg(positions[i], quats[i], frame_id=frame_id, stamp_ns=ns[i], types=types)
        for i in range(n)
    ]
    header = (
        header_msg(frame_id, stamp, types=types)
        if stamp is not None
        else header_msg(frame_id, stamp_ns=ns[-1] if n else 0, types=types)
    )
    return types.new("nav_msgs/msg/Path", header=header, poses=poses)


def point_stamped_msg(
    point: np.ndarray,
    *,
    frame_id: str = "base_link",
    stamp: float | None = None,
    stamp_ns: int | None = None,
    types: MessageFactory = RCLPY,
) -> Any:
    """Return a geometry_msgs/PointStamped for a point (3,) (a 2-D point gets z = 0)."""
    p = np.asarray(point, dtype=np.float64).reshape(-1)
    if p.shape == (2,):
        p = np.append(p, 0.0)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise ValueError(f"point must be 2 or 3 finite numbers, got {p.tolist()}")
    return types.new(
        "geometry_msgs/msg/PointStamped",
        header=header_msg(frame_id, stamp, stamp_ns=stamp_ns, types=types),
        point=types.new("geometry_msgs/msg/Point", x=float(p[0]), y=float(p[1]), z=float(p[2])),
    )


def point_stamped_to_array(msg: Any) -> tuple[float, np.ndarray, str]:
    """Return ``(stamp s, point (3,), frame_id)`` of a PointStamped."""
    stamp, frame_id = header_fields(msg.header)
    p = msg.point
    return stamp, np.array([p.x, p.y, p.z], dtype=np.float64), frame_id
