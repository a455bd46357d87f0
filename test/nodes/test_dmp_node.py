"""dmp_node as a process over real DDS: learning, generalisation to a new door, safety refusals.

The test process plays ground_node, record_node and the arm: it publishes (latched) a
synthetic door-opening demonstration with its gripper signal, the demo's task frame and new
scenes' task frames (stamped now: their grounding), and a stand-in /joint_states at Kinova's
home pose. The node's JointTrajectory is read back, re-validated and run through forward
kinematics against the new door's true arc. The faults of issue 13 reproduced here: a frame
that came before the skill, the same frame twice, far frames, planning that blocks the node.
"""

import dataclasses
import re
import time

import numpy as np
import pytest
import ros_helpers
from nav_msgs.msg import Path
from ros_helpers import (
    HOME,
    GraphClient,
    NodeProcess,
    dmp_input_publishers,
    node_help,
    status_of,
    wait_until,
)
from sensor_msgs.msg import JointState, PointCloud2
from std_msgs.msg import String
from trajectory_msgs.msg import JointTrajectory

from msg_adapters.frames import task_frame_to_pose_stamped
from msg_adapters.joint_state import ARM_JOINTS, GRIPPER_JOINT, joint_state_msg
from msg_adapters.path import arrays_to_path, path_to_arrays, point_stamped_msg
from msg_adapters.point_cloud import points_to_cloud
from msg_adapters.skill_io import features_msg, gripper_signal_msg
from msg_adapters.trajectory import joint_trajectory_to_plan
from tref6_ros.nodes.node_support import DEFAULT_QOS, LATCHED_QOS, STATUS_QOS
from tref6_ros.robot import Gen3, validate_trajectory
from tref6_ros.skill import Skill
from tref6_ros.skill.synthetic import DoorScene, door_demonstration

T0_NS = 1_700_000_000_000_000_000
TRAJECTORY_TOPIC = "/joint_trajectory_controller/joint_trajectory"
DEMO_SCENE, NEW_SCENE, DRY_SCENE = ros_helpers.door_scenes().values()
FAR_SCENES = [DoorScene(hinge=(x, 0.10, 0.30), yaw=np.radians(10.0), radius=0.30,
                        hinge_point_height=-0.10) for x in (3.0, 5.0)]
# Hinged 30 cm in front of the base: reachable by the cheap check, but the arc runs into the
# arm's own column and the path IK fails waypoint after waypoint (12 s unloaded).
SLOW_SCENE = DoorScene(hinge=(0.30, 0.0, 0.30), radius=0.30, hinge_point_height=-0.10)
# NEW_SCENE's cabinet sunk 0.35 m: the handle at the table top (base_link z = 0), where the
# wrist, square to the door, lies in the table (reachable: IK plans it).
SUNK_SCENE = DoorScene(hinge=(0.60, 0.15, 0.0), yaw=np.radians(25.0), radius=0.30,
                       hinge_point_height=-0.10)
OPENING = np.radians(-70.0)  # door_demonstration's default opening
# Tolerance the trajectory meets: the handle (tool point) stays within 1 mm of the new arc,
# at the waypoints and in between along the controller's cubic interpolation.
ARC_TOLERANCE = 1e-3


@pytest.fixture(scope="module")
def model():
    return Gen3()


@pytest.fixture(scope="module")
def graph():
    """The test's graph client; it plays the arm: ``client.arm`` says whether /joint_states
    is published (20 Hz) and at which positions (ARM_JOINTS order, HOME by default)."""
    client = GraphClient("dmp_test")
    pub = client.publisher("/joint_states", JointState, DEFAULT_QOS)
    names = [GRIPPER_JOINT, *reversed(ARM_JOINTS)]  # not model order: mapped by name
    client.arm = {"publish": True, "positions": np.asarray(HOME)}

    def publish_arm():
        if not client.arm["publish"]:
            return
        positions = np.r_[0.0, client.arm["positions"][::-1]]
        pub.publish(
            joint_state_msg(names, positions, stamp_ns=client.node.get_clock().now().nanoseconds)
        )

    client.node.create_timer(0.05, publish_arm)
    yield client
    client.close()


@pytest.fixture(scope="module")
def skill_file(tmp_path_factory):
    return tmp_path_factory.mktemp("dmp_node") / "skill.yaml"


@pytest.fixture(scope="module")
def node(skill_file):
    proc = NodeProcess(
        "dmp_node",
        {"skill_file": str(skill_file)},
        ros_args=["--params-file", ros_helpers.params_file("dmp_node")],
    )
    yield proc
    proc.stop()


@pytest.fixture(scope="module")
def io(graph, node):
    """Latched input publishers and output inboxes, shared by the tests in order."""
    pubs = dmp_input_publishers(graph, node)
    inbox = {
        "trajectory": graph.subscribe(TRAJECTORY_TOPIC, JointTrajectory, DEFAULT_QOS),
        "rollout": graph.subscribe("/tref6/rollout", Path, LATCHED_QOS),
        "status": graph.subscribe("/dmp_node/status", String, STATUS_QOS),
    }
    assert wait_until(lambda: graph.node.count_subscribers("/joint_states") > 0), node.output()
    assert wait_until(lambda: graph.node.count_publishers(TRAJECTORY_TOPIC) > 0), node.output()
    return pubs, inbox


def wait_status(inbox, predicate, start=0, timeout=60.0):
    msg = inbox["status"].wait_for(lambda m: predicate(status_of(m)), start=start, timeout=timeout)
    return None if msg is None else status_of(msg)


def publish_frame(pubs, scene, stamp_ns=None, with_point=True):
    """Publish ``scene``'s task frame (and interaction point), stamped now unless given."""
    stamp_ns = time.time_ns() if stamp_ns is None else stamp_ns
    pubs["frame"].publish(task_frame_to_pose_stamped(scene.frame(), stamp_ns=stamp_ns))
    if with_point:
        pubs["point"].publish(point_stamped_msg(scene.handle(), stamp_ns=stamp_ns))


def nothing_new(inbox, key, count, seconds=3.0):
    """True if no message beyond ``count`` arrives on ``key`` for ``seconds``."""
    return not wait_until(lambda: len(inbox[key].snapshot()) > count, seconds)


def tool_path(model, msg):
    """Tool positions (N, 3) at the points of a JointTrajectory, joints mapped by name."""
    plan = joint_trajectory_to_plan(msg)
    order = [plan.joint_names.index(n) for n in model.joint_names]
    return model.fk(plan.positions[:, order], "tool_frame")[:, :3, 3], plan, order


# ----------------------------------------------------------------------------- no graph


def test_help_needs_no_ros_graph():
    out = node_help("dmp_node")
    for text in ("~/execute", "/tref6/rollout", "dry_run", "{tref6|baseline}"):
        assert text in out


# ----------------------------------------------------------------------------- over DDS


def test_new_frame_before_any_skill_is_an_error_and_sends_nothing(graph, node, io):
    pubs, inbox = io
    start = len(inbox["status"].snapshot())
    publish_frame(pubs, NEW_SCENE)
    err = wait_status(inbox, lambda s: s["state"] == "no_skill", start)
    assert err is not None, node.output()
    assert err["level"] == "error" and "before any skill" in err["message"]
    assert "not executed on its own" in err["message"]
    assert not err["skill_learned"]
    response = graph.trigger("/dmp_node/execute")
    assert response is not None and not response.success
    assert "no skill learned yet" in response.message
    assert nothing_new(inbox, "trajectory", 0) and not inbox["rollout"].snapshot()
    assert node.alive()


def test_learned_skill_sends_a_validated_trajectory_on_the_new_arc(
    graph, node, io, model, skill_file
):
    pubs, inbox = io
    demo = door_demonstration(DEMO_SCENE)
    stamps = T0_NS + np.round(demo.times * 1e9).astype(np.int64)
    start = len(inbox["status"].snapshot())
    pubs["path"].publish(arrays_to_path(demo.positions, demo.quaternions, stamps_ns=stamps))
    pubs["gripper"].publish(gripper_signal_msg(demo.gripper))
    pubs["demo_frame"].publish(task_frame_to_pose_stamped(DEMO_SCENE.frame(), stamp_ns=T0_NS))
    features = {
        "task_label": "open the cabinet door",
        "feature": "door hinge",
        "interaction": "door handle",
    }
    pubs["features"].publish(features_msg(features))

    learned = wait_status(inbox, lambda s: s["state"] == "learned", start)
    assert learned is not None, node.output()
    assert learned["task_start_index"] == int(np.flatnonzero(demo.gripper >= 0.5)[0])
    assert learned["features"] == features
    # The frame that came before the skill is not executed on its own (issue 13, fault 1) ...
    refused = wait_status(inbox, lambda s: s["state"] == "refused", start)
    assert refused is not None, node.output()
    assert "grounded" in refused["message"] and "before the skill was learned" in refused["message"]
    assert nothing_new(inbox, "trajectory", 0, 3.0)
    # ... a new grounding of the scene is.
    start = len(inbox["status"].snapshot())
    publish_frame(pubs, NEW_SCENE)
    msg = inbox["trajectory"].wait_for(timeout=60.0)
    assert msg is not None, node.output()
    planned = wait_status(inbox, lambda s: s["state"] == "planned", start)
    assert planned is not None and "task start at the interaction point" in planned["message"]

    assert sorted(msg.joint_names) == sorted(ARM_JOINTS)
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (0, 0)  # start on receipt
    positions, plan, order = tool_path(model, msg)
    validate_trajectory(plan)  # raises TrajectoryRejected naming the rule
    timed_from_home = dataclasses.replace(plan, start_positions=np.asarray(HOME)[np.argsort(order)])
    validate_trajectory(timed_from_home)  # the first segment from the arm's state too
    last = planned["last_trajectory"]
    assert last["validated"] and last["published"] and last["points"] == len(msg.points)
    # The door is grasped where the task phase starts (the demonstration never lets go).
    assert last["gripper_events"] == [{"time": pytest.approx(plan.times[
        int(np.argmin(np.abs(plan.times - last["task_start_time"])))]), "position": 0.8}]
    np.testing.assert_allclose(last["duration"], plan.duration)

    # The handle part (after the reach) follows the new door's arc ...
    k = int(np.argmin(np.abs(plan.times - last["task_start_time"])))
    assert NEW_SCENE.arc_deviation(positions[k:]).max() < ARC_TOLERANCE
    assert np.linalg.norm(positions[k] - NEW_SCENE.handle()) < ARC_TOLERANCE
    assert abs(np.degrees(NEW_SCENE.opening_angle(positions[-1:])[0] - OPENING)) < 0.5
    # ... between the waypoints too, as the controller interpolates them ...
    t = np.linspace(plan.times[k], plan.times[-1], 4 * (len(plan.times) - k))
    q_between, _ = timed_from_home.sample(t)
    between = model.fk(q_between[:, order], "tool_frame")[:, :3, 3]
    assert NEW_SCENE.arc_deviation(between).max() < ARC_TOLERANCE
    # ... and the reach starts where the arm is.
    home_tool = model.fk(np.asarray(HOME), "tool_frame")[:3, 3]
    assert np.linalg.norm(positions[0] - home_tool) < 1e-3
    # The demonstration's frame would have put the handle on the old arc: far from the new.
    assert DEMO_SCENE.arc_deviation(positions[k:]).max() > 0.05

    rollout = inbox["rollout"].wait_for()
    assert rollout is not None
    arrays = path_to_arrays(rollout)
    assert len(arrays.positions) == len(msg.points)
    np.testing.assert_allclose(arrays.positions, positions, atol=1e-4)
    np.testing.assert_allclose(arrays.times_from_start(), plan.times - plan.times[0], atol=1e-6)

    saved = Skill.load(skill_file)
    assert saved.features == features


def test_baseline_mode_shifts_the_demonstration_without_turning_it(graph, node, io):
    _, inbox = io
    assert graph.set_parameters("/dmp_node", {"mode": "baseline", "dry_run": True})[0].successful
    n_roll = len(inbox["rollout"].snapshot())
    try:
        response = graph.trigger("/dmp_node/execute", timeout=60.0)
        assert response is not None and response.success, node.output()
        assert "baseline" in response.message and "at the interaction point" in response.message
        assert inbox["rollout"].wait_count(n_roll + 1)
    finally:
        graph.set_parameters("/dmp_node", {"mode": "tref6", "dry_run": False})
    positions = path_to_arrays(inbox["rollout"].snapshot()[-1]).positions
    # The demonstrated arc translated to the new handle: the handle is reached, then the path
    # leaves the new door's arc (the cabinet is turned by 25 degrees, the baseline never turns).
    assert np.min(np.linalg.norm(positions - NEW_SCENE.handle(), axis=1)) < ARC_TOLERANCE
    assert NEW_SCENE.arc_deviation(positions[-len(positions) // 3:]).max() > 0.05


def test_dry_run_publishes_the_rollout_but_no_trajectory(graph, node, io):
    pubs, inbox = io
    (result,) = graph.set_parameters("/dmp_node", {"dry_run": True})
    assert result.successful, result.reason
    n_traj, n_roll = len(inbox["trajectory"].snapshot()), len(inbox["rollout"].snapshot())
    start = len(inbox["status"].snapshot())
    publish_frame(pubs, DRY_SCENE, with_point=False)
    planned = wait_status(inbox, lambda s: s["state"] == "planned", start)
    assert planned is not None, node.output()
    assert "dry run" in planned["message"] and not planned["last_trajectory"]["published"]
    assert "not the same scene, ignored" in planned["message"]  # the old interaction point
    assert inbox["rollout"].wait_count(n_roll + 1)
    arrays = path_to_arrays(inbox["rollout"].snapshot()[-1])
    tail = arrays.positions[-len(arrays.positions) // 3 :]  # well inside the task phase
    assert DRY_SCENE.arc_deviation(tail).max() < ARC_TOLERANCE
    assert nothing_new(inbox, "trajectory", n_traj)
    (result,) = graph.set_parameters("/dmp_node", {"dry_run": False})
    assert result.successful


def test_execute_service_plans_for_the_latest_frame_and_sends(graph, node, io, model):
    _, inbox = io
    n_traj = len(inbox["trajectory"].snapshot())
    response = graph.trigger("/dmp_node/execute", timeout=60.0)
    assert response is not None, node.output()
    assert response.success, response.message
    assert "validated trajectory" in response.message
    assert inbox["trajectory"].wait_count(n_traj + 1)
    positions, plan, _ = tool_path(model, inbox["trajectory"].snapshot()[-1])
    validate_trajectory(plan)
    assert DRY_SCENE.arc_deviation(positions[-len(positions) // 3 :]).max() < ARC_TOLERANCE


def test_the_same_frame_is_not_executed_twice(graph, node, io):
    # Issue 13, fault 1: a task frame is executed at most once (~/execute again, or the same
    # stamp published again).
    pubs, inbox = io
    n_traj = len(inbox["trajectory"].snapshot())
    start = len(inbox["status"].snapshot())
    response = graph.trigger("/dmp_node/execute", timeout=60.0)
    assert response is not None and not response.success, node.output()
    assert "already executed" in response.message and "at most once" in response.message
    refused = wait_status(inbox, lambda s: s["state"] == "refused", start)
    assert refused is not None and "already executed" in refused["message"]
    assert nothing_new(inbox, "trajectory", n_traj, 2.0)


def test_nan_task_frame_is_refused_and_the_node_keeps_running(graph, node, io):
    pubs, inbox = io
    n_traj = len(inbox["trajectory"].snapshot())
    start = len(inbox["status"].snapshot())
    msg = task_frame_to_pose_stamped(NEW_SCENE.frame(), stamp_ns=time.time_ns())
    msg.pose.position.y = float("nan")
    pubs["frame"].publish(msg)
    err = wait_status(inbox, lambda s: s["level"] == "error", start)
    assert err is not None, node.output()
    assert "new task frame refused" in err["message"] and "non-finite" in err["message"]
    response = graph.trigger("/dmp_node/execute")
    assert response is not None and not response.success
    assert "last task frame was invalid" in response.message
    assert nothing_new(inbox, "trajectory", n_traj, 2.0)
    assert node.alive()


@pytest.mark.parametrize("scene", FAR_SCENES, ids=["3m", "5m"])
def test_unreachable_scene_is_refused_before_the_path_ik(graph, node, io, scene):
    # Issue 13, fault 2: planning to a frame 3-5 m away took 68-90 s, and ~/execute did not
    # answer meanwhile. The reachability check refuses it first (its time: tref6-bench planning).
    text = refusal_of(node, io, scene)
    assert "reachability" in text and "beyond the arm's reach" in text
    response = graph.trigger("/dmp_node/execute")
    assert response is not None, "~/execute did not answer"
    assert not response.success
    assert "reachability" in response.message and "beyond the arm's reach" in response.message
    assert node.alive()


def refusal_of(node, io, scene, stamp_ns=None):
    """The error status for ``scene``'s frame; no trajectory goes out, the node runs on."""
    pubs, inbox = io
    n_traj = len(inbox["trajectory"].snapshot())
    start = len(inbox["status"].snapshot())
    publish_frame(pubs, scene, stamp_ns)
    err = wait_status(inbox, lambda s: s["level"] == "error", start)
    assert err is not None, node.output()
    assert not err["last_trajectory"]["validated"]
    assert nothing_new(inbox, "trajectory", n_traj, 2.0)
    assert node.alive()
    return err["message"]


def test_a_frame_leading_into_the_table_is_refused_naming_the_link(graph, node, io):
    # Issue 13, fault 3: nothing kept a link out of the table; only the tool point was judged.
    text = refusal_of(node, io, SUNK_SCENE)
    assert "[collision]" in text and "from the table" in text, text
    assert re.search(r"(bracelet|spherical_wrist_\d|forearm)_link [-\d.]+ cm from the table", text)
    assert re.search(r"at t = \d+\.\d\d s", text)


def test_scene_points_on_the_path_refuse_it_only_for_their_own_frame(graph, node, io):
    pubs, inbox = io
    cloud = graph.publisher("/tref6/scene_points", PointCloud2, LATCHED_QOS)
    assert graph.wait_for_subscriber(cloud), node.output()
    assert graph.set_parameters("/dmp_node", {"dry_run": True})[0].successful
    try:
        n_roll = len(inbox["rollout"].snapshot())
        publish_frame(pubs, NEW_SCENE)  # no cloud yet: planned
        assert inbox["rollout"].wait_count(n_roll + 1), node.output()
        path = path_to_arrays(inbox["rollout"].snapshot()[-1]).positions
        # a 6 cm square board across the reach, 60 % of the way to the handle
        k = int(np.argmin(np.linalg.norm(path - NEW_SCENE.handle(), axis=1)))
        centre, ahead = path[int(0.6 * k)], path[int(0.6 * k) + 5] - path[int(0.6 * k)]
        ahead /= np.linalg.norm(ahead)
        side = np.cross(ahead, [0.0, 0.0, 1.0])
        side /= np.linalg.norm(side)
        up = np.cross(side, ahead)
        grid = np.linspace(-0.03, 0.03, 7)
        board = np.array([centre + a * side + b * up for a in grid for b in grid])
        start = len(inbox["status"].snapshot())
        stamp = time.time_ns()
        cloud.publish(points_to_cloud(board, frame_id="base_link", stamp_ns=stamp))
        time.sleep(1.0)  # topics are not ordered with each other: the points first
        publish_frame(pubs, NEW_SCENE, stamp)
        err = wait_status(inbox, lambda s: s["level"] == "error", start)
        assert err is not None, node.output()
        assert "[collision]" in err["message"] and "from a scene point" in err["message"]
        # the same points stamped for another grounding are not this scene's: planned
        start = len(inbox["status"].snapshot())
        publish_frame(pubs, NEW_SCENE)
        planned = wait_status(inbox, lambda s: s["state"] in ("planned", "error"), start)
        assert planned is not None and planned["state"] == "planned", planned
        assert "no /tref6/scene_points of this task frame" in planned["message"]
    finally:
        graph.set_parameters("/dmp_node", {"dry_run": False})


def test_status_parameters_and_execute_answer_while_planning(graph, node, io):
    # Issue 13, fault 2: while a plan ran, no status line came and ~/execute did not answer.
    # A plan the cheap check lets through but the path IK cannot finish is cancelled at
    # max_planning_time; meanwhile the node answers.
    pubs, inbox = io
    assert graph.set_parameters("/dmp_node", {"max_planning_time": 3.0})[0].successful
    n_traj = len(inbox["trajectory"].snapshot())
    start = len(inbox["status"].snapshot())
    try:
        publish_frame(pubs, SLOW_SCENE)
        planning = wait_status(inbox, lambda s: s["state"] == "planning", start)
        assert planning is not None, node.output()
        assert "max_planning_time 3 s" in planning["message"]
        assert graph.get_parameters("/dmp_node", ["max_planning_time"]) == {
            "max_planning_time": 3.0}
        response = graph.trigger("/dmp_node/execute", timeout=30.0)
        assert response is not None, "~/execute did not answer while planning"
        answered = len(inbox["status"].snapshot())
        assert not response.success and "planning in progress" in response.message
        err = wait_status(inbox, lambda s: s["state"] == "error", start)
        assert err is not None, node.output()
        assert "longer than max_planning_time (3 s) and was cancelled" in err["message"]
        # Both answers came while it planned: its end was reported after them.
        ended = next(i for i, m in enumerate(inbox["status"].snapshot()[start:], start)
                     if status_of(m)["state"] == "error")
        assert ended >= answered
    finally:
        graph.set_parameters("/dmp_node", {"max_planning_time": 5.0})
    assert nothing_new(inbox, "trajectory", n_traj, 2.0)


def test_nan_in_the_demonstration_keeps_the_previous_skill(graph, node, io):
    pubs, inbox = io
    demo = door_demonstration(DEMO_SCENE)
    stamps = T0_NS + np.round(demo.times * 1e9).astype(np.int64)
    bad = arrays_to_path(demo.positions, demo.quaternions, stamps_ns=stamps)
    bad.poses[40].pose.orientation.w = float("nan")
    start = len(inbox["status"].snapshot())
    pubs["path"].publish(bad)
    err = wait_status(inbox, lambda s: s["level"] == "error", start)
    assert err is not None, node.output()
    assert "learning failed" in err["message"] and "path pose 40" in err["message"]
    assert "keeping the skill from demonstration" in err["message"] and err["skill_learned"]
    assert node.alive()
    pubs["path"].publish(arrays_to_path(demo.positions, demo.quaternions, stamps_ns=stamps))
    assert wait_status(inbox, lambda s: s["state"] == "learned", start) is not None


def test_stale_joint_state_is_never_planned_from(graph, node, io, model):
    pubs, inbox = io
    n_traj = len(inbox["trajectory"].snapshot())
    # Where the arm is when it publishes again: 0.04 .. 0.08 rad away from HOME.
    moved = np.asarray(HOME) + np.array([0.08, -0.05, 0.06, 0.05, -0.04, -0.06, 0.04])
    graph.arm["publish"] = False
    try:
        time.sleep(1.5)  # the last joint state is now 3 x max_joint_state_age (0.5 s) old
        response = graph.trigger("/dmp_node/execute")
        assert response is not None and not response.success
        found = re.search(r"no fresh /joint_states \(last one ([0-9.]+) s old", response.message)
        assert found is not None, response.message
        assert 1.0 < float(found.group(1)) < 30.0

        # A new frame while the state is stale: a warning, then after fresh_joint_state_wait
        # (2 s) an error naming the stale state, and no trajectory.
        start = len(inbox["status"].snapshot())
        publish_frame(pubs, NEW_SCENE)
        waiting = wait_status(inbox, lambda s: s["state"] == "waiting", start, timeout=10.0)
        assert waiting is not None and "no fresh /joint_states" in waiting["message"]
        err = wait_status(inbox, lambda s: s["level"] == "error", start, timeout=20.0)
        assert err is not None, node.output()
        assert "no trajectory, no fresh /joint_states (last one" in err["message"]
        assert not err["last_trajectory"]["validated"]
        assert len(inbox["trajectory"].snapshot()) == n_traj

        # The next frame waits; the arm publishes again, elsewhere: planned from there.
        start = len(inbox["status"].snapshot())
        publish_frame(pubs, NEW_SCENE)
        assert wait_status(inbox, lambda s: s["state"] == "waiting", start, timeout=10.0)
        assert len(inbox["trajectory"].snapshot()) == n_traj
        graph.arm.update(positions=moved, publish=True)
        msg = inbox["trajectory"].wait_for(start=n_traj, timeout=60.0)
        assert msg is not None, node.output()
    finally:
        graph.arm.update(positions=np.asarray(HOME), publish=True)
    positions, plan, order = tool_path(model, msg)
    first = plan.positions[0, order]
    assert np.abs(first - moved).max() < 0.01  # from the fresh state ...
    assert np.abs(first - np.asarray(HOME)).max() > 0.05  # ... not from the stale HOME
    validate_trajectory(dataclasses.replace(plan, start_positions=moved[np.argsort(order)]))
    assert np.linalg.norm(positions[0] - model.fk(moved, "tool_frame")[:3, 3]) < 1e-3
    assert NEW_SCENE.arc_deviation(positions[-len(positions) // 3 :]).max() < ARC_TOLERANCE


def test_bad_parameter_values_are_refused_with_a_reason(graph, io):
    (result,) = graph.set_parameters("/dmp_node", {"mode": "magic"})
    assert not result.successful and "must be one of tref6, baseline" in result.reason
    (result,) = graph.set_parameters("/dmp_node", {"dt": 0.0})
    assert not result.successful and "out of range" in result.reason
    (result,) = graph.set_parameters("/dmp_node", {"velocity_fraction": 1.5})
    assert not result.successful and "out of range" in result.reason
    (result,) = graph.set_parameters("/dmp_node", {"dry_run": "yes"})
    assert not result.successful and "type" in result.reason.lower()
    (result,) = graph.set_parameters("/dmp_node", {"trajectory_topic": "/elsewhere"})
    assert not result.successful and "read-only" in result.reason
    (result,) = graph.set_parameters("/dmp_node", {"max_joint_state_age": 0.0})
    assert not result.successful and "out of range" in result.reason
    for name in ("max_frame_age", "max_planning_time"):
        (result,) = graph.set_parameters("/dmp_node", {name: 0.1})
        assert not result.successful and "out of range" in result.reason
    values = graph.get_parameters("/dmp_node", ["mode", "dt", "velocity_fraction", "dry_run"])
    assert values == {"mode": "tref6", "dt": 0.01, "velocity_fraction": 0.8, "dry_run": False}


def test_saved_skill_is_loaded_at_start_up(graph, skill_file):
    assert skill_file.is_file()
    status = graph.subscribe("/dmp_reload/status", String, STATUS_QOS)
    proc = NodeProcess(
        "dmp_node",
        {"skill_file": str(skill_file), "dry_run": True, "auto_execute": False},
        ros_args=["-r", "__node:=dmp_reload"],
    )
    try:
        loaded = status.wait_for(
            lambda m: status_of(m)["message"].startswith("skill loaded"), timeout=60.0
        )
        assert loaded is not None, proc.output()
        assert status_of(loaded)["skill_learned"]
    finally:
        assert proc.stop() == 0
    assert "Traceback" not in proc.output()


@pytest.mark.parametrize("delay", [0.0, 0.02, 0.1, 0.3])
def test_ctrl_c_at_any_moment_of_start_up_exits_cleanly(graph, io, skill_file, delay):
    # The latched demonstration inputs of the tests above reach the new node while it starts
    # its executor's worker threads: a Ctrl-C then once left a worker nobody woke at exit.
    proc = NodeProcess(
        "dmp_node",
        {"skill_file": str(skill_file), "dry_run": True, "auto_execute": False},
        ros_args=["-r", "__node:=dmp_interrupted"],
    )
    assert proc.wait_for_output("skill loaded", timeout=60.0), proc.output()
    time.sleep(delay)
    assert proc.stop() == 0, proc.output()
    assert "Traceback" not in proc.output()


def test_without_the_controllers_action_server_it_falls_back_to_the_topic_once(node, io):
    _, inbox = io
    assert len(inbox["trajectory"].snapshot()) >= 2  # every motion went out on the topic
    fallback = ("no FollowJointTrajectory server on "
                "/joint_trajectory_controller/follow_joint_trajectory: sending on "
                "/joint_trajectory_controller/joint_trajectory")
    assert node.output().count(fallback) == 1, node.output()


def test_stop_on_the_topic_path_publishes_the_jtc_stop(graph, node, io):
    _, inbox = io
    count = len(inbox["trajectory"].snapshot())
    response = graph.trigger("/dmp_node/stop")
    assert response is not None and response.success
    assert "empty trajectory (the JTC's stop)" in response.message
    msg = inbox["trajectory"].wait_for(start=count)
    assert msg is not None and len(msg.points) == 0
    assert sorted(msg.joint_names) == sorted(ARM_JOINTS)


def test_ctrl_c_shuts_down_cleanly(node, io):
    assert node.alive()
    assert node.stop() == 0
    assert "Traceback" not in node.output()
