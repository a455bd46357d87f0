"""The ROS-free planning chain: skill + task frame + joint state -> validated plan, or a refusal."""

import dataclasses

import numpy as np
import pytest

from tref6_ros.pipeline import motion
from tref6_ros.robot import Gen3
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
