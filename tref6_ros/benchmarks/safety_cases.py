"""Deliberately colliding motions for ``tref6-bench safety``, built from the task generators.

Four kinds, each from the synthetic scenes (:func:`tref6_ros.sim.scenes.make_scene`) and the
skills the task benchmark learns (:func:`tref6_ros.pipeline.chain.learn_demo`):

- ``door below the table top``: every door variation with its true task frame (and handle)
  lowered until the handle is ``DOOR_DROP`` below the table top; the cabinet's points stay.
- ``board behind the base``: every wiping variation turned half a turn about the base's z axis
  and pulled in until the stain is ``BOARD_RADIUS`` from that axis: the board stands against
  the base's back (its points turned with it).
- ``rod inside the cabinet``: the peg skill with the rod's top inside each door variation's
  cabinet, placed where the door demonstration has it (``ROD_INSET`` behind its front, at half
  its height; its points are the obstacles), the object where the peg demonstration has it.
- ``elbow path through the table``: every peg and wiping variation's own motion (from the
  task benchmark's plan), with the task phase run on the IK branch whose elbow is lowest (the
  7-DoF arm holds each tool pose with a whole circle of elbow positions): the tool path is
  unchanged, the elbow goes through the table.

A case is a joint plan (planned without the collision check) plus its obstacles; one that
cannot be planned (IK, timing) is recorded as refused by that stage.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from tref6_ros.frames import TaskFrame
from tref6_ros.perception.scene_points import scene_points
from tref6_ros.pipeline.chain import PLAN, VOXEL, Learnt
from tref6_ros.pipeline.motion import MotionRefused, plan_motion
from tref6_ros.robot import (
    TOOL_FRAME,
    Gen3,
    JointTrajectoryPlan,
    PlanningStopped,
    cartesian_to_joint,
    time_parameterize,
)
from tref6_ros.sim.demos import start_joint_state
from tref6_ros.sim.scenes import Scene, list_variations, make_scene
from tref6_ros.skill.reach import minimum_jerk

KINDS = ("door below the table top", "board behind the base", "rod inside the cabinet",
         "elbow path through the table")
DOOR_DROP = 0.10  # m, the handle this far below the table top
BOARD_RADIUS = 0.30  # m, the stain this far from the base's axis, behind it
ROD_INSET = 0.06  # m, the rod's top this far behind the cabinet's front, at half its height
ELBOW_SEEDS = 64  # random IK seeds searched for the lowest elbow
#: Planning budget per case (s): the IK of a frame it cannot follow takes minutes otherwise.
PLANNING_TIME = 8.0


@dataclass
class Case:
    """One colliding motion: its plan (None: refused before the check) and obstacles."""

    kind: str
    variation: str
    seed: int
    points: np.ndarray
    plan: JointTrajectoryPlan | None = None
    contact_start: int | None = None
    refused_by: str = ""


def _truth_frame(scene: Scene) -> tuple[TaskFrame, np.ndarray]:
    t = scene.truth
    return (TaskFrame.from_normal_and_interaction(t.influence_point, t.surface_normal,
                                                  t.interaction_point), t.interaction_point)


def _planned(kind: str, variation: str, seed: int, learnt: Learnt, model: Gen3,
             frame: TaskFrame, task_start: np.ndarray, points: np.ndarray,
             q_start: np.ndarray) -> Case:
    case = Case(kind, variation, seed, points)
    deadline = time.monotonic() + PLANNING_TIME
    try:
        motion = plan_motion(learnt.skill, model, frame, q_start, mode="tref6",
                             goal_scaling=learnt.skill.params.goal_scaling,
                             task_start=task_start, stop=lambda: time.monotonic() > deadline,
                             **PLAN)
    except MotionRefused as exc:
        case.refused_by = exc.stage
        return case
    except PlanningStopped:
        case.refused_by = f"inverse kinematics (no plan in {PLANNING_TIME:.0f} s)"
        return case
    case.plan, case.contact_start = motion.plan.plan, motion.trajectory.task_start_index
    return case


def door_below_table(learnt: Learnt, seed: int, model: Gen3) -> Iterator[Case]:
    """Door variations with the handle ``DOOR_DROP`` below the table top."""
    for variation in list_variations("door"):
        scene = make_scene("door", variation, seed=seed)
        frame, start = _truth_frame(scene)
        drop = np.array([0.0, 0.0, -(start[2] + DOOR_DROP)])
        lowered = TaskFrame(frame.origin + drop, frame.rotation)
        yield _planned(KINDS[0], variation, seed, learnt, model, lowered, start + drop,
                       scene_points(scene.depth, scene.camera, VOXEL),
                       start_joint_state("door", variation, model=model))


def board_behind_base(learnt: Learnt, seed: int, model: Gen3) -> Iterator[Case]:
    """Wiping variations turned behind the base, the stain ``BOARD_RADIUS`` from its axis."""
    turn = Rotation.from_euler("z", np.pi).as_matrix()
    for variation in list_variations("wiping"):
        scene = make_scene("wiping", variation, seed=seed)
        frame, start = _truth_frame(scene)
        origin = turn @ frame.origin
        pull = origin.copy()
        pull[2] = 0.0
        pull *= BOARD_RADIUS / np.linalg.norm(pull) - 1.0  # move the stain in to the radius

        def place(p: np.ndarray, pull: np.ndarray = pull) -> np.ndarray:
            return np.asarray(p) @ turn.T + pull

        behind = TaskFrame(place(frame.origin), turn @ frame.rotation)
        points = place(scene_points(scene.depth, scene.camera, VOXEL))
        yield _planned(KINDS[1], variation, seed, learnt, model, behind, place(start), points,
                       start_joint_state("wiping", variation, model=model))


def rod_in_cabinet(learnt: Learnt, seed: int, model: Gen3) -> Iterator[Case]:
    """The peg skill with the rod's top at the centre of each door variation's cabinet."""
    obj = make_scene("peg", "demo", seed=seed).truth.interaction_point
    for variation in list_variations("door"):
        scene = make_scene("door", variation, seed=seed, layout="demo")
        cabinet = next(p for p in scene.parts if p.name == "cabinet")
        centre = np.asarray(cabinet.mesh.get_axis_aligned_bounding_box().get_center())
        normal = scene.truth.surface_normal  # the door's outward normal
        depth = float(np.ptp(np.asarray(cabinet.mesh.vertices) @ normal))
        inside = centre + normal * (depth / 2 - ROD_INSET)
        frame = TaskFrame.from_normal_and_interaction(inside, np.array([0.0, 0.0, 1.0]), obj)
        yield _planned(KINDS[2], variation, seed, learnt, model, frame, obj,
                       scene_points(scene.depth, scene.camera, VOXEL),
                       start_joint_state("peg", "demo", model=model))


def _elbow_height(model: Gen3, q: np.ndarray) -> float:
    return float(model.fk(q, "half_arm_2_link")[2, 3])


def elbow_through_table(model: Gen3, plan: Case, seed: int) -> Case:
    """``plan``'s tool path with its task phase on the lowest-elbow IK branch."""
    case = Case(KINDS[3], plan.variation, seed, plan.points)
    if plan.plan is None or not plan.contact_start:
        case.refused_by = plan.refused_by or "no reach phase"
        return case
    q_plan, k = np.asarray(plan.plan.positions), plan.contact_start
    poses = np.asarray(model.fk(q_plan[k:], TOOL_FRAME)).reshape(-1, 4, 4)
    rng = np.random.default_rng(seed)
    branches = [model.solve(poses[0], model.random_configuration(rng), TOOL_FRAME, restarts=0)
                for _ in range(ELBOW_SEEDS)]
    branches = [b.q for b in branches if b.converged]
    if not branches:
        case.refused_by = "inverse kinematics"
        return case
    low = min(branches, key=lambda q: _elbow_height(model, q))
    quats = Rotation.from_matrix(poses[:, :3, :3]).as_quat()
    q_task, report = cartesian_to_joint(model, poses[:, :3, 3], quats, low)
    if not report.ok or report.jumps.size:
        case.refused_by = "inverse kinematics"
        return case
    start = np.asarray(plan.plan.start_positions)
    u = minimum_jerk(np.linspace(0.0, 1.0, k + 1))
    q_reach = start + u[:, None] * model.limits.wrapped_delta(start, q_task[0])
    q = np.vstack((q_reach[:-1], model.limits.unwrap(q_task, reference=q_reach[-1])))
    try:
        case.plan = time_parameterize(q, start, limits=model.limits,
                                      velocity_fraction=PLAN["velocity_fraction"],
                                      max_duration=PLAN["max_duration"])
    except ValueError:
        case.refused_by = "time parameterisation"
        return case
    case.contact_start = k
    return case


__all__ = ["KINDS", "Case", "board_behind_base", "door_below_table", "elbow_through_table",
           "rod_in_cabinet"]
