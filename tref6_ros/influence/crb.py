"""The directional Cramer-Rao bound: the yardstick of a magnitude-free estimator.

For directions y_t ~ PN(mu_t, sigma^2 I) with mu_t the unit vector from x_t to p, the
Fisher information of p is

    F = J(sigma) sum_t (I - u_t u_t^T) / r_t^2,

u_t = (p - x_t) / r_t, with J(sigma) -> 1 / sigma^2 for small noise (the protocol's
formula) and the exact projected-normal factor ``direction_information`` otherwise. The
bound on the RMSE of any unbiased estimator that uses only the directions is
sqrt(trace F^-1); the protocol quotes its mean over seeds.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from tref6_ros.influence.projected_normal import direction_information


@lru_cache(maxsize=64)
def _information_factor(sigma: float, dim: int) -> float:
    return float(direction_information(sigma, dim))


def fisher_information(
    positions: np.ndarray,
    point: np.ndarray,
    sigma: float,
    *,
    exact: bool = True,
    magnitudes: np.ndarray | None = None,
) -> np.ndarray:
    """Fisher information (D, D) about ``point`` from the directions at ``positions``.

    Parameters
    ----------
    positions : ndarray, shape (n, D)
        Where the acceleration samples sit.
    point : ndarray, shape (D,)
        The true influence point.
    sigma : float
        Direction-noise scale (> 0).
    exact : bool
        Use the exact projected-normal factor J(sigma); False gives the small-noise
        1 / sigma^2 of influence-protocol.md.
    magnitudes : ndarray, shape (n,), optional
        For noise *added* to the force (the authors' sequential script): the noise-free
        force magnitude m_t of each sample, so that its direction noise is sigma / m_t and
        it carries m_t^2 / sigma^2 times the information (small-noise factor; ``exact``
        is then ignored).
    """
    if sigma <= 0:
        raise ValueError(f"sigma must be > 0 for a finite bound, got {sigma}")
    dim = positions.shape[1]
    d = point - positions
    r2 = np.einsum("ij,ij->i", d, d)
    if magnitudes is not None:
        w = np.asarray(magnitudes, dtype=float) ** 2 / sigma**2 / r2
        return np.eye(dim) * w.sum() - (d * (w / r2)[:, None]).T @ d
    geometry = np.eye(dim) * np.sum(1.0 / r2) - (d * (1.0 / r2**2)[:, None]).T @ d
    factor = _information_factor(float(sigma), dim) if exact else 1.0 / sigma**2
    return factor * geometry


def rmse_bound(
    positions: np.ndarray,
    point: np.ndarray,
    sigma: float,
    *,
    exact: bool = True,
    magnitudes: np.ndarray | None = None,
) -> float:
    """sqrt(trace F^-1): the smallest RMSE a magnitude-free unbiased estimator can reach."""
    info = fisher_information(positions, point, sigma, exact=exact, magnitudes=magnitudes)
    return float(np.sqrt(np.trace(np.linalg.inv(info))))
