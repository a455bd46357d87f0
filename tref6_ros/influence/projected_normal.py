"""The projected normal distribution of acceleration directions, in closed form.

Under the protocol's noise model each acceleration is a = m (mu + n), n ~ N(0, sigma^2 I),
with an unknown positive magnitude m: its direction y = a / |a| follows the projected
normal PN(mu, sigma^2 I) whatever m is. With kappa = 1 / sigma and t = kappa y.mu, the
density of y on the unit sphere S^{D-1} is

    f(y) = (2 pi)^(-D/2) exp(-kappa^2 |mu|^2 / 2) I_{D-1}(t),
    I_n(t) = int_0^inf s^n exp(s t - s^2 / 2) ds,

(D = 2: I_1(t) = 1 + t g(t); D = 3: I_2(t) = t + (1 + t^2) g(t); g = Phi / phi). The
functions obey I_n' = I_{n+1} and I_{n+1} = t I_n + n I_{n-1}, which gives the log-density
and its first two derivatives in t at the cost of one ``log_ndtr`` call. With
rho = I_{n-1} / I_n the derivatives are r1 = I_{n+1} / I_n = t + n rho and
(log I_n)'' = (n + 1) - n rho r1, which ``kernels.moment`` evaluates per sample in the
likelihood's compiled inner loop.
"""

from __future__ import annotations

from math import factorial

import numpy as np
from scipy.integrate import quad
from scipy.special import log_ndtr

LOG_SQRT_2PI = 0.5 * np.log(2.0 * np.pi)
# below this t, the asymptotic series (terms) of log I_n (also in ``kernels``)
SERIES_BELOW = -8.0
SERIES_TERMS = 12


def log_moment(t: np.ndarray, n: int, derivatives: bool = True, scaled: bool = False):
    """Log I_n(t), and if asked I_{n+1}/I_n and I_{n+2}/I_n, elementwise and stably.

    With ``scaled`` the first output is log I_n(t) - t^2 / 2, which stays small where
    log I_n grows like t^2 / 2 (a sharp, low-noise direction): callers that add
    -kappa^2 |mu|^2 / 2 then avoid cancelling two huge terms.

    For t >= -8 the recursion runs on J_k = I_k / I_0 (all terms positive for t >= 0),
    with log I_0 = log(Phi(t) / phi(t)) from ``log_ndtr``. Below -8 (a direction far from
    the mean at small sigma) it uses the asymptotic series
    I_n(t) ~ sum_k (-1/2)^k (n + 2k)! / (k! |t|^(n + 2k + 1)).

    Returns
    -------
    log_i : ndarray
    ratio1, ratio2 : ndarray
        Only when ``derivatives``: d log I_n / dt = ratio1 and
        d^2 log I_n / dt^2 = ratio2 - ratio1^2.
    """
    t = np.asarray(t, dtype=float)
    tc = np.maximum(t, SERIES_BELOW)
    log_g_scaled = LOG_SQRT_2PI + log_ndtr(tc)
    j_prev, j_cur = np.ones_like(tc), np.exp(-log_g_scaled - 0.5 * tc * tc) + tc
    top = n + 2 if derivatives else n
    js = [j_prev, j_cur]
    for k in range(1, top):
        js.append(tc * js[k] + k * js[k - 1])
    log_i = log_g_scaled + np.log(js[n])
    if not scaled:
        log_i = log_i + 0.5 * tc * tc
    if derivatives:
        ratio1, ratio2 = js[n + 1] / js[n], js[n + 2] / js[n]
    far = t < SERIES_BELOW
    if np.any(far):
        tau = -t[far]
        inv2 = 1.0 / (tau * tau)

        def series(m: int) -> np.ndarray:
            total = np.zeros_like(tau)
            power = np.ones_like(tau)
            for k in range(SERIES_TERMS):
                total += (-0.5) ** k / factorial(k) * factorial(m + 2 * k) * power
                power = power * inv2
            return total

        s0 = series(n)
        log_i[far] = np.log(s0) - (n + 1) * np.log(tau) - (0.5 * tau * tau if scaled else 0.0)
        if derivatives:
            ratio1[far] = series(n + 1) / (s0 * tau)
            ratio2[far] = series(n + 2) / (s0 * tau * tau)
    if derivatives:
        return log_i, ratio1, ratio2
    return log_i


def log_density(y_dot_mu: np.ndarray, mu_sq: np.ndarray, kappa: float, dim: int) -> np.ndarray:
    """Log-density of PN(mu, I / kappa^2) at directions y, given y.mu and |mu|^2."""
    t = kappa * np.asarray(y_dot_mu, dtype=float)
    log_i = log_moment(t, dim - 1, derivatives=False, scaled=True)
    return -dim * LOG_SQRT_2PI + 0.5 * (t * t - kappa**2 * np.asarray(mu_sq)) + log_i


def direction_information(sigma: float, dim: int) -> float:
    """Fisher information factor J(sigma) of a projected-normal direction about its mean.

    For y ~ PN(mu, sigma^2 I) with |mu| = 1, the information about a small rotation of mu
    is J(sigma) per tangent direction; J -> 1 / sigma^2 as sigma -> 0 (the small-noise
    Cramer-Rao bound) and falls below it at large noise, where a direction is a poorer
    witness of the mean than the full vector would be.
    """
    if sigma <= 0:
        return np.inf
    kappa = 1.0 / sigma

    def score_sq(c: float) -> float:
        log_i, r1, _ = log_moment(np.array([kappa * c]), dim - 1)
        return float(np.exp(log_i[0] - 0.5 * kappa**2)) * (kappa * r1[0]) ** 2 * (1.0 - c * c)

    if dim == 3:
        # density of c = y.mu on [-1, 1]: (2 pi)^(-1/2) exp(-kappa^2/2) I_2(kappa c)
        value = quad(score_sq, -1.0, 1.0, limit=200, points=[1.0 - 5 * sigma])[0]
        return value / np.sqrt(2.0 * np.pi) / 2.0
    # dim == 2: angle theta, density (2 pi)^(-1) exp(-kappa^2/2) I_1(kappa cos theta)
    peak = min(5.0 * sigma, np.pi / 2)
    value = quad(lambda th: score_sq(np.cos(th)), 0.0, np.pi, limit=200, points=[peak])[0]
    return 2.0 * value / (2.0 * np.pi)
