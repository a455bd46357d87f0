"""Optional magnitude term of the ``tref6`` likelihood: what |a_t| says about distance.

The directional model ignores |a_t|, which is right when nothing links force magnitude
to the point. If the force grows (or shrinks) as a power of the distance to it --
the protocol's "diminishing attraction" is m = u r, a power of 1 -- then

    log|a_t| = beta log r_t + b + e_t,   e_t i.i.d. N(0, V),

and with b, beta and V profiled out (the least-squares line of log|a| on log r) the
magnitudes add

    -(n/2) log V(p) - sum_t log|a_t| - (n/2)(1 + log 2 pi)

to the log-likelihood, where V(p) is the residual variance of that line: ratios of
magnitudes then also tell distances along the rays, which directions alone pin down
poorly at high noise. Fitting beta keeps the term honest when the law is not the
protocol's: magnitudes unrelated to distance (beta ~ 0) leave the estimate essentially
directional, and an inverse law (beta ~ -1) helps as much as a proportional one
(measured on variants of the protocol: bench/results/influence). Distances are the
softened s = sqrt(|p - x_t|^2 + delta^2) of the directional term.

The derivatives in p are assembled by the likelihood (``directional``) from the per-sample
weights :meth:`MagnitudeTerm.profile` returns; with h_t = d_t / s_t^2 = d log s_t / dp,
r_t = log s_t - mean, e_t the line's residuals and s_rr = sum r_t^2:

    dV/dp   = -(2/n) beta sum e_t h_t
    d2V/dp2 = -(2/n) [s_rr g g^T + beta (sum e_t dh_t/dp - beta (sum h h^T - n hbar hbar^T))]

with g = d beta / dp = (sum e_t h_t - beta sum r_t h_t) / s_rr.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from tref6_ros.influence import arrays

MAGNITUDE_MODELS = ("power_law", "none")
# Floor of the residual variance (exactly power-law forces would give 0).
VAR_FLOOR = 1e-12
_LOG_2PI = math.log(2.0 * math.pi)


class MagnitudeProfile(NamedTuple):
    """The profiled power-law fit at one p."""

    value: float
    beta: float
    var: float
    resid: np.ndarray
    log_r_centred: np.ndarray
    s_rr: float


class MagnitudeTerm:
    """-(n/2) log V(p) of the power-law magnitude model (plus its constant)."""

    def __init__(self, log_magnitudes: np.ndarray):
        self.la = log_magnitudes
        self.n = n = log_magnitudes.shape[0]
        self.ones = arrays.ones(n)
        total = float(log_magnitudes.dot(self.ones))
        self.centred = log_magnitudes - total / n
        self.ss = float(self.centred.dot(self.centred))
        self.const = -total - 0.5 * n * (1.0 + _LOG_2PI)

    def subset(self, step: int) -> MagnitudeTerm:
        """The same term on every ``step``-th sample."""
        return MagnitudeTerm(self.la[::step])

    def value(self, s2: np.ndarray) -> np.ndarray:
        """The term for squared distances s2 of shape (n,) or (M, n)."""
        log_r = 0.5 * np.log(s2)
        r_c = log_r - log_r.mean(axis=-1, keepdims=True)
        s_ar = r_c @ self.centred
        s_rr = np.einsum("...i,...i->...", r_c, r_c)
        var = (self.ss - s_ar**2 / np.maximum(s_rr, 1e-300)) / self.n
        return self.const - 0.5 * self.n * np.log(np.maximum(var, VAR_FLOOR))

    def profile(self, inv_s2: np.ndarray, out: np.ndarray | None = None) -> MagnitudeProfile:
        """The fitted line at the distances 1 / sqrt(inv_s2), and the term's value.

        ``out`` (2, n), if given, receives the residuals and the centred log distances.
        """
        resid, r_c = (None, None) if out is None else out
        r_c = np.log(inv_s2, out=r_c)
        r_c *= -0.5
        r_c -= r_c.dot(self.ones) / self.n
        s_rr = max(float(r_c.dot(r_c)), 1e-300)
        beta = float(r_c.dot(self.centred)) / s_rr
        resid = np.multiply(r_c, -beta, out=resid)
        resid += self.centred
        var = max(float(resid.dot(resid)) / self.n, VAR_FLOOR)
        value = self.const - 0.5 * self.n * math.log(var)
        return MagnitudeProfile(value, beta, var, resid, r_c, s_rr)

    def rank_one_hessian(self, prof: MagnitudeProfile, sums: np.ndarray) -> np.ndarray:
        """The Hessian terms of -(n/2) log V that are outer products of summed vectors.

        ``sums`` holds the rows sum e_t h_t, sum r_t h_t and sum h_t (shape (3, D)); the
        terms s_rr g g^T / V + beta^2 hbar hbar^T n / V + (n / 2V^2) dV dV^T are the Gram
        matrix U^T U of three combinations U = C sums of them. The per-sample parts (sum
        e_t dh_t/dp and sum h h^T) are added by the caller with weights
        -(beta / V) (2 e_t + beta) / s_t^4 on d d^T and (beta / V) e_t / s_t^2 on I.
        """
        n, beta, var = self.n, prof.beta, prof.var
        a = 1.0 / math.sqrt(prof.s_rr * var)
        coef = np.array(
            (a, -beta * a, 0.0, 0.0, 0.0, abs(beta) / math.sqrt(n * var))
            + (beta * math.sqrt(2.0 / n) / var, 0.0, 0.0)
        ).reshape(3, 3)
        u = coef.dot(sums)
        return u.T.dot(u)
