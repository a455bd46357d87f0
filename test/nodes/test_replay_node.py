"""replay_node as a separate process: a test bag's messages arrive with their types and stamps."""

import json
import os
import shutil
import subprocess
import sys
import time

import numpy as np
import pytest
from nav_msgs.msg import Path
from ros_helpers import (
    RECORDER_QOS,
    REPO,
    NodeProcess,
    make_demo_bag,
    node_env,
    params_file,
    status_of,
    wait_until,
)
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, CompressedImage, Image, JointState
from std_msgs.msg import String

from msg_adapters.compressed import compressed_depth_to_metres
from msg_adapters.image import image_to_numpy
from msg_adapters.joint_state import joint_state_to_arrays
from msg_adapters.time import to_nanoseconds
from tref6_ros.nodes.node_support import DEFAULT_QOS, LATCHED_QOS, SENSOR_QOS, STATUS_QOS

TOPICS = {
    "/joint_states": (JointState, RECORDER_QOS),
    "/camera/color/image_raw": (Image, SENSOR_QOS),
    "/camera/color/camera_info": (CameraInfo, SENSOR_QOS),
    "/camera/depth/image_raw/compressedDepth": (CompressedImage, SENSOR_QOS),
    "/tref6/demo/path": (Path, LATCHED_QOS),
}


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    return make_demo_bag(tmp_path_factory.mktemp("replay") / "demo", duration=2.0)


def subscribe_all(graph, node_name):
    inboxes = {t: graph.subscribe(t, cls, qos) for t, (cls, qos) in TOPICS.items()}
    status = graph.subscribe(f"/{node_name}/status", String, STATUS_QOS)
    return inboxes, status


def finished(status, start=0):
    return status.wait_for(lambda m: status_of(m)["state"] == "done", timeout=60, start=start)


def test_bag_messages_arrive_with_types_content_and_clock(graph, bag):
    inboxes, status = subscribe_all(graph, "replay_node")
    clock = graph.subscribe("/clock", Clock, DEFAULT_QOS)
    node = NodeProcess(
        "replay_node",
        {
            "bag_path": str(bag["path"]),
            "publish_clock": True,
            "start_delay": 0.2,
            "wait_for_subscribers": True,
        },
    )
    try:
        done = finished(status)
        assert done is not None, node.output()
        report = status_of(done)
        assert report["messages"] == bag["joint_count"] + 3 * bag["frames"] + 1
        # Reliable joint states arrive in order, mapped by name, with their recorded stamps.
        # (The replaying writer keeps 10, as recorded: a few may still go on a loaded machine.)
        n = bag["joint_count"]
        assert inboxes["/joint_states"].wait_count(int(0.9 * n)), node.output()
        joints = inboxes["/joint_states"].snapshot()
        stamps = np.array([to_nanoseconds(m.header.stamp) for m in joints]) - bag["t0_ns"]
        index = np.searchsorted(np.round(bag["times"] * 1e9), stamps)
        assert np.all(np.diff(index) > 0)
        np.testing.assert_array_equal(stamps, np.round(bag["times"][index] * 1e9))
        q = np.array([joint_state_to_arrays(m).positions for m in joints])
        np.testing.assert_allclose(q, bag["joints"][index])
        # Best-effort camera streams: delivery is checked, not completeness.
        images = inboxes["/camera/color/image_raw"].snapshot()
        assert len(images) >= bag["frames"] // 2
        first = [int(image_to_numpy(m)[0, 0, 0]) for m in images]
        assert first == sorted(first) and set(first) <= set(range(bag["frames"]))
        assert inboxes["/camera/color/camera_info"].wait_count(1)
        assert inboxes["/camera/depth/image_raw/compressedDepth"].wait_count(1)
        depth = compressed_depth_to_metres(
            inboxes["/camera/depth/image_raw/compressedDepth"].snapshot()[0]
        )
        assert np.nanmax(np.abs(depth - 0.8)) < 1e-3
        # /clock carries bag time.
        assert clock.wait_count(1)
        ticks = [to_nanoseconds(c.clock) for c in clock.snapshot()]
        assert all(bag["t0_ns"] <= t <= bag["t0_ns"] + 2_000_000_000 for t in ticks)
        # Real time: the pass cannot finish before the recorded duration (a lower bound).
        assert report["seconds"] >= bag["duration"] * 0.98
        # The latched path reaches a subscriber that joins after playback ended.
        late = graph.subscribe("/tref6/demo/path", Path, LATCHED_QOS)
        got = late.wait_for()
        assert got is not None and len(got.poses) == 10
    finally:
        assert node.stop() == 0
    assert "Traceback" not in node.output()


def test_topic_filter_offset_and_faster_than_real_time(graph, bag):
    inboxes, status = subscribe_all(graph, "replay_fast")
    node = NodeProcess(
        "replay_node",
        {
            "bag_path": str(bag["path"]),
            "topics": "/joint_states",
            "start_offset": 1.0,
            "rate": 10.0,
            "start_delay": 0.2,
            "wait_for_subscribers": True,
        },
        ros_args=["-r", "__node:=replay_fast"],
    )
    try:
        done = finished(status)
        assert done is not None, node.output()
        report = status_of(done)
        expected = int(np.sum(bag["times"] >= 1.0))
        assert report["messages"] == expected
        # A burst of 1000 msg/s may overrun a loaded subscriber (KEEP_LAST): check what arrived.
        assert inboxes["/joint_states"].wait_count(1)
        got = [
            to_nanoseconds(m.header.stamp) - bag["t0_ns"]
            for m in inboxes["/joint_states"].snapshot()
        ]
        assert min(got) >= 1_000_000_000 and got == sorted(got)
        assert inboxes["/camera/color/image_raw"].snapshot() == []
        # Ten times real time: 1 s of bag is scheduled over 0.1 s; far below 1 s even when loaded.
        assert report["seconds"] < 1.0
        assert report["rate"] == 10.0
    finally:
        assert node.stop() == 0


def test_bad_bag_is_reported_then_play_service_with_slow_rate(graph, bag, tmp_path):
    _, status = subscribe_all(graph, "replay_slow")
    (tmp_path / "notabag").mkdir()
    node = NodeProcess(
        "replay_node",
        {"bag_path": str(tmp_path / "notabag")},
        ros_args=["-r", "__node:=replay_slow"],
    )
    try:
        err = status.wait_for(lambda m: status_of(m)["state"] == "error")
        assert err is not None, node.output()
        assert "no metadata.yaml" in status_of(err)["message"]
        assert node.alive()
        results = graph.set_parameters(
            "/replay_slow",
            {"bag_path": str(bag["path"]), "rate": 2.0, "start_offset": 1.5, "start_delay": 0.0},
        )
        assert all(r.successful for r in results)
        (bad,) = graph.set_parameters("/replay_slow", {"rate": -1.0})
        assert not bad.successful and "out of range" in bad.reason
        start = len(status.snapshot())
        response = graph.trigger("/replay_slow/play")
        assert response is not None and response.success, response
        done = finished(status, start=start)
        assert done is not None, node.output()
        report = status_of(done)
        assert report["messages"] > 0
        # rate 2 over the last 0.5 s of the bag: at least 0.25 s (a lower bound, load-proof).
        assert report["seconds"] >= 0.24
    finally:
        assert node.stop() == 0


def test_a_chunk_failing_its_crc_is_named_and_skipped(graph, bag, tmp_path):
    from mcap.reader import make_reader

    from tref6_ros.bags import BagReader

    damaged = tmp_path / "damaged"
    shutil.copytree(bag["path"], damaged)
    (mcap_file,) = damaged.glob("*.mcap")
    with open(mcap_file, "rb") as f:
        chunks = sorted(make_reader(f).get_summary().chunk_indexes,
                        key=lambda c: c.chunk_start_offset)
    assert len(chunks) >= 3
    bad = chunks[1]
    with open(mcap_file, "r+b") as f:  # 4 KiB of garbage in the middle of chunk 1
        f.seek(bad.chunk_start_offset + bad.chunk_length // 2)
        f.write(bytes(range(256)) * 16)
    with BagReader(damaged) as reader:
        intact = sum(1 for _ in reader.messages(decode=False))
    total = bag["joint_count"] + 3 * bag["frames"] + 1
    assert 0 < intact < total
    inboxes, status = subscribe_all(graph, "replay_damaged")
    node = NodeProcess(
        "replay_node",
        # Wait for the test's subscriptions (in a long run the new node discovered them only
        # after its matching wait had agreed on none), then a 2 s match settle: the test's
        # reader can match the writer after the writer matched it (discovery is asymmetric).
        {"bag_path": str(damaged), "rate": 0.0, "start_delay": 0.2, "match_settle": 2.0,
         "wait_for_subscribers": True, "subscriber_timeout": 30.0},
        ros_args=["-r", "__node:=replay_damaged"],
    )
    try:
        warning = status.wait_for(lambda m: status_of(m)["level"] == "warn"
                                  and "CRC" in status_of(m)["message"])
        assert warning is not None, node.output()
        assert f"chunk 1 of {mcap_file.name}" in status_of(warning)["message"]
        assert f"byte {bad.chunk_start_offset}" in status_of(warning)["message"]
        done = finished(status)
        assert done is not None, node.output()
        assert status_of(done)["messages"] == intact  # the damaged chunk's were not played
        # No joint state from inside the damaged chunk's time span arrived (its first and last
        # stamps are shared with messages of the chunks around it).
        wait_until(lambda: len(inboxes["/joint_states"].snapshot()) >= 0.9 * bag["joint_count"]
                   * intact / total, 10.0)
        stamps = [to_nanoseconds(m.header.stamp) for m in inboxes["/joint_states"].snapshot()]
        assert stamps and not any(
            bad.message_start_time < t < bad.message_end_time for t in stamps)
    finally:
        assert node.stop() == 0
    assert "Traceback" not in node.output()


def test_params_file_loads(graph):
    node = NodeProcess(
        "replay_node", ros_args=["--params-file", params_file("replay_node")]
    )
    try:
        values = graph.get_parameters(
            "/replay_node", ["rate", "loop", "topics", "start_delay", "restamp", "match_timeout"]
        )
        assert values == {
            "rate": 1.0,
            "loop": False,
            "topics": "",
            "start_delay": 1.0,
            "restamp": False,
            "match_timeout": 5.0,
        }
        assert wait_until(lambda: "no bag_path set" in node.output())
    finally:
        assert node.stop() == 0


def test_loop_plays_the_bag_again(graph, bag):
    status = graph.subscribe("/replay_loop/status", String, STATUS_QOS)
    node = NodeProcess(
        "replay_node",
        {
            "bag_path": str(bag["path"]),
            "loop": True,
            "rate": 0.0,
            "start_delay": 0.0,
            "status_period": 0.05,
        },
        ros_args=["-r", "__node:=replay_loop"],
    )
    try:
        looped = status.wait_for(lambda m: status_of(m).get("passes", 0) >= 3)
        assert looped is not None, node.output()
        report = status_of(looped)
        assert report["state"] == "looping"
        assert report["messages"] == bag["joint_count"] + 3 * bag["frames"] + 1  # per pass
    finally:
        assert node.stop() == 0


LISTENER = """
import json, sys, time
sys.path.insert(0, sys.argv[1])
from ros_helpers import RECORDER_QOS, GraphClient
from sensor_msgs.msg import JointState
from msg_adapters.time import to_nanoseconds
client = GraphClient("replay_listener")
inbox = client.subscribe("/joint_states", JointState, RECORDER_QOS)
import os
print("subscribed", os.environ.get("ROS_DOMAIN_ID"), flush=True)
inbox.wait_count(int(sys.argv[2]), timeout=float(sys.argv[3]))
time.sleep(0.5)
print(json.dumps([to_nanoseconds(m.header.stamp) for m in inbox.snapshot()]), flush=True)
client.close()
"""


def test_second_subscriber_gets_the_first_message(graph, bag):
    # Two subscribers in two processes (as joint-state consumers and record_node are): both
    # must be matched before the first message is published.
    n = bag["joint_count"]
    listener = subprocess.Popen(
        [sys.executable, "-c", LISTENER, str(REPO / "test"), str(n), "40"],
        stdout=subprocess.PIPE,
        text=True,
        env=node_env(),
    )
    line = listener.stdout.readline().split()
    assert line == ["subscribed", os.environ["ROS_DOMAIN_ID"]], line
    first = graph.subscribe("/joint_states", JointState, RECORDER_QOS)
    status = graph.subscribe("/replay_match/status", String, STATUS_QOS)
    # As in the pipeline: the node is up (peers discovered) and ~/play creates the publishers.
    node = NodeProcess(
        "replay_node",
        {
            "bag_path": str(bag["path"]),
            "topics": "/joint_states",
            "rate": 1.0,
            "start_delay": 0.0,
            "autostart": False,
            # The writer sees a match before the listener's reader has matched it (DDS
            # discovery is asymmetric); on a loaded 2-core machine the reader side lagged
            # more than the default 0.5 s settle and missed 1.5 s of messages.
            "match_settle": 2.0,
        },
        ros_args=["-r", "__node:=replay_match"],
    )
    try:
        response = graph.trigger("/replay_match/play")
        assert response is not None and response.success, node.output()
        done = finished(status)
        assert done is not None, node.output()
        matched = status.wait_for(lambda m: "all subscriptions matched" in status_of(m)["message"])
        assert matched is not None, node.output()
        assert status_of(matched)["matched"]["/joint_states"] >= 2, node.output()
        out, _ = listener.communicate(timeout=60)
        for stamps in (json.loads(out), [to_nanoseconds(m.header.stamp) for m in first.snapshot()]):
            # Both matched before the first message: it arrives, and (reliable, real time) all do.
            assert stamps[0] == bag["t0_ns"], (stamps[:3], node.output())
            assert len(stamps) == n and stamps == sorted(stamps), (len(stamps), node.output())
    finally:
        assert node.stop() == 0
        if listener.poll() is None:
            listener.kill()


def test_restamp_moves_header_stamps_by_one_offset(graph, bag):
    inboxes, status = subscribe_all(graph, "replay_restamp")
    before = time.time_ns()
    node = NodeProcess(
        "replay_node",
        {
            "bag_path": str(bag["path"]),
            "restamp": True,
            "start_delay": 0.2,
            "wait_for_subscribers": True,
        },
        ros_args=["-r", "__node:=replay_restamp"],
    )
    try:
        done = finished(status)
        assert done is not None, node.output()
        after = time.time_ns()
        assert inboxes["/joint_states"].wait_count(int(0.9 * bag["joint_count"]))
        images = inboxes["/camera/color/image_raw"].snapshot()
        assert images, node.output()
        frame_ns = np.round(bag["times"][::10] * 1e9).astype(np.int64) + bag["t0_ns"]
        # Colour frame k (pixel (0, 0) = k) was recorded at frame_ns[k]: that fixes the offset.
        offsets = {
            to_nanoseconds(m.header.stamp) - frame_ns[int(image_to_numpy(m)[0, 0, 0])]
            for m in images
        }
        assert len(offsets) == 1
        (offset,) = offsets
        # The new stamps are the wall clock of this run, not 2023's recording.
        assert before - bag["t0_ns"] < offset < after - bag["t0_ns"]
        joint_ns = np.round(bag["times"] * 1e9).astype(np.int64) + bag["t0_ns"]
        joints = [
            to_nanoseconds(m.header.stamp) - offset for m in inboxes["/joint_states"].snapshot()
        ]
        assert set(joints) <= set(joint_ns.tolist())
        # Equal recorded stamps stay equal: camera info and depth share the colour frames' stamps.
        image_stamps = {to_nanoseconds(m.header.stamp) for m in images}
        for topic in ("/camera/color/camera_info", "/camera/depth/image_raw/compressedDepth"):
            assert inboxes[topic].wait_count(1)
            stamps = {to_nanoseconds(m.header.stamp) for m in inboxes[topic].snapshot()}
            assert stamps <= set((frame_ns + offset).tolist())
            assert stamps & image_stamps
        # Content is unchanged by the round trip through deserialisation.
        q = np.array(
            [joint_state_to_arrays(m).positions for m in inboxes["/joint_states"].snapshot()]
        )
        index = np.searchsorted(joint_ns, joints)
        np.testing.assert_allclose(q, bag["joints"][index])
    finally:
        assert node.stop() == 0
    assert "Traceback" not in node.output()
