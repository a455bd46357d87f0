"""The DMP transformation system (Ijspeert et al. 2013), solved exactly on a uniform grid.

In goal-relative coordinates ``e = y - g`` and with ``z = tau * dy/dt``::

    tau * dz/dt = -alpha_z * beta_z * e - alpha_z * z + f(t)
    tau * de/dt = z

This is linear and time-invariant in its state, so a rollout needs no step-by-step integration:
with the forcing ``f`` sampled on the grid and taken piecewise linear between samples
(first-order hold), the matrix exponential gives the exact one-step map
``x_(k+1) = Ad x_k + Ga f_k + Gb f_(k+1)``, whose output ``e_k`` is a second-order linear
recursion in ``f``. :func:`scipy.signal.lfilter` runs that recursion for all dimensions at once,
plus a second recursion for the free response from the initial state.
"""

from __future__ import annotations

import functools

import numpy as np
from scipy.linalg import expm
from scipy.signal import lfilter


@functools.lru_cache(maxsize=64)
def _discretise(
    alpha_z: float, beta_z: float, duration: float, step: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """One-step map of the system with first-order-hold forcing.

    Returns the lfilter numerator ``b`` and denominator ``a`` from ``f`` to ``e``, the state
    transition ``Ad`` (2, 2) and the input vector ``Gb`` of ``f_(k+1)``.
    """
    a_cont = np.array([[0.0, 1.0], [-alpha_z * beta_z, -alpha_z]]) / duration
    b_cont = np.array([0.0, 1.0]) / duration
    # State [e, z, f, df/dt]: f ramps linearly over one step, df/dt is constant.
    augmented = np.zeros((4, 4))
    augmented[:2, :2] = a_cont
    augmented[:2, 2] = b_cont
    augmented[2, 3] = 1.0
    phi = expm(augmented * step)
    ad, g_f, g_df = phi[:2, :2], phi[:2, 2], phi[:2, 3]
    ga = g_f - g_df / step
    gb = g_df / step
    # H(z) = [1, 0] (zI - Ad)^-1 (Ga + z Gb), written in powers of 1/z.
    b = np.array([
        gb[0],
        ga[0] - ad[1, 1] * gb[0] + ad[0, 1] * gb[1],
        -ad[1, 1] * ga[0] + ad[0, 1] * ga[1],
    ])
    a = np.array([1.0, -np.trace(ad), np.linalg.det(ad)])
    return b, a, ad, gb


class TransformationSystem:
    """Spring-damper ``alpha_z, beta_z`` driven by a forcing term, in goal-relative form."""

    def __init__(self, alpha_z: float, beta_z: float) -> None:
        self.alpha_z = float(alpha_z)
        self.beta_z = float(beta_z)

    def forcing_target(self, times: np.ndarray, e: np.ndarray, duration: float) -> np.ndarray:
        """Forcing (T, D) that makes the system follow ``e(t)`` (T, D) sampled at ``times``.

        Velocities and accelerations are second-order finite differences on the (possibly
        non-uniform) sample times.
        """
        vel = np.gradient(e, times, axis=0, edge_order=2)
        acc = np.gradient(vel, times, axis=0, edge_order=2)
        az, bz = self.alpha_z, self.beta_z
        return duration**2 * acc + az * duration * vel + az * bz * e

    def integrate(
        self,
        e0: np.ndarray,
        forcing: np.ndarray,
        duration: float,
        step: float,
        velocity0: np.ndarray | None = None,
    ) -> np.ndarray:
        """Goal-relative positions (n, D) on the grid ``k * step`` from ``e(0) = e0``.

        ``forcing`` (n, D) is sampled on the same grid; ``velocity0`` is de/dt at t = 0 (zero,
        the DMP starting at rest, by default).
        """
        b, a, ad, gb = _discretise(self.alpha_z, self.beta_z, float(duration), float(step))
        n = forcing.shape[0]
        z0 = np.zeros_like(e0) if velocity0 is None else duration * np.asarray(velocity0)
        # Free response from the initial state, corrected for the hold's f_0 term.
        x0 = np.stack([e0, z0]) - gb[:, None] * forcing[0]
        kick = np.zeros_like(forcing)
        kick[0] = x0[0]
        if n > 1:
            kick[1] = ad[0] @ x0 - np.trace(ad) * x0[0]
        return lfilter(b, a, forcing, axis=0) + lfilter([1.0], a, kick, axis=0)
