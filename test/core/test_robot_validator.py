"""Validator: one test per joint_trajectory_controller rule and per package rule."""

import numpy as np
import pytest

from tref6_ros.robot import (
    RULES,
    JointTrajectoryPlan,
    TrajectoryRejected,
    ValidatedPlan,
    default_limits,
    find_violations,
    time_parameterize,
    validate_trajectory,
)

LIMITS = default_limits()
NAMES = LIMITS.names
HOME = np.array([0.0, 0.2618, np.pi, -2.2689, 0.0, 0.9599, np.pi / 2])


@pytest.fixture(scope="module")
def good():
    s = np.linspace(0.0, 1.0, 20)[:, None]
    return time_parameterize(HOME + 0.4 * np.sin(np.pi * s), HOME)


def plan_with(good, **changes):
    fields = {
        "joint_names": good.joint_names,
        "positions": good.positions,
        "velocities": good.velocities,
        "times": good.times,
        "stamp": good.stamp,
        "start_positions": good.start_positions,
    }
    fields.update(changes)
    return JointTrajectoryPlan(**fields)


def rejected(plan, rule, point=None, now=None):
    with pytest.raises(TrajectoryRejected) as info:
        validate_trajectory(plan, now=now)
    assert info.value.rule == rule, str(info.value)
    assert rule in RULES
    if point is not None:
        assert info.value.point == point
    assert isinstance(info.value, ValueError)
    return info.value


def test_good_plan_is_accepted(good):
    ready = good.validated()
    assert isinstance(ready, ValidatedPlan)
    assert ready.joint_names == NAMES and ready.duration == good.duration
    assert find_violations(good) == []


def test_validated_plans_are_minted_by_the_validator_only(good):
    with pytest.raises(TypeError):
        ValidatedPlan(good, None)
    with pytest.raises(ValueError):
        good.positions[0, 0] = 1.0  # read-only after construction


def test_joint_order_is_free_and_mapped_by_name(good):
    order = [6, 2, 0, 4, 1, 5, 3]
    names = tuple(NAMES[i] for i in order)
    shuffled = plan_with(
        good,
        joint_names=names,
        positions=good.positions[:, order],
        velocities=good.velocities[:, order],
        start_positions=good.start_positions[order],
    )
    shuffled.validated()
    # joint_2 sits in column 4 now: 2.4 rad there breaks its limit even though joint_7 allows it
    pos = shuffled.positions.copy()
    pos[5, 4] = 2.4
    err = rejected(plan_with(shuffled, positions=pos), "position_limits", point=5)
    assert "joint_2" in str(err)


# --- the joint_trajectory_controller's rules -------------------------------------------------


def test_rule_1_all_joint_names(good):
    err = rejected(plan_with(good, joint_names=NAMES[:6] + ("joint_8",)), "joint_names")
    assert "joint_7" in str(err) and "joint_8" in str(err)
    rejected(plan_with(good, joint_names=NAMES[:6] + ("joint_1",)), "joint_names")


def test_rule_2_points_not_empty(good):
    rejected(
        plan_with(good, positions=np.zeros((0, 7)), velocities=None, times=[]), "points_not_empty"
    )


def test_rule_3_point_sizes(good):
    rejected(plan_with(good, positions=good.positions[:, :6]), "point_sizes")
    rejected(plan_with(good, velocities=good.velocities[:-1]), "point_sizes")
    rejected(plan_with(good, times=good.times[:-1]), "point_sizes")


def test_rule_3_empty_velocities_are_allowed(good):
    # positions only (linear interpolation in the controller) is a valid message
    plan = plan_with(good, velocities=[])
    assert plan.velocities is None
    plan.validated()


def test_rule_4_time_strictly_increasing(good):
    times = good.times.copy()
    times[7] = times[6]
    rejected(plan_with(good, times=times), "time_strictly_increasing", point=7)
    times = good.times.copy()
    times[7] = times[6] + 1e-10  # equal at the message's nanosecond resolution
    rejected(plan_with(good, times=times), "time_strictly_increasing", point=7)


def test_rule_5_last_velocity_zero(good):
    vel = good.velocities.copy()
    vel[-1, 3] = 0.01
    err = rejected(plan_with(good, velocities=vel), "last_velocity_zero", point=19)
    assert "joint_4" in str(err)
    vel[-1, 3] = 1e-9  # below the controller's float epsilon
    plan_with(good, velocities=vel).validated()


def test_rule_6_stamp_not_in_past(good):
    plan = plan_with(good, stamp=1000.0)
    rejected(plan, "stamp_not_in_past", now=1000.0 + good.duration + 0.1)
    plan.validated(now=1000.5)
    rejected(plan, "stamp_not_in_past")  # a non-zero stamp cannot be judged without a clock
    plan_with(good, stamp=0.0).validated(now=1e9)  # zero stamp: "start now"


# --- the package's rules ---------------------------------------------------------------------


def test_finite(good):
    pos = good.positions.copy()
    pos[3, 1] = np.nan
    rejected(plan_with(good, positions=pos), "finite", point=3)
    vel = good.velocities.copy()
    vel[2, 0] = np.inf
    rejected(plan_with(good, velocities=vel), "finite", point=2)


def test_first_time_positive(good):
    times = good.times - good.times[0]
    rejected(plan_with(good, times=times), "first_time_positive", point=0)


def test_position_limits(good):
    pos = good.positions.copy()
    pos[4, 3] = -2.6  # joint_4 limit is 2.57
    rejected(plan_with(good, positions=pos), "position_limits", point=4)


def test_continuous_joints_have_no_position_limit(good):
    pos = good.positions + 4 * np.pi * LIMITS.continuous
    start = good.start_positions + 4 * np.pi * LIMITS.continuous
    plan_with(good, positions=pos, start_positions=start).validated()


def test_velocity_limits(good):
    vel = good.velocities.copy()
    vel[5, 4] = 1.3  # joint_5 limit is 1.2218
    rejected(plan_with(good, velocities=vel), "velocity_limits", point=5)


def test_segment_velocity_between_points(good):
    times = good.times.copy()
    times[5:] -= times[5] - times[4] - 0.005  # segment 4 -> 5 in 5 ms
    err = rejected(plan_with(good, times=times), "segment_velocity", point=5)
    assert "in 0.0050 s" in str(err)


def test_segment_velocity_from_the_start_state(good):
    start = good.start_positions.copy()
    start[1] -= 1.0  # the first point is 1 rad away from the state the plan starts from
    rejected(plan_with(good, start_positions=start), "segment_velocity", point=0)
    start = good.start_positions.copy()
    start[0] += 2 * np.pi  # the controller wraps continuous joints on the first segment
    plan_with(good, start_positions=start).validated()


def test_continuous_unwrapped(good):
    pos = good.positions.copy()
    pos[12:, 2] -= 2 * np.pi  # same poses, but joint_3 jumps a full turn before point 12
    times = good.times + np.arange(20) * 10.0  # slow enough for the segment speed rule
    plan = plan_with(good, positions=pos, times=times, velocities=None)
    rejected(plan, "continuous_unwrapped", point=12)


def test_all_violations_are_listed(good):
    pos = good.positions.copy()
    pos[4, 3] = -2.6
    vel = good.velocities.copy()
    vel[-1, 0] = 0.5
    rules = {v.rule for v in find_violations(plan_with(good, positions=pos, velocities=vel))}
    assert {"position_limits", "last_velocity_zero"} <= rules
