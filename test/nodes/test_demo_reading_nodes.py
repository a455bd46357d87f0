"""The ROS path reads a demonstration as the chain does (one reading, tref6_ros.skill.reading).

record_node records the joint states of the synthetic peg demonstration and publishes the path
(tool poses: the robot model's tool offset applied after forward kinematics) and the gripper
signal; infer_node fits the influence point on that path's task phase. With a NON-identity tool
offset (a TREF6_CONFIG_DIR copy of config/ whose robot.yaml says so) its point is the one
``chain.demo_influence`` (what ``chain.learn_demo`` fits) gives on the same demonstration, and
not the one of the end_effector_link path.
"""

import shutil
import time

import numpy as np
import pytest
from geometry_msgs.msg import PointStamped
from nav_msgs.msg import Path
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from ros_helpers import REPO, NodeProcess, node_env
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from msg_adapters.joint_state import ARM_JOINTS, joint_state_msg
from msg_adapters.path import path_to_arrays, point_stamped_to_array
from msg_adapters.skill_io import gripper_signal_to_array, path_to_demonstration
from tref6_ros.nodes.node_support import LATCHED_QOS
from tref6_ros.pipeline.chain import demo_influence
from tref6_ros.robot import EE_FRAME, TOOL_FRAME, Gen3
from tref6_ros.sim.demos import make_demo
from tref6_ros.skill import Demonstration

T0_NS = 1_700_000_000_000_000_000
OFFSET_XYZ = [0.01, -0.02, 0.12]  # m, a gripper's grasp point ahead of end_effector_link
OFFSET_QUAT = Rotation.from_euler("z", 0.4).as_quat().tolist()
BURST_QOS = QoSProfile(depth=5000, history=HistoryPolicy.KEEP_LAST,
                       reliability=ReliabilityPolicy.RELIABLE)


@pytest.fixture(scope="module")
def config_dir(tmp_path_factory):
    """config/ with a tool offset in robot.yaml."""
    target = tmp_path_factory.mktemp("tool_offset_config")
    shutil.copytree(REPO / "config", target, dirs_exist_ok=True)
    robot = target / "robot.yaml"
    text = robot.read_text()
    identity = "  xyz: [0.0, 0.0, 0.0]          # m\n  quat_xyzw: [0.0, 0.0, 0.0, 1.0]\n"
    assert identity in text
    robot.write_text(text.replace(identity, f"  xyz: {OFFSET_XYZ}\n  quat_xyzw: {OFFSET_QUAT}\n"))
    return target


@pytest.fixture(scope="module")
def nodes(config_dir, tmp_path_factory):
    env = node_env({"TREF6_CONFIG_DIR": str(config_dir)})
    out = tmp_path_factory.mktemp("demos")
    recorder = NodeProcess("record_node", {"output_dir": str(out), "record_camera": False},
                           env=env)
    infer = NodeProcess("infer_node", env=env)
    yield recorder, infer
    recorder.stop()
    infer.stop()


def test_record_then_infer_gives_the_chain_s_point_with_a_tool_offset(graph, nodes):
    recorder, infer = nodes
    recording = make_demo("peg", "demo", seed=0)
    q = recording.joint_state_positions()  # the arm's joints, then the gripper's
    names = [*ARM_JOINTS, recording.gripper_joint]
    pub = graph.publisher("/joint_states", JointState, BURST_QOS)
    path_inbox = graph.subscribe("/tref6/demo/path", Path, LATCHED_QOS)
    grip_inbox = graph.subscribe("/tref6/demo/gripper", Float64MultiArray, LATCHED_QOS)
    points = graph.subscribe("/tref6/influence_point", PointStamped, LATCHED_QOS)
    assert graph.wait_for_subscriber(pub), recorder.output()
    started = graph.trigger("/record_node/start")
    assert started is not None and started.success, recorder.output()
    for k, t in enumerate(recording.times):
        stamp = T0_NS + int(round(t * 1e9))
        pub.publish(joint_state_msg(names, q[k], stamp_ns=stamp))
        # ~400 Hz: record_node's joint-state queue (200) then holds 0.5 s of a stall on a
        # loaded machine (at 2 kHz it lost 24 of 1486 once).
        time.sleep(0.0025)
    time.sleep(0.5)
    stopped = graph.trigger("/record_node/stop")
    assert stopped is not None and stopped.success, recorder.output()
    path_msg, grip_msg = path_inbox.wait_for(), grip_inbox.wait_for()
    assert path_msg is not None and grip_msg is not None, recorder.output()
    assert len(path_msg.poses) == len(q), "record_node missed joint states"
    assert points.wait_for() is not None, infer.output()
    node_point = point_stamped_to_array(points.snapshot()[-1])[1]

    # The published path is the tool's: end_effector_link's FK with the offset applied.
    tool = Gen3(tool_offset=np.r_[OFFSET_XYZ, OFFSET_QUAT])
    np.testing.assert_allclose(path_to_arrays(path_msg).positions,
                               tool.fk(recording.joint_positions, TOOL_FRAME)[:, :3, 3],
                               atol=1e-9)
    gripper = gripper_signal_to_array(grip_msg)
    demo, _ = path_to_demonstration(path_msg, gripper)
    chain_point = demo_influence(demo)[0].point
    np.testing.assert_allclose(node_point, chain_point, atol=1e-9)

    # Fitting the end_effector_link path instead would put the point elsewhere.
    ee = np.asarray(tool.fk(recording.joint_positions, EE_FRAME))
    ee_demo = Demonstration.from_matrices(demo.times, ee, gripper)
    assert np.linalg.norm(demo_influence(ee_demo)[0].point - node_point) > 0.01
