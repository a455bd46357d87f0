"""mujoco_sim_node over real DDS: the physical arm follows a trajectory, the JTC's rejections,
the gripper's refusal, the cameras' RGB-D and the evaluation topics.

One node for the module (it is slow to start): its own action and camera names, so that no
other module's node answers.
"""

import json

import numpy as np
import pytest
from ros_helpers import NodeProcess, stand_in_arm_io, status_of, wait_until
from sensor_msgs.msg import CameraInfo, Image, JointState
from std_msgs.msg import String

from msg_adapters.image import depth_to_metres
from msg_adapters.joint_state import GRIPPER_JOINT, joint_state_to_arrays
from msg_adapters.trajectory import plan_to_joint_trajectory
from tref6_ros.nodes.node_support import DEFAULT_QOS, SENSOR_QOS
from tref6_ros.perception.camera import KINOVA_WRIST_COLOR
from tref6_ros.robot import time_parameterize
from tref6_ros.robot.execution import INVALID_JOINTS

TOPIC = "/joint_trajectory_controller/joint_trajectory"
ACTION = "/mujoco_sim_test/follow_joint_trajectory"
GRIPPER = "/mujoco_sim_test/gripper_cmd"
WRIST = "/mujoco_sim_test/camera"


@pytest.fixture(scope="module")
def node():
    proc = NodeProcess("mujoco_sim_node", {
        "action_name": ACTION, "gripper_action_name": GRIPPER, "wrist_camera_ns": WRIST,
        "fixed_camera_ns": "/mujoco_sim_test/fixed", "camera_rate": 2.0, "task": "door"})
    yield proc
    proc.stop()


@pytest.fixture(scope="module")
def io(graph, node):
    return stand_in_arm_io(graph, node, timeout=120)  # MuJoCo and the renderer start slowly


def measured(states) -> np.ndarray:
    return joint_state_to_arrays(states.snapshot()[-1]).positions


def test_trajectory_executes_and_joint_states_follow_it(io, node):
    pub, states, status = io
    start = measured(states)
    target = start + np.array([0.3, -0.2, 0.2, 0.2, 0.0, 0.2, 0.1])
    plan = time_parameterize(np.vstack([(start + target) / 2, target]), start).validated()
    pub.publish(plan_to_joint_trajectory(plan))
    assert status.wait_for(lambda m: "executed" in status_of(m)["message"],
                           timeout=plan.duration + 60), node.output()
    assert wait_until(lambda: np.abs(measured(states) - target).max() < 3e-3, timeout=30)
    msg = states.snapshot()[-1]
    assert GRIPPER_JOINT in msg.name
    assert status_of(status.snapshot()[-1])["final_error"] < 5e-3


def test_jtc_rejection_is_reproduced_with_its_error_code(graph, io, node):
    actions = pytest.importorskip("control_msgs.action", reason="control_msgs stand-in not built")
    from msg_adapters.control import trajectory_goal

    _, states, _ = io
    start = measured(states)
    plan = time_parameterize(np.vstack([start + 0.1]), start).validated()
    goal = trajectory_goal(actions.FollowJointTrajectory, plan)
    goal.trajectory.joint_names[0] = "joint_0"
    handle, _ = graph.send_goal(actions.FollowJointTrajectory, ACTION, goal, timeout=60)
    response = graph.goal_result(handle, timeout=60)
    assert response.result.error_code == INVALID_JOINTS
    assert "joint_0" in response.result.error_string
    assert np.abs(measured(states) - start).max() < 2e-3  # never moved


def test_gripper_out_of_range_is_refused(graph, io, node):
    actions = pytest.importorskip("control_msgs.action", reason="control_msgs stand-in not built")
    from msg_adapters.control import gripper_goal

    _, _, status = io
    pgc = actions.ParallelGripperCommand
    handle, _ = graph.send_goal(pgc, GRIPPER, gripper_goal(pgc, 1.2, GRIPPER_JOINT), timeout=60)
    assert handle is not None and not handle.accepted
    assert status.wait_for(lambda m: "gripper goal refused" in status_of(m)["message"])
    assert node.alive()


def test_rgbd_and_evaluation_topics_arrive(graph, io, node):
    colour = graph.subscribe(f"{WRIST}/color/image_raw", Image, SENSOR_QOS)
    depth = graph.subscribe(f"{WRIST}/depth/image_raw", Image, SENSOR_QOS)
    info = graph.subscribe(f"{WRIST}/color/camera_info", CameraInfo, SENSOR_QOS)
    fixed = graph.subscribe("/mujoco_sim_test/fixed/depth/image_raw", Image, SENSOR_QOS)
    contacts = graph.subscribe("/tref6/sim/contacts", String, DEFAULT_QOS)
    objects = graph.subscribe("/tref6/sim/object_states", JointState, DEFAULT_QOS)
    for inbox in (colour, depth, info, fixed, contacts, objects):
        assert inbox.wait_count(1, timeout=120), node.output()
    rgb, d, k = colour.snapshot()[-1], depth.snapshot()[-1], info.snapshot()[-1]
    assert (rgb.encoding, rgb.width, rgb.height) == ("rgb8", 640, 480)
    assert d.encoding == "16UC1" and d.header.frame_id == "camera_color_frame"
    metres = depth_to_metres(d)
    assert 0.3 < np.nanmedian(metres) < 3.0  # the wall and the table in view, in metres
    assert np.allclose(np.reshape(k.k, (3, 3)), KINOVA_WRIST_COLOR.K)
    assert "contacts" in json.loads(contacts.snapshot()[-1].data)
    hinge = objects.snapshot()[-1]
    assert "door_hinge" in hinge.name  # task:=door: the door's hinge angle, closed
    assert abs(hinge.position[list(hinge.name).index("door_hinge")]) < 0.02


def test_a_variation_the_task_does_not_have_stops_the_node_naming_the_valid_ones():
    bad = NodeProcess("mujoco_sim_node", {"task": "door", "variation": "hinge_sideways",
                                          "render": False},
                      ros_args=["-r", "__node:=mujoco_bad_variation_test"])
    try:
        assert wait_until(lambda: not bad.alive(), timeout=120), bad.output()
        assert bad.proc.returncode == 2, bad.output()
        assert "unknown door variation 'hinge_sideways'" in bad.output()
        assert "hinge_top-frontal" in bad.output()
    finally:
        bad.stop()


def test_a_lost_camera_leaves_the_arm_running_and_says_so(graph):
    # glfw without a display: the renderer cannot start, as on a machine without GL
    lost = NodeProcess("mujoco_sim_node", {
        "joint_states_topic": "/mujoco_lost_test/joint_states",
        "trajectory_topic": "/mujoco_lost_test/joint_trajectory",
        "action_name": "/mujoco_lost_test/follow_joint_trajectory",
        "gripper_action_name": "/mujoco_lost_test/gripper_cmd",
        "wrist_camera_ns": "/mujoco_lost_test/camera", "fixed_camera_ns": ""},
        ros_args=["-r", "__node:=mujoco_lost_test"], env={"MUJOCO_GL": "glfw", "DISPLAY": ""})
    try:
        assert lost.wait_for_output("camera lost", timeout=120), lost.output()
        states = graph.subscribe("/mujoco_lost_test/joint_states", JointState, DEFAULT_QOS)
        assert states.wait_count(20, timeout=60), lost.output()
        assert lost.alive()
    finally:
        lost.stop()
