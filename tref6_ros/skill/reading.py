"""One reading of a demonstration: its tool path, its gripper events and its task phase.

infer_node, ground_node, dmp_node and :func:`tref6_ros.pipeline.chain.learn_demo` all read a
demonstration through :func:`read_demonstration`, so they agree on where the task phase is and
on which point's path is fitted. Convention: a demonstration path (``/tref6/demo/path``) holds
tool poses (record_node applies the robot model's tool offset after forward kinematics); a path
of another frame is read with the 4x4 ``tool_offset`` from that frame to the tool (for
``end_effector_link``: ``Gen3.tool_offset``, from ``config/robot.yaml``). The gripper rule and
its threshold are :func:`~tref6_ros.skill.phases.gripper_events` and config/dmp.yaml's
``skill.gripper_closed_threshold``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from tref6_ros.dmp.params import load_params
from tref6_ros.skill.phases import gripper_events
from tref6_ros.skill.trajectory import Demonstration, pose_matrices


@dataclass(frozen=True, eq=False)
class DemoReading:
    """A demonstration as every stage reads it.

    ``positions`` (N, 3) and ``quaternions`` (N, 4, x y z w) are the tool's. ``gripper`` is the
    signal used (``None`` when there is none or it does not fit the path; ``note`` then says
    why). ``close`` is the first sample with the gripper closed, ``reopen`` the first open one
    after it (each ``None`` when it does not happen).
    """

    positions: np.ndarray
    quaternions: np.ndarray
    gripper: np.ndarray | None
    close: int | None
    reopen: int | None
    note: str = ""

    @property
    def task_phase(self) -> slice:
        """The samples while the gripper is closed; the whole path when it never closes."""
        return _phase(self.close, self.reopen, len(self.positions))

    def phase_note(self) -> str:
        """Which samples :attr:`task_phase` holds, in words (for status lines)."""
        if self.gripper is None:
            return "whole path, " + ("gripper signal of another length" if self.note
                                     else "no gripper signal")
        if self.close is None:
            return "whole path, the gripper never closes"
        phase = self.task_phase
        return f"task phase, poses {phase.start}..{phase.stop - 1}"


def gripper_threshold() -> float:
    """Signal (0 open .. 1 closed) at and above which the gripper is closed (config/dmp.yaml)."""
    return load_params()[1].gripper_closed_threshold


def task_phase(gripper: np.ndarray, threshold: float | None = None) -> slice:
    """The samples of ``gripper`` while it is closed (the whole signal if it never closes)."""
    limit = gripper_threshold() if threshold is None else float(threshold)
    close, reopen = gripper_events(gripper, limit)
    return _phase(close, reopen, len(gripper))


def _phase(close: int | None, reopen: int | None, n: int) -> slice:
    if close is None:
        return slice(None)
    return slice(close, n if reopen is None else reopen)


def tool_poses(matrices: np.ndarray, tool_offset: np.ndarray | None = None) -> np.ndarray:
    """Tool poses (N, 4, 4) of poses of a robot frame, ``tool_offset`` being the tool in it.

    ``None`` (the convention for demonstration paths): the poses are the tool's already.
    """
    matrices = np.asarray(matrices, dtype=np.float64)
    return matrices if tool_offset is None else matrices @ np.asarray(tool_offset)


def read_demonstration(
    positions: np.ndarray,
    quaternions: np.ndarray,
    gripper: np.ndarray | None = None,
    *,
    tool_offset: np.ndarray | None = None,
    threshold: float | None = None,
) -> DemoReading:
    """Read a demonstration path (N poses) and its optional gripper signal (N values).

    Parameters
    ----------
    positions, quaternions
        The path's poses in the base frame: (N, 3) m and (N, 4) x y z w.
    gripper
        Closure per pose (0 open .. 1 closed); one of another length is not used (``note``).
    tool_offset
        4x4 pose of the tool in the path's frame; ``None``: the path is the tool's.
    threshold
        Gripper-closed threshold; ``None``: config/dmp.yaml's ``gripper_closed_threshold``.
    """
    positions = np.asarray(positions, dtype=np.float64)
    quaternions = np.asarray(quaternions, dtype=np.float64)
    if tool_offset is not None:
        matrices = tool_poses(pose_matrices(positions, quaternions), tool_offset)
        positions = matrices[:, :3, 3]
        quaternions = Rotation.from_matrix(matrices[:, :3, :3]).as_quat()
    note = ""
    if gripper is not None:
        gripper = np.asarray(gripper, dtype=np.float64)
        if len(gripper) != len(positions):
            note = f"gripper signal has {len(gripper)} values for {len(positions)} path poses"
            gripper = None
    close = reopen = None
    if gripper is not None:
        limit = gripper_threshold() if threshold is None else float(threshold)
        close, reopen = gripper_events(gripper, limit)
    return DemoReading(positions, quaternions, gripper, close, reopen, note)


def read(demo: Demonstration, *, threshold: float | None = None) -> DemoReading:
    """:func:`read_demonstration` of a :class:`Demonstration` of the tool."""
    return read_demonstration(demo.positions, demo.quaternions, demo.gripper, threshold=threshold)


__all__ = ["DemoReading", "gripper_threshold", "read", "read_demonstration", "task_phase",
           "tool_poses"]
