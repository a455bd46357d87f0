"""msg_adapters.frames and msg_adapters.markers on rclpy messages and on rosbags objects."""

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped
from rclpy.serialization import deserialize_message, serialize_message
from scipy.spatial.transform import Rotation
from visualization_msgs.msg import MarkerArray

from msg_adapters.frames import (
    pose_stamped_to_task_frame,
    task_frame_to_pose_stamped,
    task_frame_to_transform_stamped,
    transform_stamped_to_task_frame,
)
from msg_adapters.markers import (
    AXIS_COLORS,
    LABEL_ID,
    TEXT_VIEW_FACING,
    frame_markers,
    marker_array_msg,
    marker_arrow_ends,
)
from msg_adapters.types import rosbags_factory
from tref6_ros.frames import TaskFrame

ROTATION = Rotation.from_rotvec([0.2, -0.4, 0.9])
FRAME = TaskFrame([0.4, -0.1, 0.25], ROTATION.as_matrix(), "base_link")


@pytest.fixture(scope="module")
def rosbags():
    return rosbags_factory()


def test_pose_stamped_round_trip_rclpy():
    msg = task_frame_to_pose_stamped(FRAME, stamp_ns=5)
    assert isinstance(msg, PoseStamped) and msg.header.frame_id == "base_link"
    back = pose_stamped_to_task_frame(msg)
    np.testing.assert_allclose(back.as_matrix(), FRAME.as_matrix(), atol=1e-12)


def test_transform_stamped_round_trip_through_a_bag_typestore(rosbags):
    msg = task_frame_to_transform_stamped(FRAME, "tref6_task_frame", stamp_ns=7, types=rosbags)
    raw = rosbags.typestore.serialize_cdr(msg, "geometry_msgs/msg/TransformStamped")
    decoded = rosbags.typestore.deserialize_cdr(raw, "geometry_msgs/msg/TransformStamped")
    frame, child = transform_stamped_to_task_frame(decoded)
    assert child == "tref6_task_frame" and frame.frame_id == "base_link"
    np.testing.assert_allclose(frame.origin, FRAME.origin, atol=1e-12)
    np.testing.assert_allclose(frame.rotation, FRAME.rotation, atol=1e-12)
    np.testing.assert_allclose(
        [
            decoded.transform.rotation.x,
            decoded.transform.rotation.y,
            decoded.transform.rotation.z,
            decoded.transform.rotation.w,
        ],
        FRAME.quaternion,
        atol=1e-12,
    )


def test_empty_header_frame_takes_the_default_parent():
    msg = task_frame_to_pose_stamped(FRAME)
    msg.header.frame_id = ""
    assert pose_stamped_to_task_frame(msg, default_frame="world").frame_id == "world"


@pytest.mark.parametrize(
    ("position", "quat", "reason"),
    [
        ((np.nan, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0), "non-finite position"),
        ((0.0, 0.0, 0.0), (0.0, np.inf, 0.0, 1.0), "non-finite orientation"),
        ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0), "zero-norm quaternion"),
    ],
)
def test_bad_poses_raise_a_clear_value_error(position, quat, reason):
    msg = PoseStamped()
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = position
    o = msg.pose.orientation
    o.x, o.y, o.z, o.w = quat
    with pytest.raises(ValueError, match=reason):
        pose_stamped_to_task_frame(msg)


def test_a_child_frame_cannot_be_its_own_parent():
    with pytest.raises(ValueError, match="its own parent"):
        task_frame_to_transform_stamped(FRAME, "base_link")
    with pytest.raises(ValueError, match="non-empty"):
        task_frame_to_transform_stamped(FRAME, "")


def check_markers(markers, length):
    assert [m.id for m in markers] == [0, 1, 2, LABEL_ID]
    for axis in range(3):
        tail, tip = marker_arrow_ends(markers[axis])
        np.testing.assert_allclose(tail, FRAME.origin)
        np.testing.assert_allclose(tip, FRAME.origin + length * ROTATION.as_matrix()[:, axis])
        c = markers[axis].color
        assert (c.r, c.g, c.b, c.a) == AXIS_COLORS[axis]
        assert markers[axis].header.frame_id == "base_link"
    label = markers[LABEL_ID]
    assert label.type == TEXT_VIEW_FACING and label.text == "task frame"
    assert label.scale.z == pytest.approx(0.03)


def test_frame_markers_rclpy_survive_serialization():
    markers = frame_markers(
        FRAME, namespace="tref6_task_frame", label="task frame", axis_length=0.15, text_height=0.03
    )
    array = deserialize_message(serialize_message(marker_array_msg(markers)), MarkerArray)
    assert {m.ns for m in array.markers} == {"tref6_task_frame"}
    check_markers(list(array.markers), 0.15)


def test_frame_markers_as_rosbags_objects(rosbags):
    markers = frame_markers(
        FRAME, namespace="f", label="task frame", axis_length=0.15, text_height=0.03, types=rosbags
    )
    array = marker_array_msg(markers, types=rosbags)
    raw = rosbags.typestore.serialize_cdr(array, "visualization_msgs/msg/MarkerArray")
    decoded = rosbags.typestore.deserialize_cdr(raw, "visualization_msgs/msg/MarkerArray")
    check_markers(list(decoded.markers), 0.15)


def test_bad_marker_sizes_are_refused():
    with pytest.raises(ValueError, match="axis_length must be a positive length"):
        frame_markers(FRAME, namespace="f", axis_length=0.0)
    with pytest.raises(ValueError, match="text_height"):
        frame_markers(FRAME, namespace="f", text_height=float("nan"))
