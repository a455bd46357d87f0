"""From a task plan to a feasible timed demonstration: the reach, the arm's branch, retiming.

The reach phase swings the arm in joint space (minimum-jerk, the arm pulled along as a
whole) from its start state to a pre-grasp configuration; the rest of the demonstration is
Cartesian. Which pre-grasp configuration (IK branch) is chosen matters: a warm-started
Cartesian tracker follows the branch it starts on, and a door pull started on a bad one
drives the elbow or the wrist into a limit. :func:`pregrasp_branches` therefore tries IK
solutions from several seeds, keeps those whose whole Cartesian remainder tracks and
:func:`rank_branches` orders them. :func:`retime` slows down segments in which a joint would
move faster than allowed, as a person guiding the arm slows down where it is awkward.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from tref6_ros.robot import TOOL_FRAME, Gen3, cartesian_to_joint
from tref6_ros.sim.demos.motion import PathFunction, Segment, line_path, sample_segments, still_path
from tref6_ros.sim.demos.tasks import TaskPlan, Timing

#: IK settings of a demonstration: a person moves the arm, so the planner's posture term
#: (config/robot.yaml ik.posture_gain) plays no part in where the elbow goes.
HUMAN_IK = {"posture_gain": 0.0}

__all__ = [
    "Branch",
    "grasp_segments",
    "joint_path",
    "pregrasp_branches",
    "rank_branches",
    "reach_segments",
    "retime",
]

#: Random IK seeds tried after the named poses and the start state (deterministic).
_RANDOM_SEEDS = 6
#: Room (rad) to the revolute limits a branch should keep along the whole demonstration.
_MIN_ROOM = 0.05
#: IK iterations per waypoint in that check (warm-started tracking needs a few; a branch
#: stuck at a joint limit would spend the solver's full budget on every later waypoint).
_CHECK_ITERATIONS = 25
#: Rate (Hz) at which the remainder of a demonstration is checked for each candidate branch.
_CHECK_RATE = 20.0


def joint_path(model: Gen3, q_from: np.ndarray, q_to: np.ndarray) -> PathFunction:
    """Tool poses along the joint-space line from ``q_from`` to ``q_to`` (short way round)."""
    q_from = np.asarray(q_from, dtype=float)
    delta = model.limits.wrapped_delta(q_from, np.asarray(q_to, dtype=float))

    def path(s: np.ndarray) -> tuple[np.ndarray, Rotation]:
        poses = np.asarray(model.fk(q_from + s[:, None] * delta, TOOL_FRAME)).reshape(-1, 4, 4)
        return poses[:, :3, 3], Rotation.from_matrix(poses[:, :3, :3])

    return path


def grasp_segments(plan: TaskPlan, timing: Timing) -> list[Segment]:
    """Straight approach from the pre-grasp to the grasp, the gripper closing, a hold."""
    grasp, rot = plan.grasp, plan.rotation
    return [
        Segment("approach", timing.move(np.linalg.norm(grasp - plan.pregrasp), "approach_speed"),
                line_path(plan.pregrasp, grasp, rot)),
        Segment("close", timing.value("gripper_close_s"), still_path(grasp, rot),
                gripper=(0.0, 1.0)),
        Segment("hold", timing.value("hold_s"), still_path(grasp, rot), gripper=(1.0, 1.0)),
    ]


def reach_segments(model: Gen3, q_start: np.ndarray, q_pregrasp: np.ndarray,
                   timing: Timing) -> list[Segment]:
    """Still at the start, then the joint-space reach to ``q_pregrasp``."""
    T0 = model.fk(q_start, TOOL_FRAME)
    start_rot = Rotation.from_matrix(T0[:3, :3])
    reach = joint_path(model, q_start, q_pregrasp)
    positions, rotations = reach(np.linspace(0.0, 1.0, 50))
    length = float(np.sum(np.linalg.norm(np.diff(positions, axis=0), axis=1)))
    turn = (rotations[-1] * start_rot.inv()).magnitude()
    return [
        Segment("rest", timing.value("rest_s"), still_path(T0[:3, 3], start_rot)),
        Segment("reach", timing.move(length, "reach_speed", turn), reach),
    ]


def _limit_room(model: Gen3, q: np.ndarray) -> float:
    """Smallest distance (rad) of the revolute joints to their limits along ``q`` (N, 7)."""
    lower, upper = model.limits.lower, model.limits.upper
    room = np.minimum(q - lower, upper - q)[:, ~model.continuous]
    return float(np.min(room))


@dataclass(frozen=True)
class Branch:
    """A pre-grasp configuration from which a plan's Cartesian remainder tracks.

    Attributes
    ----------
    q
        The pre-grasp joint configuration (rad).
    room
        Smallest distance (rad) of a revolute joint to its limit along the remainder.
    travel
        Largest joint change (rad) of the reach from the start state.
    plan
        Index of the plan (way of grasping) it belongs to.
    """

    q: np.ndarray
    room: float
    travel: float
    plan: int


def rank_branches(branches: list[Branch]) -> list[Branch]:
    """Best first: those keeping ``_MIN_ROOM`` to the limits, shortest reach first; then the
    others, most room first (a coarse check can pass a branch that fails at full rate).
    """
    roomy = sorted((b for b in branches if b.room >= _MIN_ROOM), key=lambda b: b.travel)
    tight = sorted((b for b in branches if b.room < _MIN_ROOM), key=lambda b: -b.room)
    return roomy + tight


def pregrasp_branches(model: Gen3, plan: TaskPlan, tail: list[Segment], q_start: np.ndarray,
                      index: int = 0) -> list[Branch]:
    """Pre-grasp configurations from which the Cartesian ``tail`` tracks (see
    :func:`rank_branches` for their order).

    Seeds: Kinova's ``home`` and ``retract``, the start state and a few deterministic random
    configurations. Every converged IK solution of the pre-grasp pose is tried on the tail,
    sampled at a coarse rate.

    Raises
    ------
    ValueError
        If the pre-grasp pose is out of reach, or no branch tracks the whole tail.
    """
    target = np.eye(4)
    target[:3, :3], target[:3, 3] = plan.rotation.as_matrix(), plan.pregrasp
    rng = np.random.default_rng(0)
    seeds = [model.named_pose("home"), model.named_pose("retract"), np.asarray(q_start)]
    seeds += [model.random_configuration(rng) for _ in range(_RANDOM_SEEDS)]
    samples = sample_segments(tail, _CHECK_RATE)
    quats = samples.rotations.as_quat()
    feasible, converged = [], 0
    for seed in seeds:
        result = model.solve(target, seed, TOOL_FRAME, restarts=0, **HUMAN_IK)
        if not result.converged:
            continue
        converged += 1
        q, report = cartesian_to_joint(model, samples.positions, quats, result.q,
                                       frame=TOOL_FRAME, max_iterations=_CHECK_ITERATIONS,
                                       **HUMAN_IK)
        if report.ok and not report.jumps.size:
            travel = float(np.max(np.abs(model.limits.wrapped_delta(q_start, result.q))))
            feasible.append(Branch(result.q, _limit_room(model, q), travel, index))
    if converged == 0:
        raise ValueError(f"pre-grasp pose {np.round(plan.pregrasp, 3).tolist()} m is out of "
                         "the arm's reach")
    if not feasible:
        raise ValueError(f"no IK branch of the pre-grasp pose (of {converged} found) tracks "
                         "the whole approach and task phase within the joint limits")
    return feasible


def retime(segments: list[Segment], segment_of_sample: np.ndarray, joint_speed: np.ndarray,
           allowed: np.ndarray) -> tuple[list[Segment], float]:
    """Stretch the segments in which a joint exceeds its allowed speed.

    Parameters
    ----------
    segments
        The chain that was sampled.
    segment_of_sample
        (T,) segment index of each sample.
    joint_speed
        (T, 7) absolute joint speeds, rad/s.
    allowed
        (7,) allowed speeds, rad/s.

    Returns
    -------
    segments, worst
        The chain with each offending segment slowed by its excess ratio (plus 5 %), and the
        worst ratio of speed to allowed speed found (<= 1 means nothing changed).
    """
    ratio = np.max(joint_speed / allowed, axis=1)
    worst = float(np.max(ratio, initial=0.0))
    out = []
    for i, seg in enumerate(segments):
        mine = ratio[segment_of_sample == i]
        excess = float(np.max(mine, initial=0.0))
        out.append(dataclasses.replace(seg, duration=seg.duration * excess * 1.05)
                   if excess > 1.0 else seg)
    return out, worst
