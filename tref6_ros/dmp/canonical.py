"""Canonical system of a discrete DMP: the phase ``s`` that replaces time in the forcing term.

``tau * ds/dt = -alpha_s * s`` with ``s(0) = 1``, so ``s(t) = exp(-alpha_s * t / tau)``; the
closed form is used directly, no integration. ``alpha_s`` is chosen so that ``s(tau)`` has a
given final value (``final_phase`` in ``config/dmp.yaml``).
"""

from __future__ import annotations

import numpy as np


def phase(times: np.ndarray, duration: float, alpha_s: float) -> np.ndarray:
    """Phase ``s`` at ``times`` (s from the start) of a movement lasting ``duration``."""
    return np.exp(-alpha_s * np.asarray(times, dtype=float) / duration)
