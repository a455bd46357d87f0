"""A cheap reachability check of a tool path, before the full path IK (ROS-free).

The IK along a path that leaves the arm's workspace spends its whole iteration budget on every
unreachable waypoint: a minute for a frame 3 m away. Two checks refuse such a path in
milliseconds:

- the workspace bound: no tool point is farther from joint_1's origin than the sum of the
  lengths of the links after it (the URDF's joint origins, the end-effector offset and the
  tool offset; triangle inequality, so the bound is never too small: 1.03 m for the bare
  Gen3);
- the task start's IK: the first pose of the task phase, from the arm's state and the
  configured random restarts, must have a solution.

Passing both does not make the path reachable (the full IK decides); failing either makes it
unreachable.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from tref6_ros.robot.model import TOOL_FRAME, Gen3


def reach_sphere(model: Gen3, frame: str = TOOL_FRAME) -> tuple[np.ndarray, float]:
    """Centre (joint_1's origin in the base frame, m) and radius (m) holding every ``frame``."""
    pin_model = model.model
    frame_data = pin_model.frames[model.frame_id(frame)]
    centre = np.array(pin_model.jointPlacements[1].translation)
    radius = float(np.linalg.norm(frame_data.placement.translation))
    joint = frame_data.parentJoint
    while joint > 1:
        radius += float(np.linalg.norm(pin_model.jointPlacements[joint].translation))
        joint = pin_model.parents[joint]
    return centre, radius


def reachability_refusal(
    model: Gen3,
    positions: np.ndarray,
    quaternions: np.ndarray,
    task_start_index: int,
    q_seed: np.ndarray,
) -> str:
    """Why the tool path (N, 3) m, (N, 4) x y z w, base frame, cannot be reached; '' if it may.

    ``task_start_index`` is the pose whose IK is solved (from ``q_seed``, with restarts).
    """
    positions, quaternions = np.asarray(positions, float), np.asarray(quaternions, float)
    centre, radius = reach_sphere(model)
    distance = np.linalg.norm(positions - centre, axis=1)
    beyond = np.flatnonzero(distance > radius)
    if beyond.size:
        i = int(beyond[np.argmax(distance[beyond])])
        return (f"{beyond.size} of {len(positions)} tool poses are beyond the arm's reach: "
                f"pose {i} at {np.round(positions[i], 3).tolist()} m is "
                f"{distance[i]:.2f} m from joint_1, the arm reaches {radius:.3f} m (URDF link "
                "lengths and tool offset)")
    k = int(task_start_index)
    target = np.eye(4)
    target[:3, :3] = Rotation.from_quat(quaternions[k]).as_matrix()
    target[:3, 3] = positions[k]
    result = model.solve(target, q_seed, TOOL_FRAME)
    if not result.converged:
        return (f"the task start (pose {k} at {np.round(target[:3, 3], 3).tolist()} m) has no "
                f"IK solution: best residual {result.position_error * 1e3:.1f} mm, "
                f"{np.degrees(result.orientation_error):.2f} deg")
    return ""
