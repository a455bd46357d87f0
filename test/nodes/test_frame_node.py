"""frame_node as a separate process over real DDS: markers, transforms, late joiners, bad poses."""

import json
import os
import textwrap

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped, TransformStamped
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from ros_helpers import NodeProcess, status_of, wait_until
from scipy.spatial.transform import Rotation
from std_msgs.msg import String
from visualization_msgs.msg import MarkerArray

from msg_adapters.frames import transform_stamped_to_task_frame
from msg_adapters.markers import AXIS_COLORS, LABEL_ID, TEXT_VIEW_FACING, marker_arrow_ends
from msg_adapters.path import pose_stamped_msg
from tref6_ros.nodes.node_support import LATCHED_QOS, STATUS_QOS

AXIS_LENGTH = 0.2
# Late joiners of /tref6/frame_transforms need a history as deep as the number of frames.
TRANSFORMS_QOS = QoSProfile(
    depth=10, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)
TASK_ORIGIN = np.array([0.45, -0.12, 0.31])
TASK_ROTATION = Rotation.from_euler("xyz", [0.3, -0.5, 1.1])
DEMO_ORIGIN = np.array([0.52, 0.2, 0.05])
DEMO_ROTATION = Rotation.from_euler("zyx", [-0.7, 0.2, 0.1])


@pytest.fixture(scope="module")
def node():
    proc = NodeProcess("frame_node", {"axis_length": AXIS_LENGTH})
    yield proc
    proc.stop()


@pytest.fixture(scope="module")
def io(graph, node):
    task = graph.publisher("/tref6/task_frame", PoseStamped, LATCHED_QOS)
    demo = graph.publisher("/tref6/demo_frame", PoseStamped, LATCHED_QOS)
    markers = graph.subscribe("/tref6/frame_markers", MarkerArray, LATCHED_QOS)
    transforms = graph.subscribe("/tref6/frame_transforms", TransformStamped, TRANSFORMS_QOS)
    status = graph.subscribe("/frame_node/status", String, STATUS_QOS)
    assert graph.wait_for_subscriber(task), node.output()
    assert graph.wait_for_subscriber(demo), node.output()
    return task, demo, markers, transforms, status


def by_namespace(array: MarkerArray) -> dict[str, list]:
    out: dict[str, list] = {}
    for marker in array.markers:
        out.setdefault(marker.ns, []).append(marker)
    return out


def check_frame_markers(markers, origin, rotation, label):
    """Three arrows along the rotation's columns from the origin, colours x r, y g, z b, a label."""
    arrows = sorted((m for m in markers if m.type == 0), key=lambda m: m.id)
    assert [m.id for m in arrows] == [0, 1, 2]
    matrix = rotation.as_matrix()
    for axis, marker in enumerate(arrows):
        tail, tip = marker_arrow_ends(marker)
        np.testing.assert_allclose(tail, origin, atol=1e-12)
        np.testing.assert_allclose(tip, origin + AXIS_LENGTH * matrix[:, axis], atol=1e-9)
        color = marker.color
        assert (color.r, color.g, color.b, color.a) == AXIS_COLORS[axis]
        assert marker.header.frame_id == "base_link"
    (text,) = [m for m in markers if m.type == TEXT_VIEW_FACING]
    assert text.id == LABEL_ID and text.text == label
    assert text.pose.position.z > origin[2]


def check_transform(msg, child, origin, rotation):
    frame, got_child = transform_stamped_to_task_frame(msg)
    assert got_child == child and frame.frame_id == "base_link"
    np.testing.assert_allclose(frame.origin, origin, atol=1e-12)
    np.testing.assert_allclose(frame.rotation, rotation.as_matrix(), atol=1e-9)


def test_tf2_absence_is_one_clear_log_line(node):
    assert node.wait_for_output("waiting for task frames"), node.output()
    assert node.output().count("tf2_ros is not installed") == 1
    assert "published as geometry_msgs/TransformStamped on /tref6/frame_transforms only" in (
        node.output()
    )


def test_pose_becomes_markers_and_a_transform(io, node):
    task, _, markers, transforms, status = io
    # A non-unit quaternion (x2) is normalised, not refused.
    task.publish(pose_stamped_msg(TASK_ORIGIN, 2.0 * TASK_ROTATION.as_quat(), stamp_ns=123))
    array = markers.wait_for(lambda m: "tref6_task_frame" in by_namespace(m))
    assert array is not None, node.output()
    check_frame_markers(
        by_namespace(array)["tref6_task_frame"], TASK_ORIGIN, TASK_ROTATION, "tref6_task_frame"
    )
    msg = transforms.wait_for(lambda m: m.child_frame_id == "tref6_task_frame")
    assert msg is not None, node.output()
    check_transform(msg, "tref6_task_frame", TASK_ORIGIN, TASK_ROTATION)
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (0, 123)
    ok = status.wait_for(lambda m: status_of(m)["state"] == "ok")
    assert ok is not None
    np.testing.assert_allclose(status_of(ok)["origin"], TASK_ORIGIN)


def test_second_frame_adds_its_own_markers(io, node):
    _, demo, markers, transforms, _ = io
    msg = pose_stamped_msg(DEMO_ORIGIN, DEMO_ROTATION.as_quat(), frame_id="")  # -> base_link
    demo.publish(msg)
    array = markers.wait_for(lambda m: len(by_namespace(m)) == 2)
    assert array is not None, node.output()
    groups = by_namespace(array)
    check_frame_markers(groups["tref6_demo_frame"], DEMO_ORIGIN, DEMO_ROTATION, "tref6_demo_frame")
    check_frame_markers(groups["tref6_task_frame"], TASK_ORIGIN, TASK_ROTATION, "tref6_task_frame")
    got = transforms.wait_for(lambda m: m.child_frame_id == "tref6_demo_frame")
    assert got is not None
    check_transform(got, "tref6_demo_frame", DEMO_ORIGIN, DEMO_ROTATION)


def test_late_joiner_gets_every_frame(graph, io):
    _, _, markers, transforms, _ = io
    assert markers.wait_for(lambda m: len(by_namespace(m)) == 2) is not None
    late_markers = graph.subscribe("/tref6/frame_markers", MarkerArray, LATCHED_QOS)
    late_transforms = graph.subscribe("/tref6/frame_transforms", TransformStamped, TRANSFORMS_QOS)
    array = late_markers.wait_for()
    assert array is not None
    groups = by_namespace(array)
    check_frame_markers(groups["tref6_task_frame"], TASK_ORIGIN, TASK_ROTATION, "tref6_task_frame")
    check_frame_markers(groups["tref6_demo_frame"], DEMO_ORIGIN, DEMO_ROTATION, "tref6_demo_frame")
    assert wait_until(
        lambda: (
            {m.child_frame_id for m in late_transforms.snapshot()}
            == {"tref6_task_frame", "tref6_demo_frame"}
        )
    )
    latest = {m.child_frame_id: m for m in late_transforms.snapshot()}
    check_transform(latest["tref6_task_frame"], "tref6_task_frame", TASK_ORIGIN, TASK_ROTATION)
    check_transform(latest["tref6_demo_frame"], "tref6_demo_frame", DEMO_ORIGIN, DEMO_ROTATION)


@pytest.mark.parametrize(
    ("field", "value", "reason"),
    [
        ("position", float("nan"), "non-finite position"),
        ("orientation", 0.0, "zero-norm quaternion"),
    ],
)
def test_bad_pose_is_refused_and_the_node_keeps_running(io, node, field, value, reason):
    task, _, markers, _, status = io
    before = len(status.snapshot())
    n_arrays = len(markers.snapshot())
    bad = PoseStamped()
    bad.header.frame_id = "base_link"
    if field == "position":
        bad.pose.position.x = value
    else:
        q = bad.pose.orientation
        q.x = q.y = q.z = q.w = value
    task.publish(bad)
    error = status.wait_for(lambda m: status_of(m)["level"] == "error", start=before)
    assert error is not None, node.output()
    text = status_of(error)["message"]
    assert "tref6_task_frame" in text and reason in text and "last good one" in text
    assert node.alive()
    assert len(markers.snapshot()) == n_arrays  # nothing republished for a bad pose
    # Still working: a good pose on the same topic is turned into markers.
    moved = TASK_ORIGIN + np.array([0.0, 0.0, 0.1])
    task.publish(pose_stamped_msg(moved, TASK_ROTATION.as_quat()))
    array = markers.wait_for(
        lambda m: np.allclose(marker_arrow_ends(by_namespace(m)["tref6_task_frame"][0])[0], moved),
        start=n_arrays,
    )
    assert array is not None, node.output()
    restored = len(markers.snapshot())
    task.publish(pose_stamped_msg(TASK_ORIGIN, TASK_ROTATION.as_quat()))
    assert (
        markers.wait_for(
            lambda m: np.allclose(
                marker_arrow_ends(by_namespace(m)["tref6_task_frame"][0])[0], TASK_ORIGIN
            ),
            start=restored,
        )
        is not None
    )


def test_mismatched_topic_and_frame_lists_stop_with_a_reason():
    proc = NodeProcess(
        "frame_node", {"child_frames": ["only_one"]}, ros_args=["-r", "__node:=frame_node_bad"]
    )
    try:
        assert wait_until(lambda: not proc.alive(), timeout=60), proc.output()
        assert proc.proc.returncode == 2
        assert "1 child frame names for 2 frame_topics" in proc.output()
    finally:
        proc.stop()


FAKE_TF2 = '''
"""Test double of tf2_ros's StaticTransformBroadcaster (Jazzy API): records what it is sent."""
import json, os


class StaticTransformBroadcaster:
    def __init__(self, node, qos=None):
        self.path = os.environ["FAKE_TF2_LOG"]
        self.node_name = node.get_name()

    def sendTransform(self, transform):
        items = transform if isinstance(transform, list) else [transform]
        with open(self.path, "a") as f:
            f.write(json.dumps([{"parent": t.header.frame_id, "child": t.child_frame_id,
                                 "xyz": [t.transform.translation.x, t.transform.translation.y,
                                         t.transform.translation.z]} for t in items]) + "\\n")
'''


def test_tf_static_goes_through_tf2_ros_where_it_imports(graph, tmp_path):
    """With a tf2_ros on the path, every update sends all known frames to its broadcaster."""
    package = tmp_path / "tf2_ros"
    package.mkdir()
    (package / "__init__.py").write_text("")
    (package / "static_transform_broadcaster.py").write_text(textwrap.dedent(FAKE_TF2))
    log = tmp_path / "tf_static.jsonl"
    env = {
        "PYTHONPATH": os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")]),
        "FAKE_TF2_LOG": str(log),
    }
    params = {
        "frame_topics": ["/tf_test/a", "/tf_test/b"],
        "child_frames": ["frame_a", "frame_b"],
        "markers_topic": "/tf_test/markers",
        "transforms_topic": "/tf_test/transforms",
    }
    proc = NodeProcess("frame_node", params, ros_args=["-r", "__node:=frame_node_tf"], env=env)
    try:
        pub_a = graph.publisher("/tf_test/a", PoseStamped, LATCHED_QOS)
        pub_b = graph.publisher("/tf_test/b", PoseStamped, LATCHED_QOS)
        assert graph.wait_for_subscriber(pub_a) and graph.wait_for_subscriber(pub_b), proc.output()
        pub_a.publish(pose_stamped_msg([0.1, 0.2, 0.3]))
        assert wait_until(lambda: log.is_file() and log.read_text().strip()), proc.output()
        pub_b.publish(pose_stamped_msg([0.4, 0.5, 0.6], frame_id="world"))
        assert wait_until(lambda: len(log.read_text().splitlines()) >= 2), proc.output()
        first, second = (json.loads(line) for line in log.read_text().splitlines()[:2])
        assert first == [{"parent": "base_link", "child": "frame_a", "xyz": [0.1, 0.2, 0.3]}]
        assert second == [
            {"parent": "base_link", "child": "frame_a", "xyz": [0.1, 0.2, 0.3]},
            {"parent": "world", "child": "frame_b", "xyz": [0.4, 0.5, 0.6]},
        ]
        assert "tf2_ros is not installed" not in proc.output()
    finally:
        proc.stop()
