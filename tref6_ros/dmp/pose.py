"""6-DoF pose DMP: a position DMP and an orientation DMP sharing one phase, basis and fit.

Both signals are goal-relative 3-vectors (``y - g`` and ``2 log(g * conj(q))``), so they are
stacked into one 6-dimensional :class:`~tref6_ros.dmp.linear.LinearDMP`: one design matrix,
one least-squares solve with six right-hand sides, one filter pass for the rollout.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from tref6_ros.dmp.linear import LinearDMP, PrimitiveBase, check_times
from tref6_ros.dmp.orientation import (
    check_quaternions,
    initial_error,
    one_quaternion,
    orientation_error,
    orientation_from_error,
    stored_quaternion,
)
from tref6_ros.dmp.params import DMPParams
from tref6_ros.dmp.position import check_positions, point
from tref6_ros.frames import finite_array


class PoseDMP(PrimitiveBase):
    """Pose DMP over positions (T, 3) m and quaternions (T, 4) x, y, z, w.

    Parameters
    ----------
    params
        Gains and basis; ``None`` takes ``config/dmp.yaml`` with ``overrides`` applied.
    """

    def __init__(self, params: DMPParams | None = None, **overrides: Any) -> None:
        super().__init__(params, **overrides)
        self.start_position: np.ndarray | None = None
        self.goal_position: np.ndarray | None = None
        self.start_quaternion: np.ndarray | None = None
        self.goal_quaternion: np.ndarray | None = None
        self.error0: np.ndarray | None = None

    def fit(self, times: Any, positions: Any, quaternions: Any) -> PoseDMP:
        """Fit to ``times`` (T,) s, ``positions`` (T, 3) m and ``quaternions`` (T, 4)."""
        t = check_times(times)
        y = check_positions(positions, t.size)
        q = check_quaternions(quaternions, t.size)
        self.start_position, self.goal_position = y[0].copy(), y[-1].copy()
        self.start_quaternion, self.goal_quaternion = q[0].copy(), q[-1].copy()
        rot_error = orientation_error(q, self.goal_quaternion)
        self.error0 = rot_error[0].copy()
        self.core.fit(t - t[0], np.hstack((y - self.goal_position, rot_error)))
        return self

    def rollout(
        self,
        start_position: Any = None,
        start_quaternion: Any = None,
        goal_position: Any = None,
        goal_quaternion: Any = None,
        duration: float | None = None,
        n_samples: int | None = None,
        dt: float | None = None,
        position_scale: float = 1.0,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Times (n,) from 0, positions (n, 3) and quaternions (n, 4).

        Starts and goals default to the demonstration's. ``position_scale`` multiplies the
        position forcing term (the paper's goal scaling); orientations are never scaled.
        """
        self.core.check_fitted()
        y0 = self.start_position if start_position is None else point(start_position,
                                                                      "start_position")
        g = self.goal_position if goal_position is None else point(goal_position,
                                                                   "goal_position")
        if start_quaternion is None and goal_quaternion is None:
            r0, qg = self.error0, self.goal_quaternion
        else:
            q0 = (self.start_quaternion if start_quaternion is None
                  else one_quaternion(start_quaternion, "start_quaternion"))
            qg = (self.goal_quaternion if goal_quaternion is None
                  else one_quaternion(goal_quaternion, "goal_quaternion"))
            r0 = initial_error(q0, qg, self.error0)
        if not np.isfinite(position_scale):
            raise ValueError(f"position_scale must be finite, got {position_scale}")
        scale = np.array([position_scale] * 3 + [1.0] * 3)
        times, e = self.core.rollout(np.concatenate((y0 - g, r0)), duration, n_samples, dt,
                                     scale)
        return times, e[:, :3] + g, orientation_from_error(e[:, 3:], qg)

    def to_dict(self) -> dict[str, Any]:
        """Weights, gains, starts and goals as plain Python (for YAML/JSON)."""
        self.core.check_fitted()
        return {
            "dmp": self.core.to_dict(),
            "start_position": self.start_position.tolist(),
            "goal_position": self.goal_position.tolist(),
            "start_quaternion": self.start_quaternion.tolist(),
            "goal_quaternion": self.goal_quaternion.tolist(),
            "error0": self.error0.tolist(),
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> PoseDMP:
        """Inverse of :meth:`to_dict`."""
        try:
            core = LinearDMP.from_dict(data["dmp"])
            dmp = cls(core.params)
            dmp.core = core
            dmp.start_position = point(data["start_position"], "start_position")
            dmp.goal_position = point(data["goal_position"], "goal_position")
            dmp.start_quaternion = stored_quaternion(data["start_quaternion"],
                                                     "start_quaternion")
            dmp.goal_quaternion = stored_quaternion(data["goal_quaternion"], "goal_quaternion")
            dmp.error0 = finite_array(data["error0"], "error0", (3,))
        except (KeyError, TypeError) as exc:
            raise ValueError(f"not a pose DMP description: {exc}") from exc
        if core.weights.shape[1] != 6:
            raise ValueError(f"pose DMP weights need 6 columns, got {core.weights.shape[1]}")
        return dmp
