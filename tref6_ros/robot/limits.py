"""Joint limits of the arm and the checks every joint-space input goes through.

:class:`JointLimits` is read from the URDF (through :class:`tref6_ros.robot.Gen3`), so the URDF
stays the one source of the numbers. It also owns the unwrapping of continuous joints, which
the IK, the Cartesian conversion and the time parameterisation all rely on.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

# Tolerance on the position limits: a state read back from the arm at its limit must pass.
LIMIT_TOLERANCE = 1e-9


@dataclass(frozen=True)
class JointLimits:
    """Position, velocity and effort limits of the arm's joints, in the model's joint order.

    Parameters
    ----------
    names : tuple of str
        Joint names (``joint_1`` ... ``joint_7``).
    lower, upper : ndarray (n,)
        Position limits in rad; ``-inf`` / ``inf`` for continuous joints.
    velocity : ndarray (n,)
        Velocity limits in rad/s.
    effort : ndarray (n,)
        Effort limits in N m.
    continuous : ndarray (n,) of bool
        Which joints are continuous (no position limit, wrap at 2 pi).
    """

    names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray
    continuous: np.ndarray

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.names)

    def order_of(self, names: tuple[str, ...] | list[str]) -> np.ndarray:
        """Indices into this object's joints for each of ``names`` (map by name, never order).

        Raises
        ------
        ValueError
            When a name is not a joint of the arm.
        """
        unknown = [n for n in names if n not in self.names]
        if unknown:
            raise ValueError(f"unknown joint names {unknown}; the arm has {list(self.names)}")
        return np.array([self.names.index(n) for n in names], dtype=int)

    def check_joints(self, q: object, name: str) -> np.ndarray:
        """``q`` as a finite float array whose last axis has one entry per joint.

        Raises
        ------
        ValueError
            On a wrong shape or NaN / inf entries (naming the first bad row and joint).
        """
        arr = np.asarray(q, dtype=float)
        if arr.ndim not in (1, 2) or arr.shape[-1] != self.n:
            raise ValueError(
                f"{name}: expected shape ({self.n},) or (N, {self.n}), got {arr.shape}"
            )
        bad = np.argwhere(~np.isfinite(np.atleast_2d(arr)))
        if bad.size:
            row, col = bad[0]
            where = f"row {row}, " if arr.ndim == 2 else ""
            raise ValueError(f"{name}: non-finite value at {where}{self.names[col]}")
        return arr

    def outside(self, q: np.ndarray) -> np.ndarray:
        """Boolean mask, same shape as ``q``, of entries outside the position limits."""
        return (q < self.lower - LIMIT_TOLERANCE) | (q > self.upper + LIMIT_TOLERANCE)

    def require_within(self, q: object, name: str) -> np.ndarray:
        """Check :meth:`check_joints` and the position limits of the revolute joints.

        Raises
        ------
        ValueError
            Naming the row, the joint, its value and its limits.
        """
        arr = self.check_joints(q, name)
        bad = np.argwhere(self.outside(np.atleast_2d(arr)))
        if bad.size:
            row, col = bad[0]
            value = np.atleast_2d(arr)[row, col]
            where = f"row {row}: " if arr.ndim == 2 else ""
            raise ValueError(
                f"{name} outside the joint limits: {where}{self.names[col]} = {value:.6f} rad, "
                f"limits [{self.lower[col]:.4f}, {self.upper[col]:.4f}]"
            )
        return arr

    def clip(self, q: np.ndarray) -> np.ndarray:
        """``q`` clipped to the position limits (continuous joints untouched)."""
        return np.clip(q, self.lower, self.upper)

    def unwrap(self, path: np.ndarray, reference: np.ndarray | None = None) -> np.ndarray:
        """Shift continuous joints by multiples of 2 pi so each point is within pi of the last.

        Parameters
        ----------
        path : ndarray (N, n)
            Joint positions; revolute joints are returned unchanged.
        reference : ndarray (n,), optional
            State before the first point (the first point is unwrapped against it).

        Returns
        -------
        ndarray (N, n)
            The unwrapped copy.
        """
        out = np.array(path, dtype=float, copy=True)
        cont = self.continuous
        if not np.any(cont) or out.shape[0] == 0:
            return out
        seq = out[:, cont]
        if reference is not None:
            seq = np.vstack([np.asarray(reference, dtype=float)[cont], seq])
        seq = np.unwrap(seq, axis=0)
        out[:, cont] = seq[1:] if reference is not None else seq
        return out

    def wrapped_delta(self, q_from: np.ndarray, q_to: np.ndarray) -> np.ndarray:
        """``q_to - q_from`` with continuous joints taken the short way round (in [-pi, pi])."""
        delta = np.asarray(q_to, dtype=float) - np.asarray(q_from, dtype=float)
        wrapped = (delta + np.pi) % (2.0 * np.pi) - np.pi
        return np.where(self.continuous, wrapped, delta)


@functools.cache
def default_limits() -> JointLimits:
    """Limits of the default Gen3 model (the URDF named in ``config/robot.yaml``)."""
    from tref6_ros.robot.model import Gen3

    return Gen3().limits
