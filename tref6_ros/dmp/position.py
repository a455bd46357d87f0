"""Discrete position DMP (Ijspeert et al. 2013) for Cartesian positions (T, 3) in metres.

The goal-relative signal is ``e = y - g``; the forcing term is not multiplied by
``(g - y0)`` (that per-dimension factor divides by zero when a coordinate ends where it
started, as a wiping stroke or a door arc can); goal scaling of the paper's deployment rule
is applied by the caller as an explicit ``forcing_scale``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from tref6_ros.dmp.linear import LinearDMP, PrimitiveBase, check_times
from tref6_ros.dmp.params import DMPParams
from tref6_ros.frames import finite_array, positions_array


def check_positions(positions: Any, n: int, name: str = "positions") -> np.ndarray:
    """Positions (n, 3): finite, one row per sample time."""
    p = positions_array(positions, name)
    if p.shape != (n, 3):
        raise ValueError(f"{name} must have shape ({n}, 3) to match times, got {p.shape}")
    return p


def point(value: Any, name: str) -> np.ndarray:
    """One finite position (3,)."""
    p = finite_array(value, name)
    if p.shape != (3,):
        raise ValueError(f"{name} must have shape (3,), got {p.shape}")
    return p


class PositionDMP(PrimitiveBase):
    """Position DMP: fit on any sampling, roll out from any start to any goal at any rate.

    Parameters
    ----------
    params
        Gains and basis; ``None`` takes ``config/dmp.yaml`` with ``overrides`` applied
        (for example ``n_basis=30``).
    """

    def __init__(self, params: DMPParams | None = None, **overrides: Any) -> None:
        super().__init__(params, **overrides)
        self.start: np.ndarray | None = None
        self.goal: np.ndarray | None = None

    def fit(self, times: Any, positions: Any) -> PositionDMP:
        """Fit to a demonstration: ``times`` (T,) s, ``positions`` (T, 3) m."""
        t = check_times(times)
        y = check_positions(positions, t.size)
        self.start, self.goal = y[0].copy(), y[-1].copy()
        self.core.fit(t - t[0], y - self.goal)
        return self

    def rollout(
        self,
        start: Any = None,
        goal: Any = None,
        duration: float | None = None,
        n_samples: int | None = None,
        dt: float | None = None,
        forcing_scale: float = 1.0,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Times (n,) from 0 and positions (n, 3); start and goal default to the demo's."""
        self.core.check_fitted()
        start = self.start if start is None else point(start, "start")
        goal = self.goal if goal is None else point(goal, "goal")
        times, e = self.core.rollout(start - goal, duration, n_samples, dt, forcing_scale)
        return times, e + goal

    def to_dict(self) -> dict[str, Any]:
        """Weights, gains, start and goal as plain Python (for YAML/JSON)."""
        return {"dmp": self.core.to_dict(), "start": self.start.tolist(),
                "goal": self.goal.tolist()}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> PositionDMP:
        """Inverse of :meth:`to_dict`."""
        core = LinearDMP.from_dict(data["dmp"])
        dmp = cls(core.params)
        dmp.core = core
        dmp.start, dmp.goal = point(data["start"], "start"), point(data["goal"], "goal")
        return dmp
