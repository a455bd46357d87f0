"""From a learnt skill and a task frame to a validated joint plan (ROS-free).

:func:`plan_motion` is the one chain every caller uses (dmp_node, the task benchmark):
generalise the skill (or the paper's baseline DMP), IK along the Cartesian path, time
parameterisation from the arm's joint state, and the validator. A refusal names its stage.
:func:`switch_task_start` finds the task phase of a demonstration without gripper signal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tref6_ros.frames import TaskFrame
from tref6_ros.robot import (
    TOOL_FRAME,
    CartesianReport,
    Gen3,
    TrajectoryRejected,
    ValidatedPlan,
    cartesian_to_joint,
    time_parameterize,
)
from tref6_ros.skill import Demonstration, PoseTrajectory, Skill

MODES = ("tref6", "baseline")


class MotionRefused(ValueError):
    """The chain from skill to validated plan stopped; ``stage`` names where."""

    def __init__(self, stage: str, reason: str) -> None:
        self.stage = stage
        super().__init__(f"{stage}: {reason}")


@dataclass(frozen=True)
class Motion:
    """A planned motion: the Cartesian rollout, its IK report and the validated joint plan."""

    trajectory: PoseTrajectory
    ik: CartesianReport
    plan: ValidatedPlan
    goal_scale: float


def switch_task_start(demo: Demonstration, max_samples: int) -> int:
    """First task-phase sample of a demonstration without gripper signal.

    ``detect_switches`` runs on every k-th pose, k = ceil(len(demo) / max_samples) (its search
    grows with the square of the samples); its first switch is mapped back to the full
    demonstration. No switch (or a path it cannot judge, such as a straight line) gives 0:
    the whole demonstration is the task phase.
    """
    from tref6_ros.influence import detect_switches

    stride = max(1, math.ceil(len(demo) / max_samples))
    index = np.arange(0, len(demo), stride)
    try:
        switches = detect_switches(demo.positions[index], demo.times[index])
    except ValueError:
        return 0
    return int(index[switches[0]]) if len(switches) else 0


def plan_motion(
    skill: Skill,
    model: Gen3,
    frame: TaskFrame,
    q_now: np.ndarray,
    *,
    mode: str,
    goal_scaling: str,
    task_start: np.ndarray | None,
    dt: float,
    velocity_fraction: float,
    max_duration: float,
) -> Motion:
    """Generalise ``skill`` to ``frame`` from joint state ``q_now`` and validate the joint plan.

    Raises
    ------
    MotionRefused
        Naming the stage (generalisation, inverse kinematics, time parameterisation, validator)
        and the reason; nothing of a refused motion may be published.
    """
    start_pose = model.fk(q_now, TOOL_FRAME)
    try:
        if mode == "baseline":
            shifted = task_start if task_start is not None else frame.to_base_positions(
                skill.task_start[0])
            trajectory = skill.baseline(start_pose, task_start=shifted, dt=dt)
            scale = 1.0
        else:
            trajectory = skill.generalize(frame, start_pose, task_start=task_start,
                                          goal_scaling=goal_scaling, dt=dt)
            scale = skill.goal_scale(frame, task_start) if goal_scaling == "paper" else 1.0
    except ValueError as exc:
        raise MotionRefused("generalisation", str(exc)) from None
    try:
        q, report = cartesian_to_joint(model, trajectory.positions, trajectory.quaternions, q_now)
        report.raise_if_unreachable()
    except ValueError as exc:
        raise MotionRefused("inverse kinematics", str(exc)) from None
    if report.jumps.size:
        raise MotionRefused("inverse kinematics", f"the IK solution jumps to another branch "
                            f"before waypoints {report.jumps[:10].tolist()} (the arm would "
                            "leave the Cartesian path between them)")
    try:
        plan = time_parameterize(q, q_now, times=trajectory.times, limits=model.limits,
                                 velocity_fraction=velocity_fraction, max_duration=max_duration)
    except ValueError as exc:
        raise MotionRefused("time parameterisation", str(exc)) from None
    try:
        validated = plan.validated(limits=model.limits)
    except TrajectoryRejected as exc:
        raise MotionRefused("validator", str(exc)) from None
    return Motion(trajectory, report, validated, scale)
