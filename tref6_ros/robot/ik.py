"""Damped least-squares inverse kinematics on the SE(3) log error (pinocchio).

One Gauss-Newton / Levenberg-Marquardt step per iteration: the error is
``e = log6(oMf^-1 * oMdes)`` in the frame itself, its Jacobian ``Jlog6(...) * J_local``, and
the damping ``damping + |e|^2`` (large far from the target for robustness, vanishing near it
for quadratic convergence). Revolute joints are clipped to their limits after every step;
continuous joints are free and stay near the seed.

The Gen3 is redundant (7 joints, 6 task dimensions): the first step of each solve also moves
the arm in the (damped) null space of the Jacobian towards the middle of the limited joints'
ranges, never larger than the task step itself. One such step per waypoint of a
warm-started path is the secondary task of resolved-rate control: the elbow's self-motion
keeps joint_2 and joint_6 away from their limits instead of drifting onto them. Joint_4 is
fixed by the shoulder-wrist distance and cannot be helped this way.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin
from scipy.spatial.transform import Rotation

from tref6_ros.robot.config import load_robot_config

if TYPE_CHECKING:
    from tref6_ros.robot.model import Gen3


@dataclass(frozen=True)
class IKResult:
    """Outcome of one IK solve.

    Attributes
    ----------
    q : ndarray (7,)
        Best joint angles found (rad).
    position_error : float
        Distance between the reached and the target position (m).
    orientation_error : float
        Angle between the reached and the target orientation (rad).
    iterations : int
        Iterations of the attempt that produced ``q``.
    converged : bool
        Both errors below their tolerances.
    """

    q: np.ndarray
    position_error: float
    orientation_error: float
    iterations: int
    converged: bool

    @property
    def cost(self) -> float:
        """Scalar residual used to rank failed attempts (m + rad, like the log6 norm)."""
        return float(np.hypot(self.position_error, self.orientation_error))


class UnreachableError(ValueError):
    """No joint configuration within the limits puts the frame at the target pose."""

    def __init__(self, target: np.ndarray, frame: str, result: IKResult) -> None:
        self.target = np.array(target)
        self.frame = frame
        self.result = result
        quat = Rotation.from_matrix(self.target[:3, :3]).as_quat()
        xyz = np.round(self.target[:3, 3], 4).tolist()
        super().__init__(
            f"unreachable target for {frame}: position {xyz} m, "
            f"quaternion (x, y, z, w) {np.round(quat, 4).tolist()}; best residual "
            f"{result.position_error * 1e3:.2f} mm, {np.degrees(result.orientation_error):.3f} deg "
            f"after {result.iterations} iterations"
        )


def centring_gradient(q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Gradient of ``sum ((q - c) / h)^2 / 2`` over the joints with limits.

    ``c`` is the middle of a joint's range and ``h`` its half-width, so each joint's term is
    its distance from the middle as a fraction of the way to a limit. Continuous joints
    (infinite limits) contribute nothing.
    """
    limited = np.isfinite(lower) & np.isfinite(upper)
    lo, up = np.where(limited, lower, -1.0), np.where(limited, upper, 1.0)
    half = (up - lo) / 2.0
    return np.where(limited, (q - (up + lo) / 2.0) / half**2, 0.0)


def solve_ik(
    robot: Gen3,
    target: np.ndarray,
    seed: np.ndarray,
    frame_id: int,
    *,
    position_tolerance: float | None = None,
    orientation_tolerance: float | None = None,
    max_iterations: int | None = None,
    damping: float | None = None,
    max_step: float | None = None,
    posture_gain: float | None = None,
) -> IKResult:
    """One damped least-squares attempt from ``seed`` (inputs already checked by the caller).

    Parameters
    ----------
    robot : Gen3
        Model whose pinocchio data is used as scratch space.
    target : ndarray (4, 4)
        Target pose of the frame in ``base_link``.
    seed : ndarray (7,)
        Start joint angles, inside the limits.
    frame_id : int
        Pinocchio frame index.
    position_tolerance, orientation_tolerance, max_iterations, damping, max_step, posture_gain
        Default: ``config/robot.yaml`` (section ``ik``). ``posture_gain`` scales the
        null-space step down :func:`centring_gradient` (0 switches it off).

    Returns
    -------
    IKResult
        Never raises on non-convergence: ``converged`` tells.
    """
    cfg = load_robot_config().ik
    p_tol = cfg.position_tolerance if position_tolerance is None else position_tolerance
    r_tol = cfg.orientation_tolerance if orientation_tolerance is None else orientation_tolerance
    n_iter = cfg.max_iterations if max_iterations is None else int(max_iterations)
    lam0 = cfg.damping if damping is None else damping
    step_cap = cfg.max_step if max_step is None else max_step
    gain = cfg.posture_gain if posture_gain is None else float(posture_gain)
    if not gain >= 0.0:
        raise ValueError(f"posture_gain must be >= 0 (0 = off), got {gain}")

    model, data = robot.model, robot.data
    lower, upper = robot.limits.lower, robot.limits.upper
    desired = pin.SE3(target[:3, :3], target[:3, 3])
    eye6 = np.eye(6)
    q = np.array(seed, dtype=float)
    for iteration in range(n_iter + 1):
        pin.computeJointJacobians(model, data, robot.to_pinocchio(q))
        current = pin.updateFramePlacement(model, data, frame_id)
        delta = current.actInv(desired)
        err = pin.log6(delta).vector
        pos_err = float(np.linalg.norm(desired.translation - current.translation))
        rot_err = float(np.linalg.norm(err[3:]))
        if pos_err <= p_tol and rot_err <= r_tol:
            return IKResult(q, pos_err, rot_err, iteration, True)
        if iteration == n_iter:
            break
        jac = pin.Jlog6(delta.inverse()) @ pin.getFrameJacobian(model, data, frame_id, pin.LOCAL)
        lam = lam0 + float(err @ err)
        gram = jac @ jac.T + lam * eye6
        dq = jac.T @ np.linalg.solve(gram, err)
        if gain > 0.0 and iteration == 0:
            grad = centring_gradient(q, lower, upper)
            null = gain * (grad - jac.T @ np.linalg.solve(gram, jac @ grad))
            # The self-motion never outpaces the task step (still targets: no drift).
            dq -= null * min(
                1.0, float(np.max(np.abs(dq))) / max(float(np.max(np.abs(null))), 1e-12)
            )
        largest = float(np.max(np.abs(dq)))
        if largest > step_cap:
            dq *= step_cap / largest
        q = np.clip(q + dq, lower, upper)
    return IKResult(q, pos_err, rot_err, n_iter, False)
