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
(log I_n)'' = (n + 1) - n rho r1, which ``moment_terms`` evaluates in a dozen array
operations for the likelihood's inner loop.
"""

from __future__ import annotations

from math import factorial

import numpy as np
from scipy.integrate import quad
from scipy.special import erfcx, log_ndtr

from tref6_ros.influence import arrays

LOG_SQRT_2PI = 0.5 * np.log(2.0 * np.pi)
_INV_SQRT_2PI = 1.0 / np.sqrt(2.0 * np.pi)
_INV_SQRT2 = 1.0 / np.sqrt(2.0)
_LOG_SQRT_PI_2 = 0.5 * np.log(0.5 * np.pi)
_INV_SQRT_PI_2 = 1.0 / np.sqrt(0.5 * np.pi)
_SERIES_BELOW = -8.0
_SERIES_TERMS = 12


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
    tc = np.maximum(t, _SERIES_BELOW)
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
    far = t < _SERIES_BELOW
    if np.any(far):
        tau = -t[far]
        inv2 = 1.0 / (tau * tau)

        def series(m: int) -> np.ndarray:
            total = np.zeros_like(tau)
            power = np.ones_like(tau)
            for k in range(_SERIES_TERMS):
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


def moment_terms(
    t: np.ndarray,
    n: int,
    bound: float = np.inf,
    out: np.ndarray | None = None,
    t_sq: float | None = None,
) -> tuple[float, np.ndarray, np.ndarray]:
    """Sum of log I_n(t) - t^2 / 2, and d/dt, d^2/dt^2 of log I_n, for n = 1 or 2.

    The same numbers as :func:`log_moment` (``scaled=True``; the second output minus the
    first squared), from the ratio rho = I_{n-1} / I_n: r1 = t + n rho and
    (log I_n)'' = (n + 1) - n rho r1, with J_1 = I_1 / I_0 = phi(t) / Phi(t) + t. When
    ``bound`` >= |t| is at most 8 (t = kappa cos, kappa <= 8) J_1 comes from one
    ``erfcx`` call (Phi / phi = sqrt(pi / 2) erfcx(-t / sqrt 2), which overflows for
    t > 26); otherwise from ``log_ndtr``, and arguments below -8 (a direction far from
    its mean at small sigma) go to the asymptotic series of :func:`log_moment`. ``out``
    (2, n), if given, receives the two derivatives; ``t_sq`` is sum t^2 if known.
    """
    if n not in (1, 2):
        return _series_terms(t, n, out)
    if bound <= -_SERIES_BELOW:
        # Phi / phi = sqrt(pi/2) erfcx(-t/sqrt 2): log I_n - t^2/2 = log(Phi/phi) - t^2/2
        # + log J_n
        ratio = np.multiply(t, -_INV_SQRT2)
        erfcx(ratio, out=ratio)
        j1 = np.divide(_INV_SQRT_PI_2, ratio)
        j1 += t
        t_sq = float(t.dot(t)) if t_sq is None else t_sq
        log_base = t.shape[0] * _LOG_SQRT_PI_2 - 0.5 * t_sq
    elif t.min() < _SERIES_BELOW:
        return _series_terms(t, n, out)
    else:
        # log I_n - t^2/2 = log(Phi sqrt(2 pi)) + log J_n
        ratio = log_ndtr(t)
        j1 = t * t
        j1 *= -0.5
        j1 -= ratio
        np.exp(j1, out=j1)
        j1 *= _INV_SQRT_2PI
        j1 += t
        log_base = t.shape[0] * LOG_SQRT_2PI + float(ratio.sum())
        ratio = None
    r1, var = (None, None) if out is None else out
    if n == 1:
        j_n, rho = j1, 1.0 / j1
        r1 = np.add(rho, t, out=r1)
    else:
        j_n = t * j1
        j_n += 1.0
        rho = j1 / j_n
        r1 = np.multiply(rho, 2.0, out=r1)
        r1 += t
    var = np.multiply(rho, r1, out=var)
    var *= -n
    var += n + 1
    if ratio is not None:
        j_n = j_n * ratio  # Phi / phi, up to sqrt(pi/2), times J_n
    np.log(j_n, out=j_n)
    return log_base + float(j_n.dot(arrays.ones(j_n.shape[0]))), r1, var


def _series_terms(t: np.ndarray, n: int, out: np.ndarray | None):
    """:func:`moment_terms` through :func:`log_moment` (any n, any t)."""
    log_i, r1, r2 = log_moment(t, n, scaled=True)
    var = r2 - r1 * r1
    if out is not None:
        out[0], out[1] = r1, var
        r1, var = out
    return float(log_i.sum()), r1, var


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
