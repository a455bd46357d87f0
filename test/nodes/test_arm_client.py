"""The execution client (tref6_ros.nodes.arm_client) against arm_sim_node, over real DDS.

The fault "No gripper": a motion with gripper events closes the gripper at its time, the arm
waiting for the gripper's result; "Fire and forget": acceptance, feedback and the result's
error_code reach the client, and stop() cancels. (On main there is no client: the trajectory
only went out on the topic.)
"""

import threading
import time

import numpy as np
import pytest
from ros_helpers import NodeProcess, wait_until
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from msg_adapters.joint_state import GRIPPER_JOINT, joint_state_to_arrays
from tref6_ros.nodes.node_support import DEFAULT_QOS
from tref6_ros.robot import NAMED_POSES, time_parameterize

pytest.importorskip("control_msgs.action", reason="control_msgs stand-in not built "
                    "(make .venv/.tref6-control-msgs)")
from tref6_ros.nodes.arm_client import ArmClient  # noqa: E402 - needs control_msgs

PARAMS = {  # this module's own action names (another module's arm may still be shutting down)
    "action_name": "/arm_client_test/follow_joint_trajectory",
    "trajectory_topic": "/joint_trajectory_controller/joint_trajectory",
    "gripper_action_name": "/arm_client_test/gripper_cmd",
    "gripper_action_type": "auto",
    "server_wait": 10.0,
    "goal_response_timeout": 30.0,
}


class Reports:
    """The client's status reports, in order."""

    def __init__(self) -> None:
        self.lines: list[tuple[str, str, str, dict]] = []
        self._lock = threading.Lock()

    def __call__(self, level: str, state: str, message: str, **fields) -> None:
        with self._lock:
            self.lines.append((level, state, message, fields))

    def messages(self) -> list[str]:
        with self._lock:
            return [line[2] for line in self.lines]

    def has(self, text: str) -> bool:
        return any(text in m for m in self.messages())


@pytest.fixture(scope="module")
def arm():
    proc = NodeProcess("arm_sim_node", {"rate": 100.0, "gripper_speed": 2.0,
                                        "action_name": PARAMS["action_name"],
                                        "gripper_action_name": PARAMS["gripper_action_name"]})
    yield proc
    proc.stop()


@pytest.fixture(scope="module")
def states(graph, arm):
    inbox = graph.subscribe("/joint_states", JointState, DEFAULT_QOS)
    assert inbox.wait_count(5), arm.output()
    return inbox


def split(msg: JointState) -> tuple[np.ndarray, float]:
    """(arm joints, knuckle) of a /joint_states message."""
    return (joint_state_to_arrays(msg).positions,
            float(msg.position[list(msg.name).index(GRIPPER_JOINT)]))


def at_rest(states) -> np.ndarray:
    def still() -> bool:
        a = split(states.snapshot()[-1])[0]
        wait_until(lambda: False, timeout=0.3)
        return np.allclose(a, split(states.snapshot()[-1])[0], atol=1e-9)
    assert wait_until(still, timeout=60)
    return split(states.snapshot()[-1])[0]


def motion_from(start: np.ndarray, fraction: float = 0.5):
    s = np.linspace(0.0, 1.0, 40)[:, None]
    waypoints = start + s * np.array([0.4, -0.2, 0.0, 0.2, 0.0, 0.2, 0.0])
    return time_parameterize(waypoints, start, velocity_fraction=fraction).validated()


def test_gripper_events_close_the_gripper_while_the_arm_waits(graph, states, arm):
    reports = Reports()
    client = ArmClient(graph.node, reports, PARAMS)
    start = at_rest(states)
    plan = motion_from(start)
    k = 20
    t_close = float(plan.times[k])
    count = len(states.snapshot())
    how = client.execute(plan, [(t_close, 0.8), (plan.duration + 1.0, 0.3)])
    assert "2 segments with 2 gripper events" in how
    assert client.busy()
    assert wait_until(lambda: reports.has("motion finished"), timeout=plan.duration + 60), \
        reports.messages()
    assert not client.busy()
    samples = [split(m) for m in states.snapshot()[count:]]
    knuckles = np.array([g for _, g in samples])
    joints = np.array([q for q, _ in samples])
    # the gripper closed fully, then went to 0.3 rad after the motion
    assert knuckles.max() == pytest.approx(0.8, abs=1e-6)
    assert knuckles[-1] == pytest.approx(0.3, abs=1e-6)
    # while it closed, the arm stood still at the split point (it waited for the result)
    closing = (knuckles > 0.05) & (knuckles < 0.75) & (np.arange(len(knuckles)) <
                                                       int(np.argmax(knuckles)))
    assert closing.sum() >= 5
    np.testing.assert_allclose(joints[closing], np.tile(plan.positions[k], (closing.sum(), 1)),
                               atol=1e-6)
    # before the close the arm moved, and it ended on the plan's last point
    assert np.abs(joints[: np.argmax(closing)] - start).max() > 0.05
    np.testing.assert_allclose(joints[-1], plan.positions[-1], atol=1e-6)
    messages = reports.messages()
    assert sum("trajectory goal accepted" in m for m in messages) == 2
    assert sum("trajectory goal succeeded: error_code 0 (SUCCESSFUL)" in m
               for m in messages) == 2
    assert any("gripper to 0.800 rad succeeded at 0.800 rad (reached_goal True)" in m
               for m in messages)


def test_stop_cancels_the_goal_and_the_arm_holds(graph, states, arm):
    reports = Reports()
    client = ArmClient(graph.node, reports, PARAMS)
    start = at_rest(states)
    plan = motion_from(start, fraction=0.15)
    client.execute(plan)
    assert wait_until(lambda: reports.has("trajectory goal accepted"), timeout=30)
    assert wait_until(lambda: np.abs(split(states.snapshot()[-1])[0] - start).max() > 0.05,
                      timeout=30)
    assert "goal cancelled" in client.stop()
    assert not client.busy()
    held = at_rest(states)
    assert 0.05 < np.abs(held - start).max()
    assert np.abs(held - plan.positions[-1]).max() > 0.05  # stopped on the way
    assert arm.wait_for_output("trajectory goal canceled")


def test_a_gripper_event_out_of_range_sends_nothing(graph, states):
    client = ArmClient(graph.node, Reports(), PARAMS)
    start = at_rest(states)
    with pytest.raises(ValueError, match="outside the knuckle range"):
        client.execute(motion_from(start), [(0.5, 1.0)])
    assert not client.busy()
    np.testing.assert_allclose(at_rest(states), start, atol=1e-9)


def test_auto_finds_a_gripper_command_server_and_uses_it(graph):
    names = {"action_name": "/gc_test/follow_joint_trajectory",
             "trajectory_topic": "/gc_test/joint_trajectory",
             "gripper_action_name": "/gc_test/gripper_cmd"}
    proc = NodeProcess("arm_sim_node", {**names, "joint_states_topic": "/gc_test/joint_states",
                                        "gripper_action_type": "gripper_command",
                                        "gripper_speed": 4.0},
                       ros_args=["-r", "__node:=arm_gripper_command"])
    try:
        states = graph.subscribe("/gc_test/joint_states", JointState, DEFAULT_QOS)
        assert states.wait_count(5), proc.output()
        reports = Reports()
        client = ArmClient(graph.node, reports, {**PARAMS, **names})
        start = split(states.snapshot()[-1])[0]
        plan = motion_from(start, fraction=0.8)
        client.execute(plan, [(float(plan.times[10]), 0.6)])
        assert wait_until(lambda: reports.has("motion finished"), timeout=plan.duration + 60), \
            reports.messages()
        assert split(states.snapshot()[-1])[1] == pytest.approx(0.6, abs=1e-6)
        assert reports.has("gripper to 0.600 rad succeeded at 0.600 rad (reached_goal True)")
    finally:
        assert proc.stop() == 0


class SilentDriver:
    """A FollowJointTrajectory server that holds every goal request unanswered until released.

    A driver that hangs: its node, in a context of its own, takes the request and does not say
    accepted or rejected; after ``release`` it accepts, and records a cancel.
    """

    def __init__(self, name: str) -> None:
        import rclpy
        from control_msgs.action import FollowJointTrajectory
        from rclpy.action import ActionServer, CancelResponse, GoalResponse
        from rclpy.callback_groups import ReentrantCallbackGroup
        from rclpy.context import Context
        from rclpy.executors import MultiThreadedExecutor

        self.asked, self.release, self.cancelled = (threading.Event(), threading.Event(),
                                                    threading.Event())
        self.context = Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node("silent_driver", context=self.context)

        def on_goal(_request):
            self.asked.set()
            self.release.wait()
            return GoalResponse.ACCEPT

        def on_cancel(_handle):
            self.cancelled.set()
            return CancelResponse.ACCEPT

        def execute(handle):
            while not handle.is_cancel_requested and self.context.ok():
                time.sleep(0.05)
            handle.canceled()
            return FollowJointTrajectory.Result()

        self.server = ActionServer(self.node, FollowJointTrajectory, name, execute,
                                   goal_callback=on_goal, cancel_callback=on_cancel,
                                   callback_group=ReentrantCallbackGroup())
        self.executor = MultiThreadedExecutor(num_threads=4, context=self.context)
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()

    def close(self) -> None:
        self.release.set()
        self.executor.shutdown(timeout_sec=2.0)
        self.server.destroy()
        self.node.destroy_node()
        self.context.try_shutdown()
        self.thread.join(5.0)


def test_a_driver_that_never_answers_a_goal_abandons_the_motion(graph):
    names = {**PARAMS, "action_name": "/silent_test/follow_joint_trajectory",
             "trajectory_topic": "/silent_test/joint_trajectory",
             "gripper_action_name": "/silent_test/gripper_cmd", "goal_response_timeout": 1.0}
    driver = SilentDriver(names["action_name"])
    try:
        sent = graph.subscribe(names["trajectory_topic"], JointTrajectory, DEFAULT_QOS)
        reports = Reports()
        client = ArmClient(graph.node, reports, names)
        plan = motion_from(np.array(NAMED_POSES["home"]))
        assert "as a FollowJointTrajectory goal" in client.execute(plan, [(0.5, 0.8)])
        assert driver.asked.wait(30)
        assert wait_until(lambda: reports.has("no answer to the trajectory goal within "
                                              "goal_response_timeout (1 s)"), timeout=30), \
            reports.messages()
        assert not client.busy()
        # the JTC's stop went out on the topic, and nothing else: no trajectory, no gripper
        assert wait_until(lambda: len(sent.snapshot()) >= 1, timeout=10)
        assert [len(m.points) for m in sent.snapshot()] == [0]
        assert not any("gripper" in m for m in reports.messages())
        # the driver answers late: the acceptance is cancelled at once
        driver.release.set()
        assert driver.cancelled.wait(30)
        assert not client.busy()
        assert [line[0] for line in reports.lines] == ["error"]
    finally:
        driver.close()
