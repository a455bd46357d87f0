"""The arc-length model in position space: a noisy recording's point from its positions.

Under ``parameterization="arc_length"`` the estimator's model is that the path's curvature
vector points at p. A curve whose principal normal always passes through p keeps its
distance to p (d/ds |x - p|^2 = 2 T.(x - p) = 0) and, bending only towards p, is a great
circle of that sphere: a circle about p in a plane through p. With white position noise
the maximum-likelihood p of that model is the robust least-squares fit of such an orbit to
the positions themselves (:func:`fit_orbit`: ``scipy.optimize.least_squares`` with a
soft-L1 loss; residuals the distance to the circle's sphere and to its plane), which uses
every sample once instead of differentiating twice: at millimetres of noise far more
precise than the directions of curvature vectors.

It is used only when it holds: when the orbit explains the recording to within its
measured noise (RMS residual at most ORBIT_CONSISTENCY times the noise, or ORBIT_RELATIVE of
the radius: the size of a hand's tremor on a door's arc) and agrees with the
directional estimate (Mahalanobis distance under both covariances below AGREEMENT_CHI2).
Otherwise -- a wiping loop, a peg's descent, any path that is not one orbit -- the
directional estimate stands. Its covariance is (J^T J)^-1 s^2 from the fit's Jacobian.

When the orbit explains the positions but disagrees with the directional estimate, the
two cues contradict each other: the directional point is kept and flagged
(:func:`tref6_ros.influence.inference.flag_disagreement`). A recording with no measured
noise -- smooth tremor of a few hertz, which the curvature directions follow -- is
checked that way too, with a plain least-squares orbit (no noise scale for the loss).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.optimize import least_squares

# the orbit must explain the positions to within this many times the measured noise, or
# within ORBIT_RELATIVE of its radius (hand tremor of a few millimetres on a door's arc)
ORBIT_CONSISTENCY = 1.5
ORBIT_RELATIVE = 0.01
# ... and agree with the directional estimate: chi-square with D dof at 99.9 %
AGREEMENT_CHI2 = {2: 13.8, 3: 16.3}
# soft-L1 loss scale, in measured-noise units
LOSS_SCALE = 2.0
# at most this many samples enter the fit: denser recordings are averaged in blocks of
# consecutive samples (noise / sqrt(block); the motion is smooth over a block)
MAX_SAMPLES = 800


class Orbit(NamedTuple):
    """A fitted orbit: its centre (the point), covariance of the centre, radius, RMS residual."""

    point: np.ndarray
    covariance: np.ndarray
    radius: float
    rms: float


def _plane_basis(normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    helper = np.array([1.0, 0.0, 0.0]) if abs(normal[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(normal, helper)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(normal, e1)


def fit_orbit(positions: np.ndarray, start: np.ndarray, noise: float, robust: bool = True
              ) -> Orbit | None:
    """Robust least-squares circle about p, in a plane through p, to the positions.

    Parameters
    ----------
    positions : ndarray, shape (n, D)
        The moving samples (raw, noisy), D = 2 or 3; above MAX_SAMPLES, averaged in blocks.
    start : ndarray, shape (D,)
        Where the fit starts (the directional estimate).
    noise : float
        Measured white position noise (m); sets the robust loss's scale.
    robust : bool
        Soft-L1 loss (True) or plain least squares (False: for a recording with no
        measured noise, which gives the robust loss no scale).

    Returns
    -------
    Orbit or None
        None if the fit fails or is degenerate.
    """
    block = -(-positions.shape[0] // MAX_SAMPLES)
    usable = positions.shape[0] // block * block
    x = positions[:usable].reshape(-1, block, positions.shape[1]).mean(axis=1)
    noise = noise / np.sqrt(block)
    dim = x.shape[1]
    r0 = float(np.mean(np.linalg.norm(x - start, axis=1)))
    if dim == 3:
        normal0 = np.linalg.svd(x - x.mean(axis=0), full_matrices=False)[2][-1]
        e1, e2 = _plane_basis(normal0)

        def residuals(theta: np.ndarray) -> np.ndarray:
            p, r = theta[:3], theta[3]
            n = normal0 + theta[4] * e1 + theta[5] * e2
            n = n / np.linalg.norm(n)
            d = x - p
            return np.concatenate([np.linalg.norm(d, axis=1) - r, d @ n])

        theta0 = np.concatenate([start, [r0, 0.0, 0.0]])
    else:

        def residuals(theta: np.ndarray) -> np.ndarray:
            return np.linalg.norm(x - theta[:2], axis=1) - theta[2]

        theta0 = np.concatenate([start, [r0]])
    scale = LOSS_SCALE * max(noise, 1e-12)
    try:
        fit = least_squares(residuals, theta0, loss="soft_l1" if robust else "linear",
                            f_scale=scale, x_scale="jac")
    except (ValueError, np.linalg.LinAlgError):
        return None
    res = residuals(fit.x)
    rms = float(np.sqrt(np.mean(res * res)))
    jac = fit.jac
    try:
        cov = np.linalg.pinv(jac.T @ jac) * max(rms, noise) ** 2
    except np.linalg.LinAlgError:
        return None
    point = fit.x[:dim]
    if not np.all(np.isfinite(point)) or not np.all(np.isfinite(cov)):
        return None
    # the RMS residual per recorded sample (a block mean has 1 / sqrt(block) of it)
    return Orbit(point, cov[:dim, :dim], float(fit.x[dim]), rms * np.sqrt(block))


def orbit_explains(orbit: Orbit, noise: float) -> bool:
    """Whether the orbit explains the positions: RMS residual within the noise or radius."""
    return orbit.rms <= max(ORBIT_CONSISTENCY * noise, ORBIT_RELATIVE * orbit.radius)


def orbit_distance(orbit: Orbit, point: np.ndarray, covariance: np.ndarray) -> float:
    """Squared Mahalanobis distance of ``point`` from the orbit's centre, both covariances.

    Infinite when their sum is singular.
    """
    off = orbit.point - point
    try:
        return float(off @ np.linalg.solve(orbit.covariance + covariance, off))
    except np.linalg.LinAlgError:
        return float("inf")


def orbit_agrees(orbit: Orbit, point: np.ndarray, covariance: np.ndarray, noise: float) -> bool:
    """Whether the orbit explains the positions (RMS vs noise) and agrees with ``point``."""
    return (orbit_explains(orbit, noise)
            and orbit_distance(orbit, point, covariance) <= AGREEMENT_CHI2[point.shape[0]])
