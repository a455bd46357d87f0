"""Unit-quaternion maps the orientation DMP needs, on arrays in ROS order (x, y, z, w).

The exponential map goes through :class:`scipy.spatial.transform.Rotation`, which keeps the
sign of its inputs (no canonical ``w >= 0``). Two maps are written here: the logarithm, because
scipy's ``as_rotvec`` folds every rotation into ``[0, pi]`` while the DMP needs the log of a
sign-continuous quaternion, which may exceed ``pi`` and must not jump; and the Hamilton
product, because composing ``Rotation`` objects of 1000 samples costs about 0.7 ms here, more
than the rest of a whole DMP rollout.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

#: Below this |vector part| the log map uses its first-order expansion.
_SMALL = 1e-12


def multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product ``a * b`` of quaternions (..., 4) x, y, z, w, with broadcasting."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    va, wa = a[..., :3], a[..., 3:]
    vb, wb = b[..., :3], b[..., 3:]
    vec = wa * vb + wb * va + np.cross(va, vb)
    w = wa * wb - np.sum(va * vb, axis=-1, keepdims=True)
    return np.concatenate((vec, w), axis=-1)


def conjugate(q: np.ndarray) -> np.ndarray:
    """Conjugate (inverse of a unit quaternion), (..., 4)."""
    return np.asarray(q, dtype=float) * np.array([-1.0, -1.0, -1.0, 1.0])


def log_map(q: np.ndarray) -> np.ndarray:
    """Rotation vector ``2 log(q)`` (..., 3) of unit quaternions (..., 4), sign kept.

    For ``w >= 0`` this is the usual rotation vector (angle <= pi); for ``w < 0`` its norm
    lies in (pi, 2 pi), so a sign-continuous quaternion path maps to a continuous path.

    Raises
    ------
    ValueError
        At ``q = -1`` (a full turn), where the axis is undefined.
    """
    q = np.asarray(q, dtype=float)
    vec, w = q[..., :3], q[..., 3]
    norm = np.linalg.norm(vec, axis=-1)
    if np.any((norm < _SMALL) & (w < 0.0)):
        raise ValueError("orientation error of a full turn (quaternion -1): axis undefined")
    safe = np.where(norm < _SMALL, 1.0, norm)
    factor = np.where(norm < _SMALL, 2.0 / np.where(w == 0.0, 1.0, w),
                      2.0 * np.arctan2(norm, w) / safe)
    return vec * factor[..., None]


def exp_map(rotvec: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4) ``exp(rotvec / 2)``: inverse of :func:`log_map`."""
    return Rotation.from_rotvec(rotvec).as_quat()
