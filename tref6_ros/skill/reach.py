"""Reach-phase helpers: warping the demonstrated reach onto new ends, or a minimum-jerk reach.

A DMP rolled out from a start far from the demonstrated one is pulled by its spring at once:
its speed peaks in the first tenth of the movement (about 1.2 m/s for a reach twice the
demonstrated length in the demonstrated time). For the reach, whose ends move with the scene,
the demonstrated path is kept instead and its ends are moved with a minimum-jerk blend
(:func:`warp`), which starts and ends at rest and ends exactly on the first task pose.
"""

from __future__ import annotations

import numpy as np

from tref6_ros.dmp import quaternion as quat
from tref6_ros.dmp.linear import rollout_grid


def minimum_jerk(u: np.ndarray) -> np.ndarray:
    """Minimum-jerk profile ``10u^3 - 15u^4 + 6u^5`` on ``u`` clipped to [0, 1]."""
    u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
    return u**3 * (10.0 + u * (-15.0 + 6.0 * u))


def shortest_rotation(q_from: np.ndarray, q_to: np.ndarray) -> np.ndarray:
    """Rotation vector (3,) of ``q_to * conj(q_from)``, taken the short way (angle <= pi)."""
    delta = quat.multiply(q_to, quat.conjugate(q_from))
    return quat.log_map(delta if delta[3] >= 0.0 else -delta)


def minimum_jerk_reach(
    start: tuple[np.ndarray, np.ndarray],
    goal: tuple[np.ndarray, np.ndarray],
    duration: float,
    dt: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Straight-line minimum-jerk move and constant-axis turn from ``start`` to ``goal`` poses.

    Poses are (position (3,), quaternion (4,)). Returns times, positions, quaternions.
    """
    times, _ = rollout_grid(duration, dt=dt)
    s = minimum_jerk(times / duration)[:, None]
    positions = start[0] + s * (goal[0] - start[0])
    quaternions = quat.multiply(quat.exp_map(s * shortest_rotation(start[1], goal[1])), start[1])
    return times, positions, quaternions


def warp(
    times: np.ndarray,
    positions: np.ndarray,
    quaternions: np.ndarray,
    start: tuple[np.ndarray, np.ndarray],
    goal: tuple[np.ndarray, np.ndarray],
) -> tuple[np.ndarray, np.ndarray]:
    """Move a path's ends onto ``start`` and ``goal`` poses, keeping its shape in between.

    The offsets at the two ends (a translation, and a rotation applied on the left) are
    blended with a minimum-jerk weight, so the added motion starts and ends at rest and the
    path near the goal keeps the demonstrated approach. Poses are (position, quaternion).
    """
    w = minimum_jerk((times - times[0]) / (times[-1] - times[0]))[:, None]
    positions = positions + (1.0 - w) * (start[0] - positions[0]) + w * (goal[0] - positions[-1])
    offset_start = quat.multiply(start[1], quat.conjugate(quaternions[0]))
    offset_goal = quat.multiply(goal[1], quat.conjugate(quaternions[-1]))
    offset = quat.multiply(quat.exp_map(w * shortest_rotation(offset_start, offset_goal)),
                           offset_start)
    return positions, quat.multiply(offset, quaternions)
