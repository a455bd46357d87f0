"""tref6_ros.bags: MCAP round trips and clear errors (no ROS graph; rosbags + the mcap reader)."""

import numpy as np
import pytest
import yaml
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.interfaces import QosDurability, QosReliability
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from msg_adapters.image import image_to_numpy, numpy_to_image
from msg_adapters.joint_state import ARM_JOINTS, joint_state_msg, joint_state_to_arrays
from msg_adapters.path import arrays_to_path, path_to_arrays
from msg_adapters.types import rosbags_factory
from tref6_ros.bags import (
    BagCorruptError,
    BagError,
    BagNotFoundError,
    BagReader,
    BagWriter,
    MissingTopicError,
    UnknownMessageTypeError,
    read_topic,
)

T0 = 1_700_000_000_000_000_000
F = rosbags_factory()


@pytest.fixture
def demo_bag(tmp_path):
    """A bag with joint states at 100 Hz, images at 10 Hz and one latched path."""
    path = tmp_path / "demo"
    with BagWriter(path) as w:
        w.add_topic("/joint_states", "sensor_msgs/msg/JointState")
        w.add_topic("/camera/color/image_raw", "sensor_msgs/msg/Image", "sensor")
        w.add_topic("/tref6/demo/path", "nav_msgs/msg/Path", "latched")
        for i in range(50):
            t = T0 + i * 10_000_000
            w.write(
                "/joint_states",
                t,
                joint_state_msg(ARM_JOINTS, np.full(7, i * 0.01), stamp_ns=t, types=F),
            )
            if i % 10 == 0:
                pixels = np.full((12, 16, 3), i, np.uint8)
                w.write(
                    "/camera/color/image_raw",
                    t,
                    numpy_to_image(
                        pixels, "rgb8", frame_id="camera_color_frame", stamp_ns=t, types=F
                    ),
                )
        positions = np.column_stack([np.linspace(0, 1, 20), np.zeros(20), np.ones(20)])
        w.write(
            "/tref6/demo/path",
            T0 + 500_000_000,
            arrays_to_path(positions, times=np.arange(20) * 0.1, types=F),
        )
    return path


def test_round_trip_topics_counts_qos_and_content(demo_bag):
    with BagReader(demo_bag) as r:
        topics = r.topics
        assert {t: (s.msgtype, s.count) for t, s in topics.items()} == {
            "/joint_states": ("sensor_msgs/msg/JointState", 50),
            "/camera/color/image_raw": ("sensor_msgs/msg/Image", 5),
            "/tref6/demo/path": ("nav_msgs/msg/Path", 1),
        }
        assert topics["/tref6/demo/path"].qos[0].durability == QosDurability.TRANSIENT_LOCAL
        assert topics["/camera/color/image_raw"].qos[0].reliability == QosReliability.BEST_EFFORT
        assert r.message_count == 56
        assert r.start_ns == T0
        assert r.duration == pytest.approx(0.5)
        stamps = [m.timestamp for m in r.messages()]
        assert stamps == sorted(stamps)
        joints = [m for m in r.messages(["/joint_states"])]
        assert len(joints) == 50
        np.testing.assert_allclose(joint_state_to_arrays(joints[7].msg).positions, 0.07)
        images = r.read_topic("/camera/color/image_raw")
        assert image_to_numpy(images[2].msg)[0, 0, 0] == 20
        window = list(r.messages(start_ns=T0 + 100_000_000, stop_ns=T0 + 200_000_000))
        assert [m.topic for m in window].count("/joint_states") == 10
    with BagReader(next(demo_bag.glob("*.mcap"))) as bare:  # the .mcap file alone also reads
        assert bare.message_count == 56 and len(list(bare.messages())) == 56
    only_path = read_topic(demo_bag, "/tref6/demo/path")
    np.testing.assert_allclose(path_to_arrays(only_path[0].msg).positions[-1], [1.0, 0.0, 1.0])


def test_raw_bytes_are_rclpy_cdr(demo_bag):
    from sensor_msgs.msg import Image, JointState

    with BagReader(demo_bag) as r:
        raw = [m for m in r.messages(["/camera/color/image_raw"], decode=False)]
        assert raw[0].msg is None
        img = deserialize_message(raw[1].data, Image)
        assert (img.width, img.height, img.encoding) == (16, 12, "rgb8")
        js = deserialize_message(r.read_topic("/joint_states")[3].data, JointState)
        assert list(js.name) == list(ARM_JOINTS)


def test_rclpy_serialised_messages_are_decoded(tmp_path):
    """rclpy pads some messages (empty trailing sequences): the reader still decodes them."""
    msg = joint_state_msg(ARM_JOINTS, np.arange(7.0), stamp=1.0)  # empty velocity and effort
    with BagWriter(tmp_path / "raw") as w:
        w.add_topic("/joint_states", "sensor_msgs/msg/JointState")
        w.write_raw("/joint_states", T0, serialize_message(msg))
    back = read_topic(tmp_path / "raw", "/joint_states")[0].msg
    np.testing.assert_allclose(back.position, np.arange(7.0))


def test_bag_is_standard_rosbag2_mcap(demo_bag):
    from mcap.reader import make_reader

    meta = yaml.safe_load((demo_bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9
    assert meta["storage_identifier"] == "mcap"
    assert meta["message_count"] == 56
    with open(demo_bag / meta["relative_file_paths"][0], "rb") as stream:
        summary = make_reader(stream).get_summary()
    schemas = {s.name for s in summary.schemas.values()}
    assert schemas == {"sensor_msgs/msg/JointState", "sensor_msgs/msg/Image", "nav_msgs/msg/Path"}
    assert {c.message_encoding for c in summary.channels.values()} == {"cdr"}
    assert sum(summary.statistics.channel_message_counts.values()) == 56


def test_missing_bag(tmp_path):
    with pytest.raises(BagNotFoundError, match="does not exist") as info:
        BagReader(tmp_path / "nowhere")
    assert isinstance(info.value, ValueError) and isinstance(info.value, FileNotFoundError)


def test_directory_without_metadata(tmp_path):
    (tmp_path / "half").mkdir()
    with pytest.raises(BagCorruptError, match="no metadata.yaml"):
        BagReader(tmp_path / "half")


@pytest.mark.parametrize("keep", [0.5, 0.97, 0.0])
def test_truncated_mcap(demo_bag, keep):
    mcap_file = next(demo_bag.glob("*.mcap"))
    data = mcap_file.read_bytes()
    mcap_file.write_bytes(data[: int(len(data) * keep)])
    with pytest.raises(BagCorruptError, match="cannot be read"):
        with BagReader(demo_bag) as r:
            list(r.messages())


def test_not_an_mcap_file(tmp_path):
    bogus = tmp_path / "bogus.mcap"
    bogus.write_bytes(b"definitely not mcap" * 10)
    with pytest.raises(BagCorruptError):
        BagReader(bogus)


def test_missing_topic_names_what_is_there(demo_bag):
    with BagReader(demo_bag) as r:
        with pytest.raises(
            MissingTopicError, match=r"lacks topic\(s\) \['/tref6/nope'\].*/joint_states"
        ):
            r.require(["/joint_states", "/tref6/nope"])
        with pytest.raises(MissingTopicError, match="holds nav_msgs/msg/Path, expected"):
            r.require(["/tref6/demo/path"], {"/tref6/demo/path": "geometry_msgs/msg/PoseArray"})
        with pytest.raises(MissingTopicError):
            list(r.messages(["/camera/depth/image_raw"]))


def _custom_bag(path, with_definition):
    store = get_typestore(Stores.EMPTY)
    store.register(get_types_from_msg("float64 x\nstring label", "tref6_test/msg/Blob"))
    blob = store.types["tref6_test/msg/Blob"](x=2.5, label="hello")
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        if with_definition:
            conn = w.add_connection("/blob", "tref6_test/msg/Blob", typestore=store)
        else:
            conn = w.add_connection(
                "/blob", "tref6_test/msg/Blob", msgdef="", rihs01="RIHS01_" + "0" * 64
            )
        w.write(conn, T0, bytes(store.serialize_cdr(blob, "tref6_test/msg/Blob")))


def test_unknown_type_without_definition(tmp_path):
    _custom_bag(tmp_path / "custom", with_definition=False)
    with BagReader(tmp_path / "custom") as r:
        assert r.topics["/blob"].msgtype == "tref6_test/msg/Blob"
        raw = list(r.messages(decode=False))  # raw access still works
        assert len(raw) == 1
        with pytest.raises(UnknownMessageTypeError, match="tref6_test/msg/Blob"):
            list(r.messages())


def test_custom_type_defined_in_the_bag_is_decoded(tmp_path):
    _custom_bag(tmp_path / "custom", with_definition=True)
    (msg,) = read_topic(tmp_path / "custom", "/blob")
    assert (msg.msg.x, msg.msg.label) == (2.5, "hello")


def test_writer_errors_and_keeps_data_on_failure(tmp_path):
    with pytest.raises(UnknownMessageTypeError, match="not a ROS 2 Jazzy type"):
        with BagWriter(tmp_path / "a") as w:
            w.add_topic("/x", "nonexistent_msgs/msg/Thing")
    with pytest.raises(BagError, match="already exists"):
        BagWriter(tmp_path / "a")
    with pytest.raises(BagError, match="not a rosbags message"):
        with BagWriter(tmp_path / "b") as w:
            w.write("/x", T0, object())
    with pytest.raises(RuntimeError, match="crash mid-recording"):
        with BagWriter(tmp_path / "c") as w:
            for i in range(3):
                w.write(
                    "/joint_states",
                    T0 + i,
                    joint_state_msg(ARM_JOINTS, np.zeros(7), stamp_ns=T0 + i, types=F),
                )
            raise RuntimeError("crash mid-recording")
    assert len(read_topic(tmp_path / "c", "/joint_states")) == 3
