"""Plain joint-trajectory data: what a ``trajectory_msgs/JointTrajectory`` carries, ROS-free.

A :class:`JointTrajectoryPlan` is any joint trajectory (built by
:func:`tref6_ros.robot.time_parameterize` or by hand). Only a :class:`ValidatedPlan` is ready
for the arm: it can only be obtained from :meth:`JointTrajectoryPlan.validated` (or
:func:`tref6_ros.robot.validate_trajectory`), which runs every acceptance rule of the Kinova
driver's joint_trajectory_controller plus the joint position and velocity limits.
``msg_adapters`` converts ``ValidatedPlan`` objects only, so nothing reaches the arm unchecked.

Conventions (those of the message): ``times`` are ``time_from_start`` in seconds; ``stamp`` is
``header.stamp`` in seconds on the controller's clock, ``0.0`` meaning "start on receipt";
positions in rad, velocities in rad/s, columns in the order of ``joint_names``. The controller
interpolates from its current state to the first point, so ``times[0]`` must be positive.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np
from scipy.interpolate import CubicHermiteSpline

if TYPE_CHECKING:
    from tref6_ros.robot.limits import JointLimits
    from tref6_ros.robot.validator import ClearanceRule

_MINT = object()  # only tref6_ros.robot.validator creates ValidatedPlan objects


def _frozen(value: object, name: str, ndim: int) -> np.ndarray | None:
    if value is None:
        return None
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: not a rectangular array of numbers ({exc})") from exc
    if arr.ndim != ndim and arr.size:
        raise ValueError(f"{name}: expected {ndim} dimensions, got shape {arr.shape}")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class JointTrajectoryPlan:
    """A joint trajectory: names, positions, velocities and times from start.

    Parameters
    ----------
    joint_names : sequence of str
        Joint of each column.
    positions : array_like (N, M)
        Joint positions (rad).
    velocities : array_like (N, M) or None
        Joint velocities (rad/s); ``None`` means the controller interpolates linearly.
    times : array_like (N,)
        ``time_from_start`` of each point (s).
    stamp : float
        ``header.stamp`` (s); 0 means "start on receipt".
    start_positions : array_like (M,), optional
        Joint state the plan was timed from (lets the validator check the first segment).
    accelerations : array_like (N, M), optional
        Joint accelerations (rad/s^2); rarely used (the controller then interpolates quintic).

    Notes
    -----
    The constructor only stores read-only copies; it does not judge the content (that is the
    validator's job, which reports the rule and the point at fault).
    """

    joint_names: tuple[str, ...]
    positions: np.ndarray
    velocities: np.ndarray | None
    times: np.ndarray
    stamp: float = 0.0
    start_positions: np.ndarray | None = None
    accelerations: np.ndarray | None = field(default=None)

    def __post_init__(self) -> None:
        object.__setattr__(self, "joint_names", tuple(str(n) for n in self.joint_names))
        positions = _frozen(self.positions, "positions", 2)
        if positions.size == 0:
            positions = np.zeros((0, len(self.joint_names)))
            positions.setflags(write=False)
        object.__setattr__(self, "positions", positions)
        for name in ("velocities", "accelerations"):  # empty means "not given", as in the message
            arr = _frozen(getattr(self, name), name, 2)
            object.__setattr__(self, name, None if arr is not None and arr.size == 0 else arr)
        object.__setattr__(self, "times", _frozen(np.atleast_1d(self.times), "times", 1))
        object.__setattr__(
            self, "start_positions", _frozen(self.start_positions, "start_positions", 1)
        )
        object.__setattr__(self, "stamp", float(self.stamp))

    @property
    def n_points(self) -> int:
        """Number of points."""
        return int(self.positions.shape[0])

    @property
    def duration(self) -> float:
        """``time_from_start`` of the last point (s), 0 for an empty plan."""
        return float(self.times[-1]) if self.times.size else 0.0

    def validated(
        self,
        limits: JointLimits | None = None,
        now: float | None = None,
        clearance: ClearanceRule | None = None,
    ) -> ValidatedPlan:
        """Check every rule: a :class:`ValidatedPlan`, or :class:`TrajectoryRejected` naming it.

        Parameters
        ----------
        limits : JointLimits, optional
            Default: the limits of the default Gen3 model.
        now : float, optional
            Current time on the controller's clock (s); required when ``stamp`` is non-zero.
        clearance : ClearanceRule, optional
            The collision check (:class:`tref6_ros.robot.clearance.PlanClearance`).
        """
        from tref6_ros.robot.validator import validate_trajectory

        return validate_trajectory(self, limits=limits, now=now, clearance=clearance)

    def sample(self, t: object) -> tuple[np.ndarray, np.ndarray]:
        """Positions and velocities the controller's cubic interpolation passes through at ``t``.

        The segment before the first point starts at ``start_positions`` at rest at t = 0 (the
        controller starts from the measured state). Requires velocities and start positions.

        Returns
        -------
        q, qd : ndarray (len(t), M)
        """
        spline = self._spline
        ts = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, spline.x[-1])
        return spline(ts), spline(ts, 1)

    @cached_property
    def _spline(self) -> CubicHermiteSpline:
        """The cubic interpolation of :meth:`sample`, built once (a controller samples it at
        every tick).
        """
        if self.velocities is None or self.start_positions is None:
            raise ValueError("sample() needs velocities and start_positions")
        knots = np.concatenate([[0.0], self.times])
        pos = np.vstack([self.start_positions, self.positions])
        vel = np.vstack([np.zeros_like(self.start_positions), self.velocities])
        return CubicHermiteSpline(knots, pos, vel, axis=0)


class ValidatedPlan:
    """A :class:`JointTrajectoryPlan` that passed every validator rule: ready for the arm.

    Created only by :func:`tref6_ros.robot.validate_trajectory` (and
    :meth:`JointTrajectoryPlan.validated`); direct construction raises ``TypeError``. The
    arrays are read-only, so the content cannot change after validation.
    """

    __slots__ = ("_plan", "now")

    def __init__(self, plan: JointTrajectoryPlan, now: float | None, _key: object = None) -> None:
        if _key is not _MINT:
            raise TypeError("a ValidatedPlan comes from JointTrajectoryPlan.validated() only")
        self._plan = plan
        self.now = now

    @property
    def plan(self) -> JointTrajectoryPlan:
        """The underlying plan."""
        return self._plan

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Joint of each column."""
        return self._plan.joint_names

    @property
    def positions(self) -> np.ndarray:
        """Positions (N, M), rad."""
        return self._plan.positions

    @property
    def velocities(self) -> np.ndarray | None:
        """Velocities (N, M), rad/s, or None."""
        return self._plan.velocities

    @property
    def accelerations(self) -> np.ndarray | None:
        """Accelerations (N, M), rad/s^2, or None."""
        return self._plan.accelerations

    @property
    def times(self) -> np.ndarray:
        """``time_from_start`` (N,), s."""
        return self._plan.times

    @property
    def stamp(self) -> float:
        """``header.stamp`` (s); 0 means start on receipt."""
        return self._plan.stamp

    @property
    def duration(self) -> float:
        """``time_from_start`` of the last point (s)."""
        return self._plan.duration

    def __repr__(self) -> str:
        n, names = self._plan.n_points, self.joint_names
        return f"ValidatedPlan({n} points, {self.duration:.3f} s, {names})"
