"""The point-mass protocol's exact likelihood of the influence point: a yardstick.

An estimator for demonstrations cannot know how the force magnitude was drawn or how
large the noise is; the simulator does. Its exact log-likelihood of p, maximised, is what
an estimator could reach on the simulator if it knew everything but p (it is
asymptotically efficient, so at 30-100 samples it is close to the best any estimator
does): where even it stays above a published number, that number did not come from the
simulator.

The law (influence-protocol.md, and the project's 3-D sequential variant): with
d_t = p - x_t, r_t = |d_t|, e_t = d_t / r_t, u ~ U(0, 1) and n ~ N(0, sigma^2 I),
a_t = u r_t (e_t + n). With b = a / r, w = 1 / u and c = b.e / |b|^2,

    p(a) = (2 pi)^(-D/2) (r sigma)^(-D) exp(-(1 - cos^2 theta) / (2 sigma^2))
           * int_1^inf w^(D-2) exp(-|b|^2 (w - c)^2 / (2 sigma^2)) dw,

whose integral is a Gaussian tail for D = 2 and a tail plus its first moment for D = 3
(written with the Mills ratio R(z) = Phi(-z) / phi(z), z = (1 - c) |b| / sigma).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import minimize
from scipy.special import erfcx, log_ndtr

_LOG_2PI = math.log(2.0 * math.pi)
_SQRT_HALF_PI = math.sqrt(math.pi / 2.0)


def _mills_ratio(z: np.ndarray) -> np.ndarray:
    """R(z) = Phi(-z) / phi(z), finite for every z (erfcx avoids the underflow)."""
    return _SQRT_HALF_PI * erfcx(z / math.sqrt(2.0))


def _per_sample(dist: np.ndarray, cos: np.ndarray, b_norm: np.ndarray, sigma: float, dim: int):
    """The log-density log p(a_t) of each sample."""
    s = b_norm / sigma
    z = (1.0 - cos / b_norm) * s
    if dim == 2:
        log_tail = 0.5 * _LOG_2PI - np.log(s) + log_ndtr(-z)
    else:
        log_tail = np.empty_like(z)
        ahead = z >= 0
        za, sa = z[ahead], s[ahead]
        ratio = _mills_ratio(za)
        log_tail[ahead] = -np.log(sa) - 0.5 * za * za + np.log(ratio + (1.0 - za * ratio) / sa)
        zb, sb = z[~ahead], s[~ahead]
        log_tail[~ahead] = (
            0.5 * _LOG_2PI
            - np.log(sb)
            + np.logaddexp(-0.5 * zb * zb - 0.5 * _LOG_2PI - np.log(sb),
                           np.log1p(-zb / sb) + log_ndtr(-zb))
        )
    return (
        -0.5 * dim * _LOG_2PI
        - dim * np.log(dist * sigma)
        - (1.0 - cos * cos) / (2.0 * sigma**2)
        + log_tail
    )


def log_likelihood(
    point: np.ndarray, positions: np.ndarray, accelerations: np.ndarray, sigma: float
) -> float:
    """Exact log-likelihood of ``point`` given the samples (x_t, a_t) of one segment.

    Parameters
    ----------
    point : ndarray, shape (D,), D = 2 or 3
    positions, accelerations : ndarray, shape (n, D)
        Where each force acted, and the force (exact second differences recover it).
    sigma : float
        The simulator's noise level (> 0).
    """
    if sigma <= 0:
        raise ValueError(f"sigma must be > 0 for a finite likelihood, got {sigma}")
    dim = positions.shape[1]
    if dim not in (2, 3):
        raise ValueError(f"positions must be 2-D or 3-D, got D = {dim}")
    d = np.asarray(point, dtype=float) - positions
    dist = np.linalg.norm(d, axis=1)
    b = accelerations / np.where(dist > 0, dist, 1.0)[:, None]
    b_norm = np.linalg.norm(b, axis=1)
    if np.any(dist == 0) or np.any(b_norm == 0):
        return -math.inf
    cos = np.einsum("ij,ij->i", b, d) / (b_norm * dist)
    return float(np.sum(_per_sample(dist, cos, b_norm, sigma, dim)))


def maximum_likelihood(
    positions: np.ndarray,
    accelerations: np.ndarray,
    sigma: float,
    start: np.ndarray,
) -> np.ndarray:
    """The point that maximises :func:`log_likelihood`, searched from ``start``.

    Nelder-Mead (the likelihood is smooth but its gradient is long to write for a
    reference); start from a good estimate, e.g. ``tref6``'s, since the likelihood is not
    concave far from the point.

    Parameters
    ----------
    positions, accelerations, sigma
        As for :func:`log_likelihood`.
    start : ndarray, shape (D,)
        Where the search begins.

    Returns
    -------
    ndarray, shape (D,)
    """
    start = np.asarray(start, dtype=float)

    def cost(p: np.ndarray) -> float:
        value = log_likelihood(p, positions, accelerations, sigma)
        return -value if math.isfinite(value) else math.inf

    result = minimize(
        cost, start, method="Nelder-Mead",
        options={"xatol": 1e-6, "fatol": 1e-8, "maxiter": 4000, "maxfev": 8000},
    )
    return np.asarray(result.x, dtype=float)
