"""arm_sim_node's actions over real DDS: FollowJointTrajectory with the JTC's semantics, gripper.

Needs control_msgs: the stand-in that ``make test`` builds into the venv (test/interfaces).
"""

import numpy as np
import pytest
from ros_helpers import NodeProcess, status_of, wait_until
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from trajectory_msgs.msg import JointTrajectory

from msg_adapters.control import gripper_goal, trajectory_goal
from msg_adapters.joint_state import GRIPPER_JOINT, joint_state_to_arrays
from msg_adapters.trajectory import plan_to_joint_trajectory
from tref6_ros.nodes.node_support import DEFAULT_QOS, STATUS_QOS
from tref6_ros.robot import NAMED_POSES, time_parameterize
from tref6_ros.robot.execution import INVALID_GOAL, INVALID_JOINTS, SUCCESSFUL

actions = pytest.importorskip("control_msgs.action", reason="control_msgs stand-in not built "
                              "(make .venv/.tref6-control-msgs)")
FJT = actions.FollowJointTrajectory
PGC = actions.ParallelGripperCommand
# This module's own action names: a server of another module's arm_sim_node, still shutting
# down, must not answer this module's goals.
ACTION = "/arm_sim_actions_test/follow_joint_trajectory"
GRIPPER = "/arm_sim_actions_test/gripper_cmd"
HOME = np.array(NAMED_POSES["home"])
SUCCEEDED, CANCELED, ABORTED = 4, 5, 6  # action_msgs/GoalStatus


@pytest.fixture(scope="module")
def node():
    proc = NodeProcess("arm_sim_node", {"rate": 100.0, "action_monitor_rate": 20.0,
                                        "action_name": ACTION, "gripper_action_name": GRIPPER})
    yield proc
    proc.stop()


@pytest.fixture(scope="module")
def io(graph, node):
    states = graph.subscribe("/joint_states", JointState, DEFAULT_QOS)
    status = graph.subscribe("/arm_sim_node/status", String, STATUS_QOS)
    topic = graph.publisher("/joint_trajectory_controller/joint_trajectory", JointTrajectory,
                            DEFAULT_QOS)
    assert states.wait_count(5), node.output()
    assert graph.wait_for_subscriber(topic), node.output()
    return states, status, topic


def measured(states) -> np.ndarray:
    return joint_state_to_arrays(states.snapshot()[-1]).positions


def knuckle(states) -> float:
    msg = states.snapshot()[-1]
    return float(msg.position[list(msg.name).index(GRIPPER_JOINT)])


def plan_to(goal: np.ndarray, start: np.ndarray, fraction: float = 0.8):
    """A validated plan from ``start`` to ``goal`` through their midpoint."""
    return time_parameterize(np.vstack([(start + goal) / 2.0, goal]), start,
                             velocity_fraction=fraction).validated()


def wait_at_rest(states) -> np.ndarray:
    """The measured joints once two /joint_states 0.3 s apart agree."""
    def still() -> bool:
        a = measured(states)
        wait_until(lambda: False, timeout=0.3)
        return np.allclose(a, measured(states), atol=1e-9)
    assert wait_until(still, timeout=60)
    return measured(states)


def test_a_good_goal_succeeds_with_feedback(graph, io):
    states, _, _ = io
    start = wait_at_rest(states)
    target = start + np.array([0.3, -0.2, 0.2, 0.2, 0.0, 0.2, 0.1])
    plan = plan_to(target, start)
    handle, feedback = graph.send_goal(FJT, ACTION, trajectory_goal(FJT, plan))
    assert handle is not None and handle.accepted
    response = graph.goal_result(handle, timeout=plan.duration + 30)
    assert response.status == SUCCEEDED, response
    assert response.result.error_code == SUCCESSFUL
    # feedback at action_monitor_rate (20 Hz): several messages during the motion
    assert len(feedback) >= max(3, int(plan.duration * 20 * 0.3)), len(feedback)
    assert list(feedback[-1].joint_names) == list(plan.joint_names)
    assert len(feedback[-1].actual.positions) == 7
    np.testing.assert_allclose(wait_at_rest(states), target, atol=1e-6)


def test_bad_goals_are_aborted_with_the_jtc_error_code(graph, io):
    states, _, _ = io
    start = wait_at_rest(states)
    msg = plan_to_joint_trajectory(plan_to(start + 0.2, start))
    msg.joint_names[0] = "joint_0"
    handle, _ = graph.send_goal(FJT, ACTION, FJT.Goal(trajectory=msg))
    response = graph.goal_result(handle)
    assert response.status == ABORTED
    assert response.result.error_code == INVALID_JOINTS
    assert "[joint_names]" in response.result.error_string
    assert "joint_0" in response.result.error_string

    fast = plan_to_joint_trajectory(plan_to(start + 0.5, start))
    for point in fast.points:  # same path in a tenth of the time: above the velocity limits
        t = point.time_from_start
        total = (t.sec * 10**9 + t.nanosec) // 10
        point.time_from_start.sec, point.time_from_start.nanosec = divmod(total, 10**9)
        point.velocities = [v * 10 for v in point.velocities]
    handle, _ = graph.send_goal(FJT, ACTION, FJT.Goal(trajectory=fast))
    response = graph.goal_result(handle)
    assert response.status == ABORTED
    assert response.result.error_code == INVALID_GOAL
    assert "velocity" in response.result.error_string
    np.testing.assert_allclose(wait_at_rest(states), start, atol=1e-9)  # never moved


def test_cancel_holds_the_arm_where_it_is(graph, io):
    states, _, _ = io
    start = wait_at_rest(states)
    target = start + np.array([0.6, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    plan = plan_to(target, start, fraction=0.2)  # several seconds
    assert plan.duration > 3.0
    handle, _ = graph.send_goal(FJT, ACTION, trajectory_goal(FJT, plan))
    assert handle.accepted
    assert wait_until(lambda: abs(measured(states)[0] - start[0]) > 0.05, timeout=30)
    cancel = handle.cancel_goal_async()
    assert wait_until(cancel.done, timeout=30)
    response = graph.goal_result(handle)
    assert response.status == CANCELED
    held = wait_at_rest(states)
    assert start[0] + 0.05 < held[0] < target[0] - 0.05  # stopped on the way


def test_a_new_goal_replaces_the_running_one(graph, io):
    states, _, _ = io
    start = wait_at_rest(states)
    first = plan_to(start + np.array([0.6, 0, 0, 0, 0, 0, 0]), start, fraction=0.2)
    old, _ = graph.send_goal(FJT, ACTION, trajectory_goal(FJT, first))
    assert old.accepted
    assert wait_until(lambda: abs(measured(states)[0] - start[0]) > 0.05, timeout=30)
    now = measured(states)
    target = now + np.array([0, 0.2, 0, 0, 0, 0, 0])
    second = plan_to(target, now)
    new, _ = graph.send_goal(FJT, ACTION, trajectory_goal(FJT, second))
    assert new.accepted
    replaced = graph.goal_result(old)
    assert replaced.status == ABORTED
    assert "new incoming action" in replaced.result.error_string
    done = graph.goal_result(new, timeout=second.duration + 30)
    assert done.status == SUCCEEDED and done.result.error_code == SUCCESSFUL
    final = wait_at_rest(states)
    assert final[1] == pytest.approx(target[1], abs=1e-6)  # the new goal's joint_2
    assert start[0] < final[0] < start[0] + 0.6 - 0.05  # joint_1 left where it was cut


def test_an_empty_trajectory_on_the_topic_stops_the_motion(graph, io):
    states, status, topic = io
    start = wait_at_rest(states)
    target = start + np.array([-0.6, 0, 0, 0, 0, 0, 0])
    handle, _ = graph.send_goal(FJT, ACTION, trajectory_goal(FJT, plan_to(target, start, 0.2)))
    assert wait_until(lambda: abs(measured(states)[0] - start[0]) > 0.05, timeout=30)
    topic.publish(JointTrajectory(joint_names=[f"joint_{i}" for i in range(1, 8)]))
    response = graph.goal_result(handle)
    assert response.status == ABORTED
    assert "empty trajectory" in response.result.error_string
    held = wait_at_rest(states)
    assert target[0] + 0.05 < held[0] < start[0] - 0.05
    assert status.wait_for(lambda m: "the JTC's stop" in status_of(m)["message"])


def test_a_gripper_goal_moves_the_knuckle_on_joint_states(graph, io):
    states, _, _ = io
    assert knuckle(states) == pytest.approx(0.0)
    handle, feedback = graph.send_goal(PGC, GRIPPER, gripper_goal(PGC, 0.8, GRIPPER_JOINT))
    assert handle is not None and handle.accepted
    response = graph.goal_result(handle)
    assert response.status == SUCCEEDED
    assert response.result.reached_goal
    assert list(response.result.state.name) == [GRIPPER_JOINT]
    assert response.result.state.position[0] == pytest.approx(0.8)
    assert feedback  # 0.8 s at 1 rad/s, feedback at 20 Hz
    assert wait_until(lambda: knuckle(states) == pytest.approx(0.8), timeout=30)
    handle, _ = graph.send_goal(PGC, GRIPPER, gripper_goal(PGC, 0.0, GRIPPER_JOINT))
    assert graph.goal_result(handle).status == SUCCEEDED
    assert wait_until(lambda: knuckle(states) == pytest.approx(0.0), timeout=30)


@pytest.mark.parametrize("position", [1.2, -0.1])
def test_an_out_of_range_gripper_goal_is_refused(graph, io, node, position):
    states, status, _ = io
    handle, _ = graph.send_goal(PGC, GRIPPER, gripper_goal(PGC, position, GRIPPER_JOINT))
    assert handle is not None and not handle.accepted
    assert status.wait_for(lambda m: "gripper goal refused" in status_of(m)["message"]
                           and f"{position:.4f}" in status_of(m)["message"])
    assert knuckle(states) == pytest.approx(0.0)
    assert node.alive()
