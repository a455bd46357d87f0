"""Cartesian pose trajectories to joint waypoints: warm start, unwrapping, unreachable points."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tref6_ros.robot import Gen3, cartesian_to_joint, default_limits


@pytest.fixture(scope="module")
def gen3():
    return Gen3()


def poses_of(gen3, qs, frame="end_effector_link"):
    poses = gen3.fk(qs, frame)
    return poses[:, :3, 3], Rotation.from_matrix(poses[:, :3, :3]).as_quat()


def test_smooth_path_is_reproduced(gen3):
    home = gen3.named_pose("home")
    s = np.linspace(0.0, 1.0, 120)[:, None]
    qs = home + np.sin(np.pi * s) * np.array([0.4, 0.3, -0.5, 0.4, 0.6, -0.4, 0.8])
    pos, quat = poses_of(gen3, qs)
    q, report = cartesian_to_joint(gen3, pos, quat, home)
    assert report.ok and report.jumps.size == 0
    reached = gen3.fk(q)
    assert np.max(np.linalg.norm(reached[:, :3, 3] - pos, axis=1)) < 1e-5
    rot_err = (
        Rotation.from_matrix(reached[:, :3, :3]).inv() * Rotation.from_quat(quat)
    ).magnitude()
    assert np.max(rot_err) < 1e-4
    assert np.max(report.position_error) < 1e-5
    # warm start keeps consecutive solutions close: the path is smooth in joint space
    assert np.max(np.abs(np.diff(q, axis=0))) < 0.05
    assert "120/120 waypoints solved" in report.summary()


def test_continuous_joint_is_unwrapped_past_pi(gen3):
    # the tool spins 3 pi about its own axis: joint_7 must keep turning, not wrap back
    start = np.array([0.0, 0.5, 0.0, 1.5, 0.0, 1.0, 0.0])
    base = gen3.fk(start)
    angles = np.linspace(0.0, 3 * np.pi, 150)
    spin = Rotation.from_matrix(base[:3, :3]) * Rotation.from_rotvec(
        angles[:, None] * [0.0, 0.0, 1.0]
    )
    pos = np.tile(base[:3, 3], (angles.size, 1))
    q, report = cartesian_to_joint(gen3, pos, spin.as_quat(), start)
    assert report.ok
    assert np.all(np.abs(np.diff(q[:, gen3.continuous], axis=0)) < np.pi)
    # joint_7 carries most of the spin (the others share the rest): it turns past 2 pi
    assert abs(q[-1, 6] - q[0, 6]) > 2 * np.pi
    reached = gen3.fk(q)
    assert np.max(np.linalg.norm(reached[:, :3, 3] - pos, axis=1)) < 1e-5


def test_unwrap_helper():
    limits = default_limits()
    path = np.zeros((3, 7))
    path[:, 0] = [3.1, -3.1, -3.0]  # continuous: crosses +pi
    path[:, 1] = [2.0, -2.0, 1.0]  # revolute: untouched
    out = limits.unwrap(path, reference=np.zeros(7))
    np.testing.assert_allclose(out[:, 0], [3.1, 2 * np.pi - 3.1, 2 * np.pi - 3.0])
    np.testing.assert_allclose(out[:, 1], path[:, 1])
    ref = np.zeros(7)
    ref[0] = 4 * np.pi
    np.testing.assert_allclose(limits.unwrap(path, reference=ref)[0, 0], 4 * np.pi + 3.1)


def test_unreachable_waypoints_are_reported_not_returned(gen3):
    home = gen3.named_pose("home")
    s = np.linspace(0.0, 1.0, 40)[:, None]
    pos, quat = poses_of(gen3, home + 0.3 * s * np.array([0.5, 0.4, 0.0, 0.5, 0.0, -0.5, 0.0]))
    pos[[10, 11, 12, 30]] += [1.5, 0.0, 0.0]
    q, report = cartesian_to_joint(gen3, pos, quat, home)
    assert not report.ok
    assert report.unreachable.tolist() == [10, 11, 12, 30]
    assert np.all(np.isnan(q[report.unreachable]))
    assert np.all(report.position_error[report.unreachable] > 0.3)
    good = np.setdiff1d(np.arange(40), report.unreachable)
    reached = gen3.fk(q[good])
    assert np.max(np.linalg.norm(reached[:, :3, 3] - pos[good], axis=1)) < 1e-5
    with pytest.raises(ValueError, match="4 unreachable waypoints: 10"):
        report.raise_if_unreachable()


def test_bad_inputs_are_clear_errors(gen3):
    home = gen3.named_pose("home")
    pos, quat = poses_of(gen3, np.tile(home, (3, 1)))
    with pytest.raises(ValueError, match="not unit at waypoints \\[1\\]"):
        cartesian_to_joint(gen3, pos, quat * np.array([[1], [2], [1]]), home)
    bad = pos.copy()
    bad[2, 1] = np.nan
    with pytest.raises(ValueError, match="positions: non-finite values at waypoints \\[2\\]"):
        cartesian_to_joint(gen3, bad, quat, home)
    with pytest.raises(ValueError, match="quaternions: expected shape"):
        cartesian_to_joint(gen3, pos, quat[:2], home)
    start = home.copy()
    start[5] = 2.5
    with pytest.raises(ValueError, match="q_start outside the joint limits: joint_6"):
        cartesian_to_joint(gen3, pos, quat, start)
