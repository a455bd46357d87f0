"""The two trajectory types of the skill API: a recorded demonstration and a generated pose path.

Both hold times (T,) in s, tool positions (T, 3) in m and orientations (T, 4) as quaternions in
ROS order (x, y, z, w), all in the base frame. The arrays are checked on construction (a clear
``ValueError`` for NaN, shapes, times not increasing, too few samples, zero quaternions),
quaternions are normalised and made sign-continuous, and the arrays are read-only.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from tref6_ros.dmp.linear import check_times
from tref6_ros.dmp.orientation import check_quaternions
from tref6_ros.dmp.position import check_positions
from tref6_ros.frames import finite_array


def _frozen(arr: np.ndarray) -> np.ndarray:
    arr = np.array(arr, dtype=float, copy=True)
    arr.flags.writeable = False
    return arr


def _check_gripper(gripper: Any, n: int) -> np.ndarray | None:
    if gripper is None:
        return None
    g = finite_array(gripper, "gripper")
    if g.shape != (n,):
        raise ValueError(f"gripper must have shape ({n},) to match times, got {g.shape}")
    return _frozen(g)


def _pose_arrays(times: Any, positions: Any, quaternions: Any, n_min: int
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t = check_times(times, n_min)
    p = check_positions(positions, t.size)
    q = check_quaternions(quaternions, t.size)
    return _frozen(t), _frozen(p), _frozen(q)


def pose_matrices(positions: np.ndarray, quaternions: np.ndarray) -> np.ndarray:
    """Homogeneous transforms (T, 4, 4) from positions (T, 3) and quaternions (T, 4)."""
    matrices = np.tile(np.eye(4), (len(positions), 1, 1))
    matrices[:, :3, :3] = Rotation.from_quat(quaternions).as_matrix()
    matrices[:, :3, 3] = positions
    return matrices


@dataclass(frozen=True, eq=False)
class Demonstration:
    """One recorded demonstration of the tool in the base frame.

    Parameters
    ----------
    times
        Sample times (T,), s, strictly increasing, any spacing.
    positions
        Tool positions (T, 3), m.
    quaternions
        Tool orientations (T, 4), x, y, z, w; normalised and made sign-continuous here.
    gripper
        Optional gripper signal (T,), 0 open to 1 closed; the task phase starts where it closes.
    """

    times: np.ndarray
    positions: np.ndarray
    quaternions: np.ndarray
    gripper: np.ndarray | None = None

    def __post_init__(self) -> None:
        t, p, q = _pose_arrays(self.times, self.positions, self.quaternions, n_min=5)
        object.__setattr__(self, "times", t)
        object.__setattr__(self, "positions", p)
        object.__setattr__(self, "quaternions", q)
        object.__setattr__(self, "gripper", _check_gripper(self.gripper, t.size))

    @classmethod
    def from_matrices(cls, times: Any, matrices: Any, gripper: Any = None) -> Demonstration:
        """Demonstration from tool poses as homogeneous transforms (T, 4, 4)."""
        m = finite_array(matrices, "matrices", (4, 4))
        if m.ndim != 3:
            raise ValueError(f"matrices must have shape (T, 4, 4), got {m.shape}")
        return cls(times, m[:, :3, 3], Rotation.from_matrix(m[:, :3, :3]).as_quat(), gripper)

    def __len__(self) -> int:
        return int(self.times.size)

    @property
    def duration(self) -> float:
        """Time from first to last sample, s."""
        return float(self.times[-1] - self.times[0])


@dataclass(frozen=True, eq=False)
class PoseTrajectory:
    """A generated tool path in the base frame, ready for IK and time parameterisation.

    Parameters
    ----------
    times
        Sample times (T,), s from the start, strictly increasing.
    positions
        Tool positions (T, 3), m.
    quaternions
        Tool orientations (T, 4), x, y, z, w.
    gripper
        Gripper command (T,), 0 open, 1 closed, when the skill was learnt with a gripper.
    task_start_index
        First sample of the task phase (after the reach phase); 0 without a reach.
    """

    times: np.ndarray
    positions: np.ndarray
    quaternions: np.ndarray
    gripper: np.ndarray | None = None
    task_start_index: int = 0

    def __post_init__(self) -> None:
        t, p, q = _pose_arrays(self.times, self.positions, self.quaternions, n_min=2)
        object.__setattr__(self, "times", t)
        object.__setattr__(self, "positions", p)
        object.__setattr__(self, "quaternions", q)
        object.__setattr__(self, "gripper", _check_gripper(self.gripper, t.size))
        index = int(self.task_start_index)
        if index != self.task_start_index or not 0 <= index < t.size:
            raise ValueError(f"task_start_index must be an index into the {t.size} samples, "
                             f"got {self.task_start_index}")
        object.__setattr__(self, "task_start_index", index)

    def __len__(self) -> int:
        return int(self.times.size)

    @property
    def duration(self) -> float:
        """Time from first to last sample, s."""
        return float(self.times[-1] - self.times[0])

    def as_matrices(self) -> np.ndarray:
        """Tool poses as homogeneous transforms (T, 4, 4) in the base frame."""
        return pose_matrices(self.positions, self.quaternions)
