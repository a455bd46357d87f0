"""dmp_node with the stand-in arm over real DDS: no second motion while the arm moves (unless
``~/replace`` asks), and no stale motion from a killed and restarted node (issue 13, fault 1).

arm_sim_node executes what dmp_node sends and publishes ``/joint_states`` with velocities at
100 Hz: dmp_node knows the arm moves from them (the topic path). The test process publishes,
latched, the door demonstration, its frame and new scenes' task frames (stamped now).
"""

import signal
import time

import numpy as np
import pytest
import ros_helpers
from ros_helpers import NodeProcess, dmp_input_publishers, status_of, wait_until
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from trajectory_msgs.msg import JointTrajectory

from msg_adapters.frames import task_frame_to_pose_stamped
from msg_adapters.joint_state import ARM_JOINTS, joint_state_to_arrays
from msg_adapters.path import arrays_to_path, point_stamped_msg
from msg_adapters.skill_io import gripper_signal_msg
from tref6_ros.nodes.node_support import DEFAULT_QOS, STATUS_QOS
from tref6_ros.skill.synthetic import door_demonstration

TRAJECTORY_TOPIC = "/joint_trajectory_controller/joint_trajectory"
DEMO_SCENE, NEW_SCENE, OTHER_SCENE = ros_helpers.door_scenes().values()
MOVING = 0.05  # rad/s: the arm is seen moving (its trajectories peak near 1 rad/s)


def dmp_process(skill_file):
    return NodeProcess("dmp_node", {"skill_file": str(skill_file), "max_frame_age": 600.0},
                       ros_args=["--params-file", ros_helpers.params_file("dmp_node")])


@pytest.fixture(scope="module")
def nodes(tmp_path_factory):
    """The processes: ``arm``, and ``dmp``, a list whose last one runs (a test restarts it)."""
    skill_file = tmp_path_factory.mktemp("dmp_execution") / "skill.yaml"
    procs = {"skill_file": skill_file, "arm": NodeProcess("arm_sim_node", {"rate": 100.0}),
             "dmp": [dmp_process(skill_file)]}
    yield procs
    for proc in (procs["arm"], *procs["dmp"]):
        proc.stop()


@pytest.fixture(scope="module")
def io(graph, nodes):
    pubs = dmp_input_publishers(graph, nodes["dmp"][-1])
    inbox = {
        "trajectory": graph.subscribe(TRAJECTORY_TOPIC, JointTrajectory, DEFAULT_QOS),
        "status": graph.subscribe("/dmp_node/status", String, STATUS_QOS),
        "arm": graph.subscribe("/arm_sim_node/status", String, STATUS_QOS),
        "states": graph.subscribe("/joint_states", JointState, DEFAULT_QOS),
    }
    assert inbox["states"].wait_count(5), nodes["arm"].output()
    assert wait_until(lambda: graph.node.count_publishers(TRAJECTORY_TOPIC) > 0)
    return pubs, inbox


def wait_status(inbox, predicate, start=0, key="status", timeout=60.0):
    msg = inbox[key].wait_for(lambda m: predicate(status_of(m)), start=start, timeout=timeout)
    return None if msg is None else status_of(msg)


def publish_frame(pubs, scene):
    stamp = time.time_ns()
    pubs["frame"].publish(task_frame_to_pose_stamped(scene.frame(), stamp_ns=stamp))
    pubs["point"].publish(point_stamped_msg(scene.handle(), stamp_ns=stamp))


def arm_speed(inbox) -> float:
    """Largest joint speed of the latest /joint_states (rad/s)."""
    sample = joint_state_to_arrays(inbox["states"].snapshot()[-1], ARM_JOINTS)
    return float(np.max(np.abs(sample.velocities)))


def arm_idle(inbox, start):
    return wait_status(inbox, lambda s: s["state"] == "idle" and "executed" in s["message"],
                       start, key="arm", timeout=120.0)


def test_no_second_motion_while_the_arm_moves_unless_replaced(graph, nodes, io):
    pubs, inbox = io
    node = nodes["dmp"][-1]
    demo = door_demonstration(DEMO_SCENE)
    stamps = time.time_ns() + np.round(demo.times * 1e9).astype(np.int64)
    start = len(inbox["status"].snapshot())
    pubs["path"].publish(arrays_to_path(demo.positions, demo.quaternions, stamps_ns=stamps))
    pubs["gripper"].publish(gripper_signal_msg(demo.gripper))
    pubs["demo_frame"].publish(task_frame_to_pose_stamped(DEMO_SCENE.frame(),
                                                          stamp_ns=time.time_ns()))
    assert wait_status(inbox, lambda s: s["state"] == "learned", start), node.output()
    arm_start = len(inbox["arm"].snapshot())
    publish_frame(pubs, NEW_SCENE)
    assert inbox["trajectory"].wait_count(1, timeout=60.0), node.output()
    assert wait_status(inbox, lambda s: s["state"] == "executing", arm_start, key="arm")
    assert wait_until(lambda: arm_speed(inbox) > MOVING, 30.0)

    # A new frame while the arm moves: refused with the reason, nothing sent.
    start = len(inbox["status"].snapshot())
    publish_frame(pubs, OTHER_SCENE)
    refused = wait_status(inbox, lambda s: s["state"] == "refused", start)
    assert refused is not None, node.output()
    assert "the arm is moving" in refused["message"]
    assert "no second motion (call ~/replace" in refused["message"]
    response = graph.trigger("/dmp_node/execute", timeout=60.0)
    assert response is not None and not response.success
    assert "the arm is moving" in response.message
    assert arm_speed(inbox) > MOVING  # still moving: the refusals were not for a still arm
    assert len(inbox["trajectory"].snapshot()) == 1

    # ~/replace replaces it, re-timed from the measured state: the arm accepts it.
    replaced_at = len(inbox["arm"].snapshot())
    response = graph.trigger("/dmp_node/replace", timeout=60.0)
    assert response is not None and response.success, response and response.message
    assert inbox["trajectory"].wait_count(2)
    accepted = wait_status(inbox, lambda s: s["state"] in ("executing", "idle")
                           and "trajectory" in s["message"], replaced_at, key="arm")
    assert accepted is not None and "replacing the motion in progress" in accepted["message"], (
        accepted)


def test_a_killed_and_restarted_node_sends_no_stale_motion(graph, nodes, io):
    pubs, inbox = io
    # Killed (SIGKILL: no clean-up) while the arm executes the replacement.
    wait_until(lambda: arm_speed(inbox) > MOVING, 5.0)
    nodes["dmp"][-1].proc.send_signal(signal.SIGKILL)
    nodes["dmp"][-1].proc.wait(10)
    n_traj = len(inbox["trajectory"].snapshot())
    start = len(inbox["status"].snapshot())
    arm_start = len(inbox["arm"].snapshot())
    nodes["dmp"].append(dmp_process(nodes["skill_file"]))
    node = nodes["dmp"][-1]
    # It loads the skill, relearns it from the latched demonstration and receives the latched
    # task frame: refused, with the reason, and nothing is sent.
    refused = wait_status(inbox, lambda s: s["state"] == "refused", start)
    assert refused is not None, node.output()
    assert "before the skill was" in refused["message"], refused
    assert "ground the scene again or call ~/execute" in refused["message"]
    assert not wait_until(lambda: len(inbox["trajectory"].snapshot()) > n_traj, 5.0)
    # Once the arm is still, an explicit ~/execute sends the latched frame's motion.
    assert arm_idle(inbox, arm_start) is not None
    response = graph.trigger("/dmp_node/execute", timeout=60.0)
    assert response is not None and response.success, response and response.message
    assert inbox["trajectory"].wait_count(n_traj + 1)
    assert node.alive()
