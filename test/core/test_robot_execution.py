"""Execution of a validated plan (tref6_ros.robot.execution, tref6_ros.sim.gripper), ROS-free."""

import numpy as np
import pytest

from tref6_ros.robot import NAMED_POSES, default_limits, find_violations, time_parameterize
from tref6_ros.robot.execution import (
    INVALID_GOAL,
    INVALID_JOINTS,
    OLD_HEADER_TIMESTAMP,
    SUCCESSFUL,
    ArmSegment,
    GripperStep,
    execution_steps,
    jtc_error,
    knuckle_refusal,
)
from tref6_ros.robot.trajectory import JointTrajectoryPlan
from tref6_ros.sim.gripper import SimulatedGripper

HOME = np.array(NAMED_POSES["home"])


@pytest.fixture(scope="module")
def plan():
    """A validated 50-waypoint motion away from home and back part of the way."""
    s = np.linspace(0.0, 1.0, 50)[:, None]
    waypoints = HOME + np.sin(np.pi * s) * np.array([0.4, -0.3, 0.3, 0.3, 0.2, 0.3, 0.2])
    return time_parameterize(waypoints, HOME).validated()


def test_events_split_the_plan_into_arm_segments_and_gripper_steps(plan):
    t_close, t_open = float(plan.times[15]), float(plan.times[35]) + 1e-4
    steps = execution_steps(plan, [(t_open, 0.0), (t_close, 0.8)])  # any order
    kinds = [type(s) for s in steps]
    assert kinds == [ArmSegment, GripperStep, ArmSegment, GripperStep, ArmSegment]
    first, close, middle, opening, last = steps
    assert (close.position, close.time) == (0.8, t_close)
    assert (opening.position, opening.time) == (0.0, t_open)
    # the segments cover every point once, in order, each timed from its own start
    points = np.vstack([first.plan.positions, middle.plan.positions, last.plan.positions])
    np.testing.assert_array_equal(points, plan.positions)
    assert first.plan.plan.n_points == 16 and middle.plan.plan.n_points == 20
    assert (first.start, middle.start) == (0.0, t_close)
    assert middle.plan.times[0] == pytest.approx(plan.times[16] - plan.times[15])
    np.testing.assert_allclose(middle.plan.times + middle.start, plan.times[16:36])
    # the arm stops at each split (it waits for the gripper): last velocity zero, and the
    # next segment starts from that point, so the controller's first segment is checked
    for segment, previous in ((middle, first), (last, middle)):
        np.testing.assert_array_equal(segment.plan.plan.start_positions,
                                      previous.plan.positions[-1])
    for segment in (first, middle, last):
        np.testing.assert_array_equal(segment.plan.velocities[-1], 0.0)
        assert find_violations(segment.plan.plan, default_limits()) == []
    np.testing.assert_array_equal(middle.plan.velocities[:-1], plan.velocities[16:35])


def test_events_before_and_after_the_motion(plan):
    steps = execution_steps(plan, [(0.0, 0.8), (plan.duration + 5.0, 0.2)])
    assert [type(s) for s in steps] == [GripperStep, ArmSegment, GripperStep]
    assert steps[1].plan.plan.n_points == plan.plan.n_points
    np.testing.assert_array_equal(steps[1].plan.positions, plan.positions)
    assert execution_steps(plan, [])[0].plan.plan.n_points == plan.plan.n_points


@pytest.mark.parametrize("event, reason", [((1.0, 0.9), "outside the knuckle range"),
                                           ((1.0, -0.01), "outside the knuckle range"),
                                           ((float("nan"), 0.5), "not finite"),
                                           ((1.0, float("inf")), "not finite")])
def test_a_bad_event_is_refused_with_the_reason(plan, event, reason):
    with pytest.raises(ValueError, match=reason):
        execution_steps(plan, [event])


def test_jtc_error_codes_follow_the_rule_broken():
    names = ("joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "joint_6", "joint_x")
    wrong = JointTrajectoryPlan(names, [HOME + 0.1], None, [1.0])
    code, text = jtc_error(find_violations(wrong))
    assert code == INVALID_JOINTS and "[joint_names]" in text and "joint_x" in text
    old = JointTrajectoryPlan(default_limits().names, [HOME + 0.1], None, [1.0], stamp=5.0)
    code, text = jtc_error(find_violations(old, now=100.0))
    assert code == OLD_HEADER_TIMESTAMP and "[stamp_not_in_past]" in text
    fast = JointTrajectoryPlan(default_limits().names, [HOME + 1.0], None, [0.1],
                               start_positions=HOME)
    code, text = jtc_error(find_violations(fast))
    assert code == INVALID_GOAL and "[segment_velocity]" in text
    assert jtc_error([]) == (SUCCESSFUL, "")


def test_knuckle_range():
    assert knuckle_refusal(0.0) == knuckle_refusal(0.8) == knuckle_refusal(0.4) == ""
    assert "outside" in knuckle_refusal(0.81)
    assert "not finite" in knuckle_refusal(float("nan"))


def test_the_simulated_gripper_moves_at_its_speed_and_refuses_out_of_range():
    gripper = SimulatedGripper(0.0, speed=0.5)
    assert gripper.command(0.8, now=10.0) == ""
    assert gripper.step(10.8) == pytest.approx(0.4)
    assert not gripper.reached
    assert gripper.step(12.0) == pytest.approx(0.8) and gripper.reached
    assert "outside" in gripper.command(1.0, now=12.0)
    assert gripper.target == 0.8
    gripper.command(0.0, now=12.0)
    gripper.step(12.4)
    gripper.stop(12.4)
    assert gripper.step(20.0) == pytest.approx(0.6)  # held where it was stopped
    with pytest.raises(ValueError, match="outside"):
        SimulatedGripper(0.9)
