"""Orientation DMP on unit quaternions (x, y, z, w), after Ude et al. (2014).

The error is Ude's, ``e = 2 log(g * conj(q))`` (a rotation vector, zero at the goal), and the
output ``q = exp(-e / 2) * g`` is a unit quaternion by construction. The second-order dynamics
act on ``e`` itself (the log-space form of Koutras & Doulgeri, 2019), so they are the same
linear system as the position DMP and roll out exactly, without step-by-step quaternion
integration; for rotations about a fixed axis this coincides with Ude's formulation.

Input quaternions are normalised and made sign-continuous; the goal's sign is the last
sample's, so ``e`` is continuous along the demonstration even beyond half a turn.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from tref6_ros.dmp import quaternion as quat
from tref6_ros.dmp.linear import LinearDMP, PrimitiveBase, check_times
from tref6_ros.dmp.params import DMPParams
from tref6_ros.frames import continuous_quaternions, finite_array, unit_quaternions


def check_quaternions(quaternions: Any, n: int, name: str = "quaternions") -> np.ndarray:
    """Unit, sign-continuous quaternions (n, 4), one row per sample time."""
    q = unit_quaternions(quaternions, name)
    if q.shape != (n, 4):
        raise ValueError(f"{name} must have shape ({n}, 4) to match times, got {q.shape}")
    return continuous_quaternions(q)


def one_quaternion(value: Any, name: str) -> np.ndarray:
    """One unit quaternion (4,), normalised."""
    q = unit_quaternions(value, name)
    if q.shape != (4,):
        raise ValueError(f"{name} must have shape (4,), got {q.shape}")
    return q


def stored_quaternion(value: Any, name: str) -> np.ndarray:
    """A quaternion (4,) read back from a file: must already be unit, and is kept bit-exact."""
    q = finite_array(value, name)
    if q.shape != (4,) or abs(float(np.linalg.norm(q)) - 1.0) > 1e-9:
        raise ValueError(f"{name} must be a unit quaternion (4,), got {q.tolist()}")
    return q


def orientation_error(quaternions: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """``2 log(goal * conj(q_t))`` (T, 3) for sign-continuous ``quaternions`` (T, 4)."""
    return quat.log_map(quat.multiply(goal, quat.conjugate(quaternions)))


def orientation_from_error(error: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """Quaternions (T, 4) ``exp(-e / 2) * goal``: inverse of :func:`orientation_error`."""
    return quat.multiply(quat.exp_map(-error), goal)


def initial_error(start: np.ndarray, goal: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Error ``2 log(goal * conj(start))`` at a new start, signed like ``reference``.

    Of the two signs of ``goal * conj(start)`` the one nearer ``exp(reference / 2)`` (the
    demonstration's initial error) is taken, so a demonstrated turn beyond pi keeps its way.
    """
    error_q = quat.multiply(goal, quat.conjugate(start))
    if np.dot(error_q, quat.exp_map(reference)) < 0.0:
        error_q = -error_q
    return quat.log_map(error_q)


class OrientationDMP(PrimitiveBase):
    """Quaternion DMP: fit on any sampling, roll out between any orientations at any rate.

    Parameters
    ----------
    params
        Gains and basis; ``None`` takes ``config/dmp.yaml`` with ``overrides`` applied.
    """

    def __init__(self, params: DMPParams | None = None, **overrides: Any) -> None:
        super().__init__(params, **overrides)
        self.start: np.ndarray | None = None
        self.goal: np.ndarray | None = None
        self.error0: np.ndarray | None = None

    def fit(self, times: Any, quaternions: Any) -> OrientationDMP:
        """Fit to ``times`` (T,) s and ``quaternions`` (T, 4) x, y, z, w."""
        t = check_times(times)
        q = check_quaternions(quaternions, t.size)
        self.start, self.goal = q[0].copy(), q[-1].copy()
        error = orientation_error(q, self.goal)
        self.error0 = error[0].copy()
        self.core.fit(t - t[0], error)
        return self

    def rollout(
        self,
        start: Any = None,
        goal: Any = None,
        duration: float | None = None,
        n_samples: int | None = None,
        dt: float | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Times (n,) from 0 and quaternions (n, 4); start and goal default to the demo's."""
        self.core.check_fitted()
        if start is None and goal is None:
            error0, goal = self.error0, self.goal
        else:
            start = self.start if start is None else one_quaternion(start, "start")
            goal = self.goal if goal is None else one_quaternion(goal, "goal")
            error0 = initial_error(start, goal, self.error0)
        times, error = self.core.rollout(error0, duration, n_samples, dt)
        return times, orientation_from_error(error, goal)

    def to_dict(self) -> dict[str, Any]:
        """Weights, gains, start and goal as plain Python (for YAML/JSON)."""
        return {"dmp": self.core.to_dict(), "start": self.start.tolist(),
                "goal": self.goal.tolist(), "error0": self.error0.tolist()}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> OrientationDMP:
        """Inverse of :meth:`to_dict`."""
        core = LinearDMP.from_dict(data["dmp"])
        dmp = cls(core.params)
        dmp.core = core
        dmp.start = stored_quaternion(data["start"], "start")
        dmp.goal = stored_quaternion(data["goal"], "goal")
        dmp.error0 = finite_array(data["error0"], "error0", (3,))
        return dmp
