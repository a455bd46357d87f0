"""Inverse-dynamics triangulation: the point nearest, in least squares, to all acceleration rays."""

from __future__ import annotations

import numpy as np


def unit_directions(accel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit acceleration directions and the mask of samples with a non-zero acceleration."""
    norms = np.linalg.norm(accel, axis=1)
    keep = norms > 0
    return accel[keep] / norms[keep, None], keep


def triangulate(
    positions: np.ndarray, directions: np.ndarray, weights: np.ndarray | None = None
) -> np.ndarray:
    """Least-squares intersection of the rays x_t + s a_t (paper, Appendix C).

    Minimises sum_t w_t |(I - a_t a_t^T)(x_t - p)|^2, whose normal equations are
    (sum_t w_t P_t) p = sum_t w_t P_t x_t with P_t = I - a_t a_t^T.

    Parameters
    ----------
    positions : ndarray, shape (n, D)
        Ray origins.
    directions : ndarray, shape (n, D)
        Unit ray directions.
    weights : ndarray, shape (n,), optional
        Non-negative weights (default: all ones, the published baseline).
    """
    w = np.ones(positions.shape[0]) if weights is None else weights
    dim = positions.shape[1]
    proj_sum = np.eye(dim) * w.sum() - (directions * w[:, None]).T @ directions
    along = np.einsum("ij,ij->i", directions, positions)
    rhs = (w[:, None] * (positions - along[:, None] * directions)).sum(axis=0)
    return np.linalg.solve(proj_sum, rhs)


def ray_distances_sq(
    point: np.ndarray, positions: np.ndarray, directions: np.ndarray
) -> np.ndarray:
    """Squared distance from ``point`` to each ray's line."""
    offset = point - positions
    along = np.einsum("ij,ij->i", offset, directions)
    return np.einsum("ij,ij->i", offset, offset) - along**2
