"""Normalised Gaussian basis functions of the phase, and the forcing term's design matrix.

``psi_i(s) = exp(-h_i (s - c_i)^2)``. The centres are spaced uniformly in *time*,
``c_i = exp(-alpha_s * i / (N - 1))``, so every part of the movement gets the same number of
basis functions. Width rule: each function takes the value ``overlap`` at the next centre,
``h_i = -ln(overlap) / (c_i - c_(i+1))^2`` (the last one reuses the previous width).

The forcing term is ``f(s) = s * sum_i psi_i(s) w_i / sum_i psi_i(s)``: linear in the weights,
with design-matrix row ``s * psi(s) / sum psi(s)``. Two numerical details: past the last
centre (a rollout longer than the demonstration) the Gaussians are evaluated at the last
centre, where the normalised basis is already almost entirely the last function; and
exponents below ``-60`` are clipped (``psi < 1e-26`` next to a neighbour near 1), which keeps
``exp`` off its slow underflow path and changes nothing measurable.
"""

from __future__ import annotations

import numpy as np

_MIN_EXPONENT = -60.0


class GaussianBasis:
    """``n`` normalised Gaussians on the phase of a canonical system with gain ``alpha_s``."""

    def __init__(self, n: int, alpha_s: float, overlap: float) -> None:
        if n < 2:
            raise ValueError(f"need at least 2 basis functions, got {n}")
        self.n = int(n)
        self.centers = np.exp(-alpha_s * np.linspace(0.0, 1.0, self.n))
        gaps = -np.diff(self.centers)
        self.widths = -np.log(overlap) / np.append(gaps, gaps[-1]) ** 2

    def design(self, s: np.ndarray) -> np.ndarray:
        """Design matrix (len(s), n): row ``k`` is ``s_k * psi(s_k) / sum psi(s_k)``."""
        s = np.asarray(s, dtype=float)
        psi = np.subtract.outer(np.maximum(s, self.centers[-1]), self.centers)
        psi *= psi
        psi *= -self.widths
        np.maximum(psi, _MIN_EXPONENT, out=psi)
        np.exp(psi, out=psi)
        psi *= (s / psi.sum(axis=1))[:, None]
        return psi
