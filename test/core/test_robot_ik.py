"""Gen3 inverse kinematics: round trips, limits, continuous joints, unreachable targets."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tref6_ros.robot import TOOL_FRAME, Gen3, UnreachableError
from tref6_ros.robot.ik import solve_ik


@pytest.fixture(scope="module")
def gen3():
    return Gen3()


def pose_errors(a, b):
    """Position (m) and orientation (rad) distance of two 4x4 poses."""
    rot = Rotation.from_matrix(a[:3, :3].T @ b[:3, :3]).as_rotvec()
    return np.linalg.norm(a[:3, 3] - b[:3, 3]), np.linalg.norm(rot)


def test_round_trips_at_random_reachable_poses(gen3):
    rng = np.random.default_rng(11)
    seed = gen3.named_pose("home")
    for _ in range(30):
        target = gen3.fk(gen3.random_configuration(rng))
        q = gen3.ik(target, seed)
        dp, dr = pose_errors(gen3.fk(q), target)
        assert dp < 1e-5 and dr < 1e-4
        assert not np.any(gen3.limits.outside(q))


def test_warm_start_stays_on_the_seed_branch(gen3):
    seed = np.array([0.3, 0.6, -2.5, -1.8, 0.4, 1.1, 2.0])
    target = gen3.fk(seed + np.array([0.01, -0.02, 0.015, 0.01, -0.02, 0.01, 0.02]))
    q = gen3.ik(target, seed, restarts=0)
    assert np.max(np.abs(q - seed)) < 0.1


def test_continuous_joints_are_returned_near_the_seed(gen3):
    seed = np.array([2 * np.pi + 0.2, 0.5, -4 * np.pi - 0.3, -1.5, 0.2, 1.0, 6.0])
    target = gen3.fk(seed)
    q = gen3.ik(target, seed + 0.01 * gen3.continuous)
    # near the seed, not 2 pi away (the posture step may move the elbow a few mrad)
    np.testing.assert_allclose(q, seed, atol=0.02)


def test_joint_limits_are_respected_at_a_limit(gen3):
    # a pose whose exact solution has joint_2 at its limit: the answer must not exceed it
    q_true = np.array([0.0, 2.24, 0.0, 1.0, 0.0, 0.5, 0.0])
    target = gen3.fk(q_true)
    q = gen3.ik(target, np.array([0.0, 2.0, 0.0, 1.0, 0.0, 0.5, 0.0]))
    assert q[1] <= 2.24 + 1e-9
    dp, dr = pose_errors(gen3.fk(q), target)
    assert dp < 1e-5 and dr < 1e-4


def test_solution_beyond_a_limit_is_not_returned(gen3):
    # the nearest solution has joint_2 = 2.4 rad, beyond its 2.24 rad limit
    target = gen3.fk(np.array([0.0, 2.4, 0.0, 1.0, 0.0, 0.5, 0.0]))
    result = gen3.solve(target, np.array([0.0, 2.2, 0.0, 1.0, 0.0, 0.5, 0.0]), restarts=0)
    assert not np.any(gen3.limits.outside(result.q))
    if result.converged:  # another configuration inside the limits is fine
        dp, dr = pose_errors(gen3.fk(result.q), target)
        assert dp < 1e-5 and dr < 1e-4
    else:
        with pytest.raises(UnreachableError):
            gen3.ik(target, np.array([0.0, 2.2, 0.0, 1.0, 0.0, 0.5, 0.0]), restarts=0)


def test_tool_frame_ik(gen3):
    tooled = Gen3(tool_offset=[0.0, 0.0, 0.12, 0.0, 0.0, 0.0, 1.0])
    seed = tooled.named_pose("home")
    target = tooled.fk(seed + 0.05, TOOL_FRAME)
    q = tooled.ik(target, seed, frame=TOOL_FRAME)
    dp, dr = pose_errors(tooled.fk(q, TOOL_FRAME), target)
    assert dp < 1e-5 and dr < 1e-4
    # the flange is then 0.12 m behind the tool point along the tool axis
    flange = tooled.fk(q)
    np.testing.assert_allclose(target[:3, 3] - flange[:3, 3], 0.12 * flange[:3, 2], atol=1e-5)


def test_unreachable_target_is_a_clear_error(gen3):
    target = np.eye(4)
    target[:3, 3] = [2.0, 0.0, 0.5]
    with pytest.raises(UnreachableError) as info:
        gen3.ik(target, gen3.named_pose("home"), restarts=2)
    err = info.value
    assert isinstance(err, ValueError)
    assert "[2.0, 0.0, 0.5]" in str(err) and "mm" in str(err)
    assert err.result.position_error > 0.5  # the arm reaches about 0.9 m from the shoulder
    assert not err.result.converged


def test_seed_outside_the_limits_is_rejected(gen3):
    seed = gen3.named_pose("home")
    seed[3] = -2.8
    with pytest.raises(ValueError, match="joint_4 = -2.800000 rad"):
        gen3.ik(gen3.fk(gen3.named_pose("home")), seed)


def test_malformed_targets_are_rejected(gen3):
    seed = gen3.named_pose("home")
    bad = gen3.fk(seed)
    bad[0, 3] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        gen3.ik(bad, seed)
    with pytest.raises(ValueError, match="not a rotation"):
        gen3.ik(np.diag([2.0, 1.0, 1.0, 1.0]), seed)
    with pytest.raises(ValueError, match="non-finite value at joint_1"):
        gen3.ik(gen3.fk(seed), [np.nan, 0, 0, 0, 0, 0, 0])


def test_centring_gradient_points_away_from_the_middle_of_limited_joints(gen3):
    from tref6_ros.robot.ik import centring_gradient

    lower, upper = gen3.limits.lower, gen3.limits.upper
    q = np.array([3.0, 1.12, -1.0, -2.57, 0.5, -1.045, 2.0])
    grad = centring_gradient(q, lower, upper)
    # continuous joints: nothing; limited: (q - middle) / half-range^2
    np.testing.assert_array_equal(grad[gen3.continuous], 0.0)
    np.testing.assert_allclose(grad[[1, 3, 5]], [1.12 / 2.24**2, -2.57 / 2.57**2, -0.5 / 2.09])


def test_posture_step_moves_only_in_the_null_space(gen3):
    # A target sliding 1 mm per waypoint, warm-started as along a path: with the posture
    # step, joint_6 heads for the middle of its range by the elbow's self-motion while every
    # waypoint is still reached; without it the arm keeps its posture.
    q0 = np.array([0.2, 0.9, 2.6, -1.9, -0.4, 1.9, 0.5])
    start = gen3.fk(q0)
    fid = gen3.frame_id("end_effector_link")
    finals = {}
    for gain in (0.5, 0.0):
        q = q0
        for k in range(1, 61):
            target = start.copy()
            target[:3, 3] += [0.001 * k, 0.0, 0.0]
            result = solve_ik(gen3, target, q, fid, posture_gain=gain)
            assert result.converged
            q = result.q
        finals[gain] = q
    assert abs(finals[0.5][5]) < abs(finals[0.0][5]) - 0.04
    # The step is no larger than the task's: a still target does not move the arm.
    still = solve_ik(gen3, start, q0, fid, posture_gain=0.5, max_iterations=1,
                     position_tolerance=0.0, orientation_tolerance=0.0)
    np.testing.assert_allclose(still.q, q0, atol=1e-6)
    with pytest.raises(ValueError, match="posture_gain"):
        solve_ik(gen3, start, q0, fid, posture_gain=-1.0)
