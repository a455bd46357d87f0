"""arm_sim_node as a process over real DDS: executes validated trajectories, rejects bad ones."""


import numpy as np
import pytest
from ros_helpers import NodeProcess, node_help, stand_in_arm_io, status_of, wait_until
from trajectory_msgs.msg import JointTrajectory

from msg_adapters.joint_state import ARM_JOINTS, GRIPPER_JOINT, joint_state_to_arrays
from msg_adapters.time import duration_msg
from msg_adapters.trajectory import plan_to_joint_trajectory
from tref6_ros.robot import NAMED_POSES, time_parameterize

TOPIC = "/joint_trajectory_controller/joint_trajectory"
HOME = np.array(NAMED_POSES["home"])
TOL = 1e-6  # rad: the stand-in tracks perfectly, so the end state is the last point


@pytest.fixture(scope="module")
def node():
    proc = NodeProcess("arm_sim_node", {"rate": 100.0})
    yield proc
    proc.stop()


@pytest.fixture(scope="module")
def io(graph, node):
    return stand_in_arm_io(graph, node)


def measured(states) -> np.ndarray:
    """The arm joints of the latest /joint_states, mapped by name."""
    return joint_state_to_arrays(states.snapshot()[-1]).positions


def last_status(status) -> dict:
    return status_of(status.snapshot()[-1])


def wait_status(status, predicate, start=0):
    return status.wait_for(lambda m: predicate(status_of(m)), start=start)


def wait_idle(status, start=0):
    """Wait until the arm finished the motion it was executing."""
    return wait_status(
        status, lambda s: s["state"] == "idle" and "executed" in s["message"], start=start
    )


def shuffled(msg: JointTrajectory, order: list[int]) -> JointTrajectory:
    """The same trajectory with its joints listed in another order (the JTC maps by name)."""
    msg.joint_names = [msg.joint_names[i] for i in order]
    for p in msg.points:
        p.positions = [p.positions[i] for i in order]
        p.velocities = [p.velocities[i] for i in order]
    return msg


def trajectory_to(goal: np.ndarray, start: np.ndarray) -> tuple[JointTrajectory, np.ndarray]:
    """A validated two-waypoint trajectory from ``start`` to ``goal`` as a message."""
    plan = time_parameterize(np.vstack([(start + goal) / 2.0, goal]), start).validated()
    return plan_to_joint_trajectory(plan), plan.positions[-1]


def assert_stays_at(states, q, seconds=1.0):
    count = len(states.snapshot())
    assert wait_until(lambda: len(states.snapshot()) >= count + int(seconds * 50), timeout=30)
    for msg in states.snapshot()[count:]:
        np.testing.assert_allclose(joint_state_to_arrays(msg).positions, q, atol=1e-12)


def test_help_needs_no_ros_graph():
    out = node_help("arm_sim_node")
    assert TOPIC in out


def test_starts_at_home_with_every_joint(io):
    _, states, _ = io
    msg = states.snapshot()[-1]
    assert list(msg.name) == [*ARM_JOINTS, GRIPPER_JOINT]
    sample = joint_state_to_arrays(msg)
    np.testing.assert_allclose(sample.positions, HOME, atol=1e-12)
    assert sample.gripper == 0.0
    assert len(msg.velocity) == len(msg.name)


def test_executes_a_validated_trajectory_mapping_joints_by_name(io, node):
    pub, states, status = io
    goal = HOME + np.array([0.25, -0.2, 0.3, 0.35, -0.3, 0.2, 0.4])
    msg, last = trajectory_to(goal, measured(states))
    msg = shuffled(msg, [6, 2, 0, 4, 1, 5, 3])
    before_states, before_status = len(states.snapshot()), len(status.snapshot())
    pub.publish(msg)
    done = wait_idle(status, start=before_status)
    assert done is not None, node.output()
    report = status_of(done)
    assert report["executed"] == 1 and report["rejected"] == 0
    assert report["final_error"] < TOL
    assert wait_until(lambda: len(states.snapshot()) > before_states + 10)
    np.testing.assert_allclose(measured(states), last, atol=TOL)
    # It moved through the trajectory (many small steps), it did not jump to the goal.
    path = np.array([joint_state_to_arrays(m).positions for m in states.snapshot()[before_states:]])
    steps = np.abs(np.diff(path, axis=0)).max(axis=1)
    assert (steps > 1e-6).sum() > 20
    assert steps.max() < 1.3963 * 0.05  # < velocity limit x 50 ms, even with dropped samples


@pytest.mark.parametrize(
    ("breakage", "rule"),
    [
        ("repeat_time", "time_strictly_increasing"),
        ("drop_joint", "joint_names"),
        ("moving_end", "last_velocity_zero"),
        ("too_fast", "segment_velocity"),
    ],
)
def test_a_trajectory_breaking_a_rule_is_rejected_and_the_arm_stays(io, node, breakage, rule):
    pub, states, status = io
    here = measured(states)
    msg, _ = trajectory_to(here + 0.2, here)
    if breakage == "repeat_time":
        msg.points[1].time_from_start = msg.points[0].time_from_start
    elif breakage == "drop_joint":
        msg.joint_names = list(msg.joint_names[:6])
        for p in msg.points:
            p.positions, p.velocities = list(p.positions[:6]), list(p.velocities[:6])
    elif breakage == "moving_end":
        msg.points[-1].velocities = [0.1] * 7
    else:
        msg.points[0].time_from_start = duration_msg(0.01)
    before = len(status.snapshot())
    executed = last_status(status)["executed"]
    pub.publish(msg)
    got = wait_status(status, lambda s: s["level"] == "error", start=before)
    assert got is not None, node.output()
    report = status_of(got)
    assert report["rule"] == rule and f"[{rule}]" in report["message"]
    assert "stays put" in report["message"] and report["executed"] == executed
    assert_stays_at(states, here)
    assert node.alive()


def test_a_new_trajectory_replaces_the_running_one(io, node):
    pub, states, status = io
    start = measured(states)
    slow = time_parameterize(
        np.vstack([start + 0.4, start + 0.8]), start, velocity_fraction=0.2
    ).validated()
    assert slow.duration > 2.0
    before = len(status.snapshot())
    pub.publish(plan_to_joint_trajectory(slow))
    assert wait_status(status, lambda s: s["state"] == "executing", start=before), node.output()
    assert wait_until(lambda: np.abs(measured(states) - start).max() > 0.05)
    goal = start - 0.2
    msg, last = trajectory_to(goal, measured(states))
    executed = last_status(status)["executed"]
    pub.publish(msg)
    done = wait_idle(status, start=before)
    assert done is not None, node.output()
    report = status_of(done)
    assert report["preempted"] >= 1 and report["executed"] == executed + 1
    np.testing.assert_allclose(measured(states), last, atol=TOL)
    assert_stays_at(states, last, seconds=0.5)


def test_controller_acceptance_tolerates_package_rules_only(graph, io, node):
    pub, states, status = io
    (result,) = graph.set_parameters("/arm_sim_node", {"acceptance": "magic"})
    assert not result.successful and "must be one of all, controller" in result.reason
    (result,) = graph.set_parameters("/arm_sim_node", {"rate": 10.0})
    assert not result.successful and "read-only" in result.reason
    (result,) = graph.set_parameters("/arm_sim_node", {"acceptance": "controller"})
    assert result.successful, result.reason
    try:
        here = measured(states)
        msg, last = trajectory_to(here + 0.2, here)
        msg.points[0].time_from_start = duration_msg(0.05)  # too fast: a package rule only
        before = len(status.snapshot())
        pub.publish(msg)
        done = wait_idle(status, start=before)
        assert done is not None, node.output()
        np.testing.assert_allclose(measured(states), last, atol=TOL)
        assert "accepted despite [segment_velocity]" in node.output()
        msg.points[1].time_from_start = msg.points[0].time_from_start  # a JTC rule still rejects
        before = len(status.snapshot())
        pub.publish(msg)
        got = wait_status(status, lambda s: s["level"] == "error", start=before)
        assert got is not None and status_of(got)["rule"] == "time_strictly_increasing"
    finally:
        (result,) = graph.set_parameters("/arm_sim_node", {"acceptance": "all"})
        assert result.successful


def test_initial_pose_outside_the_limits_stops_with_a_reason():
    q = list(HOME)
    q[1] = 3.0  # joint_2 is limited to +-2.24 rad
    proc = NodeProcess(
        "arm_sim_node",
        {"initial_pose": "custom", "initial_positions": q},
        ros_args=["-r", "__node:=arm_sim_bad", "-r", "/joint_states:=/bad_states"],
    )
    try:
        assert wait_until(lambda: not proc.alive(), timeout=60), proc.output()
        assert proc.proc.returncode == 2
        assert "joint_2 = 3.000000 rad" in proc.output()
    finally:
        proc.stop()
