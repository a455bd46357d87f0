"""Small constant arrays the inner loops reuse, made once and read-only."""

from __future__ import annotations

from functools import lru_cache

import numpy as np


@lru_cache(maxsize=32)
def ones(n: int) -> np.ndarray:
    """np.ones(n), shared and read-only (``v.dot(ones(n))`` is the fastest sum of v)."""
    out = np.ones(n)
    out.flags.writeable = False
    return out


@lru_cache(maxsize=8)
def identity(dim: int) -> np.ndarray:
    """np.eye(dim), shared and read-only."""
    out = np.eye(dim)
    out.flags.writeable = False
    return out
