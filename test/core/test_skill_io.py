"""msg_adapters.skill_io: demonstration Path (+ gripper) in, features JSON, rollout Path out."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from msg_adapters.path import arrays_to_path, path_to_arrays
from msg_adapters.skill_io import (
    features_msg,
    features_to_dict,
    gripper_signal_msg,
    gripper_signal_to_array,
    path_to_demonstration,
    pose_trajectory_to_path,
)
from msg_adapters.types import rosbags_factory
from tref6_ros.skill import PoseTrajectory
from tref6_ros.skill.synthetic import minimum_jerk_demo

T0_NS = 1_700_000_000_000_000_000


def demo_path(n=50):
    times, positions, quaternions = minimum_jerk_demo(n=n)
    stamps = T0_NS + np.round(times * 1e9).astype(np.int64)
    return arrays_to_path(positions, quaternions, stamps_ns=stamps), times, positions, quaternions


def test_path_and_gripper_become_a_demonstration():
    msg, times, positions, quaternions = demo_path()
    gripper = np.linspace(0.0, 1.0, len(times))
    signal = gripper_signal_to_array(gripper_signal_msg(gripper))
    demo, frame_id = path_to_demonstration(msg, signal)
    assert frame_id == "base_link"
    np.testing.assert_allclose(demo.times, times, atol=1e-9)
    np.testing.assert_allclose(demo.positions, positions)
    np.testing.assert_allclose(np.abs(np.sum(demo.quaternions * quaternions, axis=1)), 1.0)
    np.testing.assert_allclose(demo.gripper, gripper)


def test_tool_offset_moves_the_demonstration_to_the_tool_point():
    msg, _, positions, quaternions = demo_path()
    offset = np.eye(4)
    offset[2, 3] = 0.15  # 15 cm along the flange's z
    demo, _ = path_to_demonstration(msg, tool_offset=offset)
    expected = positions + Rotation.from_quat(quaternions).apply([0.0, 0.0, 0.15])
    np.testing.assert_allclose(demo.positions, expected, atol=1e-12)


@pytest.mark.parametrize(
    ("case", "expected"),
    [("gripper length", "gripper signal has 49 values for 50 path poses"),
     ("unstamped", "unstamped"),
     ("repeated stamp", "strictly increasing"),
     ("too short", "need at least 5 samples")],
)
def test_bad_demonstrations_are_clear_errors(case, expected):
    msg, times, _, _ = demo_path()
    gripper = None
    if case == "gripper length":
        gripper = np.zeros(49)
    elif case == "unstamped":
        for pose in msg.poses:
            pose.header.stamp.sec, pose.header.stamp.nanosec = 0, 0
    elif case == "repeated stamp":
        msg.poses[10].header.stamp = msg.poses[9].header.stamp
    else:
        msg.poses = msg.poses[:4]
    with pytest.raises(ValueError, match=expected):
        path_to_demonstration(msg, gripper)


def test_gripper_signal_checks():
    factory = rosbags_factory()
    np.testing.assert_allclose(
        gripper_signal_to_array(gripper_signal_msg([0.0, 1.02, 0.5], types=factory)),
        [0.0, 1.0, 0.5])
    with pytest.raises(ValueError, match="0 \\(open\\) .. 1 \\(closed\\)"):
        gripper_signal_to_array(gripper_signal_msg([0.0, 0.8 / 0.5]))
    with pytest.raises(ValueError, match="empty"):
        gripper_signal_to_array(gripper_signal_msg([]))


def test_features_round_trip_and_bad_json():
    features = {"task_label": "open door", "feature": "hinge", "interaction": "handle"}
    assert features_to_dict(features_msg(features)) == features
    bad = features_msg(features)
    bad.data = "{not json"
    with pytest.raises(ValueError, match="not valid JSON"):
        features_to_dict(bad)
    bad.data = "[1, 2]"
    with pytest.raises(ValueError, match="JSON object"):
        features_to_dict(bad)


def test_pose_trajectory_to_path_uses_the_given_times():
    times, positions, quaternions = minimum_jerk_demo(n=20)
    trajectory = PoseTrajectory(times, positions, quaternions)
    replanned = times * 2.0 + 0.1
    arrays = path_to_arrays(pose_trajectory_to_path(trajectory, replanned, start_ns=T0_NS,
                                                    frame_id="base_link"))
    np.testing.assert_allclose(arrays.positions, positions)
    np.testing.assert_array_equal(arrays.stamps_ns, T0_NS + np.round(replanned * 1e9))
    with pytest.raises(ValueError, match="times must be"):
        pose_trajectory_to_path(trajectory, replanned[:-1])
