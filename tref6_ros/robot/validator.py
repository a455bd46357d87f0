"""Acceptance rules for joint trajectories bound for the Gen3's joint_trajectory_controller.

Rules 1-6 are the controller's own (``validate_trajectory_msg`` of ros2_controllers' JTC, as
listed in the project's kinova-gen3 reference); a message breaking one is rejected by the arm.
The other rules are the package's: the JTC enforces no limits and the Gen3 configuration sets
no tolerances, so the sender must keep every point and segment inside them.

Each rule has a short id (the keys of :data:`RULES`); a rejection names the rule, the point
and, where it applies, the joint.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from tref6_ros.robot.limits import JointLimits, default_limits
from tref6_ros.robot.trajectory import _MINT, JointTrajectoryPlan, ValidatedPlan

RULES = {
    "joint_names": "JTC 1: joint_names lists every joint of the arm exactly once (any order)",
    "points_not_empty": "JTC 2: the trajectory has at least one point",
    "point_sizes": "JTC 3: one position per joint in every point; velocities and accelerations "
    "empty or of the same size (the plan has no effort field, so effort is always empty)",
    "time_strictly_increasing": "JTC 4: time_from_start strictly increases (at ns resolution)",
    "last_velocity_zero": "JTC 5: the last point's velocities are zero or empty",
    "stamp_not_in_past": "JTC 6: a non-zero header stamp plus the last time_from_start is not "
    "in the past",
    "finite": "package: no NaN or inf anywhere",
    "first_time_positive": "package: the first point has a positive time_from_start (a first "
    "point at 0 makes the arm jump)",
    "position_limits": "package: every point inside the revolute joints' position limits",
    "velocity_limits": "package: every stated velocity inside the joint velocity limits",
    "segment_velocity": "package: the mean velocity between consecutive points (and from the "
    "start state to the first point) inside the joint velocity limits",
    "continuous_unwrapped": "package: continuous joints move at most pi between consecutive points",
    "collision": "package (when a clearance check is given): no link within clearance of the "
    "table or a scene point, or within self_clearance of another link, at any point "
    "(tref6_ros.robot.clearance; the task object's contact region exempt)",
}

# JTC compares the last velocities with float epsilon, not exactly zero.
LAST_VELOCITY_TOLERANCE = float(np.finfo(np.float32).eps)
_REL = 1e-9  # relative slack on the limits, for round-off only


@dataclass(frozen=True)
class Violation:
    """One broken rule: its id, the point index (None for the whole plan) and a message."""

    rule: str
    point: int | None
    message: str

    def __str__(self) -> str:
        where = "" if self.point is None else f" at point {self.point}"
        return f"[{self.rule}]{where}: {self.message}"


class TrajectoryRejected(ValueError):
    """A plan broke at least one rule; ``rule`` and ``point`` are those of the first one."""

    def __init__(self, violations: list[Violation]) -> None:
        self.violations = violations
        self.rule = violations[0].rule
        self.point = violations[0].point
        more = f" (+{len(violations) - 1} more)" if len(violations) > 1 else ""
        super().__init__(f"trajectory rejected {violations[0]}{more}")


class ClearanceRule(Protocol):
    """A collision check the validator runs last (``tref6_ros.robot.clearance.PlanClearance``)."""

    def violations(self, plan: JointTrajectoryPlan) -> list[Violation]:
        """The ``collision`` violations of ``plan`` (empty when it keeps clear)."""


def _structure(plan: JointTrajectoryPlan, limits: JointLimits) -> list[Violation]:
    names = plan.joint_names
    out = []
    missing = [n for n in limits.names if n not in names]
    unknown = [n for n in names if n not in limits.names]
    duplicated = sorted({n for n in names if names.count(n) > 1})
    if missing or unknown or duplicated:
        out.append(
            Violation(
                "joint_names",
                None,
                f"missing {missing}, unknown {unknown}, duplicated {duplicated}",
            )
        )
    n, m = plan.positions.shape[0], len(names)
    if n == 0:
        out.append(Violation("points_not_empty", None, "no points"))
        return out
    if plan.positions.shape[1] != m:
        out.append(
            Violation("point_sizes", 0, f"{plan.positions.shape[1]} positions for {m} joint names")
        )
    for field in ("velocities", "accelerations"):
        arr = getattr(plan, field)
        if arr is not None and arr.shape != (n, m):
            out.append(
                Violation("point_sizes", None, f"{field} shape {arr.shape}, expected {(n, m)}")
            )
    if plan.times.shape != (n,):
        out.append(Violation("point_sizes", None, f"{plan.times.size} times for {n} points"))
    if plan.start_positions is not None and plan.start_positions.shape != (m,):
        out.append(
            Violation("point_sizes", None, f"start_positions shape {plan.start_positions.shape}")
        )
    if out:
        return out
    per_point = {"positions": True, "velocities": True, "accelerations": True, "times": True}
    for field in (*per_point, "start_positions"):
        arr = getattr(plan, field)
        if arr is None or np.all(np.isfinite(arr)):
            continue
        point = int(np.argwhere(~np.isfinite(arr))[0][0]) if field in per_point else None
        out.append(Violation("finite", point, f"non-finite value in {field}"))
    if not np.isfinite(plan.stamp):
        out.append(Violation("finite", None, f"non-finite stamp {plan.stamp}"))
    return out


def _timing(plan: JointTrajectoryPlan, now: float | None) -> list[Violation]:
    out = []
    ns = np.round(plan.times * 1e9).astype(np.int64)
    if ns[0] <= 0:
        out.append(Violation("first_time_positive", 0, f"time_from_start {plan.times[0]:.9f} s"))
    bad = np.flatnonzero(np.diff(ns) <= 0)
    if bad.size:
        i = int(bad[0]) + 1
        out.append(
            Violation(
                "time_strictly_increasing",
                i,
                f"time_from_start {plan.times[i]:.9f} s after {plan.times[i - 1]:.9f} s",
            )
        )
    if plan.velocities is not None:
        last = plan.velocities[-1]
        if np.any(np.abs(last) > LAST_VELOCITY_TOLERANCE):
            j = int(np.argmax(np.abs(last)))
            out.append(
                Violation(
                    "last_velocity_zero",
                    plan.n_points - 1,
                    f"{plan.joint_names[j]} velocity {last[j]:.6g} rad/s",
                )
            )
    if plan.stamp != 0.0:
        end = plan.stamp + plan.duration
        if now is None:
            out.append(
                Violation("stamp_not_in_past", None, "non-zero stamp: pass now= to check it")
            )
        elif end < now:
            out.append(
                Violation(
                    "stamp_not_in_past",
                    plan.n_points - 1,
                    f"stamp {plan.stamp:.3f} s + {plan.duration:.3f} s ends before now {now:.3f} s",
                )
            )
    return out


def _first_bad(mask: np.ndarray) -> tuple[int, int] | None:
    hits = np.argwhere(mask)
    return (int(hits[0][0]), int(hits[0][1])) if hits.size else None


def _limits(plan: JointTrajectoryPlan, limits: JointLimits) -> list[Violation]:
    out = []
    idx = limits.order_of(plan.joint_names)
    names = plan.joint_names
    lower, upper, vmax = limits.lower[idx], limits.upper[idx], limits.velocity[idx]
    continuous = limits.continuous[idx]
    q = plan.positions
    hit = _first_bad((q < lower - 1e-9) | (q > upper + 1e-9))
    if hit:
        i, j = hit
        out.append(
            Violation(
                "position_limits",
                i,
                f"{names[j]} = {q[i, j]:.6f} rad outside [{lower[j]:.4f}, {upper[j]:.4f}]",
            )
        )
    if plan.velocities is not None:
        hit = _first_bad(np.abs(plan.velocities) > vmax * (1 + _REL))
        if hit:
            i, j = hit
            out.append(
                Violation(
                    "velocity_limits",
                    i,
                    f"{names[j]} velocity {plan.velocities[i, j]:.4f} rad/s, limit {vmax[j]:.4f}",
                )
            )
    delta = np.diff(q, axis=0)
    dt = np.diff(plan.times)
    first_dt = plan.times[0]
    if plan.start_positions is not None and first_dt > 0:
        first = np.asarray(q[0] - plan.start_positions)
        wrapped = (first + np.pi) % (2 * np.pi) - np.pi  # the JTC wraps the first segment
        delta = np.vstack([np.where(continuous, wrapped, first), delta])
        dt = np.concatenate([[first_dt], dt])
        offset = 0
    else:
        offset = 1
    with np.errstate(divide="ignore", invalid="ignore"):
        speed = np.abs(delta) / dt[:, None]
    hit = _first_bad(speed > vmax * (1 + _REL))
    if hit:
        i, j = hit
        point = i + offset
        out.append(
            Violation(
                "segment_velocity",
                point,
                f"{names[j]} moves {delta[i, j]:.4f} rad in {dt[i]:.4f} s "
                f"({speed[i, j]:.4f} rad/s, limit {vmax[j]:.4f}) to reach this point",
            )
        )
    jumps = np.abs(np.diff(q, axis=0)) > np.pi + 1e-9
    hit = _first_bad(jumps & continuous)
    if hit:
        i, j = hit
        out.append(
            Violation(
                "continuous_unwrapped",
                i + 1,
                f"{names[j]} jumps {q[i + 1, j] - q[i, j]:.4f} rad from the previous point",
            )
        )
    return out


def find_violations(
    plan: JointTrajectoryPlan,
    limits: JointLimits | None = None,
    now: float | None = None,
    clearance: ClearanceRule | None = None,
) -> list[Violation]:
    """Every broken rule of ``plan`` (empty when it is ready for the arm).

    Structural rules (names, sizes, finiteness) are checked first; when one fails, the others
    are not evaluated, since they would be meaningless. The ``collision`` rule runs only with
    a ``clearance`` check, and only on a plan that passed every other rule.
    """
    limits = default_limits() if limits is None else limits
    out = _structure(plan, limits)
    if out:
        return out
    out = _timing(plan, now) + _limits(plan, limits)
    if clearance is not None and not out:
        out = clearance.violations(plan)
    return out


def validate_trajectory(
    plan: JointTrajectoryPlan,
    limits: JointLimits | None = None,
    now: float | None = None,
    clearance: ClearanceRule | None = None,
) -> ValidatedPlan:
    """``plan`` as a :class:`ValidatedPlan` when it passes every rule of :data:`RULES`.

    Parameters
    ----------
    plan : JointTrajectoryPlan
        The trajectory to check.
    limits : JointLimits, optional
        Default: the limits of the default Gen3 model.
    now : float, optional
        Controller clock (s), needed only when ``plan.stamp`` is non-zero.
    clearance : ClearanceRule, optional
        The collision check (the ``collision`` rule); None: not checked.

    Raises
    ------
    TrajectoryRejected
        (a ``ValueError``) with ``rule``, ``point`` and all ``violations``.
    """
    violations = find_violations(plan, limits, now, clearance)
    if violations:
        raise TrajectoryRejected(violations)
    return ValidatedPlan(plan, now, _key=_MINT)
