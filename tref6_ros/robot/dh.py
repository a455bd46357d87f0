"""Kinova's published classical DH table of the Gen3 7-DoF, for cross-checking the URDF only.

The table (Kinova user guide) has a fixed "base" row, a rotation of pi about x, that takes
``base_link`` to DH frame 0 (z pointing down). With it, DH frame 7 coincides with
``end_effector_link`` up to the table's rounding (about 0.4 mm). ``a`` is 0 for every row.
The model itself is the URDF (:class:`tref6_ros.robot.Gen3`); this module is not used by it.
"""

from __future__ import annotations

import numpy as np

# (alpha rad, d m, theta offset rad) per row; theta_i = q_i + offset.
BASE_ROW = (np.pi, 0.0, 0.0)
DH_ROWS = (
    (np.pi / 2, -(0.1564 + 0.1284), 0.0),
    (np.pi / 2, -(0.0054 + 0.0064), np.pi),
    (np.pi / 2, -(0.2104 + 0.2104), np.pi),
    (np.pi / 2, -(0.0064 + 0.0064), np.pi),
    (np.pi / 2, -(0.2084 + 0.1059), np.pi),
    (np.pi / 2, 0.0, np.pi),
    (np.pi, -(0.1059 + 0.0615), np.pi),
)


def dh_transform(alpha: float, d: float, theta: float, a: float = 0.0) -> np.ndarray:
    """Classical DH link transform Rz(theta) Tz(d) Tx(a) Rx(alpha) as a 4x4 matrix."""
    ca, sa, ct, st = np.cos(alpha), np.sin(alpha), np.cos(theta), np.sin(theta)
    return np.array(
        [
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0.0, sa, ca, d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def dh_fk(q: object) -> np.ndarray:
    """Pose of DH frame 7 (``end_effector_link``) in ``base_link`` for 7 joint angles (rad)."""
    angles = np.asarray(q, dtype=float)
    if angles.shape != (7,) or not np.all(np.isfinite(angles)):
        raise ValueError(f"q: expected 7 finite joint angles, got {angles}")
    pose = dh_transform(*BASE_ROW)
    for (alpha, d, offset), angle in zip(DH_ROWS, angles, strict=True):
        pose = pose @ dh_transform(alpha, d, angle + offset)
    return pose
