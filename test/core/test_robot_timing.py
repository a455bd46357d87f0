"""Time parameterisation: velocity fraction, acceleration limit, rest at the end, bad input."""

import numpy as np
import pytest

from tref6_ros.robot import default_limits, time_parameterize

LIMITS = default_limits()
HOME = np.array([0.0, 0.2618, np.pi, -2.2689, 0.0, 0.9599, np.pi / 2])


def dense_path(n=300):
    s = np.linspace(0.0, 1.0, n)[:, None]
    wiggle = np.sin(2 * np.pi * s) * np.array([0.8, 0.4, -0.9, 0.5, 1.2, -0.6, 1.5])
    return HOME + wiggle + s * np.array([0.5, 0.2, 0.0, 0.3, 0.0, 0.2, 1.0])


def peaks(plan, samples=40000):
    t = np.linspace(0.0, plan.duration, samples)
    q, qd = plan.sample(t)
    qdd = np.diff(qd, axis=0) / np.diff(t)[:, None]
    return q, np.max(np.abs(qd), axis=0), np.max(np.abs(qdd), axis=0)


def test_dense_path_stays_within_fraction_and_acceleration():
    plan = time_parameterize(dense_path(), HOME)
    _, vmax, amax = peaks(plan)
    ratio = vmax / LIMITS.velocity
    assert np.max(ratio) <= 0.8 + 1e-6
    assert np.max(ratio) > 0.75  # stretched no more than needed somewhere on the path
    assert np.all(amax <= 2.0 * 1.01)  # sampled finite differences of the exact peak 2.0
    assert plan.velocities[-1].tolist() == [0.0] * 7
    assert plan.times[0] > 0 and np.all(np.diff(plan.times) > 0)
    plan.validated()


def test_velocity_fraction_is_configurable():
    plan = time_parameterize(dense_path(80), HOME, velocity_fraction=0.5, acceleration_limit=50.0)
    _, vmax, _ = peaks(plan)
    assert np.max(vmax / LIMITS.velocity) <= 0.5 + 1e-6
    assert np.max(vmax / LIMITS.velocity) > 0.45


def test_single_far_waypoint_is_a_rest_to_rest_move():
    goal = HOME + np.array([1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    plan = time_parameterize(goal[None], HOME)
    _, vmax, amax = peaks(plan)
    # a rest-to-rest cubic peaks at 1.5 x the mean speed and 6 d / T^2 in acceleration
    assert plan.duration == pytest.approx(max(1.5 / (0.8 * 1.3963), np.sqrt(6 / 2.0)), rel=1e-4)
    assert vmax[0] <= 0.8 * 1.3963 + 1e-6 and amax[0] <= 2.0 * 1.001
    np.testing.assert_allclose(plan.positions[-1], goal)


def test_desired_times_are_kept_when_slow_enough():
    path = dense_path(50)
    desired = np.linspace(1.0, 60.0, 50)
    plan = time_parameterize(path, HOME, times=desired)
    np.testing.assert_allclose(plan.times, desired, rtol=1e-9)


def test_first_point_gets_positive_time_from_the_current_state():
    plan = time_parameterize(np.tile(HOME, (3, 1)), HOME)
    assert plan.times[0] >= 0.002
    np.testing.assert_allclose(plan.start_positions, HOME)


def test_waypoints_are_unwrapped_against_the_current_state():
    start = HOME.copy()
    start[0] = 3.1
    way = np.tile(HOME, (2, 1))
    way[:, 0] = [-3.1, -3.0]  # 0.08 and 0.18 rad ahead across +pi
    plan = time_parameterize(way, start)
    np.testing.assert_allclose(plan.positions[:, 0], [2 * np.pi - 3.1, 2 * np.pi - 3.0])
    assert plan.duration < 1.0  # the short way round, not 6 rad


def test_spline_overshoot_near_a_limit_falls_back_to_monotone():
    way = np.zeros((3, 7))
    way[:, 1] = [2.2, 2.24, -1.0]  # a C2 spline overshoots 2.24 after the short segment
    plan = time_parameterize(way, np.zeros(7))
    q, vmax, _ = peaks(plan)
    assert np.max(q[:, 1]) <= 2.24 + 1e-9
    assert vmax[1] <= 0.8 * 1.3963 + 1e-6
    plan.validated()


def test_start_state_outside_the_limits():
    start = HOME.copy()
    start[1] = 2.3
    with pytest.raises(ValueError, match="start state q_current outside the joint limits: joint_2"):
        time_parameterize(dense_path(10), start)


def test_nan_and_shape_errors():
    path = dense_path(10)
    path[4, 2] = np.nan
    with pytest.raises(ValueError, match="q_waypoints: non-finite value at row 4, joint_3"):
        time_parameterize(path, HOME)
    with pytest.raises(ValueError, match="expected shape"):
        time_parameterize(np.zeros((5, 6)), HOME)
    with pytest.raises(ValueError, match="times: expected 10"):
        time_parameterize(dense_path(10), HOME, times=np.ones(3))
    with pytest.raises(ValueError, match="velocity_fraction"):
        time_parameterize(dense_path(10), HOME, velocity_fraction=1.5)


def test_too_long_after_maximum_stretch():
    with pytest.raises(ValueError, match="more than max_duration = 1.00 s"):
        time_parameterize(dense_path(), HOME, max_duration=1.0)
