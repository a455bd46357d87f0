"""A D-dimensional discrete DMP in goal-relative coordinates: least-squares fit and rollout.

The position and orientation DMPs (and the pose DMP that stacks them) map their signals to a
goal-relative vector ``e(t)`` that must reach 0 at the end, and use this class for the rest:
forcing target, weights, and the exact rollout of :mod:`tref6_ros.dmp.transformation`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.linalg

from tref6_ros.dmp.basis import GaussianBasis
from tref6_ros.dmp.canonical import phase
from tref6_ros.dmp.params import DMPParams, dmp_params
from tref6_ros.dmp.transformation import TransformationSystem
from tref6_ros.frames import finite_array

#: Fewest samples a demonstration may have (second differences need at least 3 per side).
MIN_SAMPLES = 5


def check_times(times: Any, n_min: int = MIN_SAMPLES) -> np.ndarray:
    """Sample times (T,) in s: finite, strictly increasing, at least ``n_min`` of them.

    Raises
    ------
    ValueError
        Naming the problem (shape, NaN, not increasing, too few samples).
    """
    t = finite_array(times, "times")
    if t.ndim != 1:
        raise ValueError(f"times must have shape (T,), got {t.shape}")
    if t.size < n_min:
        raise ValueError(f"need at least {n_min} samples, got {t.size}")
    steps = np.diff(t)
    if np.any(steps <= 0.0):
        k = int(np.flatnonzero(steps <= 0.0)[0])
        raise ValueError(f"times must be strictly increasing (times[{k + 1}] <= times[{k}])")
    return t


def rollout_grid(
    duration: float, n_samples: int | None = None, dt: float | None = None
) -> tuple[np.ndarray, float]:
    """Uniform grid over ``[0, duration]``: ``n_samples`` points, or the step closest to ``dt``.

    Returns the times and the step. With ``dt``, the step is ``duration / ceil(duration / dt)``
    (never longer than ``dt``) so that the grid ends exactly at ``duration``.
    """
    if not np.isfinite(duration) or duration <= 0.0:
        raise ValueError(f"duration must be positive and finite, got {duration}")
    if n_samples is not None and dt is not None:
        raise ValueError("give n_samples or dt, not both")
    if dt is not None:
        if not np.isfinite(dt) or dt <= 0.0:
            raise ValueError(f"dt must be positive and finite, got {dt}")
        n_samples = int(np.ceil(duration / dt - 1e-9)) + 1
    if n_samples is None or int(n_samples) < 2:
        raise ValueError(f"n_samples must be an integer >= 2, got {n_samples}")
    n_samples = int(n_samples)
    step = duration / (n_samples - 1)
    return np.arange(n_samples) * step, step


class LinearDMP:
    """Discrete DMP of a D-dimensional goal-relative signal ``e`` (``e = 0`` at the goal).

    Parameters
    ----------
    params
        Gains, basis and regularisation (:class:`~tref6_ros.dmp.params.DMPParams`).
    """

    def __init__(self, params: DMPParams) -> None:
        self.params = params
        self.system = TransformationSystem(params.alpha_z, params.beta_z)
        self.basis = GaussianBasis(params.n_basis, params.alpha_s, params.basis_overlap)
        self.weights: np.ndarray | None = None
        self.duration: float | None = None
        self.n_fit: int | None = None

    def fit(self, times: np.ndarray, e: np.ndarray) -> LinearDMP:
        """Least-squares weights (N, D) so the DMP follows ``e`` (T, D) sampled at ``times``.

        ``times`` are already checked and start at 0; ``e`` ends at (or near) 0.
        """
        duration = float(times[-1])
        target = self.system.forcing_target(times, e, duration)
        design = self.basis.design(phase(times, duration, self.params.alpha_s))
        gram = design.T @ design
        ridge = self.params.regularization * np.trace(gram) / gram.shape[0]
        gram[np.diag_indices_from(gram)] += ridge
        self.weights = scipy.linalg.solve(gram, design.T @ target, assume_a="pos",
                                          check_finite=False)
        self.duration = duration
        self.n_fit = int(times.size)
        return self

    def forcing(self, times: np.ndarray, duration: float) -> np.ndarray:
        """Forcing term (n, D) at ``times`` of a rollout lasting ``duration``."""
        self.check_fitted()
        return self.basis.design(phase(times, duration, self.params.alpha_s)) @ self.weights

    def rollout(
        self,
        e0: np.ndarray,
        duration: float | None = None,
        n_samples: int | None = None,
        dt: float | None = None,
        forcing_scale: float | np.ndarray = 1.0,
        velocity0: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Times (n,) and goal-relative signal (n, D) from ``e(0) = e0``.

        The grid is uniform: ``n_samples`` points, or a step of at most ``dt``, or by default
        as many points as the demonstration had.
        ``duration`` (default: the demonstration's) rescales time; ``forcing_scale`` multiplies
        the forcing term, per dimension if an array (the paper's goal scaling enters here).
        """
        self.check_fitted()
        duration = self.duration if duration is None else float(duration)
        if n_samples is None and dt is None:
            n_samples = self.n_fit
        times, step = rollout_grid(duration, n_samples, dt)
        forcing = self.forcing(times, duration)
        if np.any(np.asarray(forcing_scale) != 1.0):
            forcing *= forcing_scale
        return times, self.system.integrate(np.asarray(e0, dtype=float), forcing, duration,
                                            step, velocity0)

    def check_fitted(self) -> None:
        """Raise ``ValueError`` unless :meth:`fit` (or :meth:`from_dict`) has run."""
        if self.weights is None:
            raise ValueError("DMP is not fitted: call fit() first")

    def to_dict(self) -> dict[str, Any]:
        """Weights, duration and parameters as plain Python (for YAML/JSON)."""
        self.check_fitted()
        return {
            "params": self.params.to_dict(),
            "duration": float(self.duration),
            "n_fit": int(self.n_fit),
            "weights": self.weights.tolist(),
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> LinearDMP:
        """Inverse of :meth:`to_dict`."""
        try:
            dmp = cls(DMPParams.from_dict(data["params"]))
            weights = finite_array(data["weights"], "weights")
            duration = float(data["duration"])
            n_fit = int(data["n_fit"])
        except (KeyError, TypeError) as exc:
            raise ValueError(f"not a DMP description: {exc}") from exc
        if weights.ndim != 2 or weights.shape[0] != dmp.basis.n:
            raise ValueError(f"weights must have shape ({dmp.basis.n}, D), got {weights.shape}")
        if not np.isfinite(duration) or duration <= 0.0:
            raise ValueError(f"duration must be positive, got {duration}")
        dmp.weights, dmp.duration, dmp.n_fit = weights, duration, max(2, n_fit)
        return dmp


class PrimitiveBase:
    """What the position, orientation and pose DMPs share: their parameters and linear core.

    Parameters
    ----------
    params
        Gains and basis; ``None`` takes ``config/dmp.yaml`` with ``overrides`` applied.
    """

    def __init__(self, params: DMPParams | None = None, **overrides: Any) -> None:
        self.params = params.updated(**overrides) if params else dmp_params(**overrides)
        self.core = LinearDMP(self.params)

    @property
    def duration(self) -> float:
        """Duration of the fitted demonstration (s)."""
        self.core.check_fitted()
        return float(self.core.duration)
