"""msg_adapters: round trips on rclpy messages and on rosbags typestore objects (no ROS graph)."""

import struct

import cv2
import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message

from msg_adapters import camera_info, compressed, image, joint_state, path, trajectory
from msg_adapters import time as mtime
from msg_adapters.types import RCLPY, msgtype_of, rclpy_message_class, rosbags_factory
from tref6_ros.bags import decode_cdr, jazzy_typestore

ROSBAGS = rosbags_factory()
FACTORIES = pytest.mark.parametrize("types", [RCLPY, ROSBAGS], ids=["rclpy", "rosbags"])


def through_cdr(msg):
    """Serialise with one library and decode with the other (rclpy <-> rosbags)."""
    ts = jazzy_typestore()
    name = msgtype_of(msg)
    if hasattr(msg, "__msgtype__"):
        return deserialize_message(bytes(ts.serialize_cdr(msg, name)), rclpy_message_class(name))
    return decode_cdr(serialize_message(msg), name)


def both(msg):
    """The message itself and its decoded twin from the other library."""
    return [msg, through_cdr(msg)]


def smooth_rgb(h=48, w=64):
    y, x = np.mgrid[0:h, 0:w]
    return np.stack([x * 255 // w, y * 255 // h, (x + y) * 127 // (w + h)], axis=-1).astype(
        np.uint8
    )


def random_depth(h=40, w=50, seed=0):
    d = np.random.default_rng(seed).uniform(0.25, 4.0, (h, w))
    d[3, 4] = np.nan
    d[10, 20] = 0.0
    return d


# ----------------------------------------------------------------------------- types and time
def test_msgtype_names_and_classes():
    from sensor_msgs.msg import Image

    assert rclpy_message_class("sensor_msgs/msg/Image") is Image
    assert rclpy_message_class("sensor_msgs/Image") is Image
    assert msgtype_of(Image()) == "sensor_msgs/msg/Image"
    assert msgtype_of(ROSBAGS.new("sensor_msgs/msg/Image")) == "sensor_msgs/msg/Image"
    with pytest.raises(ValueError, match="not installed"):
        rclpy_message_class("no_such_msgs/msg/Thing")
    with pytest.raises(ValueError, match="has no Nope"):
        rclpy_message_class("sensor_msgs/msg/Nope")
    with pytest.raises(ValueError, match="no field"):
        ROSBAGS.new("std_msgs/msg/String", bogus=1)


@FACTORIES
def test_time_and_duration_round_trip(types):
    t = mtime.time_msg(1_700_000_123.25, types=types)
    assert (t.sec, t.nanosec) == (1_700_000_123, 250_000_000)
    for m in both(t):
        assert mtime.to_seconds(m) == pytest.approx(1_700_000_123.25, abs=1e-9)
        assert mtime.to_nanoseconds(m) == 1_700_000_123_250_000_000
    d = mtime.duration_msg(-0.5, types=types)
    assert (d.sec, d.nanosec) == (-1, 500_000_000)
    assert mtime.to_seconds(d) == pytest.approx(-0.5)
    assert mtime.to_nanoseconds(mtime.time_msg(nanoseconds=123, types=types)) == 123
    with pytest.raises(ValueError, match="negative"):
        mtime.time_msg(-1.0, types=types)
    with pytest.raises(ValueError, match="finite"):
        mtime.duration_msg(float("nan"), types=types)


# ----------------------------------------------------------------------------- raw images
@FACTORIES
@pytest.mark.parametrize("encoding", ["rgb8", "bgr8", "mono8"])
def test_color_image_round_trip(types, encoding):
    rgb = smooth_rgb()
    pixels = {
        "rgb8": rgb,
        "bgr8": rgb[..., ::-1].copy(),
        "mono8": cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY),
    }[encoding]
    msg = image.numpy_to_image(
        pixels, encoding, frame_id="camera_color_frame", stamp=5.5, types=types
    )
    assert (msg.height, msg.width, msg.encoding) == (48, 64, encoding)
    for m in both(msg):
        np.testing.assert_array_equal(image.image_to_numpy(m), pixels)
        assert m.header.frame_id == "camera_color_frame"
        assert mtime.to_seconds(m.header.stamp) == 5.5
    if encoding != "mono8":
        np.testing.assert_array_equal(image.image_to_rgb(msg), rgb)


def test_image_with_row_padding_and_big_endian():
    from sensor_msgs.msg import Image

    depth_mm = np.arange(12, dtype=np.uint16).reshape(3, 4) * 1000 + 7
    rows = [r.astype(">u2").tobytes() + b"\x00" * 6 for r in depth_mm]
    padded = Image(
        height=3, width=4, encoding="16UC1", is_bigendian=1, step=14, data=b"".join(rows)
    )
    np.testing.assert_array_equal(image.image_to_numpy(padded), depth_mm)
    metres = image.depth_to_metres(padded)
    assert metres.dtype == np.float32
    assert metres[2, 3] == pytest.approx(11.007)


@FACTORIES
@pytest.mark.parametrize("encoding,tolerance", [("16UC1", 5e-4 + 1e-6), ("32FC1", 1e-6)])
def test_depth_round_trip_in_metres(types, encoding, tolerance):
    d = random_depth()
    msg = image.depth_to_image(d, encoding, frame_id="camera_depth_frame", types=types)
    for m in both(msg):
        back = image.depth_to_metres(m)
        assert back.shape == d.shape
        assert np.isnan(back[3, 4]) and np.isnan(back[10, 20])  # holes stay holes
        valid = np.isfinite(d) & (d > 0)
        assert np.max(np.abs(back[valid] - d[valid])) <= tolerance
    if encoding == "16UC1":
        assert image.image_to_numpy(msg)[0, 0] == round(d[0, 0] * 1000)


def test_image_errors_are_clear():
    from sensor_msgs.msg import Image

    with pytest.raises(ValueError, match="unsupported image encoding 'yuv422'"):
        image.image_to_numpy(Image(height=1, width=1, encoding="yuv422", step=2, data=b"ab"))
    short = Image(height=10, width=10, encoding="rgb8", step=30, data=bytes(100))
    with pytest.raises(ValueError, match="expected height\\*step = 300"):
        image.image_to_numpy(short)
    with pytest.raises(ValueError, match="needs dtype uint8"):
        image.numpy_to_image(np.zeros((4, 4, 3), np.float32), "rgb8")
    with pytest.raises(ValueError, match="needs 3 channel"):
        image.numpy_to_image(np.zeros((4, 4), np.uint8), "rgb8")
    with pytest.raises(ValueError, match="not a depth encoding"):
        image.depth_to_metres(image.numpy_to_image(smooth_rgb(), "rgb8"))
    with pytest.raises(ValueError, match="exceeds 16UC1"):
        image.depth_to_image(np.full((2, 2), 70.0))


# ----------------------------------------------------------------------------- compressed images
@FACTORIES
def test_compressed_color_png_exact_and_jpeg_close(types):
    rgb = smooth_rgb()
    png = compressed.numpy_to_compressed(rgb, "rgb8", "png", frame_id="cam", types=types)
    assert png.format == "rgb8; png compressed bgr8"
    for m in both(png):
        np.testing.assert_array_equal(compressed.compressed_to_rgb(m), rgb)
        pixels, enc = compressed.compressed_to_numpy(m)
        assert enc == "rgb8"
        np.testing.assert_array_equal(pixels, rgb)
    jpeg = compressed.numpy_to_compressed(rgb, "bgr8", "jpeg", quality=95, types=types)
    assert jpeg.format == "bgr8; jpeg compressed bgr8"
    pixels, enc = compressed.compressed_to_numpy(jpeg)
    assert enc == "bgr8"
    assert np.abs(pixels.astype(int) - rgb.astype(int)).mean() < 3.0  # lossy but close


@FACTORIES
def test_compressed_depth_round_trip(types):
    d = random_depth()
    valid = np.isfinite(d) & (d > 0)
    msg16 = compressed.depth_to_compressed(d, "16UC1", types=types)
    assert msg16.format == "16UC1; compressedDepth png"
    for m in both(msg16):
        back = compressed.compressed_depth_to_metres(m)
        assert np.isnan(back[3, 4]) and np.isnan(back[10, 20])
        assert np.max(np.abs(back[valid] - d[valid])) <= 5e-4 + 1e-6
    msg32 = compressed.depth_to_compressed(d, "32FC1", types=types)
    back = compressed.compressed_depth_to_metres(msg32)
    # inverse-depth quantisation with z0 = 100: error grows as z^2 / (z0 (z0 + 1)), below 2 mm here
    assert np.max(np.abs(back[valid] - d[valid]) / d[valid] ** 2) < 1.0 / (100 * 101) + 1e-6
    assert np.isnan(back[3, 4])


def test_compressed_depth_as_image_transport_lays_it_out():
    from sensor_msgs.msg import CompressedImage

    depth_mm = (np.arange(30, dtype=np.uint16).reshape(5, 6) + 1) * 100
    depth_mm[0, 0] = 0
    ok, png = cv2.imencode(".png", depth_mm)
    assert ok
    header = struct.pack("<iff", 0, 0.0, 0.0)  # ConfigHeader{INV_DEPTH, depthParam[2]}
    msg = CompressedImage(format="16UC1; compressedDepth png", data=header + png.tobytes())
    metres = compressed.compressed_depth_to_metres(msg)
    assert np.isnan(metres[0, 0])
    assert metres[4, 5] == pytest.approx(3.0)


def test_compressed_errors_are_clear():
    from sensor_msgs.msg import CompressedImage

    with pytest.raises(ValueError, match="corrupt image"):
        compressed.compressed_to_numpy(
            CompressedImage(format="rgb8; jpeg compressed bgr8", data=b"not a jpeg at all")
        )
    with pytest.raises(ValueError, match="unsupported CompressedImage format"):
        compressed.compressed_to_numpy(CompressedImage(format="theora", data=b"x"))
    with pytest.raises(ValueError, match="only png"):
        compressed.compressed_to_numpy(
            CompressedImage(format="16UC1; compressedDepth rvl", data=b"x" * 20)
        )
    with pytest.raises(ValueError, match="no data"):
        compressed.compressed_to_numpy(CompressedImage(format="png", data=b""))


# ----------------------------------------------------------------------------- camera info
K = np.array([[653.68, 0.0, 311.75], [0.0, 651.86, 232.40], [0.0, 0.0, 1.0]])


@FACTORIES
def test_camera_info_round_trip_and_pinhole_camera(types):
    d = np.array([0.1, -0.05, 0.001, 0.002, 0.0])
    msg = camera_info.camera_info_msg(
        K, 640, 480, d=d, frame_id="camera_color_frame", stamp=3.0, types=types
    )
    T = np.eye(4)
    T[:3, 3] = [0.4, 0.0, 0.6]
    for m in both(msg):
        f = camera_info.camera_info_fields(m)
        np.testing.assert_allclose(f.k, K)
        np.testing.assert_allclose(f.d, d)
        assert (f.width, f.height, f.frame_id, f.stamp) == (640, 480, "camera_color_frame", 3.0)
        np.testing.assert_allclose(np.asarray(m.p).reshape(3, 4)[:, :3], K)
        cam = camera_info.camera_info_to_camera(m, T)
        assert (cam.fx, cam.cy, cam.width) == pytest.approx((653.68, 232.40, 640))
        np.testing.assert_allclose(cam.T_base_camera, T)
    back = camera_info.camera_to_camera_info(cam, stamp=4.0, types=types)
    np.testing.assert_allclose(camera_info.camera_info_fields(back).k, K)
    np.testing.assert_allclose(camera_info.camera_info_fields(back).d, d)


def test_uncalibrated_camera_info_is_refused():
    from sensor_msgs.msg import CameraInfo

    with pytest.raises(ValueError, match="not a calibrated intrinsic matrix"):
        camera_info.camera_info_fields(CameraInfo(width=640, height=480))
    with pytest.raises(ValueError, match="empty image size"):
        camera_info.camera_info_fields(CameraInfo(k=K.ravel()))


# ----------------------------------------------------------------------------- paths and poses
@FACTORIES
def test_path_round_trip(types):
    rng = np.random.default_rng(3)
    positions = rng.normal(size=(25, 3))
    quats = rng.normal(size=(25, 4))
    quats /= np.linalg.norm(quats, axis=1, keepdims=True)
    times = 1_700_000_000.0 + np.arange(25) * 0.01
    msg = path.arrays_to_path(positions, quats, times, frame_id="base_link", types=types)
    assert len(msg.poses) == 25
    for m in both(msg):
        arrays = path.path_to_arrays(m)
        np.testing.assert_allclose(arrays.positions, positions)
        np.testing.assert_allclose(arrays.quaternions, quats)
        np.testing.assert_allclose(arrays.times, times, atol=1e-6)
        assert arrays.frame_id == "base_link"
        np.testing.assert_allclose(arrays.times_from_start(), np.arange(25) * 0.01, atol=2e-7)
    exact = path.arrays_to_path(
        positions, stamps_ns=1_700_000_000_000_000_000 + np.arange(25) * 7, types=types
    )
    for m in both(exact):
        arrays = path.path_to_arrays(m)
        np.testing.assert_array_equal(arrays.stamps_ns - arrays.stamps_ns[0], np.arange(25) * 7)
        np.testing.assert_allclose(arrays.times_from_start()[-1], 24 * 7e-9)
        assert mtime.to_nanoseconds(m.header.stamp) == arrays.stamps_ns[-1]
    empty = path.path_to_arrays(path.arrays_to_path(np.zeros((0, 3)), types=types))
    assert empty.positions.shape == (0, 3) and empty.times.shape == (0,)


@FACTORIES
def test_path_with_nan_names_the_pose(types):
    positions = np.zeros((5, 3))
    msg = path.arrays_to_path(positions, types=types)
    msg.poses[3].pose.position.y = float("nan")
    with pytest.raises(ValueError, match="path pose 3 of 5 has a non-finite position"):
        path.path_to_arrays(msg)
    with pytest.raises(ValueError, match="non-finite"):
        path.arrays_to_path(np.full((2, 3), np.nan), types=types)


@FACTORIES
def test_points_poses_and_matrices(types):
    pt = path.point_stamped_msg([0.1, -0.2, 0.3], frame_id="base_link", stamp=2.0, types=types)
    for m in both(pt):
        stamp, p, frame = path.point_stamped_to_array(m)
        assert (stamp, frame) == (2.0, "base_link")
        np.testing.assert_allclose(p, [0.1, -0.2, 0.3])
    _, p2, _ = path.point_stamped_to_array(path.point_stamped_msg([1.0, 2.0], types=types))
    np.testing.assert_allclose(p2, [1.0, 2.0, 0.0])
    q = np.array([0.0, 0.0, np.sin(0.3), np.cos(0.3)])
    ps = path.pose_stamped_msg([1.0, 2.0, 3.0], q, frame_id="world", stamp=1.5, types=types)
    for m in both(ps):
        stamp, position, quat, frame = path.pose_stamped_to_arrays(m)
        assert (stamp, frame) == (1.5, "world")
        np.testing.assert_allclose(quat, q)
        T = path.pose_to_matrix(m.pose)
        np.testing.assert_allclose(T[:3, 3], [1.0, 2.0, 3.0])
        np.testing.assert_allclose(T[0, :2], [np.cos(0.6), -np.sin(0.6)], atol=1e-12)
        np.testing.assert_allclose(
            path.pose_to_matrix(path.matrix_to_pose(T, types=types)), T, atol=1e-12
        )


# ----------------------------------------------------------------------------- joint states
@FACTORIES
def test_joint_state_maps_by_name(types):
    names = ["robotiq_85_left_knuckle_joint"] + [f"joint_{i}" for i in range(7, 0, -1)]
    positions = [0.8, 0.7, 0.6, 0.5, 0.4, 0.3, 0.2, 0.1]
    msg = joint_state.joint_state_msg(
        names, positions, velocities=np.arange(8.0), stamp=9.0, types=types
    )
    for m in both(msg):
        s = joint_state.joint_state_to_arrays(m)
        np.testing.assert_allclose(s.positions, [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7])
        np.testing.assert_allclose(s.velocities, [7, 6, 5, 4, 3, 2, 1])
        assert s.gripper == pytest.approx(0.8)
        assert s.stamp == 9.0


def test_joint_state_errors_and_series():
    arm = list(joint_state.ARM_JOINTS)
    no_j4 = joint_state.joint_state_msg([n for n in arm if n != "joint_4"], np.zeros(6))
    with pytest.raises(ValueError, match=r"lacks joint\(s\) \['joint_4'\]"):
        joint_state.joint_state_to_arrays(no_j4)
    bad = joint_state.joint_state_msg(arm, np.zeros(7))
    bad.position[2] = float("nan")
    with pytest.raises(ValueError, match="non-finite position.*joint_3"):
        joint_state.joint_state_to_arrays(bad)
    gripper_only = joint_state.joint_state_msg([joint_state.GRIPPER_JOINT], [0.4])
    msgs = [joint_state.joint_state_msg(arm, np.full(7, i / 10), stamp=float(i)) for i in range(3)]
    series = joint_state.joint_states_to_arrays([msgs[0], gripper_only, msgs[1], msgs[2]])
    assert series.skipped == 1
    np.testing.assert_allclose(series.times, [0.0, 1.0, 2.0])
    np.testing.assert_allclose(series.positions[:, 0], [0.0, 0.1, 0.2])
    assert np.all(np.isnan(series.gripper))
    with pytest.raises(ValueError, match="JointState message 1: .*lacks"):
        joint_state.joint_states_to_arrays([msgs[0], no_j4])


# ----------------------------------------------------------------------------- trajectories
def _plan():
    from tref6_ros.robot import JointTrajectoryPlan

    names = [f"joint_{i}" for i in (3, 1, 2, 4, 5, 6, 7)]  # any order: mapped by name
    start = np.array([0.0, 0.2, 0.0, -1.0, 0.0, 0.5, 0.0])
    times = np.array([1.0, 2.0, 3.0])
    positions = start + np.outer([0.1, 0.2, 0.3], np.ones(7))
    velocities = np.vstack([np.full(7, 0.1), np.full(7, 0.1), np.zeros(7)])
    return JointTrajectoryPlan(names, positions, velocities, times, start_positions=start)


@FACTORIES
def test_validated_plan_to_joint_trajectory_and_back(types):
    plan = _plan()
    msg = trajectory.plan_to_joint_trajectory(plan.validated(), types=types)
    assert list(msg.joint_names) == list(plan.joint_names)
    assert len(msg.points) == 3
    assert mtime.to_seconds(msg.points[1].time_from_start) == 2.0
    assert len(msg.points[0].effort) == 0
    for m in both(msg):
        back = trajectory.joint_trajectory_to_plan(m)
        np.testing.assert_allclose(back.positions, plan.positions)
        np.testing.assert_allclose(back.velocities, plan.velocities)
        np.testing.assert_allclose(back.times, plan.times)
        assert back.accelerations is None and back.stamp == 0.0


def test_unvalidated_plan_is_refused():
    from tref6_ros.robot import TrajectoryRejected

    plan = _plan()
    with pytest.raises(TypeError, match="only a ValidatedPlan"):
        trajectory.plan_to_joint_trajectory(plan)
    bad = type(plan)(
        plan.joint_names,
        plan.positions,
        plan.velocities,
        [1.0, 1.0, 2.0],
        start_positions=plan.start_positions,
    )
    with pytest.raises(TrajectoryRejected, match="time_strictly_increasing"):
        bad.validated()


def test_gripper_closure_scales_fills_and_clips():
    from msg_adapters.joint_state import gripper_closure

    out = gripper_closure([np.nan, 0.0, 0.4, np.nan, 0.8, 0.9])
    np.testing.assert_allclose(out, [0.0, 0.0, 0.5, 0.5, 1.0, 1.0])


def test_status_report_to_diagnostic_status_and_back():
    from msg_adapters.diagnostics import (
        diagnostic_array_msg,
        diagnostic_to_dict,
        report_to_diagnostic,
    )

    report = {"node": "dmp_node", "level": "warn", "state": "planned", "message": "late frame",
              "errors": np.int64(2), "gain": np.float64(-0.8), "frame": [0.1, np.float64(0.2)],
              "features": {"task_label": "open"}, "ok": True, "last": None}
    status = report_to_diagnostic(report, "robot/dmp_node", "gen3")
    assert status.level == bytes([1])  # WARN
    back = diagnostic_to_dict(status)
    assert back == {
        "name": "robot/dmp_node", "hardware_id": "gen3", "level": "warn", "message": "late frame",
        "values": {"state": "planned", "errors": "2", "gain": "-0.8", "frame": "[0.1, 0.2]",
                   "features": '{"task_label": "open"}', "ok": "True", "last": ""},
    }
    assert [kv.key for kv in status.values][0] == "state"
    assert diagnostic_to_dict(report_to_diagnostic({**report, "level": "error"}, "n"))[
        "level"] == "error"
    assert diagnostic_to_dict(report_to_diagnostic({"level": "info", "message": "m"}, "n"))[
        "level"] == "info"
    array = diagnostic_array_msg([status], stamp_ns=1_700_000_000_250_000_000)
    restored = deserialize_message(serialize_message(array), type(array))
    assert (restored.header.stamp.sec, restored.header.stamp.nanosec) == (1_700_000_000,
                                                                          250_000_000)
    assert diagnostic_to_dict(restored.status[0]) == back


# ----------------------------------------------------------------------------- PointCloud2


def test_point_cloud_round_trip_through_cdr_and_rosbags():
    from msg_adapters.point_cloud import cloud_to_points, points_to_cloud

    points = np.random.default_rng(0).uniform(-1.0, 1.0, (100, 3))
    for msg in both(points_to_cloud(points, frame_id="base_link", stamp_ns=1_234_567_891)):
        stamp, frame_id, back = cloud_to_points(msg)
        assert (stamp, frame_id) == (1_234_567_891, "base_link")
        np.testing.assert_allclose(back, points, atol=1e-6)  # float32 on the wire
    rosbags_msg = points_to_cloud(points, frame_id="base_link", types=rosbags_factory())
    np.testing.assert_allclose(cloud_to_points(rosbags_msg)[2], points, atol=1e-6)


def test_point_cloud_with_other_fields_big_endian_doubles_and_rows_is_read():
    from msg_adapters.point_cloud import cloud_to_points

    points = np.array([[1.0, 2.0, 3.0], [np.nan, 0.0, 0.0], [4.0, 5.0, 6.0], [7.0, 8.0, 9.0]])
    # x, y, z as big-endian float64 after a 4-byte intensity, 32-byte points, 2 rows of 2
    raw = b"".join(struct.pack(">f", 0.5) + struct.pack(">ddd", *p) + b"\0" * 4 for p in points)
    cls = rclpy_message_class("sensor_msgs/msg/PointCloud2")
    field = rclpy_message_class("sensor_msgs/msg/PointField")
    msg = cls(height=2, width=2, point_step=32, row_step=64, is_bigendian=True, data=raw,
              fields=[field(name="intensity", offset=0, datatype=7, count=1)]
              + [field(name=n, offset=4 + 8 * i, datatype=8, count=1)
                 for i, n in enumerate("xyz")])
    _, _, back = cloud_to_points(msg)
    np.testing.assert_array_equal(back, points[[0, 2, 3]])  # the NaN point is dropped
    msg.fields = msg.fields[:3]
    with pytest.raises(ValueError, match="no field"):
        cloud_to_points(msg)
    msg.fields = [field(name=n, offset=4 + 8 * i, datatype=2, count=1) for i, n in enumerate("xyz")]
    with pytest.raises(ValueError, match="datatype"):
        cloud_to_points(msg)


def test_task_state_becomes_joint_state_poses_wrenches_and_contacts():
    import json

    from msg_adapters.task_state import task_state_messages
    from tref6_ros.sim.physics.fragment import Contact, TaskState

    state = TaskState(12.5, joints={"door_hinge": 1.1, "door_latch": 0.02},
                      poses={"peg_cube": (np.array([0.4, -0.2, 0.05]),
                                          np.array([0.0, 0.0, 0.3826834, 0.9238795]))},
                      forces={"wiping_sponge": np.array([0.1, -0.2, 7.5])},
                      contacts=(Contact("wiping_sponge_geom", "wiping_board", 7.5),))
    msgs = task_state_messages(state, stamp_ns=12_500_000_000)
    assert list(msgs.joints.name) == ["door_hinge", "door_latch"]
    assert list(msgs.joints.position) == pytest.approx([1.1, 0.02])
    pose = msgs.poses["peg_cube"]
    assert pose.header.frame_id == "base_link" and pose.header.stamp.sec == 12
    assert (pose.pose.position.x, pose.pose.orientation.w) == pytest.approx((0.4, 0.9238795))
    assert msgs.forces["wiping_sponge"].wrench.force.z == pytest.approx(7.5)
    assert json.loads(msgs.contacts.data)["contacts"] == [
        {"geom1": "wiping_sponge_geom", "geom2": "wiping_board", "force": 7.5}]
