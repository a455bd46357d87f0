"""From a learnt skill and a task frame to a validated joint plan (ROS-free).

:func:`plan_motion` is the one chain every caller uses (dmp_node, the task benchmark):
generalise the skill (or the paper's baseline DMP), a cheap reachability check
(:func:`~tref6_ros.robot.workspace.reachability_refusal`: milliseconds, where the IK of an
unreachable path takes a minute), IK along the Cartesian path, time parameterisation from the
arm's joint state, and the validator. A refusal names its stage. The motion carries the
skill's gripper events on the plan's time axis. A plan the collision rule refuses in its task
phase is tried on the task phase's other IK branches (:func:`joint_space_reach`: the 7-DoF arm
holds the same tool path with other elbow positions) before it is refused.
:func:`retime_from` re-times a planned motion from another measured start (a replacement of a
running motion).
:func:`switch_task_start` finds the task phase of a demonstration without gripper signal.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from scipy.spatial.transform import Rotation

from tref6_ros.frames import TaskFrame
from tref6_ros.robot import (
    TOOL_FRAME,
    CartesianReport,
    Gen3,
    PlanningStopped,
    TrajectoryRejected,
    ValidatedPlan,
    cartesian_to_joint,
    check_stop,
    time_parameterize,
)
from tref6_ros.robot.clearance import ClearanceChecker, PlanClearance
from tref6_ros.robot.collision import TOOL_FIXED
from tref6_ros.robot.workspace import reachability_refusal
from tref6_ros.skill import Demonstration, PoseTrajectory, Skill
from tref6_ros.skill.gripper import GripperEvent, on_trajectory, retime
from tref6_ros.skill.phases import switch_index
from tref6_ros.skill.reach import minimum_jerk

MODES = ("tref6", "baseline")
#: Random IK seeds tried (after home, retract and the arm's state) by :func:`joint_space_reach`.
REACH_SEEDS = 8


class MotionRefused(ValueError):
    """The chain from skill to validated plan stopped; ``stage`` names where."""

    def __init__(self, stage: str, reason: str) -> None:
        self.stage = stage
        super().__init__(f"{stage}: {reason}")


@dataclass(frozen=True)
class Motion:
    """A planned motion: the Cartesian rollout, its IK report and the validated joint plan.

    ``reach`` says how the reach phase was solved: ``"cartesian"`` (IK along the skill's
    reach) or ``"joint"`` (replanned in joint space by :func:`joint_space_reach`).
    ``gripper_events`` are the skill's grasp and release at the plan's times (s from its
    start, the JointTrajectory's ``time_from_start``), knuckle positions 0 open .. 0.8 closed.
    """

    trajectory: PoseTrajectory
    ik: CartesianReport
    plan: ValidatedPlan
    goal_scale: float
    reach: str = "cartesian"
    gripper_events: tuple[GripperEvent, ...] = ()

    def summary(self) -> dict:
        """Plain facts for a status line: points, duration, IK, task start, gripper events."""
        plan = self.plan
        return {
            "points": plan.plan.n_points,
            "duration": plan.duration,
            "validated": True,
            "goal_scale": self.goal_scale,
            "task_start_time": float(plan.times[self.trajectory.task_start_index]),
            "ik": self.ik.summary(),
            "reach": self.reach,
            "gripper_events": [event.to_dict() for event in self.gripper_events],
        }


def scene_task_start(point: tuple | None, frame_stamp: int) -> tuple[np.ndarray | None, str]:
    """The interaction point ``(stamp_ns, frame_id, xyz)`` as the task start, and a note.

    Only when it belongs to the task frame's scene (the same stamp: one grounding of one
    scene); otherwise None (the demonstration's task start is carried over).
    """
    if point is None:
        return None, "no interaction point: task start carried over through the frames"
    stamp, _, xyz = point
    if stamp != frame_stamp:
        return None, (f"interaction point stamped {stamp} ns, task frame {frame_stamp} ns: "
                      "not the same scene, ignored (task start carried over)")
    return xyz, "task start at the interaction point"


def switch_task_start(demo: Demonstration, max_samples: int) -> int:
    """First task-phase sample of a demonstration without gripper signal.

    The first switch of :func:`~tref6_ros.skill.phases.switch_index` on at most
    ``max_samples`` poses; a path it cannot judge (such as a straight line) gives 0: the whole
    demonstration is the task phase.
    """
    try:
        return switch_index(demo, max_samples)
    except ValueError:
        return 0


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
    stop: Callable[[], bool] | None = None,
    clearance: ClearanceChecker | None = None,
) -> Motion:
    """Generalise ``skill`` to ``frame`` from joint state ``q_now`` and validate the joint plan.

    When the IK cannot follow the path from ``q_now``, the reach is replanned in joint space
    (:func:`joint_space_reach`) before giving up; the task phase is never altered. When the
    validator's collision rule refuses the plan at a point of the task phase, for a link the
    elbow's posture moves (not one of :data:`~tref6_ros.robot.collision.TOOL_FIXED`), the
    other IK branches of the task phase are tried in :func:`joint_space_reach`'s order (the
    same tool path, another elbow posture; the first one that passes is taken, ``reach`` then
    says ``"joint"``). ``stop``
    (None: never) is asked between IK waypoints and attempts: the IK of a far frame takes tens
    of seconds, and a node that shuts down must not wait for it. ``clearance`` adds the
    validator's ``collision`` rule (the task phase is the contact phase); None: not checked.

    Raises
    ------
    MotionRefused
        Naming the stage (generalisation, inverse kinematics, time parameterisation, validator)
        and the reason; nothing of a refused motion may be published.
    PlanningStopped
        When ``stop`` returned True (not a refusal: nothing is wrong with the frame).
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
    check_stop(stop)
    unreachable = reachability_refusal(model, trajectory.positions, trajectory.quaternions,
                                       trajectory.task_start_index, q_now)
    if unreachable:
        raise MotionRefused("reachability", unreachable)
    q, report = cartesian_to_joint(model, trajectory.positions, trajectory.quaternions, q_now,
                                   stop=stop)
    reach = "cartesian"
    if not report.ok or report.jumps.size:
        replanned = joint_space_reach(model, trajectory, q_now, stop=stop)
        if replanned is not None:
            (q, report, trajectory), reach = replanned, "joint"
    try:
        report.raise_if_unreachable()
    except ValueError as exc:
        raise MotionRefused("inverse kinematics", str(exc)) from None
    if report.jumps.size:
        raise MotionRefused("inverse kinematics", f"the IK solution jumps to another branch "
                            f"before waypoints {report.jumps[:10].tolist()} (the arm would "
                            "leave the Cartesian path between them)")
    events = on_trajectory(skill.gripper_events, trajectory.times, trajectory.task_start_index)

    def validate(q: np.ndarray, path: PoseTrajectory) -> ValidatedPlan:
        return _timed(model, q, q_now, path, velocity_fraction, max_duration, clearance)

    try:
        validated = validate(q, trajectory)
    except MotionRefused as exc:
        if clearance is None or "[collision]" not in str(exc):
            raise
        contact = clearance.check(q, q_now, trajectory.task_start_index).contact
        if contact is None or contact.index < trajectory.task_start_index:
            raise  # in the reach: the skill's reach path is refused as it is
        fixed = [link for link in contact.links if link in TOOL_FIXED]
        if fixed:  # every branch has that link there
            raise MotionRefused(exc.stage, f"{str(exc).removeprefix(exc.stage + ': ')} "
                                f"({fixed[0]} is placed by the tool's pose alone, in the task "
                                "phase: no other posture helps)") from None
        try:
            # each branch keeps its own elbow (no centring step: it would draw them together)
            posture = joint_space_reach(model, trajectory, q_now, stop=stop, accept=validate,
                                        posture_gain=0.0)
            why = "and on no other IK branch of the task phase"
        except PlanningStopped:  # the budget is spent: the refusal stands, with its reason
            posture, why = None, "(the search for another posture was stopped)"
        if posture is None:
            raise MotionRefused(exc.stage, f"{str(exc).removeprefix(exc.stage + ': ')} "
                                f"{why}") from None
        (q, report, trajectory), reach = posture, "joint"
        validated = validate(q, trajectory)
    return Motion(trajectory, report, validated, scale, reach,
                  retime(events, trajectory.times, validated.times))


def _timed(model: Gen3, q: np.ndarray, q_now: np.ndarray, trajectory: PoseTrajectory,
           velocity_fraction: float, max_duration: float,
           clearance: ClearanceChecker | None = None) -> ValidatedPlan:
    """Time-parameterise joint waypoints ``q`` from ``q_now`` and validate (stages named).

    ``clearance``: the validator's collision rule too (the task phase is the contact phase).
    """
    try:
        plan = time_parameterize(q, q_now, times=trajectory.times, limits=model.limits,
                                 velocity_fraction=velocity_fraction, max_duration=max_duration)
    except ValueError as exc:
        raise MotionRefused("time parameterisation", str(exc)) from None
    try:
        rule = None if clearance is None else PlanClearance(clearance,
                                                            trajectory.task_start_index)
        return plan.validated(limits=model.limits, clearance=rule)
    except TrajectoryRejected as exc:
        raise MotionRefused("validator", str(exc)) from None


def retime_from(motion: Motion, model: Gen3, q_start: np.ndarray, *, velocity_fraction: float,
                max_duration: float) -> Motion:
    """``motion`` re-timed and re-validated from the measured joint state ``q_start``.

    The joint path is kept; only the timing (the first segment above all, from where the arm
    is now rather than where it was when planning began) and the gripper events' times change.

    Raises
    ------
    MotionRefused
        When the re-timed plan breaks a limit (say the arm is now far from the path's start).
    """
    path_times = motion.trajectory.times
    plan_events = retime(motion.gripper_events, motion.plan.times, path_times)
    validated = _timed(model, motion.plan.positions, np.asarray(q_start, dtype=float),
                       motion.trajectory, velocity_fraction, max_duration)
    return replace(motion, plan=validated,
                   gripper_events=retime(plan_events, path_times, validated.times))


def joint_space_reach(
    model: Gen3,
    trajectory: PoseTrajectory,
    q_now: np.ndarray,
    seeds: int = REACH_SEEDS,
    stop: Callable[[], bool] | None = None,
    accept: Callable[[np.ndarray, PoseTrajectory], object] | None = None,
    **ik_settings: float | int | None,
) -> tuple[np.ndarray, CartesianReport, PoseTrajectory] | None:
    """The reach replanned in joint space, for a path whose Cartesian reach IK cannot follow.

    A 7-DoF arm can hold the task phase's first pose in many configurations, and the one the
    warm-started IK arrives at from ``q_now`` may run into a joint limit later (for example a
    start far from the work, such as the wrist camera's observation pose). So: the IK branches
    of that pose (from ``home``, ``retract``, ``q_now`` and seeded random configurations) are
    tried in turn until one tracks the whole task phase; the reach becomes a minimum-jerk joint
    move from ``q_now`` to it over the reach's own duration, and its Cartesian path is the
    forward kinematics of that move. The task phase is unchanged. ``accept(q, path)``, when
    given, must also pass (it raises :class:`MotionRefused` otherwise: say the collision rule
    refuses that posture) for a branch to be taken. ``None`` when there is no reach (task phase
    from the first sample) or no branch tracks the task phase (and is accepted); ``stop`` as in
    :func:`plan_motion`; ``ik_settings`` go to the task phase's IK
    (:func:`~tref6_ros.robot.cartesian_to_joint`).
    """
    k = trajectory.task_start_index
    if not k:
        return None
    positions, quaternions = trajectory.positions[k:], trajectory.quaternions[k:]
    target = np.eye(4)
    target[:3, :3] = Rotation.from_quat(quaternions[0]).as_matrix()
    target[:3, 3] = positions[0]
    rng = np.random.default_rng(0)
    starts = [model.named_pose("home"), model.named_pose("retract"), np.asarray(q_now, float)]
    starts += [model.random_configuration(rng) for _ in range(seeds)]
    for start in starts:
        check_stop(stop)
        grasp = model.solve(target, start, TOOL_FRAME, restarts=0)
        if not grasp.converged:
            continue
        q_task, report = cartesian_to_joint(model, positions, quaternions, grasp.q, stop=stop,
                                            **ik_settings)
        if not report.ok or report.jumps.size:
            continue
        branch = _joint_reach(model, trajectory, q_now, q_task, report)
        if accept is None:
            return branch
        try:
            accept(branch[0], branch[2])
        except MotionRefused:
            continue
        return branch
    return None


def _joint_reach(model: Gen3, trajectory: PoseTrajectory, q_now: np.ndarray,
                 q_task: np.ndarray, report: CartesianReport
                 ) -> tuple[np.ndarray, CartesianReport, PoseTrajectory]:
    """The plan of :func:`joint_space_reach` for one task-phase branch ``q_task``."""
    k = trajectory.task_start_index
    positions, quaternions = trajectory.positions[k:], trajectory.quaternions[k:]
    times = trajectory.times[: k + 1]
    u = minimum_jerk((times - times[0]) / (times[-1] - times[0]))
    q_reach = q_now + u[:, None] * model.limits.wrapped_delta(q_now, q_task[0])
    q_task = model.limits.unwrap(q_task, reference=q_reach[-1])
    q = np.vstack((q_reach[:-1], q_task))
    poses = np.asarray(model.fk(q_reach, TOOL_FRAME)).reshape(-1, 4, 4)
    reach_quats = Rotation.from_matrix(poses[:, :3, :3]).as_quat()
    path = PoseTrajectory(
        trajectory.times,
        np.vstack((poses[:-1, :3, 3], positions)),
        np.vstack((reach_quats[:-1], quaternions)),
        trajectory.gripper,
        task_start_index=k,
    )
    n = len(q)
    full = CartesianReport(np.zeros(n), np.zeros(n), np.zeros(n, dtype=int),
                           np.array([], dtype=int), np.array([], dtype=int), TOOL_FRAME)
    full.position_error[k:], full.orientation_error[k:] = (report.position_error,
                                                           report.orientation_error)
    full.iterations[k:] = report.iterations
    return q, full, path
