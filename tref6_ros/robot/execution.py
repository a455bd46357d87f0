"""How a validated plan is executed by the Gen3's controllers, ROS-free.

- :func:`jtc_error`: the joint_trajectory_controller's ``FollowJointTrajectory`` result code
  and text for the validator rules a goal breaks (the action's ``error_code`` constants are
  mirrored here, so the core needs no control_msgs).
- :func:`knuckle_refusal`: why a gripper position is outside the Robotiq 2F-85 knuckle range
  (0.0 open .. 0.8 closed, the driver's ``robotiq_85_left_knuckle_joint``).
- :func:`execution_steps`: a plan with gripper events as the sequence the arm runs: arm
  segments split at the events' times and gripper commands between them. The arm waits for
  each gripper result before its next segment (the issue's "split at gripper events" option),
  so a split point is a stop: its velocity is set to zero and every segment is validated again
  from the previous segment's end.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from tref6_ros.robot.limits import JointLimits
from tref6_ros.robot.trajectory import JointTrajectoryPlan, ValidatedPlan
from tref6_ros.robot.validator import Violation

SUCCESSFUL = 0
INVALID_GOAL = -1
INVALID_JOINTS = -2
OLD_HEADER_TIMESTAMP = -3
PATH_TOLERANCE_VIOLATED = -4
GOAL_TOLERANCE_VIOLATED = -5
ERROR_NAMES = {
    SUCCESSFUL: "SUCCESSFUL",
    INVALID_GOAL: "INVALID_GOAL",
    INVALID_JOINTS: "INVALID_JOINTS",
    OLD_HEADER_TIMESTAMP: "OLD_HEADER_TIMESTAMP",
    PATH_TOLERANCE_VIOLATED: "PATH_TOLERANCE_VIOLATED",
    GOAL_TOLERANCE_VIOLATED: "GOAL_TOLERANCE_VIOLATED",
}
"""``control_msgs/action/FollowJointTrajectory`` result codes (Jazzy), by value."""
_RULE_CODES = {"joint_names": INVALID_JOINTS, "stamp_not_in_past": OLD_HEADER_TIMESTAMP}

KNUCKLE_RANGE = (0.0, 0.8)
"""Robotiq 2F-85 ``robotiq_85_left_knuckle_joint`` range (rad): 0.0 open, 0.8 closed."""


def jtc_error(violations: Sequence[Violation]) -> tuple[int, str]:
    """The JTC's result ``(error_code, error_string)`` for a goal breaking ``violations``.

    Wrong joint names give ``INVALID_JOINTS``, a stamp in the past ``OLD_HEADER_TIMESTAMP``,
    every other rule ``INVALID_GOAL``; the string names the first rule and point.
    ``(SUCCESSFUL, '')`` when there is nothing wrong.
    """
    if not violations:
        return SUCCESSFUL, ""
    first = violations[0]
    more = f" (+{len(violations) - 1} more)" if len(violations) > 1 else ""
    return _RULE_CODES.get(first.rule, INVALID_GOAL), f"{first}{more}"


def knuckle_refusal(position: float) -> str:
    """Why ``position`` (rad) cannot be sent to the gripper; '' when it can."""
    low, high = KNUCKLE_RANGE
    if not np.isfinite(position):
        return f"gripper position {position} is not finite"
    if not low <= position <= high:
        return f"gripper position {position:.4f} outside the knuckle range [{low}, {high}] rad"
    return ""


@dataclass(frozen=True)
class ArmSegment:
    """One piece of the arm's motion, ready for the controller."""

    plan: ValidatedPlan
    start: float  # s from the motion's start at which this piece begins


@dataclass(frozen=True)
class GripperStep:
    """A gripper command the arm waits for before its next segment."""

    position: float  # knuckle position (rad), 0.0 open .. 0.8 closed
    time: float  # s from the motion's start, as the event asked


def execution_steps(plan: ValidatedPlan, events: Sequence[object],
                    limits: JointLimits | None = None) -> list[ArmSegment | GripperStep]:
    """Split ``plan`` at gripper ``events`` into arm segments and gripper steps, in order.

    Parameters
    ----------
    plan
        The validated motion (times from its start, s).
    events
        ``(time, position)`` pairs, or objects with ``time`` and ``position`` (the skill's
        gripper events): seconds from the motion's start and the knuckle position (0.0
        open .. 0.8 closed). Sorted here; an event at or before the first point comes
        before any motion, one at or after the end after it. Each event splits the plan at the
        nearest point.
    limits
        Joint limits for re-validating the segments (default: the Gen3 model's).

    Raises
    ------
    ValueError
        An event with a non-finite time or a position outside :data:`KNUCKLE_RANGE`.
    TrajectoryRejected
        A segment fails validation (cannot happen for a plan that passed it, except through
        the zero velocity set at a split point, which only lowers speeds).
    """
    ordered = sorted(_pair(event) for event in events)
    for t, p in ordered:
        reason = knuckle_refusal(p) or ("" if np.isfinite(t) else f"event time {t} not finite")
        if reason:
            raise ValueError(f"gripper event at {t} s refused: {reason}")
    times = plan.times
    # each event's split index: the last point of the segment before it (-1: before the motion)
    splits = [_split_index(times, t) for t, _ in ordered]
    steps: list[ArmSegment | GripperStep] = []
    first = 0
    start_positions = plan.plan.start_positions
    for (t, p), last in zip(ordered, splits, strict=True):
        if last >= first:
            segment = _segment(plan, first, last, start_positions, limits)
            steps.append(segment)
            start_positions = plan.positions[last]
            first = last + 1
        steps.append(GripperStep(p, t))
    if first < plan.plan.n_points:
        steps.append(_segment(plan, first, plan.plan.n_points - 1, start_positions, limits))
    return steps


def _pair(event: object) -> tuple[float, float]:
    """``(time, position)`` of a pair or of an object with those attributes."""
    if hasattr(event, "time") and hasattr(event, "position"):
        return float(event.time), float(event.position)
    t, p = event  # type: ignore[misc]
    return float(t), float(p)


def _split_index(times: np.ndarray, t: float) -> int:
    """Index of the point nearest ``t`` (the last point of the segment before the event)."""
    if t <= times[0] * 0.5:
        return -1
    return int(np.argmin(np.abs(times - t)))


def _segment(plan: ValidatedPlan, first: int, last: int, start_positions: np.ndarray | None,
             limits: JointLimits | None) -> ArmSegment:
    """Points ``first..last`` of ``plan`` as a plan of their own, timed from the previous point."""
    t0 = 0.0 if first == 0 else float(plan.times[first - 1])
    velocities = None if plan.velocities is None else np.array(plan.velocities[first:last + 1])
    if velocities is not None:
        velocities[-1] = 0.0  # the arm stops here (a gripper step or the end)
    accelerations = (None if plan.accelerations is None
                     else np.array(plan.accelerations[first:last + 1]))
    if accelerations is not None:
        accelerations[-1] = 0.0
    part = JointTrajectoryPlan(
        plan.joint_names, plan.positions[first:last + 1], velocities,
        plan.times[first:last + 1] - t0, stamp=plan.stamp if first == 0 else 0.0,
        start_positions=start_positions, accelerations=accelerations)
    return ArmSegment(part.validated(limits, now=plan.now), t0)
