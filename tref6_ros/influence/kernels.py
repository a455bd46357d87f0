"""Compiled per-sample loops of the ``tref6`` likelihood (numba).

At protocol sizes (about 100 samples) a numpy evaluation of the log-likelihood's value,
gradient and Hessian costs its ~70 array operations' call overhead, not their length;
these kernels run the same sums as one loop over the samples. The model, notation and
derivation are those of ``directional`` (its ``_Likelihood.derivatives``); the special
functions are those of ``projected_normal``: with rho = I_{n-1} / I_n,
d/dt log I_n = t + n rho and d^2/dt^2 log I_n = (n + 1) - n rho r1, and
J_1 = I_1 / I_0 = t + phi(t) / Phi(t) from ``math.erfc``; below t = -8 (a direction far
from its mean at small sigma) the asymptotic series of :func:`projected_normal.log_moment`.

Conventions: float64 arrays in, float64 out; an empty ``w`` means every concentration
factor is 1, an empty ``mag_centred`` means no magnitude term. ``cache=True``: the first
call in a fresh process compiles (seconds) or loads the machine code from numba's cache
(``__pycache__`` beside this file, or the user-wide cache when that is read-only).
Numba's cache is keyed on this file only: the constants imported below are frozen into
the machine code, so after changing one of them touch this file (or clear the cache).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from tref6_ros.influence.magnitude import VAR_FLOOR
from tref6_ros.influence.projected_normal import LOG_SQRT_2PI, SERIES_BELOW, SERIES_TERMS

_INV_SQRT_2PI = 1.0 / math.sqrt(2.0 * math.pi)
_SQRT_2_PI = math.sqrt(2.0 / math.pi)
_INV_SQRT2 = 1.0 / math.sqrt(2.0)


@numba.njit(cache=True)
def _series(m: int, inv2: float) -> float:
    """sum_k (-1/2)^k (m + 2k)! / k! inv2^k over SERIES_TERMS terms."""
    coef = math.gamma(m + 1.0)
    total = 0.0
    power = 1.0
    for k in range(SERIES_TERMS):
        total += coef * power
        coef *= -0.5 / (k + 1) * (m + 2 * k + 1) * (m + 2 * k + 2)
        power *= inv2
    return total


@numba.njit(cache=True)
def _exp_square(x: float) -> float:
    """exp(x^2), with x split so that the square is exact (no x^2 rounding amplified)."""
    hi = math.floor(x * 4096.0) / 4096.0
    lo = x - hi
    return math.exp(hi * hi) * math.exp(lo * (2.0 * hi + lo))


@numba.njit(cache=True)
def moment(t: float, n: int) -> tuple[float, float, float]:
    """Log I_n(t) - t^2 / 2, d/dt log I_n and d^2/dt^2 log I_n at one t (n = 1 or 2)."""
    if t < SERIES_BELOW:
        tau = -t
        inv2 = 1.0 / (tau * tau)
        s0 = _series(n, inv2)
        r1 = _series(n + 1, inv2) / (s0 * tau)
        r2 = _series(n + 2, inv2) * inv2 / s0
        log_i = math.log(s0) - (n + 1) * math.log(tau) - 0.5 * tau * tau
        return log_i, r1, r2 - r1 * r1
    x = -t * _INV_SQRT2
    if t < 0.0:
        tail = math.erfc(x)  # 2 Phi(t)
        log_phi = math.log(0.5 * tail)
        mills = _SQRT_2_PI / (_exp_square(x) * tail)  # phi / Phi = sqrt(2/pi) / erfcx(x)
    else:
        tail = math.erfc(-x)  # 2 (1 - Phi(t))
        log_phi = math.log1p(-0.5 * tail)
        mills = math.exp(-0.5 * t * t) * _INV_SQRT_2PI / (1.0 - 0.5 * tail)
    j1 = t + mills
    if n == 1:
        j_n = j1
        rho = 1.0 / j1
        r1 = rho + t
    else:
        j_n = t * j1 + 1.0
        rho = j1 / j_n
        r1 = 2.0 * rho + t
    return LOG_SQRT_2PI + log_phi + math.log(j_n), r1, (n + 1) - n * rho * r1


@numba.njit(cache=True)
def _sq_dist(a: np.ndarray, b: np.ndarray) -> float:
    """|a - b|^2."""
    total = 0.0
    for k in range(a.shape[0]):
        total += (a[k] - b[k]) ** 2
    return total


@numba.njit(cache=True)
def geometry(
    x: np.ndarray, y: np.ndarray, p: np.ndarray, core_sq: float
) -> tuple[np.ndarray, np.ndarray]:
    """q_t = (p - x_t).y_t and s_t^2 = |p - x_t|^2 + delta^2, shapes (n,)."""
    n, dim = x.shape
    q = np.empty(n)
    s2 = np.empty(n)
    for i in range(n):
        qi = 0.0
        dd = 0.0
        for k in range(dim):
            d = p[k] - x[i, k]
            qi += d * y[i, k]
            dd += d * d
        q[i] = qi
        s2[i] = dd + core_sq
    return q, s2


@numba.njit(cache=True)
def _magnitude_profile(s2: np.ndarray, centred: np.ndarray, const: float):
    """The profiled power law at distances sqrt(s2) (``magnitude.MagnitudeTerm.profile``).

    Returns the term's value, beta, the residual variance, s_rr, and the residuals and
    centred log distances (n,).
    """
    n = s2.shape[0]
    r_c = np.empty(n)
    mean = 0.0
    for i in range(n):
        r_c[i] = 0.5 * math.log(s2[i])
        mean += r_c[i]
    mean /= n
    s_rr = 0.0
    s_ar = 0.0
    for i in range(n):
        r_c[i] -= mean
        s_rr += r_c[i] * r_c[i]
        s_ar += r_c[i] * centred[i]
    s_rr = max(s_rr, 1e-300)
    beta = s_ar / s_rr
    resid = np.empty(n)
    ss = 0.0
    for i in range(n):
        resid[i] = centred[i] - beta * r_c[i]
        ss += resid[i] * resid[i]
    var = max(ss / n, VAR_FLOOR)
    return const - 0.5 * n * math.log(var), beta, var, s_rr, resid, r_c


@numba.njit(cache=True)
def log_likelihood(
    x: np.ndarray,
    y: np.ndarray,
    p: np.ndarray,
    kappa: float,
    core_sq: float,
    w: np.ndarray,
    mag_centred: np.ndarray,
    mag_const: float,
    sharp_k2: float,
    centre: np.ndarray,
    prior_precision: float,
) -> float:
    """Log-likelihood of (p, kappa) plus the log prior (``_Likelihood.value``).

    The across-ray term is sum w^2 (1 - delta^2 / s^2) - sum (w c)^2 while kappa^2 <=
    ``sharp_k2`` and sum w^2 |d_perp|^2 / s^2 above (where the difference cancels).
    """
    n, dim = x.shape
    k2 = kappa * kappa
    weighted = w.shape[0] > 0
    s2 = np.empty(n)
    log_i = mean_sq = cc = perp_sq = 0.0
    for i in range(n):
        qi = 0.0
        dd = 0.0
        for k in range(dim):
            d = p[k] - x[i, k]
            qi += d * y[i, k]
            dd += d * d
        s2[i] = dd + core_sq
        wi = w[i] if weighted else 1.0
        wc = wi * qi / math.sqrt(s2[i])
        log_i += moment(kappa * wc, dim - 1)[0]
        mean_sq += wi * wi * (1.0 - core_sq / s2[i])
        cc += wc * wc
        if k2 > sharp_k2:
            pp = 0.0
            for k in range(dim):
                e = (p[k] - x[i, k]) - qi * y[i, k]
                pp += e * e
            perp_sq += wi * wi * pp / s2[i]
    across = perp_sq if k2 > sharp_k2 else mean_sq - cc
    value = -n * dim * LOG_SQRT_2PI + log_i - 0.5 * k2 * across
    if mag_centred.shape[0] > 0:
        value += _magnitude_profile(s2, mag_centred, mag_const)[0]
    return value - 0.5 * prior_precision * _sq_dist(p, centre)


@numba.njit(cache=True)
def log_likelihood_derivatives(
    x: np.ndarray,
    y: np.ndarray,
    p: np.ndarray,
    kappa: float,
    core_sq: float,
    w: np.ndarray,
    mag_centred: np.ndarray,
    mag_const: float,
    sharp_k2: float,
    centre: np.ndarray,
    prior_precision: float,
):
    """Log-likelihood, gradient and Hessian in (p, log kappa), and weights r1 (n,).

    With the Gaussian prior of precision ``prior_precision`` around ``centre`` (0: none).
    Sample t contributes
    log I(t) - kappa^2 (1 - delta^2 / s^2) / 2 with t = kappa w c, c = q / s; its
    gradient in p is kappa w r1 grad(c) - kappa^2 w^2 delta^2 d / s^4 and its Hessian
    kappa^2 w^2 var grad(c) grad(c)^T + kappa w r1 hess(c) + the core term, with
    grad(c) = y / s - q d / s^3, hess(c) = -(y d^T + d y^T)/s^3 - q I/s^3 +
    3 q d d^T / s^5 (``directional``). The magnitude term adds its profiled Hessian:
    per-sample parts on d d^T and I, and three rank-one outer products of summed
    vectors (``magnitude.MagnitudeTerm.rank_one_hessian``).
    """
    n, dim = x.shape
    k2 = kappa * kappa
    weighted = w.shape[0] > 0
    with_mag = mag_centred.shape[0] > 0
    s2 = np.empty(n)
    for i in range(n):
        dd = core_sq
        for k in range(dim):
            d = p[k] - x[i, k]
            dd += d * d
        s2[i] = dd
    value = -n * dim * LOG_SQRT_2PI
    mag_b = mag_bb = mag_a = mag_beta = mag_9 = mag_10 = 0.0
    resid = r_c = s2  # placeholders, replaced when there is a magnitude term
    if with_mag:
        mag_value, mag_beta, var, s_rr, resid, r_c = _magnitude_profile(s2, mag_centred, mag_const)
        value += mag_value
        mag_b = mag_beta / var
        mag_bb = mag_b * mag_beta
        mag_a = 1.0 / math.sqrt(s_rr * var)
        mag_9 = abs(mag_beta) / math.sqrt(n * var)
        mag_10 = mag_beta * math.sqrt(2.0 / n) / var
    hess = np.zeros((dim + 1, dim + 1))
    grad = np.zeros(dim + 1)
    ranks = np.zeros((3, dim))
    r1_out = np.empty(n)
    d = np.empty(dim)
    log_i = sum_w2 = sum_k = sum_ca = sum_c2v = cc = perp_sq = diag = 0.0
    for i in range(n):
        qi = 0.0
        for k in range(dim):
            d[k] = p[k] - x[i, k]
            qi += d[k] * y[i, k]
        inv_s2 = 1.0 / s2[i]
        inv_s = math.sqrt(inv_s2)
        c = qi * inv_s
        wi = w[i] if weighted else 1.0
        w2 = wi * wi
        li, r1, var_t = moment(kappa * wi * c, dim - 1)
        log_i += li
        cc += w2 * c * c
        # the basis of the weights: A = w r1, V = w^2 var, CV = c V, CA = c A, C2V = c CV,
        # K = w^2 delta^2 / s^2
        a_t = wi * r1
        v_t = w2 * var_t
        cv = c * v_t
        ca = c * a_t
        c2v = c * cv
        k_t = w2 * core_sq * inv_s2
        r1_out[i] = a_t
        sum_w2 += w2
        sum_k += k_t
        sum_ca += ca
        sum_c2v += c2v
        if k2 > sharp_k2:
            pp = 0.0
            for k in range(dim):
                e = d[k] - qi * y[i, k]
                pp += e * e
            perp_sq += w2 * pp * inv_s2
        inv_s3 = inv_s * inv_s2
        inv_s4 = inv_s2 * inv_s2
        om_yy = k2 * v_t * inv_s2
        om_dd = (k2 * c2v + 3.0 * kappa * ca + 4.0 * k2 * k_t) * inv_s4
        om_yd = -(k2 * cv + kappa * a_t) * inv_s3
        om_y = kappa * a_t * inv_s
        om_d = -(kappa * ca + k2 * k_t) * inv_s2
        om_ky = (kappa * a_t + k2 * cv) * inv_s
        om_kd = -(kappa * ca + k2 * c2v + 2.0 * k2 * k_t) * inv_s2
        if with_mag:
            om_dd -= (2.0 * mag_b * resid[i] + mag_bb) * inv_s4
            om_d += mag_b * resid[i] * inv_s2
            u0 = (mag_a * resid[i] - mag_beta * mag_a * r_c[i]) * inv_s2
            u1 = mag_9 * inv_s2
            u2 = mag_10 * resid[i] * inv_s2
            for k in range(dim):
                ranks[0, k] += u0 * d[k]
                ranks[1, k] += u1 * d[k]
                ranks[2, k] += u2 * d[k]
        diag += om_d
        for k in range(dim):
            yk = y[i, k]
            dk = d[k]
            grad[k] += om_y * yk + om_d * dk
            hess[k, dim] += om_ky * yk + om_kd * dk
            for m in range(k + 1):
                hess[k, m] += (
                    om_yy * yk * y[i, m] + om_dd * dk * d[m] + om_yd * (dk * y[i, m] + yk * d[m])
                )
    for k in range(dim):
        hess[k, k] += diag - prior_precision
        grad[k] -= prior_precision * (p[k] - centre[k])
        for m in range(k + 1):
            if with_mag:
                hess[k, m] += ranks[0, k] * ranks[0, m] + ranks[1, k] * ranks[1, m]
                hess[k, m] += ranks[2, k] * ranks[2, m]
            hess[m, k] = hess[k, m]
        hess[dim, k] = hess[k, dim]
    mean_sq = sum_w2 - sum_k  # sum_t w_t^2 (1 - delta^2 / s^2)
    grad_k = sum_ca - kappa * mean_sq
    grad[dim] = kappa * grad_k
    hess[dim, dim] = k2 * (sum_c2v - mean_sq) + kappa * grad_k
    across = perp_sq if k2 > sharp_k2 else mean_sq - cc
    value += log_i - 0.5 * k2 * across - 0.5 * prior_precision * _sq_dist(p, centre)
    return value, grad, hess, r1_out
