"""record_node as a separate process, fed by replay_node: start/stop writes a readable bag."""

import json

import numpy as np
import pytest
from nav_msgs.msg import Path
from ros_helpers import NodeProcess, make_demo_bag, status_of
from sensor_msgs.msg import CameraInfo, Image, JointState
from std_msgs.msg import Float64MultiArray, String

from msg_adapters.joint_state import ARM_JOINTS, joint_state_msg, joint_state_to_arrays
from msg_adapters.path import path_to_arrays
from tref6_ros.bags import BagReader
from tref6_ros.nodes.node_support import DEFAULT_QOS, LATCHED_QOS, STATUS_QOS


@pytest.fixture(scope="module")
def replay(tmp_path_factory):
    """The arm and camera stand-in: a 2 s demonstration bag played in a loop."""
    bag = make_demo_bag(tmp_path_factory.mktemp("record_src") / "demo", duration=2.0)
    raw = (
        "/joint_states,/camera/color/image_raw,/camera/color/camera_info,"
        "/camera/depth/image_raw/compressedDepth"
    )  # not the bag's path: record_node makes one
    proc = NodeProcess(
        "replay_node",
        {
            "bag_path": str(bag["path"]),
            "loop": True,
            "topics": raw,
            "start_delay": 0.5,
            "status_period": 100.0,
        },
    )
    yield bag
    proc.stop()


@pytest.fixture
def recorder(tmp_path):
    out = tmp_path / "demos"
    proc = NodeProcess("record_node", {"output_dir": str(out), "bag_prefix": "kinesthetic"})
    yield proc, out
    proc.stop()


def joint_states_seen(graph):
    return graph.subscribe("/joint_states", JointState, DEFAULT_QOS)


def test_start_stop_writes_a_readable_bag_with_the_end_effector_path(graph, replay, recorder):
    from tref6_ros.robot import Gen3

    proc, out = recorder
    seen = joint_states_seen(graph)
    assert seen.wait_count(20), "replay_node is not publishing"
    assert proc.wait_for_output("receiving /joint_states"), proc.output()
    refused = graph.trigger("/record_node/stop")
    assert refused is not None and not refused.success and "not recording" in refused.message
    started = graph.trigger("/record_node/start")
    assert started is not None and started.success, proc.output()
    again = graph.trigger("/record_node/start")
    assert not again.success and "already recording" in again.message
    # Inject malformed joint states: recorded as received, left out of the path.
    bad_pub = graph.publisher("/joint_states", JointState, DEFAULT_QOS)
    assert graph.wait_for_subscriber(bad_pub, count=2)  # this test's inbox and record_node
    for _ in range(3):
        bad_pub.publish(joint_state_msg(list(ARM_JOINTS[:5]), np.zeros(5)))
    n0 = len(seen.snapshot())
    assert seen.wait_count(n0 + 100)
    stopped = graph.trigger("/record_node/stop")
    assert stopped is not None and stopped.success, proc.output()
    summary = json.loads(stopped.message)
    assert summary["bad_joint_states"] == 3
    assert summary["path_poses"] == summary["counts"]["/joint_states"] - 3
    bag_dir = out / summary["bag"].split("/")[-1]
    assert bag_dir.name.startswith("kinesthetic_") and (bag_dir / "metadata.yaml").is_file()

    with BagReader(bag_dir) as reader:
        topics = reader.topics
        assert topics["/joint_states"].count == summary["counts"]["/joint_states"] >= 20
        assert topics["/camera/color/image_raw"].count >= 1
        assert topics["/camera/depth/image_raw/compressedDepth"].count >= 1
        assert topics["/tref6/demo/path"].count == 1
        assert topics["/tref6/demo/gripper"].count == 1
        joints = [m.msg for m in reader.messages(["/joint_states"])]
        (path_msg,) = [m.msg for m in reader.messages(["/tref6/demo/path"])]
    good = [joint_state_to_arrays(m).positions for m in joints if len(m.name) == 8]
    arrays = path_to_arrays(path_msg)
    assert arrays.frame_id == "base_link" and len(arrays.positions) == len(good)
    robot = Gen3()
    for k in (0, len(good) // 2, len(good) - 1):
        np.testing.assert_allclose(arrays.positions[k], robot.fk(good[k])[:3, 3], atol=1e-9)


def test_stop_publishes_the_latched_path_and_snapshot(graph, replay, recorder):
    proc, _ = recorder
    seen = joint_states_seen(graph)
    assert seen.wait_count(10)
    assert proc.wait_for_output("receiving /camera/color/camera_info"), proc.output()
    # The snapshot is the state current at ~/start: grab the latest frames the stand-in sent.
    assert graph.trigger("/record_node/start").success
    n0 = len(seen.snapshot())
    assert seen.wait_count(n0 + 50)
    assert graph.trigger("/record_node/stop").success
    late_path = graph.subscribe("/tref6/demo/path", Path, LATCHED_QOS)
    snap_js = graph.subscribe("/tref6/demo/snapshot/joint_states", JointState, LATCHED_QOS)
    snap_rgb = graph.subscribe("/tref6/demo/snapshot/color/image_raw", Image, LATCHED_QOS)
    snap_info = graph.subscribe("/tref6/demo/snapshot/color/camera_info", CameraInfo, LATCHED_QOS)
    late_gripper = graph.subscribe("/tref6/demo/gripper", Float64MultiArray, LATCHED_QOS)
    path_msg = late_path.wait_for()
    assert path_msg is not None and len(path_msg.poses) >= 10
    gripper = late_gripper.wait_for()
    assert gripper is not None and len(gripper.data) == len(path_msg.poses)
    assert np.all((np.asarray(gripper.data) >= 0.0) & (np.asarray(gripper.data) <= 1.0))
    js = snap_js.wait_for()
    assert js is not None
    q = joint_state_to_arrays(js).positions
    assert np.min(np.abs(replay["joints"] - q).max(axis=1)) < 1e-12  # a recorded state
    assert snap_rgb.wait_for() is not None and snap_info.wait_for() is not None
    assert snap_info.snapshot()[0].width == 320


def test_ctrl_c_while_recording_keeps_the_bag(graph, replay, recorder):
    proc, out = recorder
    status = graph.subscribe("/record_node/status", String, STATUS_QOS)
    seen = joint_states_seen(graph)
    assert seen.wait_count(10)
    assert proc.wait_for_output("receiving /joint_states"), proc.output()
    assert status.wait_count(1), proc.output()  # the last lines (STATUS_QOS keeps ten) are in
    start = len(status.snapshot())
    assert graph.trigger("/record_node/start").success
    assert status.wait_for(lambda m: status_of(m)["state"] == "recording", start=start)
    n0 = len(seen.snapshot())
    assert seen.wait_count(n0 + 50)
    assert proc.stop() == 0
    assert "Traceback" not in proc.output()
    (bag_dir,) = list(out.iterdir())
    with BagReader(bag_dir) as reader:
        assert reader.topics["/joint_states"].count >= 10
        assert reader.topics["/tref6/demo/path"].count == 1
