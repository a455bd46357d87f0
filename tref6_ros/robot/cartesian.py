"""Whole Cartesian trajectories to joint space: warm-started IK along the path.

Each waypoint is solved from the previous solution, so consecutive joint configurations stay
on one IK branch and the continuous joints are unwrapped to stay within pi of the previous
point. A waypoint that does not converge is reported (index and residual) and its row of the
output is NaN, so it cannot be mistaken for a valid pose; the next waypoint is solved from the
last good solution.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from tref6_ros.robot.config import load_robot_config
from tref6_ros.robot.ik import solve_ik
from tref6_ros.robot.model import TOOL_FRAME, Gen3


class PlanningStopped(Exception):
    """The caller's ``stop`` predicate asked a long IK to give up (a node shutting down).

    Not a ``ValueError``: nothing is wrong with the path, nobody is to be told it is refused.
    """


def check_stop(stop: Callable[[], bool] | None) -> None:
    """Raise :class:`PlanningStopped` when ``stop`` (None: never) returns True."""
    if stop is not None and stop():
        raise PlanningStopped("planning stopped on request")


@dataclass(frozen=True)
class CartesianReport:
    """What happened to each waypoint of :func:`cartesian_to_joint`.

    Attributes
    ----------
    position_error : ndarray (N,)
        Residual position error of each waypoint's solution (m).
    orientation_error : ndarray (N,)
        Residual orientation error (rad).
    iterations : ndarray (N,) of int
        IK iterations spent on each waypoint.
    unreachable : ndarray of int
        Indices of the waypoints with no converged solution (NaN rows in ``q``).
    jumps : ndarray of int
        Indices whose largest joint change from the previous solution exceeds
        ``max_joint_step`` (the path may leave the Cartesian line between them).
    frame : str
        The model frame the poses were solved for.
    """

    position_error: np.ndarray
    orientation_error: np.ndarray
    iterations: np.ndarray
    unreachable: np.ndarray
    jumps: np.ndarray
    frame: str

    @property
    def ok(self) -> bool:
        """Every waypoint converged."""
        return self.unreachable.size == 0

    def summary(self) -> str:
        """One line: counts and worst residuals."""
        solved = np.setdiff1d(np.arange(self.position_error.size), self.unreachable)
        worst_p = float(np.max(self.position_error[solved], initial=0.0)) * 1e3
        worst_r = float(np.degrees(np.max(self.orientation_error[solved], initial=0.0)))
        return (
            f"{solved.size}/{self.position_error.size} waypoints solved for {self.frame} "
            f"(worst {worst_p:.4f} mm, {worst_r:.4f} deg), {self.unreachable.size} unreachable, "
            f"{self.jumps.size} joint jumps"
        )

    def raise_if_unreachable(self) -> None:
        """Raise a ``ValueError`` listing the unreachable waypoints and their residuals."""
        if self.ok:
            return
        shown = ", ".join(
            f"{i} ({self.position_error[i] * 1e3:.1f} mm, "
            f"{np.degrees(self.orientation_error[i]):.2f} deg)"
            for i in self.unreachable[:10]
        )
        more = "" if self.unreachable.size <= 10 else f" and {self.unreachable.size - 10} more"
        raise ValueError(f"{self.unreachable.size} unreachable waypoints: {shown}{more}")


def _check_poses(positions: object, quaternions: object) -> tuple[np.ndarray, np.ndarray]:
    pos = np.asarray(positions, dtype=float)
    quat = np.asarray(quaternions, dtype=float)
    if pos.ndim != 2 or pos.shape[1] != 3 or pos.shape[0] == 0:
        raise ValueError(f"positions: expected shape (N, 3) with N >= 1, got {pos.shape}")
    if quat.shape != (pos.shape[0], 4):
        raise ValueError(
            f"quaternions: expected shape ({pos.shape[0]}, 4) (x, y, z, w), got {quat.shape}"
        )
    for name, arr in (("positions", pos), ("quaternions", quat)):
        bad = np.flatnonzero(~np.all(np.isfinite(arr), axis=1))
        if bad.size:
            raise ValueError(f"{name}: non-finite values at waypoints {bad[:10].tolist()}")
    norms = np.linalg.norm(quat, axis=1)
    bad = np.flatnonzero(np.abs(norms - 1.0) > 1e-3)
    if bad.size:
        raise ValueError(
            f"quaternions: not unit at waypoints {bad[:10].tolist()} "
            f"(norms {norms[bad[:3]].round(4).tolist()})"
        )
    return pos, quat


def cartesian_to_joint(
    model: Gen3,
    positions: object,
    quaternions: object,
    q_start: object,
    *,
    frame: str = TOOL_FRAME,
    first_restarts: int | None = None,
    max_joint_step: float | None = None,
    stop: Callable[[], bool] | None = None,
    **ik_settings: float | int | None,
) -> tuple[np.ndarray, CartesianReport]:
    """Joint waypoints for a Cartesian pose trajectory, warm-started from ``q_start``.

    Parameters
    ----------
    model : Gen3
        The arm model (its tool offset defines ``tool_frame``).
    positions : array_like (N, 3)
        Positions of ``frame`` in ``base_link`` (m).
    quaternions : array_like (N, 4)
        Orientations, unit quaternions in ROS order (x, y, z, w).
    q_start : array_like (7,)
        Current joint state (rad), inside the joint limits; seeds the first waypoint.
    frame : str
        Model frame the poses are of (default ``tool_frame``).
    first_restarts : int, optional
        Random restarts allowed for the first waypoint only (later ones are warm-started and
        never restarted, which would jump to another IK branch). Default: config.
    max_joint_step : float, optional
        Joint change (rad) between consecutive solutions above which a jump is reported.
    stop : callable, optional
        Asked before each waypoint; when it returns True the solve ends with
        :class:`PlanningStopped` (a far path takes seconds: a node that shuts down cannot wait).
    **ik_settings
        Forwarded to :func:`tref6_ros.robot.ik.solve_ik` (tolerances, iterations...).

    Returns
    -------
    q : ndarray (N, 7)
        Joint angles, continuous joints unwrapped along the path; NaN rows where unreachable.
    report : CartesianReport
        Residuals, unreachable indices and jumps; check ``report.ok``.

    Raises
    ------
    ValueError
        On malformed or non-finite poses, or a start state outside the joint limits.
    PlanningStopped
        When ``stop`` returned True.
    """
    cfg = load_robot_config().cartesian
    restarts = cfg.first_restarts if first_restarts is None else int(first_restarts)
    jump = cfg.max_joint_step if max_joint_step is None else float(max_joint_step)
    pos, quat = _check_poses(positions, quaternions)
    start = model.limits.require_within(q_start, "q_start")
    if start.ndim != 1:
        raise ValueError(f"q_start: expected shape (7,), got {start.shape}")
    fid = model.frame_id(frame)

    n = pos.shape[0]
    targets = np.tile(np.eye(4), (n, 1, 1))
    targets[:, :3, :3] = Rotation.from_quat(quat).as_matrix()
    targets[:, :3, 3] = pos
    q_out = np.full((n, model.n_joints), np.nan)
    p_err = np.zeros(n)
    r_err = np.zeros(n)
    iters = np.zeros(n, dtype=int)
    previous = start
    for i in range(n):
        check_stop(stop)
        if i == 0:
            result = model.solve(targets[0], start, frame, restarts=restarts, **ik_settings)
        else:
            result = solve_ik(model, targets[i], previous, fid, **ik_settings)
        p_err[i], r_err[i], iters[i] = (
            result.position_error,
            result.orientation_error,
            result.iterations,
        )
        if result.converged:
            q_out[i] = model.limits.unwrap(result.q[None], reference=previous)[0]
            previous = q_out[i]

    unreachable = np.flatnonzero(np.isnan(q_out[:, 0]))
    solved = np.flatnonzero(~np.isnan(q_out[:, 0]))
    chain = np.vstack([start, q_out[solved]])
    steps = np.max(np.abs(np.diff(chain, axis=0)), axis=1)
    jumps = solved[steps > jump]
    report = CartesianReport(p_err, r_err, iters, unreachable, jumps, frame)
    return q_out, report
