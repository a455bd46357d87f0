"""record_node without ~/start (auto_record), its default output folder, its refusals on status.

auto_record is what `ros2 launch tref6_ros tref6.launch.py mode:=demo` relies on: replay_node
plays a demonstration once and record_node records it from the first joint state to the
replay's 'done', by itself. Joint states outside the joint limits stay out of the path.
"""

import json

import numpy as np
import pytest
from ros_helpers import NodeProcess, make_demo_bag, status_of, wait_until
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from msg_adapters.joint_state import ARM_JOINTS, joint_state_msg
from tref6_ros.bags import BagReader
from tref6_ros.nodes.node_support import DEFAULT_QOS, STATUS_QOS


def statuses(inbox):
    return [status_of(m) for m in inbox.snapshot()]


def test_auto_record_records_one_replayed_demonstration_without_start(graph, tmp_path):
    bag = make_demo_bag(tmp_path / "src" / "demo", duration=2.0)
    with BagReader(bag["path"]) as reader:
        in_bag = reader.topics["/joint_states"].count
    out = tmp_path / "demos"
    status = graph.subscribe("/record_node/status", String, STATUS_QOS)
    recorder = NodeProcess("record_node", {"output_dir": str(out), "auto_record": True,
                                           "auto_stop_topic": "/replay_auto/status",
                                           "auto_stop_idle": 30.0})
    try:
        assert recorder.wait_for_output("auto_record starts recording"), recorder.output()
        replay = NodeProcess("replay_node", {
            "bag_path": str(bag["path"]), "loop": False, "start_delay": 0.5,
            "topics": "/joint_states,/camera/color/image_raw,/camera/color/camera_info",
            "wait_for_subscribers": True}, ros_args=["-r", "__node:=replay_auto"])
        try:
            assert wait_until(lambda: any(s["state"] == "stopped" for s in statuses(status)),
                              60.0), recorder.output() + replay.output()
        finally:
            assert replay.stop() == 0
        (stopped,) = [s for s in statuses(status) if s["state"] == "stopped"]
        assert "reported 'done'" in recorder.output()  # the replay's end, not the idle timeout
        assert stopped["counts"]["/joint_states"] == in_bag >= 150
        assert stopped["path_poses"] == in_bag and stopped["out_of_limit_joint_states"] == 0
        # One demonstration: joint states after it start no second recording.
        pub = graph.publisher("/joint_states", JointState, DEFAULT_QOS)
        assert graph.wait_for_subscriber(pub)
        for _ in range(5):
            pub.publish(joint_state_msg(list(ARM_JOINTS), np.zeros(7)))
        assert not wait_until(lambda: len(list(out.iterdir())) > 1, 2.0)
        assert not any(s["state"] == "recording" and "recording to" in s["message"]
                       for s in statuses(status)[-3:])
    finally:
        assert recorder.stop() == 0


@pytest.fixture
def home_recorder(tmp_path):
    """record_node with the default output_dir, HOME in the test's folder."""
    proc = NodeProcess("record_node", env={"HOME": str(tmp_path)})
    yield proc, tmp_path
    proc.stop()


def test_default_folder_and_out_of_limit_joint_states(graph, home_recorder):
    proc, home = home_recorder
    status = graph.subscribe("/record_node/status", String, STATUS_QOS)
    assert proc.wait_for_output("ready: call ~/start"), proc.output()
    started = graph.trigger("/record_node/start")
    assert started is not None and started.success, proc.output()
    pub = graph.publisher("/joint_states", JointState, DEFAULT_QOS)
    assert graph.wait_for_subscriber(pub, count=1)
    q = np.array([0.0, 0.26, 3.14, -2.27, 0.0, 0.96, 1.57])
    far = q.copy()
    far[1] = 5.0  # joint_2, limits about +-2.41 rad
    for k in range(23):
        pub.publish(joint_state_msg(list(ARM_JOINTS), far if k % 8 == 7 else q))
    assert wait_until(lambda: any("outside the joint limits" in s["message"]
                                  for s in statuses(status)), 10.0), proc.output()
    stopped = graph.trigger("/record_node/stop")
    assert stopped is not None and stopped.success, proc.output()
    summary = json.loads(stopped.message)
    assert summary["out_of_limit_joint_states"] == 2
    assert summary["counts"]["/joint_states"] == 23 and summary["path_poses"] == 21
    warn = next(s for s in statuses(status) if "outside the joint limits" in s["message"])
    assert warn["level"] == "warn" and "joint_2 = 5.0000 rad" in warn["message"]
    bag = home / ".ros" / "tref6" / "demos"
    (recorded,) = list(bag.iterdir())
    assert summary["bag"] == str(recorded) and (recorded / "metadata.yaml").is_file()


def test_a_failed_start_is_reported_on_status_and_in_the_log(graph, tmp_path):
    blocker = tmp_path / "not_a_folder"
    blocker.write_text("a file where the output folder should be")
    proc = NodeProcess("record_node", {"output_dir": str(blocker / "demos")})
    try:
        status = graph.subscribe("/record_node/status", String, STATUS_QOS)
        assert proc.wait_for_output("ready: call ~/start"), proc.output()
        reply = graph.trigger("/record_node/start")
        assert reply is not None and not reply.success and "~/start failed" in reply.message
        assert wait_until(lambda: any(s["level"] == "error" and "~/start failed" in s["message"]
                                      for s in statuses(status)), 10.0)
        assert proc.wait_for_output("~/start failed: cannot open a bag under"), proc.output()
        assert proc.alive()
    finally:
        assert proc.stop() == 0
