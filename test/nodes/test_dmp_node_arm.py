"""dmp_node with arm_sim_node over real DDS: the motion goes through the controller's action.

Reproduces the fault "Fire and forget": on main the trajectory went out on the topic only,
nobody learned whether it was accepted or finished, and there was no way to stop it. Here the
status shows acceptance, feedback and the result's error_code; ``~/stop`` and Ctrl-C during a
motion cancel the goal, and the stand-in arm holds.
"""

import dataclasses

import numpy as np
import pytest
from geometry_msgs.msg import PointStamped, PoseStamped
from ros_helpers import NodeProcess, status_of, wait_until
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from trajectory_msgs.msg import JointTrajectory

from msg_adapters.frames import task_frame_to_pose_stamped
from msg_adapters.joint_state import GRIPPER_JOINT, joint_state_to_arrays
from msg_adapters.path import point_stamped_msg
from tref6_ros.nodes.node_support import DEFAULT_QOS, LATCHED_QOS, STATUS_QOS
from tref6_ros.pipeline.motion import Motion
from tref6_ros.skill import Skill
from tref6_ros.skill.synthetic import DoorScene, door_demonstration

pytest.importorskip("control_msgs.action", reason="control_msgs stand-in not built "
                    "(make .venv/.tref6-control-msgs)")

DEMO = DoorScene(hinge=(0.55, 0.25, 0.30), radius=0.30, hinge_point_height=-0.10)
SCENES = [DoorScene(hinge=(0.60, 0.15 - 0.04 * i, 0.35), yaw=np.radians(25.0 - 10 * i),
                    radius=0.30, hinge_point_height=-0.10) for i in range(5)]
TRAJECTORY_TOPIC = "/joint_trajectory_controller/joint_trajectory"
ACTIONS = {  # this module's own (another module's arm may still be shutting down)
    "action_name": "/dmp_node_arm_test/follow_joint_trajectory",
    "gripper_action_name": "/dmp_node_arm_test/gripper_cmd",
}


@pytest.fixture(scope="module")
def skill_file(tmp_path_factory):
    demo = door_demonstration(DEMO)
    skill = Skill.learn(demo, DEMO.frame(),
                        task_start_index=int(np.flatnonzero(demo.gripper >= 0.5)[0]))
    path = tmp_path_factory.mktemp("dmp_arm") / "skill.yaml"
    skill.save(path)
    return path


@pytest.fixture(scope="module")
def arm():
    proc = NodeProcess("arm_sim_node", {"rate": 100.0, **ACTIONS})
    yield proc
    proc.stop()


@pytest.fixture(scope="module")
def dmp(skill_file, arm):
    proc = NodeProcess("dmp_node", {"skill_file": str(skill_file), **ACTIONS})
    yield proc
    proc.stop()


@pytest.fixture(scope="module")
def io(graph, arm, dmp):
    pubs = {"frame": graph.publisher("/tref6/task_frame", PoseStamped, LATCHED_QOS),
            "point": graph.publisher("/tref6/interaction_point", PointStamped, LATCHED_QOS)}
    inbox = {"status": graph.subscribe("/dmp_node/status", String, STATUS_QOS),
             "arm": graph.subscribe("/arm_sim_node/status", String, STATUS_QOS),
             "states": graph.subscribe("/joint_states", JointState, DEFAULT_QOS),
             "topic": graph.subscribe(TRAJECTORY_TOPIC, JointTrajectory, DEFAULT_QOS)}
    for pub in pubs.values():
        assert graph.wait_for_subscriber(pub), dmp.output()
    assert dmp.wait_for_output("skill loaded", timeout=60), dmp.output()
    assert inbox["states"].wait_count(5), arm.output()
    return pubs, inbox


def send_scene(pubs, i, graph):
    stamp = graph.node.get_clock().now().nanoseconds  # fresh: grounded now
    pubs["frame"].publish(task_frame_to_pose_stamped(SCENES[i].frame(), stamp_ns=stamp))
    pubs["point"].publish(point_stamped_msg(SCENES[i].handle(), stamp_ns=stamp))


def statuses(inbox, key="status", start=0):
    return [status_of(m) for m in inbox[key].snapshot()[start:]]


def wait_message(inbox, text, start=0, key="status", timeout=90.0):
    msg = inbox[key].wait_for(lambda m: text in status_of(m)["message"], start=start,
                              timeout=timeout)
    return None if msg is None else status_of(msg)


def arm_joints(inbox):
    return joint_state_to_arrays(inbox["states"].snapshot()[-1]).positions


def wait_moving(inbox, start_q):
    assert wait_until(lambda: np.abs(arm_joints(inbox) - start_q).max() > 0.02, timeout=60)


def wait_still(inbox):
    def still():
        a = arm_joints(inbox)
        wait_until(lambda: False, timeout=0.3)
        return np.allclose(a, arm_joints(inbox), atol=1e-9)
    assert wait_until(still, timeout=60)
    return arm_joints(inbox)


def test_the_motion_goes_through_the_action_and_its_result_is_on_status(graph, io, dmp,
                                                                          arm):
    pubs, inbox = io
    start = len(inbox["status"].snapshot())
    send_scene(pubs, 0, graph)
    done = wait_message(inbox, "motion finished", start, timeout=120)
    assert done is not None, dmp.output()
    lines = [s["message"] for s in statuses(inbox, start=start)]
    assert any("trajectory goal accepted" in m for m in lines), lines
    assert any(m.startswith("feedback:") for m in lines), lines
    assert any("trajectory goal succeeded: error_code 0 (SUCCESSFUL)" in m for m in lines)
    planned = next(s for s in statuses(inbox, start=start) if s["state"] == "planned")
    assert "as a FollowJointTrajectory goal" in planned["message"]
    assert planned["last_trajectory"]["sent_via"] == "action"
    assert not inbox["topic"].snapshot()  # nothing on the bare topic
    assert wait_message(inbox, "(as an action goal)", key="arm") is not None
    assert wait_message(inbox, "trajectory executed", key="arm") is not None
    assert "sending on" not in dmp.output()  # no fallback line


def test_stop_cancels_the_goal_and_the_arm_holds(graph, io, dmp, arm):
    pubs, inbox = io
    q0 = wait_still(inbox)
    start = len(inbox["status"].snapshot())
    arm_start = len(inbox["arm"].snapshot())
    send_scene(pubs, 1, graph)
    assert wait_message(inbox, "trajectory goal accepted", start) is not None, dmp.output()
    wait_moving(inbox, q0)
    refused = len(inbox["status"].snapshot())  # no second motion while the goal runs
    send_scene(pubs, 2, graph)
    assert wait_message(inbox, "the controller's action goal is active", refused) is not None
    response = graph.trigger("/dmp_node/stop")
    assert response is not None and response.success, dmp.output()
    assert "goal cancelled" in response.message
    assert wait_message(inbox, "trajectory goal canceled", arm_start, key="arm") is not None
    held = wait_still(inbox)
    assert np.abs(held - q0).max() > 0.02
    assert not any("trajectory executed" in s["message"]
                   for s in statuses(inbox, "arm", arm_start))
    assert not any("motion finished" in s["message"] for s in statuses(inbox, start=start))


@pytest.mark.skipif("gripper_events" not in {f.name for f in dataclasses.fields(Motion)},
                    reason="the skill's gripper events (Motion.gripper_events) are not merged")
def test_the_generalised_motion_closes_the_gripper(graph, io, dmp, arm):
    """The fault "No gripper": the demonstration's grasp is carried to the new scene."""
    pubs, inbox = io
    q0 = wait_still(inbox)
    graph.set_parameters("/arm_sim_node", {"gripper_position": 0.0})  # open (scene 0 closed it)
    count, start = len(inbox["states"].snapshot()), len(inbox["status"].snapshot())
    send_scene(pubs, 3, graph)
    assert wait_message(inbox, "motion finished", start, timeout=120) is not None, dmp.output()
    samples = inbox["states"].snapshot()[count:]
    knuckle = np.array([m.position[list(m.name).index(GRIPPER_JOINT)] for m in samples])
    joints = np.array([joint_state_to_arrays(m).positions for m in samples])
    assert knuckle.max() > 0.7  # closed on the handle
    assert np.abs(joints - q0).max() > 0.02
    moving = np.flatnonzero((knuckle > 0.05) & (knuckle < 0.7))
    assert moving.size and np.allclose(joints[moving], joints[moving[0]], atol=1e-9)


def test_ctrl_c_during_a_motion_stops_the_arm_before_exiting(graph, io, dmp, arm):
    pubs, inbox = io
    q0 = wait_still(inbox)
    start, arm_start = len(inbox["status"].snapshot()), len(inbox["arm"].snapshot())
    send_scene(pubs, 4, graph)
    assert wait_message(inbox, "trajectory goal accepted", start) is not None, dmp.output()
    wait_moving(inbox, q0)
    assert dmp.stop() == 0, dmp.output()
    assert "shutting down during a motion: goal cancelled" in dmp.output()
    assert wait_message(inbox, "trajectory goal canceled", arm_start, key="arm") is not None
    wait_still(inbox)
    assert not any("trajectory executed" in s["message"]
                   for s in statuses(inbox, "arm", arm_start))
