"""One planned motion run in the physical world and judged by physics.

:func:`run_episode` builds a :class:`~tref6_ros.sim.physics.world.PhysicsWorld` with one
variation's task objects (:func:`~tref6_ros.sim.physics.tasks.make_task` of the same
variation and seed as the open3d scene the pipeline grounded on), the arm at the plan's
start state, sends the validated :class:`~tref6_ros.robot.trajectory.JointTrajectoryPlan`
to the world's controller (the JTC's acceptance rules, from the measured state), commands the
gripper at the plan's :class:`~tref6_ros.skill.gripper.GripperEvent` times (as
``nodes.arm_client`` does, relative to the trajectory's start), steps to the plan's end plus
a settle time, samples the task's :class:`~tref6_ros.sim.physics.fragment.TaskState` and
judges them (:func:`~tref6_ros.sim.physics.judges.judge`).

Each failed run is attributed to one of :data:`~tref6_ros.sim.physics.judges.FAILURES`:
``controller`` (the controller refused the trajectory: its verdict's reason),
``collision`` (an arm or gripper geom pressed on the table or the wall, here, or on one of
the task's fixed parts, the judge's check), ``slip`` (the judge: the held object left the
grasp before the release), ``not_achieved`` (the motion ran and the task's criterion failed).
``perception`` and ``unreachable`` are the pipeline's refusals before any motion
(:func:`refusal_failure`). The world is not rendered: the pipeline grounds on the open3d
scene's images (rendering MuJoCo's cameras for grounding is a later step).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from tref6_ros.robot.trajectory import JointTrajectoryPlan
from tref6_ros.sim.physics.environment import PREFIX as ENV_PREFIX
from tref6_ros.sim.physics.fragment import Contact, TaskState
from tref6_ros.sim.physics.judges import judge
from tref6_ros.sim.physics.tasks import TASKS
from tref6_ros.sim.physics.tasks.base import PhysicsTask, load_physics
from tref6_ros.sim.physics.world import PhysicsWorld
from tref6_ros.skill.gripper import GripperEvent

__all__ = ["Episode", "arm_collision", "refusal_failure", "run_episode"]

#: Pipeline refusal reasons (:data:`tref6_ros.pipeline.chain.REASONS`) -> physics failure.
_REFUSALS = {"perception": "perception", "reachability": "unreachable",
             "trajectory rejected": "unreachable", "collision": "unreachable"}


@dataclass
class Episode:
    """One executed motion: the judge's verdict and the run's facts.

    ``failure`` is one of :data:`~tref6_ros.sim.physics.judges.FAILURES` (None on success);
    ``measures`` the judge's (hinge angle, off-axis distance, force fraction...) plus
    ``tracking_error_rad`` (the largest joint error at the plan's end) and ``sim_s``.
    """

    success: bool
    failure: str | None
    reason: str
    measures: dict[str, float] = field(default_factory=dict)
    states: list[TaskState] = field(default_factory=list)


def refusal_failure(reason: str) -> str:
    """The physics failure of a pipeline refusal reason: ``perception`` (grounding),
    ``unreachable`` (IK, time parameterisation, the validator's refusal).
    """
    for prefix, failure in _REFUSALS.items():
        if reason.startswith(prefix):
            return failure
    raise ValueError(f"{reason!r} is not a refusal of the pipeline")


def arm_collision(contacts: tuple[Contact, ...], min_force: float) -> Contact | None:
    """The first contact of an arm or gripper geom with the environment (``env_``: the table,
    the wall) of at least ``min_force`` (N), or None.
    """
    for c in contacts:
        for mine, other in ((c.geom1, c.geom2), (c.geom2, c.geom1)):
            if other.startswith(ENV_PREFIX) and not _is_world(mine) and c.force >= min_force:
                return c
    return None


def _is_world(name: str) -> bool:
    """Whether a geom is the environment's or a task's (not the arm's or the gripper's)."""
    return name.startswith(ENV_PREFIX) or name.split("_", 1)[0] in TASKS


def run_episode(task: PhysicsTask, plan: JointTrajectoryPlan,
                gripper_events: tuple[GripperEvent, ...] = (), *, knuckle: float = 0.0,
                settle: float = 1.5, sample_dt: float = 0.02,
                thresholds: dict | None = None, world: PhysicsWorld | None = None) -> Episode:
    """Execute ``plan`` with ``gripper_events`` on ``task`` in physics and judge it.

    Parameters
    ----------
    task
        The variation's objects (``make_task``).
    plan
        The validated joint plan; its first point is the arm's start state.
    gripper_events
        Knuckle commands at times from the plan's start (s).
    knuckle
        The gripper's knuckle at the start (rad).
    settle
        Seconds simulated after the plan's end (a released peg falls, the door swings out).
    sample_dt
        Interval of the task states the judge sees (s).
    thresholds
        Overrides of ``config/task_physics.yaml``'s judges.
    world
        A world holding ``task`` already (tests); built without cameras when None.
    """
    positions = np.asarray(plan.positions, dtype=float)
    world = world or PhysicsWorld([task], wrist_intrinsics=None, initial_positions=positions[0],
                                  knuckle=knuckle)
    world.step(0.05)  # the servos take the start state's load
    verdict = world.send_trajectory(plan)
    if not verdict.accepted:
        reasons = "; ".join(map(str, verdict.rejections))
        return Episode(False, "controller", f"the controller refused the trajectory: {reasons}")
    th = {**load_physics()["judges"], **(thresholds or {})}
    start = world.time
    duration = float(np.asarray(plan.times)[-1])
    events = sorted(gripper_events, key=lambda e: e.time)
    released_at = None
    states, hit = [], None
    end = start + duration + settle
    while world.time < end - 1e-9:
        while events and world.time - start >= events[0].time:
            event = events.pop(0)
            refusal = world.command_gripper(event.position)
            if refusal:
                return Episode(False, "controller", f"the gripper refused {event}: {refusal}")
            if event.position < knuckle:  # an opening: the release
                released_at = world.time
            knuckle = event.position
        world.step(sample_dt)
        states.append(task.state(world.model, world.data))
        if hit is None:
            hit = arm_collision(world.contacts(), float(th["collision_force"]))
            hit_time = world.time
    q_end = world.measured()[0]
    measures = {"tracking_error_rad": float(np.max(np.abs(world.limits.wrapped_delta(
        positions[-1], q_end)))), "sim_s": float(world.time - start)}
    outcome = judge(task.truth, states, released_at=released_at, thresholds=thresholds)
    measures.update(outcome.measures)
    if hit is not None:
        mine, other = ((hit.geom1, hit.geom2) if hit.geom2.startswith(ENV_PREFIX)
                       else (hit.geom2, hit.geom1))
        return Episode(False, "collision", f"{mine} touched {other} with {hit.force:.1f} N at "
                       f"{hit_time - start:.2f} s; {outcome.reason}", measures, states)
    return Episode(outcome.success, outcome.failure, outcome.reason, measures, states)
