"""Task frames: the 6-DoF frame TReF-6 anchors a skill to, and base <-> task transforms.

A :class:`TaskFrame` is a rigid transform from the task frame to a parent frame (``base_link``
by default): ``p_base = R @ p_task + origin``, with the columns of ``R`` the task frame's x, y, z
axes expressed in the parent frame. Quaternions are in ROS order (x, y, z, w) everywhere.

The module also holds the input checks for positions and quaternions that the DMP and skill
code share (one place that turns bad input into a clear ``ValueError``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

#: Below this norm a vector (normal, direction, quaternion) counts as zero.
ZERO_NORM = 1e-9
#: Largest |sin| of the angle between the normal and the interaction direction that counts as
#: parallel in :meth:`TaskFrame.from_normal_and_interaction` (about 0.06 degrees).
PARALLEL_SIN = 1e-3
#: Tolerance on ``R^T R = I`` and ``det R = 1`` for a rotation matrix handed to ``TaskFrame``.
ROTATION_TOL = 1e-6


def finite_array(value: Any, name: str, shape_tail: tuple[int, ...] = ()) -> np.ndarray:
    """Return ``value`` as a float array, checking that it is finite and ends in ``shape_tail``.

    Raises
    ------
    ValueError
        If the array is not numeric, has the wrong trailing shape, or holds NaN or inf.
    """
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be numeric, got {type(value).__name__}") from exc
    if shape_tail and arr.shape[arr.ndim - len(shape_tail) :] != shape_tail:
        raise ValueError(f"{name} must have shape (..., {', '.join(map(str, shape_tail))}), "
                         f"got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains NaN or inf")
    return arr


def positions_array(value: Any, name: str = "positions") -> np.ndarray:
    """Check a position (3,) or trajectory of positions (T, 3) in metres."""
    arr = finite_array(value, name, (3,))
    if arr.ndim > 2:
        raise ValueError(f"{name} must have shape (3,) or (T, 3), got {arr.shape}")
    return arr


def unit_quaternions(value: Any, name: str = "quaternions") -> np.ndarray:
    """Check quaternions (4,) or (T, 4) in ROS order (x, y, z, w) and normalise them.

    A non-unit quaternion is fixable and is divided by its norm; a zero (or near-zero) one has
    no rotation and raises.

    Raises
    ------
    ValueError
        On NaN/inf, a wrong shape, or a quaternion with norm below ``ZERO_NORM``.
    """
    arr = finite_array(value, name, (4,))
    if arr.ndim > 2:
        raise ValueError(f"{name} must have shape (4,) or (T, 4), got {arr.shape}")
    norms = np.linalg.norm(arr, axis=-1, keepdims=True)
    if np.any(norms < ZERO_NORM):
        bad = np.flatnonzero(norms.ravel() < ZERO_NORM)
        raise ValueError(f"{name} has zero-norm quaternion(s) at index {bad[:5].tolist()}")
    return arr / norms


def continuous_quaternions(quaternions: np.ndarray) -> np.ndarray:
    """Flip signs so consecutive quaternions (T, 4) lie in the same hemisphere (q and -q agree).

    The first quaternion keeps its sign; each later one is negated when its dot product with
    its (already fixed) predecessor is negative.
    """
    q = np.array(quaternions, dtype=float, copy=True)
    if q.ndim != 2 or len(q) < 2:
        return q
    flips = np.einsum("ij,ij->i", q[1:], q[:-1]) < 0.0
    sign = np.where(np.concatenate(([False], np.cumsum(flips) % 2 == 1)), -1.0, 1.0)
    return q * sign[:, None]


def _unit(vector: np.ndarray, name: str) -> np.ndarray:
    norm = float(np.linalg.norm(vector))
    if norm < ZERO_NORM:
        raise ValueError(f"{name} has zero length")
    return vector / norm


class TaskFrame:
    """A 6-DoF frame: origin (3,) m and rotation (3, 3) whose columns are its x, y, z axes.

    Parameters
    ----------
    origin
        Frame origin in the parent frame, metres.
    rotation
        Proper rotation matrix; column ``i`` is axis ``i`` of the task frame in the parent.
    frame_id
        Name of the parent frame (REP 105), ``base_link`` by default.
    """

    __slots__ = ("_origin", "_rotation", "frame_id")

    def __init__(self, origin: Any, rotation: Any, frame_id: str = "base_link") -> None:
        origin = finite_array(origin, "origin")
        rotation = finite_array(rotation, "rotation")
        if origin.shape != (3,):
            raise ValueError(f"origin must have shape (3,), got {origin.shape}")
        if rotation.shape != (3, 3):
            raise ValueError(f"rotation must have shape (3, 3), got {rotation.shape}")
        if (not np.allclose(rotation.T @ rotation, np.eye(3), atol=ROTATION_TOL)
                or np.linalg.det(rotation) < 0.0):
            raise ValueError("rotation must be a proper rotation matrix (orthonormal, det +1)")
        if not isinstance(frame_id, str) or not frame_id:
            raise ValueError("frame_id must be a non-empty string")
        self._origin = origin.copy()
        self._rotation = rotation.copy()
        self._origin.flags.writeable = False
        self._rotation.flags.writeable = False
        self.frame_id = frame_id

    # construction -------------------------------------------------------------------------

    @classmethod
    def from_normal_and_interaction(
        cls, origin: Any, normal: Any, interaction_point: Any, frame_id: str = "base_link"
    ) -> TaskFrame:
        """Build the frame of the paper's "Semantic Grounding" step.

        z is the surface normal at the refined influence point ``origin``; the yz-plane holds z
        and ``v = interaction_point - origin``; x is the unit normal of that plane,
        ``x = (v x z) / |v x z|``, chosen so that ``v`` has a positive y component; ``y = z x x``.

        Raises
        ------
        ValueError
            If any input is NaN/inf or has the wrong shape, the normal or ``v`` has zero
            length, or the normal is parallel to ``v`` (|sin angle| < ``PARALLEL_SIN``).
        """
        origin = positions_array(origin, "origin")
        normal = positions_array(normal, "normal")
        interaction_point = positions_array(interaction_point, "interaction_point")
        for name, arr in (("origin", origin), ("normal", normal),
                          ("interaction_point", interaction_point)):
            if arr.shape != (3,):
                raise ValueError(f"{name} must have shape (3,), got {arr.shape}")
        z = _unit(normal, "normal")
        v = _unit(interaction_point - origin, "interaction_point - origin")
        x = np.cross(v, z)
        if np.linalg.norm(x) < PARALLEL_SIN:
            raise ValueError("normal is parallel to the direction from origin to "
                             "interaction_point: the frame's x axis is undefined")
        x /= np.linalg.norm(x)
        y = np.cross(z, x)
        return cls(origin, np.column_stack((x, y, z)), frame_id)

    @classmethod
    def from_matrix(cls, matrix: Any, frame_id: str = "base_link") -> TaskFrame:
        """Frame from a 4x4 homogeneous transform (task frame in the parent frame)."""
        matrix = finite_array(matrix, "matrix")
        if matrix.shape != (4, 4) or not np.allclose(matrix[3], [0.0, 0.0, 0.0, 1.0]):
            raise ValueError("matrix must be a 4x4 homogeneous transform")
        return cls(matrix[:3, 3], matrix[:3, :3], frame_id)

    @classmethod
    def from_pose(cls, position: Any, quaternion: Any, frame_id: str = "base_link") -> TaskFrame:
        """Frame from a position (3,) and a quaternion (x, y, z, w)."""
        q = unit_quaternions(quaternion, "quaternion")
        if q.shape != (4,):
            raise ValueError(f"quaternion must have shape (4,), got {q.shape}")
        return cls(position, Rotation.from_quat(q).as_matrix(), frame_id)

    @classmethod
    def identity(cls, frame_id: str = "base_link") -> TaskFrame:
        """The parent frame itself."""
        return cls(np.zeros(3), np.eye(3), frame_id)

    # accessors ----------------------------------------------------------------------------

    @property
    def origin(self) -> np.ndarray:
        """Origin (3,) in the parent frame, metres (read-only)."""
        return self._origin

    @property
    def rotation(self) -> np.ndarray:
        """Rotation (3, 3), columns = x, y, z axes in the parent frame (read-only)."""
        return self._rotation

    @property
    def quaternion(self) -> np.ndarray:
        """Orientation of the frame as a quaternion (x, y, z, w)."""
        return Rotation.from_matrix(self._rotation).as_quat()

    def as_matrix(self) -> np.ndarray:
        """4x4 homogeneous transform of the task frame in the parent frame."""
        matrix = np.eye(4)
        matrix[:3, :3] = self._rotation
        matrix[:3, 3] = self._origin
        return matrix

    def pose(self) -> tuple[np.ndarray, np.ndarray]:
        """(position (3,), quaternion (x, y, z, w)) as a geometry_msgs/Pose needs them."""
        return self._origin.copy(), self.quaternion

    # transforms ---------------------------------------------------------------------------

    def to_local_positions(self, positions: Any) -> np.ndarray:
        """Parent-frame positions (3,) or (T, 3) expressed in this frame."""
        p = positions_array(positions)
        return (p - self._origin) @ self._rotation

    def to_base_positions(self, positions: Any) -> np.ndarray:
        """Positions (3,) or (T, 3) in this frame expressed in the parent frame."""
        p = positions_array(positions)
        return p @ self._rotation.T + self._origin

    def to_local_quaternions(self, quaternions: Any) -> np.ndarray:
        """Parent-frame orientations (4,) or (T, 4), x y z w, expressed in this frame.

        ``q_local = conj(q_frame) * q_base``; the product is linear in ``q_base``, so a
        sign-continuous input stays sign-continuous.
        """
        q = unit_quaternions(quaternions)
        return (Rotation.from_matrix(self._rotation).inv() * Rotation.from_quat(q)).as_quat()

    def to_base_quaternions(self, quaternions: Any) -> np.ndarray:
        """Orientations (4,) or (T, 4), x y z w, in this frame expressed in the parent frame."""
        q = unit_quaternions(quaternions)
        return (Rotation.from_matrix(self._rotation) * Rotation.from_quat(q)).as_quat()

    def to_local_matrix(self, matrix: Any) -> np.ndarray:
        """A 4x4 pose (or (T, 4, 4) poses) in the parent frame expressed in this frame."""
        matrix = finite_array(matrix, "matrix", (4, 4))
        return np.linalg.inv(self.as_matrix()) @ matrix

    def to_base_matrix(self, matrix: Any) -> np.ndarray:
        """A 4x4 pose (or (T, 4, 4) poses) in this frame expressed in the parent frame."""
        matrix = finite_array(matrix, "matrix", (4, 4))
        return self.as_matrix() @ matrix

    # serialisation ------------------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python description (for YAML/JSON)."""
        return {
            "frame_id": self.frame_id,
            "origin": self._origin.tolist(),
            "rotation": self._rotation.tolist(),
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> TaskFrame:
        """Inverse of :meth:`to_dict`."""
        try:
            return cls(data["origin"], data["rotation"], data.get("frame_id", "base_link"))
        except (KeyError, TypeError) as exc:
            raise ValueError(f"not a TaskFrame description: {exc}") from exc

    def __repr__(self) -> str:
        return (f"TaskFrame(origin={self._origin.tolist()}, rotation={self._rotation.tolist()}, "
                f"frame_id={self.frame_id!r})")
