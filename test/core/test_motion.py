"""The ROS-free planning chain: skill + task frame + joint state -> validated plan, or a refusal."""

import dataclasses

import numpy as np
import pytest

from tref6_ros.pipeline import motion
from tref6_ros.robot import Gen3, PlanningStopped
from tref6_ros.skill import Demonstration, Skill
from tref6_ros.skill.synthetic import DoorScene, door_demonstration

DEMO_SCENE = DoorScene(hinge=(0.55, 0.25, 0.30), radius=0.30, hinge_point_height=-0.10)
NEW_SCENE = DoorScene(
    hinge=(0.60, 0.15, 0.35), yaw=np.radians(25.0), radius=0.30, hinge_point_height=-0.10
)
HOME = Gen3().named_pose("home")


@pytest.fixture(scope="module")
def model():
    return Gen3()


def test_without_gripper_the_task_starts_at_the_first_detected_switch():
    demo = door_demonstration(DEMO_SCENE)
    no_gripper = Demonstration(demo.times, demo.positions, demo.quaternions)
    index = motion.switch_task_start(no_gripper, max_samples=100)
    # The handle starts moving on its arc at reach_time + close_time = 2.5 s.
    assert abs(no_gripper.times[index] - 2.5) < 0.25


def test_plan_motion_refuses_what_the_validator_rejects(monkeypatch, model):
    demo = door_demonstration(DEMO_SCENE)
    skill = Skill.learn(demo, DEMO_SCENE.frame())
    real = motion.time_parameterize

    def reversed_times(*args, **kwargs):
        plan = real(*args, **kwargs)
        return dataclasses.replace(plan, times=plan.times[::-1].copy())

    monkeypatch.setattr(motion, "time_parameterize", reversed_times)
    with pytest.raises(motion.MotionRefused) as info:
        motion.plan_motion(
            skill,
            model,
            NEW_SCENE.frame(),
            np.asarray(HOME),
            mode="tref6",
            goal_scaling="paper",
            task_start=None,
            dt=0.01,
            velocity_fraction=0.8,
            max_duration=120.0,
        )
    assert info.value.stage == "validator"
    assert "time_strictly_increasing" in str(info.value)


def test_a_reach_the_ik_cannot_follow_is_replanned_in_joint_space(model):
    # The wrist camera's door demonstration (tremor seed 0) starts at the observation pose;
    # its reach to a left-hinged cabinet turned left is one the Cartesian IK cannot follow (seed 1's
    # no longer does since issue 16's grounding moved its demonstration frame).
    from tref6_ros.frames import TaskFrame
    from tref6_ros.pipeline.chain import learn_demo
    from tref6_ros.robot import TOOL_FRAME, cartesian_to_joint
    from tref6_ros.sim.demos import start_joint_state
    from tref6_ros.sim.scenes import make_scene

    learnt = learn_demo("door", camera="wrist", seed=0)
    truth = make_scene("door", "hinge_left-left_angled", seed=0, noise=False,
                       resolution=(64, 48)).truth
    frame = TaskFrame.from_normal_and_interaction(truth.influence_point, truth.surface_normal,
                                                  truth.interaction_point)
    q_now = start_joint_state("door", "hinge_left-left_angled", "wrist", model=model)
    cartesian = learnt.skill.generalize(frame, model.fk(q_now, TOOL_FRAME),
                                        task_start=truth.interaction_point, dt=0.01)
    _, report = cartesian_to_joint(model, cartesian.positions, cartesian.quaternions, q_now)
    assert not report.ok and report.unreachable[0] < cartesian.task_start_index

    out = motion.plan_motion(learnt.skill, model, frame, q_now, mode="tref6",
                             goal_scaling="anchored", task_start=truth.interaction_point,
                             dt=0.01, velocity_fraction=0.8, max_duration=120.0)
    assert out.reach == "joint"
    k = out.trajectory.task_start_index
    assert k == cartesian.task_start_index
    # The task phase is the skill's, untouched; the arm starts where it is.
    np.testing.assert_allclose(out.trajectory.positions[k:], cartesian.positions[k:])
    tool = np.asarray(model.fk(out.plan.positions[k:], TOOL_FRAME)).reshape(-1, 4, 4)
    assert np.max(np.linalg.norm(tool[:, :3, 3] - cartesian.positions[k:], axis=1)) < 1e-4
    assert np.max(np.abs(out.plan.positions[0] - q_now)) < 1e-6
    # The rollout's reach is what the joint move does.
    reach = np.asarray(model.fk(out.plan.positions[:k], TOOL_FRAME)).reshape(-1, 4, 4)
    np.testing.assert_allclose(reach[:, :3, 3], out.trajectory.positions[:k], atol=1e-9)


def test_a_task_phase_out_of_reach_is_still_refused(model):
    demo = door_demonstration(DEMO_SCENE)
    skill = Skill.learn(demo, DEMO_SCENE.frame())
    far = DoorScene(hinge=(1.20, 0.10, 0.30), yaw=np.radians(10.0), radius=0.30,
                    hinge_point_height=-0.10)
    with pytest.raises(motion.MotionRefused) as info:
        motion.plan_motion(skill, model, far.frame(), np.asarray(HOME), mode="tref6",
                           goal_scaling="paper", task_start=None, dt=0.01,
                           velocity_fraction=0.8, max_duration=120.0)
    # Refused before the path IK: the door's arc leaves the arm's reach (1.03 m from joint_1).
    assert info.value.stage == "reachability" and "beyond the arm's reach" in str(info.value)


def test_a_stop_request_ends_a_far_frames_ik_between_waypoints(model):
    # A door hinged 30 cm in front of the base: the cheap reachability check passes (the
    # handle is near and its IK solvable) but the arc runs into the arm's own column, where
    # every waypoint fails after its full iterations (12 s in all). The stop predicate is
    # asked before each waypoint and each joint-space attempt.
    demo = door_demonstration(DEMO_SCENE)
    skill = Skill.learn(demo, DEMO_SCENE.frame(), task_start_index=int(
        np.flatnonzero(demo.gripper >= 0.5)[0]))
    far = DoorScene(hinge=(0.30, 0.0, 0.30), radius=0.30, hinge_point_height=-0.10)
    asked = []

    def stop() -> bool:
        asked.append(1)
        return len(asked) > 25

    with pytest.raises(PlanningStopped):
        motion.plan_motion(skill, model, far.frame(), np.asarray(HOME), mode="tref6",
                           goal_scaling="paper", task_start=far.handle(), dt=0.01,
                           velocity_fraction=0.8, max_duration=120.0, stop=stop)
    assert len(asked) == 26  # it stopped at the first True, after 25 waypoints
    assert not issubclass(PlanningStopped, ValueError)  # not a refusal


def test_a_plan_refused_for_its_elbow_is_planned_on_another_ik_branch(model):
    # An obstacle point where the elbow passes in the task phase: the 7-DoF arm can hold the
    # same tool path with the elbow elsewhere, and plan_motion finds that posture.
    from tref6_ros.robot import TOOL_FRAME
    from tref6_ros.robot.clearance import ClearanceChecker, Obstacles
    from tref6_ros.robot.collision import CollisionModel

    skill = Skill.learn(door_demonstration(DEMO_SCENE), DEMO_SCENE.frame())
    settings = dict(mode="tref6", goal_scaling="paper", task_start=None, dt=0.01,
                    velocity_fraction=0.8, max_duration=120.0)
    free = motion.plan_motion(skill, model, NEW_SCENE.frame(), np.asarray(HOME), **settings)
    collision = CollisionModel(model)
    start, _, tool = collision.segments(free.plan.positions)
    k = free.trajectory.task_start_index
    elbow = start[(k + len(tool)) // 2, 4]  # joint_4, mid-way through the task phase
    checker = ClearanceChecker(collision, Obstacles(elbow[None], 0.0), clearance=0.015,
                               contact_radius=0.08)
    first = checker.check(free.plan.positions, HOME, k).contact
    assert first is not None and first.link == "half_arm_2_link"

    out = motion.plan_motion(skill, model, NEW_SCENE.frame(), np.asarray(HOME),
                             clearance=checker, **settings)
    assert out.reach == "joint"
    assert checker.check(out.plan.positions, HOME, k).contact is None
    moved, _, tool_now = collision.segments(out.plan.positions)
    assert np.linalg.norm(moved[(k + len(tool)) // 2, 4] - elbow) > 0.05  # the elbow moved
    np.testing.assert_allclose(tool_now[k:], tool[k:], atol=1e-4)  # the tool path did not
    assert np.max(np.abs(out.plan.positions[0] - HOME)) < 1e-6
    reach = np.asarray(model.fk(out.plan.positions[:k], TOOL_FRAME)).reshape(-1, 4, 4)
    np.testing.assert_allclose(reach[:, :3, 3], out.trajectory.positions[:k], atol=1e-9)

    # a point the reach passes (the wrist on its way): the skill's reach is refused as it is
    bracelet = start[(k + len(tool)) // 2, 7]
    fixed = ClearanceChecker(collision, Obstacles(bracelet[None], 0.0), clearance=0.015,
                             contact_radius=0.0)
    assert fixed.check(free.plan.positions, HOME, k).contact.index < k
    with pytest.raises(motion.MotionRefused, match=r"\[collision\]") as info:
        motion.plan_motion(skill, model, NEW_SCENE.frame(), np.asarray(HOME), clearance=fixed,
                           **settings)
    assert "posture" not in str(info.value) and "IK branch" not in str(info.value)
