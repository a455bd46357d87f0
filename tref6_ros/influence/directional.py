"""``tref6``: the maximum-likelihood influence point from acceleration directions.

Model. Sample t sits at x_t and carries acceleration a_t = m_t (mu_t + n_t) with an
unknown magnitude m_t > 0 and n_t ~ N(0, sigma^2 I). Its direction y_t = a_t / |a_t|
follows the projected normal PN(mu_t, sigma^2 I) (``projected_normal``), whose density
does not involve m_t. The mean is the unit vector from x_t to the point, softened inside
a small core radius delta:

    mu_t = (p - x_t) / sqrt(|p - x_t|^2 + delta^2).

Without the core the likelihood is singular at every sample position (a sample at p
could point anywhere) and the optimum can snap onto a sample, stalling Newton; with
delta = 1e-3 of the path's spread the protocol estimates are unchanged to 4 decimals.

Magnitudes. The directional term ignores |a_t|; an optional ``magnitude`` term adds a
profiled power law of |a_t| against distance (``magnitude`` module), which helps most at
high noise when the force does scale with distance, as in the protocol. A weak Gaussian
prior (``prior_scale`` times the path's spread, around its centroid) keeps p finite when
the rays are nearly parallel and the likelihood is flat out to infinity.

Estimator. p and kappa = 1 / sigma are estimated jointly by Newton's method on the exact
log-likelihood with analytic gradient and Hessian (``_newton``); kappa is kept in
[kappa_min, kappa_max] (kappa_max bounds a noise-free fit). The start is the
least-squares ray triangulation re-weighted by 1 / r^2. When the first optimum looks
suspect (``scan="auto"``: fitted noise scale above SCAN_SIGMA, where directions say little
and local optima appear) or always (``scan=True``), a second start -- the most likely of
a batch of candidates along the observed rays -- guards against a local optimum. The
inverse observed information is returned as the estimate's covariance. The Cramer-Rao
bound of the directional model is in ``crb``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from scipy.linalg.lapack import dposv

from tref6_ros.influence import arrays, kernels
from tref6_ros.influence.magnitude import MagnitudeTerm
from tref6_ros.influence.validation import check_gram

# Newton decrement below which the last step is taken unverified: in the quadratic basin
# it lands within O(decrement^2) of the optimum (estimates unchanged to 1e-5).
FINISH_TOL = 1e-3
# ... and also once Newton is visibly quadratic: the decrement d after a full step from
# d_prev predicts about d^3 / d_prev^2 after the next, the squared remaining error in
# standard deviations of the estimate (the decrement is Delta^T (-H) Delta, -H^-1 its
# covariance). Measured on the protocol (2-D and 3-D, 30-80 % noise, seeds 0-49): the
# point stays within 0.005 standard deviations of the fully converged one.
FINISH_PREDICTED = 1e-6
SCAN_SAMPLES = 12
SCAN_REACH = (0.5, 1.0, 2.0)
SCAN_GAP = 0.5
# scan="auto" looks for a second optimum when the fitted sigma exceeds this.
SCAN_SIGMA = 0.6
MERGE_RADIUS = 0.02
# Above this kappa^2 the across-ray term is computed from the perpendicular vector itself:
# |d|^2 - (d.y)^2 cancels to rounding when sigma is tiny.
SHARP_KAPPA_SQ = 1e6
START_REWEIGHTS = 2
# "no concentration factors" / "no magnitude term" for the kernels
_EMPTY = np.empty(0)


class DirectionalFit(NamedTuple):
    """Result of :func:`fit_directional` (before it is wrapped in an InfluenceEstimate)."""

    point: np.ndarray
    kappa: float
    mean_log_likelihood: float
    converged: bool
    iterations: int
    weights: np.ndarray
    covariance: np.ndarray
    residuals: np.ndarray


def _kernel_array(values: np.ndarray) -> np.ndarray:
    """A C-contiguous, writeable float64 array: the one layout the kernels compile for."""
    out = np.ascontiguousarray(values, dtype=float)
    return out if out.flags.writeable else out.copy()


class _Likelihood:
    """The log-likelihood of (p, eta = log kappa) on fixed samples.

    The directional projected-normal term, plus a ``magnitude`` term and a Gaussian
    prior on p if set. The prior is centred on ``centre`` (by default the centroid). The
    value, gradient and Hessian are sums over the samples, run by the compiled loops of
    ``kernels`` (at protocol sizes, 100 samples, numpy's per-operation overhead would
    dominate); the ray triangulation's normal equations come out of one matrix-vector
    product with rows tabulated once.
    """

    def __init__(
        self,
        positions: np.ndarray,
        directions: np.ndarray,
        core_radius: float | None = None,
        magnitude: MagnitudeTerm | None = None,
        centre: np.ndarray | None = None,
        core_radius_ratio: float = 1e-3,
        concentration: np.ndarray | None = None,
    ):
        n, dim = positions.shape
        self.n, self.dim = n, dim
        self._ones = ones = arrays.ones(n)
        self.x = x = _kernel_array(positions)
        self.y = y = _kernel_array(directions)
        self.centre = ones.dot(x) / n if centre is None else centre
        xc = x - self.centre
        # RMS distance from the centre: the path's length scale
        self.spread = math.sqrt(float(np.einsum("ij,ij->", xc, xc)) / n)
        if core_radius is None:
            core_radius = core_radius_ratio * self.spread
        self.core_sq = float(core_radius) ** 2
        # ray table, (D^2 + D, n): I - y_t y_t^T flattened, then (I - y_t y_t^T) x_c,t
        y_t = y.T
        rays = self._ray_table = np.empty((dim * dim + dim, n))
        outer = rays[: dim * dim]
        np.multiply(y_t[:, None, :], y_t[None, :, :], out=outer.reshape(dim, dim, n))
        np.negative(outer, out=outer)
        outer[:: dim + 1] += 1.0
        xy = np.einsum("ij,ij->i", xc, y)
        np.subtract(xc.T, y_t * xy, out=rays[dim * dim :])
        self.magnitude = magnitude
        self._mag = (_EMPTY, 0.0) if magnitude is None else (magnitude.centred, magnitude.const)
        self.prior_precision = 0.0
        # per-sample concentration factors w_t (kappa_t = kappa w_t), None for all 1
        self.concentration = concentration
        if concentration is not None:
            self._w = _kernel_array(concentration)
            self._w2 = concentration * concentration
            self._sum_w2 = float(self._w2.dot(ones))
        else:
            self._w = _EMPTY
            self._sum_w2 = float(n)

    def set_prior(self, scale: float | None) -> None:
        """A Gaussian prior N(centre, scale^2 I) on p (None or inf: no prior)."""
        self.prior_precision = 0.0 if scale is None or not np.isfinite(scale) else scale**-2

    def subset(self, step: int) -> _Likelihood:
        """The same likelihood on every ``step``-th sample (same prior centre)."""
        mag = None if self.magnitude is None else self.magnitude.subset(step)
        w = None if self.concentration is None else self.concentration[::step]
        sub = _Likelihood(
            self.x[::step],
            self.y[::step],
            np.sqrt(self.core_sq),
            mag,
            centre=self.centre,
            concentration=w,
        )
        sub.prior_precision = self.prior_precision
        return sub

    def ray_normal(self, weights: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Normal equations of the (weighted) ray triangulation, in centred coordinates.

        sum_t w_t (I - y_t y_t^T) p_c = sum_t w_t (I - y_t y_t^T) x_c,t: the least-squares
        meeting point of the rays (``triangulation``) is their solution plus the centre.
        """
        dim = self.dim
        sums = self._ray_table.dot(self._ones if weights is None else weights)
        return sums[: dim * dim].reshape(dim, dim), sums[dim * dim :]

    def ray_weights(self, p: np.ndarray) -> np.ndarray:
        """w_t^2 / (|p - x_t|^2 + delta^2): the small-noise likelihood's weight of each ray."""
        s2 = self.geometry(p)[1]
        if self.concentration is not None:
            return np.divide(self._w2, s2, out=s2)
        return np.divide(1.0, s2, out=s2)

    def geometry(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """q_t = (p - x_t).y_t and s_t^2 = |p - x_t|^2 + delta^2 (``kernels.geometry``)."""
        return kernels.geometry(self.x, self.y, _kernel_array(p), self.core_sq)

    def cosines(self, p: np.ndarray) -> np.ndarray:
        """Cos of the angle between each observed direction and the direction to p."""
        q, s2 = self.geometry(p)
        s2 -= self.core_sq
        np.maximum(s2, 1e-300, out=s2)
        np.sqrt(s2, out=s2)
        return np.divide(q, s2, out=s2)

    def _arguments(self, p: np.ndarray, eta: float, sharp_k2: float) -> tuple:
        """The arguments of the ``kernels`` likelihood functions at (p, eta)."""
        return (
            self.x,
            self.y,
            _kernel_array(p),
            math.exp(eta),
            self.core_sq,
            self._w,
            *self._mag,
            sharp_k2,
            self.centre,
            self.prior_precision,
        )

    def value(self, p: np.ndarray, eta: float) -> float:
        """Log-likelihood (plus log prior) at (p, eta).

        Written as -kappa^2 |d_perp|^2 / (2 s^2) + [log I(t) - t^2 / 2], with d_perp the
        part of p - x_t across the observed direction: the same number as
        log I(t) - kappa^2 |mu|^2 / 2 without cancelling two terms of size kappa^2. Below
        SHARP_KAPPA_SQ the across part is sum w^2 (1 - delta^2 / s^2) - sum (w c)^2, the
        same sum from quantities the derivatives need anyway.
        """
        return kernels.log_likelihood(*self._arguments(p, eta, SHARP_KAPPA_SQ))

    def values(self, points: np.ndarray, eta: float) -> np.ndarray:
        """Log-likelihood (plus log prior) at each of ``points`` (M, D)."""
        return np.array([kernels.log_likelihood(*self._arguments(p, eta, -1.0)) for p in points])

    def derivatives(self, p: np.ndarray, eta: float):
        """Log-likelihood, gradient and Hessian in (p, eta), plus per-sample weights.

        With d = p - x_t, s^2 = |d|^2 + delta^2, q = d.y_t, c = q / s and t = kappa c,
        sample t contributes log I(t) - kappa^2 (1 - delta^2 / s^2) / 2. Its gradient in p
        is kappa r1 grad(c) - kappa^2 delta^2 d / s^4 (r1 = I'/I), and its Hessian
        kappa^2 var grad(c) grad(c)^T + kappa r1 hess(c) + the core term, with
        grad(c) = y / s - q d / s^3 and hess(c) = -(y d^T + d y^T)/s^3 - q I/s^3 +
        3 q d d^T / s^5; the sums run in ``kernels.log_likelihood_derivatives``. The
        returned weights r1 are proportional to each sample's pull kappa r1 on the
        estimate (small for outlying directions).
        """
        return kernels.log_likelihood_derivatives(*self._arguments(p, eta, SHARP_KAPPA_SQ))


class _Run(NamedTuple):
    """The end of one Newton run."""

    point: np.ndarray
    eta: float
    value: float
    converged: bool
    iterations: int
    weights: np.ndarray
    neg_hessian: np.ndarray  # at the last evaluated iterate, kappa row pinned if at a bound


def _pin(grad: np.ndarray, hess: np.ndarray, eta: float, eta_bounds) -> tuple:
    """Freeze log kappa when it sits on a bound and the gradient pushes it outwards."""
    dim = grad.shape[0] - 1
    lo, hi = eta_bounds
    if (eta >= hi and grad[dim] > 0) or (eta <= lo and grad[dim] < 0):
        grad = grad.copy()
        grad[dim] = 0.0
        hess = hess.copy()
        hess[dim, :] = hess[:, dim] = 0.0
        hess[dim, dim] = -1.0
    return grad, hess


def _solve_spd(matrix: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """Solve a symmetric positive-definite system by Cholesky (least squares if singular)."""
    _, x, info = dposv(matrix, rhs)
    if info == 0:
        return x
    return np.linalg.lstsq(matrix, rhs, rcond=None)[0]


def _newton_step(grad: np.ndarray, neg_hessian: np.ndarray) -> np.ndarray:
    """(-H)^-1 g, with -H's eigenvalues made positive (|lambda|) where it is not definite.

    A Cholesky solve when -H is positive definite (the common case, and the same step);
    the eigenvalue modification otherwise.
    """
    _, step, info = dposv(neg_hessian, grad)
    if info == 0:  # LAPACK's Cholesky fails (info > 0) on NaN as on indefinite input
        return step
    lam, vec = np.linalg.eigh(neg_hessian)
    lam = np.maximum(np.abs(lam), 1e-12 * np.abs(lam).max() + 1e-300)
    return vec @ ((vec.T @ grad) / lam)


def _newton(
    lik: _Likelihood,
    p0: np.ndarray,
    eta0: float | None,
    eta_bounds: tuple[float, float],
    max_iter: int,
    tol: float,
    xtol: float,
    merge: tuple[np.ndarray, float] | None = None,
) -> _Run:
    """Maximise the likelihood from (p0, eta0) by safeguarded Newton steps.

    ``eta0`` None starts log kappa at the moment estimate from the angles at p0.

    The Hessian is eigenvalue-modified (|lambda|) where it is not negative definite, and
    a backtracking Armijo search guards each step. A trial point's derivatives are
    computed once and reused as the next iterate's when the full step is accepted (the
    common case), so a step costs one derivative evaluation; once the Newton decrement
    g^T (-H)^-1 g is below FINISH_TOL, or after a full step predicts (quadratic
    convergence) a remaining decrement below FINISH_PREDICTED, the last step is taken
    without a confirming evaluation. Converged when the decrement is below ``tol`` or a
    step moves p by less than ``xtol`` (at kappa_max on noise-free data the decrement sits
    at rounding level).
    ``merge = (point, radius)`` abandons the run (value -inf) once an iterate comes within
    ``radius`` of ``point``: a second start falling into the basin already explored.
    """
    dim = lik.dim
    eta_lo, eta_hi = eta_bounds
    p = p0.astype(float)
    if eta0 is None:
        eta0 = _initial_eta(lik, p, eta_bounds)
    eta = min(max(float(eta0), eta_lo), eta_hi)
    value, grad, hess, w = lik.derivatives(p, eta)
    converged = False
    it = 0
    previous = 0.0  # decrement before the last step if that was a full Newton step
    for it in range(1, max_iter + 1):
        grad, hess = _pin(grad, hess, eta, eta_bounds)
        step = _newton_step(grad, -hess)
        decrement = float(grad.dot(step))
        if decrement <= FINISH_TOL or (
            decrement < previous and decrement**3 <= FINISH_PREDICTED * previous * previous
        ):
            if decrement > tol:
                p = p + step[:dim]
                eta = min(max(eta + step[dim], eta_lo), eta_hi)
            converged = True
            break
        scale = 1.0
        accepted = None
        for _ in range(40):
            p_new = p + (step[:dim] if scale == 1.0 else scale * step[:dim])
            eta_new = min(max(eta + scale * step[dim], eta_lo), eta_hi)
            if scale == 1.0:
                trial = lik.derivatives(p_new, eta_new)
                new_value = trial[0]
            else:
                trial = None
                new_value = lik.value(p_new, eta_new)
            if new_value >= value + 1e-4 * scale * decrement:
                accepted = trial
                break
            scale *= 0.5
        else:
            move = step[:dim]
            converged = bool(math.sqrt(move.dot(move)) <= xtol)
            break
        previous = decrement if scale == 1.0 else 0.0
        move = step[:dim]
        small = scale * math.sqrt(move.dot(move)) <= xtol and abs(eta_new - eta) <= 1e-10
        p, eta = p_new, eta_new
        if merge is not None:
            off = p - merge[0]
            if math.sqrt(off.dot(off)) <= merge[1]:
                return _Run(p, eta, -np.inf, False, it, w, -hess)
        value, grad, hess, w = accepted if accepted is not None else lik.derivatives(p, eta)
        if small:
            converged = True
            break
    grad, hess = _pin(grad, hess, eta, eta_bounds)
    return _Run(p, eta, value, converged, it, w, -hess)


def _covariance(neg_hessian: np.ndarray, dim: int) -> np.ndarray:
    """The p-block of the inverse observed information (eigenvalues made positive)."""
    _, inverse, info = dposv(neg_hessian, arrays.identity(dim + 1))
    if info == 0:
        return inverse[:dim, :dim]
    lam, vec = np.linalg.eigh(neg_hessian)
    lam = np.maximum(np.abs(lam), 1e-12 * np.abs(lam).max() + 1e-300)
    return ((vec / lam) @ vec.T)[:dim, :dim]


def _initial_eta(lik: _Likelihood, p: np.ndarray, eta_bounds: tuple[float, float]) -> float:
    """Small-noise moment estimate of log kappa from the residual angles at a point.

    The mean squared angle is about 2 mean(1 - cos); with concentration factors w_t,
    kappa^2 w_t^2 theta_t^2 averages D - 1, so the mean is of w_t^2 (1 - cos).
    """
    q, s2 = lik.geometry(p)
    weight = lik._ones if lik.concentration is None else lik._w2
    cos_sum = float((q / np.sqrt(np.maximum(s2 - lik.core_sq, 1e-300))).dot(weight))
    mean_angle_sq = 2.0 * (lik._sum_w2 - cos_sum) / lik.n
    if mean_angle_sq <= 0:
        return eta_bounds[1]
    return min(max(0.5 * math.log((lik.dim - 1) / mean_angle_sq), eta_bounds[0]), eta_bounds[1])


def _weighted_start(lik: _Likelihood, method: str | None) -> np.ndarray:
    """Triangulation re-weighted twice by 1 / r_t^2: the small-noise MLE's weights.

    A ray from a sample at distance r misses p by about r times its angular error, so
    weighting squared ray distances by 1 / r^2 approximates the likelihood; starting
    Newton there saves one to two iterations at low and moderate noise (measured). With
    ``method`` set, rays that do not single out a point (all parallel) raise a
    ValueError naming it.
    """
    normal, rhs = lik.ray_normal(None if lik.concentration is None else lik._w2)
    factor, p, info = dposv(normal, rhs)
    if method is not None:
        # det = prod(diag L)^2 from the Cholesky factor: check_gram's cheap bound for free
        det = float(factor.diagonal().prod()) ** 2 if info == 0 else 0.0
        check_gram(normal, method, det)
    if info != 0:
        p = _solve_spd(normal, rhs)
    p += lik.centre
    for _ in range(START_REWEIGHTS):
        p = _solve_spd(*lik.ray_normal(lik.ray_weights(p))) + lik.centre
    return p


def _scan_start(
    lik: _Likelihood,
    found: np.ndarray,
    eta: float,
    spread: float,
    extra: Callable[[], np.ndarray] | None,
) -> np.ndarray | None:
    """A second start for Newton, if a candidate away from the found optimum competes.

    Candidates are points along the observed rays, x_t + y_t * {0.5, 1, 2} * spread, for
    about a dozen samples spread along the path, plus ``extra()``; those within
    0.1 * spread of ``found`` are dropped. Their likelihood, on every other sample and at
    the kappa found, is compared with that of ``found``: the best candidate is returned
    if it is within SCAN_GAP nats per sample of it, else None (a far worse candidate
    does not lead to a better optimum in any measured case, and skipping it halves the
    cost). A second Newton run from it recovers the global optimum where the
    triangulation start fell into a local one (2-D, high noise: bench/results/influence).
    """
    every = max(1, lik.n // SCAN_SAMPLES)
    x, y = lik.x[::every], lik.y[::every]
    reach = spread * np.asarray(SCAN_REACH)
    cands = (x[:, None, :] + y[:, None, :] * reach[None, :, None]).reshape(-1, lik.dim)
    if extra is not None:
        cands = np.vstack([cands, extra()])
    cands = cands[np.linalg.norm(cands - found, axis=1) > 0.1 * spread]
    if cands.shape[0] == 0:
        return None
    sub = lik.subset(2)
    values = sub.values(np.vstack([found[None, :], cands]), eta)
    best = int(np.argmax(values[1:]))
    if values[1 + best] < values[0] - SCAN_GAP * sub.n:
        return None
    return cands[best]


def fit_directional(
    positions: np.ndarray,
    directions: np.ndarray,
    *,
    core_radius: float | None = None,
    core_radius_ratio: float = 1e-3,
    kappa_bounds: tuple[float, float] = (1e-3, 1e6),
    max_iter: int = 50,
    tol: float = 1e-10,
    xtol: float = 1e-10,
    scan: bool | str = "auto",
    extra_candidates: Callable[[], np.ndarray] | None = None,
    magnitude: MagnitudeTerm | None = None,
    prior_scale: float | None = None,
    method: str | None = None,
    concentration: np.ndarray | None = None,
    start: np.ndarray | None = None,
) -> DirectionalFit:
    """Maximum-likelihood influence point from unit acceleration directions.

    Parameters
    ----------
    positions : ndarray, shape (n, D)
        Where each acceleration sample sits.
    directions : ndarray, shape (n, D)
        Unit acceleration directions (zero accelerations already removed).
    core_radius : float, optional
        delta of the softened mean direction (same units as positions); by default
        ``core_radius_ratio`` times the spread of the positions.
    core_radius_ratio : float
        See ``core_radius``.
    kappa_bounds : (float, float)
        Range kept for kappa = 1 / sigma.
    max_iter : int
        Newton iterations per start.
    tol : float
        Stop when the Newton decrement g^T (-H)^-1 g falls below ``tol`` times n.
    xtol : float
        Or when a step moves p by less than ``xtol`` times the spread of the positions.
    scan : bool or "auto"
        Run a second Newton start from the best scanned candidate (:func:`_scan_start`):
        always (True), never (False), or when the first fit's noise scale exceeds
        SCAN_SIGMA or it did not converge ("auto").
    extra_candidates : callable, optional
        Returns more candidate starts (M, D) for the scan (e.g. the paper's top-|a| mean);
        called only if the scan runs.
    magnitude : MagnitudeTerm, optional
        Adds what the acceleration magnitudes say about distance (``magnitude``).
    prior_scale : float, optional
        Standard deviation, in units of the path's spread, of a Gaussian prior on p
        centred on the samples' centroid (None: none). It keeps p finite where the rays
        do not pin it down (a nearly straight path), and is negligible elsewhere.
    method : str, optional
        If given, directions that do not single out a point (all parallel) raise a
        ValueError naming this method (checked on the triangulation's normal equations).
    concentration : ndarray, shape (n,), optional
        Per-sample factors w_t of the concentration, kappa_t = kappa w_t (None: all 1,
        noise proportional to the force). For noise added to the force, w_t = |a_t| over
        their geometric mean: a strong force's direction is the more reliable.
    start : ndarray, shape (D,), optional
        Where Newton starts (default: the re-weighted triangulation).

    Returns
    -------
    DirectionalFit

    Raises
    ------
    ValueError
        With ``method`` set, when all directions are parallel.
    """
    lik = _Likelihood(
        positions,
        directions,
        core_radius,
        magnitude,
        core_radius_ratio=core_radius_ratio,
        concentration=concentration,
    )
    spread = lik.spread
    lik.set_prior(None if prior_scale is None else prior_scale * spread)
    eta_bounds = (math.log(kappa_bounds[0]), math.log(kappa_bounds[1]))

    def run(p0: np.ndarray, eta0: float | None = None, merge=None) -> _Run:
        return _newton(lik, p0, eta0, eta_bounds, max_iter, tol * lik.n, xtol * spread, merge)

    best = run(_weighted_start(lik, method) if start is None else np.array(start, dtype=float))
    # At kappa_max every direction agrees with the point: no other optimum can beat it.
    suspect = not best.converged or math.exp(-best.eta) > SCAN_SIGMA
    if scan == "auto":
        scan = suspect
    if scan and lik.n > lik.dim and best.eta < eta_bounds[1] - 1e-9:
        start = _scan_start(lik, best.point, best.eta, spread, extra_candidates)
        if start is not None:
            second = run(start, best.eta, merge=(best.point, MERGE_RADIUS * spread))
            if second.value > best.value:
                best = second
    peak = float(best.weights.max())  # r1 = I_{D} / I_{D-1} > 0: every weight is positive
    weights = best.weights / peak if peak > 0 else np.ones_like(best.weights)
    off = best.point - lik.centre
    log_likelihood = best.value + 0.5 * lik.prior_precision * float(off.dot(off))
    cosines = lik.cosines(best.point)
    np.minimum(cosines, 1.0, out=cosines)
    np.maximum(cosines, -1.0, out=cosines)
    return DirectionalFit(
        point=best.point,
        kappa=math.exp(best.eta),
        mean_log_likelihood=log_likelihood / lik.n,
        converged=bool(best.converged),
        iterations=int(best.iterations),
        weights=weights,
        covariance=_covariance(best.neg_hessian, lik.dim),
        residuals=np.arccos(cosines, out=cosines),
    )
