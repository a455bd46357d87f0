"""The ROS-free stand-in controller (tref6_ros.sim.arm): what it accepts and how it moves."""

import numpy as np
import pytest

from tref6_ros.robot import NAMED_POSES, JointTrajectoryPlan, default_limits, time_parameterize
from tref6_ros.sim.arm import SimulatedController, controller_rules

HOME = np.array(NAMED_POSES["home"])
NAMES = tuple(f"joint_{i}" for i in range(1, 8))


@pytest.fixture
def arm():
    return SimulatedController(default_limits(), HOME)


def test_controller_rules_are_the_jtc_ones():
    assert controller_rules() == {
        "joint_names",
        "points_not_empty",
        "point_sizes",
        "time_strictly_increasing",
        "last_velocity_zero",
        "stamp_not_in_past",
    }


def test_cubic_execution_follows_the_plan_and_ends_on_the_last_point(arm):
    plan = time_parameterize(np.vstack([HOME + 0.1, HOME + 0.3]), HOME)
    verdict = arm.receive(plan, now=100.0)
    assert verdict.accepted and not verdict.preempted
    for t in np.linspace(0.0, plan.duration, 7)[1:-1]:
        sample = arm.step(100.0 + t)
        q, qd = plan.sample(t)
        np.testing.assert_allclose(sample.positions, q[0], atol=1e-12)
        np.testing.assert_allclose(sample.velocities, qd[0], atol=1e-12)
        assert sample.executing and sample.finished is None
    end = arm.step(100.0 + plan.duration + 0.01)
    assert not end.executing and end.finished is not None
    np.testing.assert_allclose(end.positions, HOME + 0.3, atol=1e-12)
    assert end.finished.error < 1e-12
    assert arm.step(200.0).finished is None  # reported once


def test_positions_only_points_are_interpolated_linearly(arm):
    plan = JointTrajectoryPlan(NAMES, [HOME + 0.2, HOME + 0.4], None, [1.0, 2.0])
    assert arm.receive(plan, now=0.0).accepted
    np.testing.assert_allclose(arm.step(0.5).positions, HOME + 0.1, atol=1e-12)
    np.testing.assert_allclose(arm.step(0.5).velocities, np.full(7, 0.2), atol=1e-12)
    np.testing.assert_allclose(arm.step(1.75).positions, HOME + 0.35, atol=1e-12)


def test_continuous_joints_are_wrapped_towards_the_current_state(arm):
    target = HOME.copy()
    target[0] += 2 * np.pi + 0.1  # joint_1 is continuous: the arm turns 0.1 rad, not 2 pi + 0.1
    plan = JointTrajectoryPlan(NAMES, [target], np.zeros((1, 7)), [1.0])
    assert arm.receive(plan, now=0.0).accepted
    end = arm.step(2.0)
    assert end.positions[0] == pytest.approx(HOME[0] + 0.1, abs=1e-12)
    assert end.finished.error < 1e-12  # equal to the target modulo 2 pi


def test_a_future_stamp_holds_until_it_then_moves(arm):
    plan = JointTrajectoryPlan(NAMES, [HOME + 0.1], np.zeros((1, 7)), [1.0], stamp=50.0)
    assert arm.receive(plan, now=49.0).accepted
    np.testing.assert_allclose(arm.step(49.9).positions, HOME, atol=1e-12)
    np.testing.assert_allclose(arm.step(51.0).positions, HOME + 0.1, atol=1e-12)


def test_a_stamp_already_past_is_rejected(arm):
    plan = JointTrajectoryPlan(NAMES, [HOME + 0.1], np.zeros((1, 7)), [1.0], stamp=10.0)
    verdict = arm.receive(plan, now=20.0)
    assert not verdict.accepted and verdict.rule == "stamp_not_in_past"


def test_a_rejected_trajectory_leaves_the_running_motion_alone(arm):
    plan = time_parameterize(np.vstack([HOME + 0.3]), HOME)
    assert arm.receive(plan, now=0.0).accepted
    bad = JointTrajectoryPlan(NAMES[:6], [HOME[:6]], None, [1.0])
    verdict = arm.receive(bad, now=0.1)
    assert not verdict.accepted and verdict.rule == "joint_names"
    assert arm.executing
    np.testing.assert_allclose(arm.step(plan.duration + 1.0).positions, HOME + 0.3, atol=1e-12)


def test_a_new_trajectory_starts_from_the_state_reached(arm):
    first = time_parameterize(np.vstack([HOME + 0.3]), HOME)
    assert arm.receive(first, now=0.0).accepted
    halfway = arm.step(first.duration / 2).positions
    second = JointTrajectoryPlan(NAMES, [HOME - 0.1], np.zeros((1, 7)), [3.0])
    verdict = arm.receive(second, now=first.duration / 2)
    assert verdict.accepted and verdict.preempted
    np.testing.assert_allclose(arm.step(first.duration / 2 + 1e-9).positions, halfway, atol=1e-6)


def test_controller_acceptance_jumps_to_a_first_point_at_zero():
    arm = SimulatedController(default_limits(), HOME, acceptance="controller")
    plan = JointTrajectoryPlan(NAMES, [HOME + 0.05, HOME + 0.1], np.zeros((2, 7)), [0.0, 1.0])
    verdict = arm.receive(plan, now=0.0)
    assert verdict.accepted and [w.rule for w in verdict.warnings] == ["first_time_positive"]
    np.testing.assert_allclose(arm.step(0.0).positions, HOME + 0.05, atol=1e-12)
    np.testing.assert_allclose(arm.step(1.5).positions, HOME + 0.1, atol=1e-12)
    strict = SimulatedController(default_limits(), HOME)
    assert strict.receive(plan, now=0.0).rule == "first_time_positive"


def test_bad_construction_is_refused():
    with pytest.raises(ValueError, match="acceptance must be one of"):
        SimulatedController(default_limits(), HOME, acceptance="loose")
    with pytest.raises(ValueError, match="joint_2"):
        SimulatedController(default_limits(), HOME + np.array([0, 3.0, 0, 0, 0, 0, 0]))
