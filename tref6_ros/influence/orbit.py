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

The rests the measurement dropped (they carry no curvature) are positions all the same:
a rest whose mean lies on the orbit fitted to the moving samples, to within its own noise
and the orbit's covariance (:func:`rest_on_orbit`, chi-square at 99.9 %), is the hand
holding the handle at the arc's end, and the orbit is refitted with it
(:func:`with_rests`): at 30 Hz and millimetres of noise the arc's ends pin the centre far
better than its few moving samples do. A rest off the orbit (before a reach) stays out.

When the orbit explains the positions but disagrees with the directional estimate, the
two cues contradict each other: on a noisy recording the orbit's centre is kept when its
uncertainty is below both the gap and the directional uncertainty (the better-conditioned
cue); otherwise the directional point is kept and flagged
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
# a rest's mean on the orbit: chi-square with 1 (2-D) or 2 (3-D) dof at 99.9 %
REST_CHI2 = {1: 10.8, 2: 13.8}
# fewest samples of a rest tested (fewer: the speed fit's edge, not a rest)
REST_MIN_SAMPLES = 3
# at most this many samples enter the fit: denser recordings are averaged in blocks of
# consecutive samples (noise / sqrt(block); the motion is smooth over a block)
MAX_SAMPLES = 800


class Orbit(NamedTuple):
    """A fitted orbit: its centre (the point), covariance of the centre, radius, RMS residual.

    ``params`` / ``params_covariance`` the fitted parameters (centre, radius and, in 3-D,
    the plane's two tilts about ``basis`` = (normal0, e1, e2); None in 2-D) and their
    covariance, for predicting where the orbit passes (:func:`rest_on_orbit`).
    """

    point: np.ndarray
    covariance: np.ndarray
    radius: float
    rms: float
    params: np.ndarray
    params_covariance: np.ndarray
    basis: tuple | None


def _plane_basis(normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    helper = np.array([1.0, 0.0, 0.0]) if abs(normal[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(normal, helper)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(normal, e1)


def orbit_residuals(params: np.ndarray, x: np.ndarray, basis: tuple | None) -> np.ndarray:
    """Distances of ``x`` (n, D) to the orbit's sphere, then (3-D) to its plane: (n,) or (2n,)."""
    dim = x.shape[1]
    d = x - params[:dim]
    radial = np.linalg.norm(d, axis=1) - params[dim]
    if basis is None:
        return radial
    normal0, e1, e2 = basis
    n = normal0 + params[dim + 1] * e1 + params[dim + 2] * e2
    return np.concatenate([radial, d @ (n / np.linalg.norm(n))])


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
    basis = None
    theta0 = np.concatenate([start, [r0]])
    if dim == 3:
        normal0 = np.linalg.svd(x - x.mean(axis=0), full_matrices=False)[2][-1]
        basis = (normal0, *_plane_basis(normal0))
        theta0 = np.concatenate([theta0, [0.0, 0.0]])
    scale = LOSS_SCALE * max(noise, 1e-12)
    try:
        fit = least_squares(orbit_residuals, theta0, loss="soft_l1" if robust else "linear",
                            f_scale=scale, x_scale="jac", args=(x, basis))
    except (ValueError, np.linalg.LinAlgError):
        return None
    res = orbit_residuals(fit.x, x, basis)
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
    return Orbit(point, cov[:dim, :dim], float(fit.x[dim]), rms * np.sqrt(block), fit.x, cov,
                 basis)


def rest_on_orbit(orbit: Orbit, rest: np.ndarray, noise: float) -> bool:
    """Whether a rest's samples (k, D) sit on the orbit: a hand holding the handle.

    The mean of the rest's samples against where the orbit passes: its distances to the
    orbit's sphere and plane, their covariance that of the mean (noise^2 / k) plus the
    orbit's own, propagated from its parameters; chi-square within REST_CHI2. A rest
    before a reach, or anywhere off the orbit, fails and stays dropped.
    """
    mean = rest.mean(axis=0, keepdims=True)
    off = orbit_residuals(orbit.params, mean, orbit.basis)
    step = 1e-7
    grad = np.stack([(orbit_residuals(orbit.params + step * e, mean, orbit.basis) - off) / step
                     for e in np.eye(orbit.params.size)], axis=1)
    spread = grad @ orbit.params_covariance @ grad.T + np.eye(off.size) * noise**2 / len(rest)
    try:
        return bool(off @ np.linalg.solve(spread, off) <= REST_CHI2[off.size])
    except np.linalg.LinAlgError:
        return False


def with_rests(measure_samples: np.ndarray, moving: np.ndarray, orbit: Orbit, noise: float
               ) -> np.ndarray:
    """The moving samples and those of every rest on the orbit, in their recorded order.

    Rests are the runs of ``~moving``; each is tested with :func:`rest_on_orbit`.
    """
    keep = moving.copy()
    edges = np.flatnonzero(np.diff(np.concatenate([[1], moving.astype(np.int8), [1]])))
    for start, stop in zip(edges[::2], edges[1::2], strict=True):
        if stop - start >= REST_MIN_SAMPLES and rest_on_orbit(
                orbit, measure_samples[start:stop], noise):
            keep[start:stop] = True
    return measure_samples[keep]


def orbit_explains(orbit: Orbit, noise: float) -> bool:
    """Whether the orbit explains the positions: RMS residual within the noise or radius."""
    return orbit.rms <= max(ORBIT_CONSISTENCY * noise, ORBIT_RELATIVE * orbit.radius)


def orbit_within_noise(orbit: Orbit, noise: float) -> bool:
    """Whether the orbit explains the positions to within their measured noise alone.

    The strict half of :func:`orbit_explains` (no allowance relative to the radius, which a
    huge circle through a path that is no orbit meets): what an orbit must show before its
    centre replaces a directional estimate it disagrees with.
    """
    return orbit.rms <= ORBIT_CONSISTENCY * noise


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
