"""A planned motion executed and judged in physics: success, and each failure's attribution."""

import numpy as np
import pytest

from tref6_ros.pipeline.chain import learn_demo, run_variation
from tref6_ros.robot import TOOL_FRAME, Gen3
from tref6_ros.robot.model import ARM_JOINTS, NAMED_POSES
from tref6_ros.robot.trajectory import JointTrajectoryPlan
from tref6_ros.sim.physics.episode import refusal_failure, run_episode
from tref6_ros.sim.physics.tasks import make_task

HOME = np.array(NAMED_POSES["home"])
VARIATION = "hinge_right-frontal"


def min_jerk(q0, q1, duration, dt=0.02):
    t = np.arange(dt, duration + 1e-9, dt)
    u = t / duration
    s = u**3 * (10 - 15 * u + 6 * u**2)
    sd = 30 * u**2 * (1 - u) ** 2 / duration
    return JointTrajectoryPlan(ARM_JOINTS, q0 + s[:, None] * (q1 - q0), sd[:, None] * (q1 - q0),
                               t)


@pytest.fixture(scope="module")
def door_motion():
    learnt = learn_demo("door")
    out = run_variation(learnt, VARIATION, seed=0)
    assert out.motion is not None, out.detail
    return out.motion


def test_a_planned_door_opening_opens_the_physical_door(door_motion):
    assert [e.position for e in door_motion.gripper_events] == [pytest.approx(0.8)]
    episode = run_episode(make_task("door", VARIATION, seed=0), door_motion.plan.plan,
                          door_motion.gripper_events)
    assert episode.success, episode.reason
    assert episode.failure is None
    assert episode.measures["max_angle_deg"] >= 60.0
    assert episode.measures["tracking_error_rad"] < 0.05


def test_a_trajectory_the_controller_refuses_is_a_controller_failure(door_motion):
    plan = door_motion.plan.plan
    too_fast = JointTrajectoryPlan(ARM_JOINTS, np.asarray(plan.positions)[[0, -1]], None,
                                   [0.05, 0.1])
    episode = run_episode(make_task("door", VARIATION, seed=0), too_fast)
    assert not episode.success and episode.failure == "controller"
    assert "refused" in episode.reason and "[" in episode.reason  # the rule's id is named


def test_a_plan_through_the_table_is_a_collision():
    model = Gen3()
    low = HOME + np.array([-1.5, 1.4, 0.0, 0.5, 0.0, 0.5, 0.0])  # turned aside, bent down
    assert model.fk(low, TOOL_FRAME)[2, 3] < -0.05  # the tool would end below the table top
    episode = run_episode(make_task("door", VARIATION, seed=0), min_jerk(HOME, low, 4.0))
    assert not episode.success and episode.failure == "collision"
    assert "env_table" in episode.reason


def test_pipeline_refusals_map_to_perception_and_unreachable():
    assert refusal_failure("perception: no segment") == "perception"
    assert refusal_failure("reachability") == "unreachable"
    assert refusal_failure("collision") == "unreachable"
    with pytest.raises(ValueError, match="not a refusal"):
        refusal_failure("task missed")
