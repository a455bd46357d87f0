"""A stand-in for the Gen3's joint_trajectory_controller on mock hardware (ROS-free).

:class:`SimulatedController` holds the arm's joint state, checks every received trajectory
with :func:`tref6_ros.robot.find_violations` (the JTC's acceptance rules plus the package's
limits) and executes an accepted one the way the JTC does:

- a rejected trajectory is ignored: the arm keeps doing what it did (holding, or the motion
  in progress);
- an accepted one replaces the motion in progress and starts from the current state;
- continuous joints are wrapped only between the current state and the first point (every
  point is shifted by the multiple of 2 pi that brings the first one within pi of the state);
- points with velocities are interpolated cubically (:meth:`JointTrajectoryPlan.sample`),
  positions-only points linearly; a non-zero ``stamp`` starts the motion at that time;
- after the last point the arm holds it, at rest.

Perfect tracking (mock hardware): the state is the interpolated command. Simplifications: the
segment to the first point starts at rest (``sample`` starts there), and accelerations, which
make the real JTC interpolate quintically, are ignored (cubic is used).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from tref6_ros.robot.limits import JointLimits
from tref6_ros.robot.trajectory import JointTrajectoryPlan
from tref6_ros.robot.validator import RULES, Violation, find_violations

ACCEPTANCE = ("all", "controller")
"""``all``: every validator rule rejects; ``controller``: only the JTC's own rules (and NaN)."""
_ALWAYS_REJECTED = frozenset({"finite"})  # nothing can be interpolated through NaN


def controller_rules() -> frozenset[str]:
    """Ids of the rules the real joint_trajectory_controller enforces (JTC 1-6)."""
    return frozenset(rule for rule, text in RULES.items() if text.startswith("JTC"))


@dataclass(frozen=True)
class Verdict:
    """What the controller did with a trajectory: accepted or not, and why."""

    accepted: bool
    rejections: list[Violation]  # the rules that made it refuse (empty when accepted)
    warnings: list[Violation]  # broken rules it tolerated (acceptance="controller")
    preempted: bool = False  # an accepted trajectory cut a motion in progress

    @property
    def rule(self) -> str | None:
        """Id of the first rejecting rule (None when accepted)."""
        return self.rejections[0].rule if self.rejections else None


@dataclass(frozen=True)
class Finished:
    """A motion that ran to its last point."""

    target: np.ndarray  # (n,) last point in the controller's joint order, as sent (rad)
    final: np.ndarray  # (n,) joint state at the end (rad)
    error: float  # max |final - target| over joints, continuous joints modulo 2 pi (rad)
    duration: float  # s from start to the last point


@dataclass(frozen=True)
class ArmSample:
    """The arm's state at one instant."""

    positions: np.ndarray  # (n,) rad, controller joint order
    velocities: np.ndarray  # (n,) rad/s
    executing: bool
    finished: Finished | None = None  # set once, on the first sample past the last point


@dataclass
class _Motion:
    plan: JointTrajectoryPlan  # controller joint order, shifted for wrapping, start at rest
    start: float  # controller clock (s) of time_from_start = 0
    target: np.ndarray  # last point as sent (controller order, unshifted)
    interpolate: str  # "cubic" or "linear"

    def sample(self, now: float) -> tuple[np.ndarray, np.ndarray]:
        t = now - self.start
        if self.interpolate == "cubic":
            q, qd = self.plan.sample(t)
            return q[0], qd[0]
        knots = np.concatenate([[0.0], self.plan.times])
        pos = np.vstack([self.plan.start_positions, self.plan.positions])
        tc = float(np.clip(t, 0.0, knots[-1]))
        q = np.array([np.interp(tc, knots, pos[:, j]) for j in range(pos.shape[1])])
        seg = min(int(np.searchsorted(knots, tc, side="right")), len(knots) - 1)
        qd = (pos[seg] - pos[seg - 1]) / (knots[seg] - knots[seg - 1])
        return q, qd if 0.0 <= t < knots[-1] else np.zeros_like(q)


@dataclass
class SimulatedController:
    """The joint_trajectory_controller of a mock-hardware Gen3, executing what it accepts.

    Parameters
    ----------
    limits
        Joint limits (and joint names, the controller's order) of the arm.
    initial_positions
        Joint state at start-up (rad), controller order; must be inside the limits.
    acceptance
        ``"all"`` (default) rejects on any validator rule; ``"controller"`` only on the JTC's
        own rules and NaN, as the real controller does (the others become warnings).
    """

    limits: JointLimits
    initial_positions: np.ndarray
    acceptance: str = "all"
    _q: np.ndarray = field(init=False, repr=False)
    _motion: _Motion | None = field(default=None, init=False, repr=False)

    def __post_init__(self) -> None:
        if self.acceptance not in ACCEPTANCE:
            raise ValueError(f"acceptance must be one of {ACCEPTANCE}, got {self.acceptance!r}")
        q = self.limits.require_within(self.initial_positions, "initial_positions")
        if q.shape != (self.limits.n,):
            raise ValueError(f"initial_positions must have {self.limits.n} entries")
        self._q = np.array(q, dtype=float)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The controller's joints, in the order of every array it returns."""
        return self.limits.names

    @property
    def executing(self) -> bool:
        """True while a motion is in progress (or scheduled by a future stamp)."""
        return self._motion is not None

    def receive(self, plan: JointTrajectoryPlan, now: float,
                measured: np.ndarray | None = None) -> Verdict:
        """Check ``plan`` (as received, any joint order) at controller time ``now`` (s).

        On acceptance the motion starts from the state at ``now`` (``plan.start_positions``
        is ignored and replaced by that state for the checks): the commanded state, or
        ``measured`` (rad, controller order) when given, as the JTC starts a new trajectory
        from the hardware's state (a physics arm lags its command).
        """
        current = self.step(now).positions
        if measured is not None:
            current = self._measured(measured)
        checked = self._with_start(plan, current)
        violations = find_violations(checked, self.limits, now=now)
        blocking = self._blocking(violations)
        if blocking:
            return Verdict(False, blocking, [v for v in violations if v not in blocking])
        warnings = [v for v in violations if v not in blocking]
        preempted = self._motion is not None
        self._motion, self._q = self._motion_from(plan, current, now)
        return Verdict(True, [], warnings, preempted)

    def stop(self, now: float, measured: np.ndarray | None = None) -> bool:
        """Hold the state at ``now`` (the JTC's cancel or empty-trajectory stop); True if moving.

        Mock hardware tracks perfectly, so the arm holds where the command was at ``now``;
        with ``measured`` (rad, controller order) it holds there instead.
        """
        moving = self.step(now).executing
        self._motion = None
        if measured is not None:
            self._q = self._measured(measured)
        return moving

    def step(self, now: float) -> ArmSample:
        """Advance to controller time ``now`` (s) and return the state there."""
        motion = self._motion
        if motion is None:
            return ArmSample(self._q.copy(), np.zeros_like(self._q), False)
        q, qd = motion.sample(now)
        self._q = q
        if now - motion.start < motion.plan.duration:
            return ArmSample(q.copy(), qd, True)
        self._motion = None
        error = np.abs(self.limits.wrapped_delta(motion.target, q))
        done = Finished(motion.target, q.copy(), float(np.max(error)), motion.plan.duration)
        return ArmSample(q.copy(), np.zeros_like(q), False, done)

    # ------------------------------------------------------------------ internals
    def _measured(self, measured: np.ndarray) -> np.ndarray:
        q = np.array(measured, dtype=float)
        if q.shape != (self.limits.n,) or not np.all(np.isfinite(q)):
            raise ValueError(f"measured state must be {self.limits.n} finite joint positions")
        return q

    def _blocking(self, violations: list[Violation]) -> list[Violation]:
        if self.acceptance == "all":
            return list(violations)
        rules = controller_rules() | _ALWAYS_REJECTED
        return [v for v in violations if v.rule in rules]

    def _with_start(self, plan: JointTrajectoryPlan, current: np.ndarray) -> JointTrajectoryPlan:
        """``plan`` with the current state as start (in the plan's joint order, when it can)."""
        try:
            start = current[self.limits.order_of(plan.joint_names)]
        except ValueError:  # unknown joint names: the validator reports them
            start = None
        if start is not None and len(start) != self.limits.n:
            start = None
        return JointTrajectoryPlan(plan.joint_names, plan.positions, plan.velocities, plan.times,
                                   stamp=plan.stamp, start_positions=start,
                                   accelerations=plan.accelerations)

    def _in_controller_order(self, plan: JointTrajectoryPlan, field_name: str = "positions"
                             ) -> np.ndarray:
        """(N, n) array of ``field_name`` mapped by joint name onto the controller's order."""
        column = {name: j for j, name in enumerate(plan.joint_names)}
        values = getattr(plan, field_name)
        return values[:, [column[name] for name in self.limits.names]]

    def _motion_from(self, plan: JointTrajectoryPlan, current: np.ndarray,
                     now: float) -> tuple[_Motion | None, np.ndarray]:
        """The motion executing an accepted ``plan`` and the state it starts from.

        The start state is ``current``, except for a first point at ``time_from_start = 0``
        (tolerated with acceptance="controller"), where the arm jumps to that point; a plan
        of that single point gives no motion at all.
        """
        positions = self._in_controller_order(plan)
        velocities = (None if plan.velocities is None
                      else self._in_controller_order(plan, "velocities"))
        target = positions[-1].copy()
        shift = current + self.limits.wrapped_delta(current, positions[0]) - positions[0]
        positions = positions + np.where(self.limits.continuous, shift, 0.0)
        times = plan.times
        start_state = current
        if times[0] <= 0.0:
            start_state, positions, times = positions[0], positions[1:], times[1:]
            velocities = None if velocities is None else velocities[1:]
            if len(times) == 0:
                return None, start_state.copy()
        timed = JointTrajectoryPlan(self.limits.names, positions, velocities, times,
                                    start_positions=start_state)
        start = plan.stamp if plan.stamp != 0.0 else now
        kind = "linear" if velocities is None else "cubic"
        return _Motion(timed, start, target, kind), start_state.copy()
