"""Every variation of every task is within the Gen3's reach: IK along the generalised path.

The skill is learnt from each task's demonstration in its true task frame and generalised to
each variation's true frame (perfect perception), from the fixed camera's start joint state,
as the chain plans it. A variation passes when every waypoint has an IK solution, on one
branch (no joint jumps), with joint_2 / joint_4 / joint_6 inside their limits; it must also
survive a few centimetres of perception error (the frame shifted) on the door, the task whose
layouts are closest to the limits.
"""

from __future__ import annotations

import numpy as np
import pytest

from tref6_ros.frames import TaskFrame
from tref6_ros.robot import TOOL_FRAME, Gen3, cartesian_to_joint
from tref6_ros.sim.demos import make_demo, start_joint_state
from tref6_ros.sim.scenes import list_variations, make_scene
from tref6_ros.skill import Skill

TASKS = ("peg", "door", "wiping")
ALL = [(t, v) for t in TASKS for v in list_variations(t)]
_skills: dict = {}


@pytest.fixture(scope="module")
def gen3():
    return Gen3()


def _skill(task: str) -> Skill:
    if task not in _skills:
        rec = make_demo(task, "demo", seed=0)
        t = rec.truth
        frame = TaskFrame.from_normal_and_interaction(
            t.influence_point, t.surface_normal, t.interaction_point
        )
        _skills[task] = Skill.learn(rec.demonstration, frame)
    return _skills[task]


def _plan(gen3: Gen3, task: str, variation: str, shift=(0.0, 0.0, 0.0)):
    truth = make_scene(task, variation, noise=False, resolution=(32, 24)).truth
    shift = np.asarray(shift, dtype=float)
    frame = TaskFrame.from_normal_and_interaction(
        truth.influence_point + shift, truth.surface_normal, truth.interaction_point + shift
    )
    q0 = start_joint_state(task, variation, "fixed", model=gen3)
    skill = _skill(task)
    path = skill.generalize(
        frame, gen3.fk(q0, TOOL_FRAME), task_start=truth.interaction_point + shift,
        goal_scaling=skill.params.goal_scaling, dt=0.01,
    )
    return cartesian_to_joint(gen3, path.positions, path.quaternions, q0)


@pytest.mark.parametrize(("task", "variation"), ALL)
def test_variation_is_reachable_along_its_path(gen3, task, variation):
    q, report = _plan(gen3, task, variation)
    assert report.ok, f"{task} {variation}: {report.summary()}"
    assert report.jumps.size == 0, f"{task} {variation}: {report.summary()}"
    assert not gen3.limits.outside(q).any()
    # Off the limits by a margin, not clipped onto them.
    limited = np.isfinite(gen3.limits.lower)
    margin = np.minimum(q - gen3.limits.lower, gen3.limits.upper - q)[:, limited]
    assert margin.min() > 0.02, f"{task} {variation}: margin {margin.min(axis=0).round(3)} rad"


@pytest.mark.parametrize("variation", ["hinge_bottom-frontal", "hinge_left-left_angled",
                                       "hinge_right-right_angled", "hinge_top-frontal"])
@pytest.mark.parametrize("shift", [(-0.03, 0.0, 0.0), (0.03, 0.0, 0.0), (0.0, 0.0, -0.03)])
def test_door_stays_reachable_with_a_perception_error(gen3, variation, shift):
    _, report = _plan(gen3, "door", variation, shift)
    assert report.ok and report.jumps.size == 0, f"{variation} {shift}: {report.summary()}"


def test_posture_term_keeps_the_door_paths_off_the_joint_limits(gen3):
    # With the null-space centring every door path keeps 0.05 rad from the limits of
    # joint_2 / joint_6; without it some drift onto a limit (clipped there, or IK fails).
    limited = np.isfinite(gen3.limits.lower)
    clear = {None: 0, 0.0: 0}
    skill = _skill("door")
    for variation in list_variations("door"):
        truth = make_scene("door", variation, noise=False, resolution=(32, 24)).truth
        frame = TaskFrame.from_normal_and_interaction(
            truth.influence_point, truth.surface_normal, truth.interaction_point
        )
        q0 = start_joint_state("door", variation, "fixed", model=gen3)
        path = skill.generalize(frame, gen3.fk(q0, TOOL_FRAME),
                                task_start=truth.interaction_point,
                                goal_scaling=skill.params.goal_scaling, dt=0.01)
        for gain in clear:
            q, report = cartesian_to_joint(gen3, path.positions, path.quaternions, q0,
                                           posture_gain=gain)
            if report.ok and report.jumps.size == 0:
                margin = np.minimum(q - gen3.limits.lower, gen3.limits.upper - q)[:, limited]
                clear[gain] += bool(margin.min() > 0.05)
    assert clear[None] == 12
    assert clear[0.0] < 12


@pytest.mark.parametrize("camera", ["fixed", "wrist"])
@pytest.mark.parametrize(("task", "variation"), ALL)
def test_no_variation_is_refused_by_the_cheap_reachability_check(gen3, task, variation, camera):
    # plan_motion's check before the path IK (workspace bound, the task start's IK) must let
    # every reachable variation through.
    from tref6_ros.robot.workspace import reachability_refusal

    truth = make_scene(task, variation, noise=False, resolution=(32, 24)).truth
    frame = TaskFrame.from_normal_and_interaction(
        truth.influence_point, truth.surface_normal, truth.interaction_point
    )
    q0 = start_joint_state(task, variation, camera, model=gen3)
    skill = _skill(task)
    path = skill.generalize(frame, gen3.fk(q0, TOOL_FRAME), task_start=truth.interaction_point,
                            goal_scaling=skill.params.goal_scaling, dt=0.01)
    assert reachability_refusal(gen3, path.positions, path.quaternions, path.task_start_index,
                                q0) == ""
