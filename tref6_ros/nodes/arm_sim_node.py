"""arm_sim_node: a stand-in Gen3 arm behind a joint_trajectory_controller (for demos and tests).

Publishes ``/joint_states`` (sensor_msgs/JointState: joint_1 ... joint_7 and the Robotiq
gripper joint) at ``rate`` Hz from ``initial_pose``. Subscribes
``/joint_trajectory_controller/joint_trajectory`` (trajectory_msgs/JointTrajectory), checks
each message with the robot package's validator (the JTC's acceptance rules, plus the joint
limits unless ``acceptance`` is ``controller``) and executes an accepted one as the JTC does
(see :mod:`tref6_ros.sim.arm`): from the current state, cubic through points with velocities,
linear through positions-only points, joints mapped by name. A rejected message is logged
with the rule it breaks and ignored: the arm keeps holding (or finishing) what it was doing.
``~/status`` reports the executed / rejected / preempted counts and each motion's final error.

An empty JointTrajectory (no points) on the topic is the JTC's stop: the arm holds where it is.

With control_msgs installed it also serves, as the Gen3 driver does:

- ``control_msgs/action/FollowJointTrajectory`` on ``action_name`` with the JTC's semantics:
  each goal is checked by the same rules; a bad one is aborted at once with the JTC's
  ``error_code`` (INVALID_JOINTS for joint names, OLD_HEADER_TIMESTAMP for a stamp in the past,
  INVALID_GOAL otherwise; :func:`tref6_ros.robot.execution.jtc_error`) and an
  ``error_string`` naming the rule (the Jazzy JTC rejects such a goal outright; aborting carries
  the reason to the client). A good one executes from the measured state with feedback
  (desired, actual, error) at ``action_monitor_rate``; cancel holds the arm where it is; a new
  goal (or topic message) replaces the running one, which is aborted with the JTC's "Current
  goal cancelled due to new incoming action."; SUCCESSFUL when the time is up (no tolerances,
  as configured on the Gen3).
- the Robotiq gripper (when ``publish_gripper``) on ``gripper_action_name``: a
  ``ParallelGripperCommand`` (or ``GripperCommand``, ``gripper_action_type``) goal moves
  ``robotiq_85_left_knuckle_joint`` at ``gripper_speed`` to its position; a position outside
  0.0 .. 0.8 rad is refused. The knuckle's position is on ``/joint_states``.

Without control_msgs the node says so once and serves only the topic.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from msg_adapters.control import (
    goal_to_plan,
    gripper_goal_position,
    gripper_state,
    trajectory_feedback,
)
from msg_adapters.joint_state import GRIPPER_JOINT, joint_state_msg
from msg_adapters.time import to_seconds
from msg_adapters.trajectory import joint_trajectory_to_plan
from tref6_ros.nodes.arm_client import control_actions
from tref6_ros.nodes.node_support import (
    DEFAULT_QOS,
    StatusReporter,
    declare_parameters,
    help_parser,
    publish_unless_shut_down,
    run_node,
)
from tref6_ros.nodes.stopping import STOP
from tref6_ros.robot.execution import jtc_error, knuckle_refusal
from tref6_ros.robot.limits import default_limits
from tref6_ros.robot.model import NAMED_POSES
from tref6_ros.robot.validator import Violation
from tref6_ros.sim.arm import SimulatedController, Verdict
from tref6_ros.sim.gripper import SimulatedGripper

NAME = "arm_sim_node"
NS = 1_000_000_000
PREEMPTED = "Current goal cancelled due to new incoming action."  # the JTC's words


INTERFACES = """\
topics:
  subscribes  <trajectory_topic>  trajectory_msgs/JointTrajectory (reliable, volatile)
  publishes   <joint_states_topic>  sensor_msgs/JointState at `rate` Hz (reliable, volatile)
  publishes   ~/status  std_msgs/String, JSON status lines (last 10 latched): counts, final error
actions (with control_msgs installed):
  serves      <action_name>  control_msgs/action/FollowJointTrajectory (the JTC's semantics)
  serves      <gripper_action_name>  control_msgs/action/ParallelGripperCommand, or
              GripperCommand (gripper_action_type); knuckle 0.0 open .. 0.8 closed"""


class ArmSimNode(Node):
    """Simulated Gen3 + joint_trajectory_controller (+ Robotiq gripper) on mock hardware.

    ``name`` is the node's (and its schema's) name: mujoco_sim_node subclasses this node and
    replaces the arm and the gripper (:meth:`_make_arm`, :meth:`_make_gripper`) by the
    physical world's, behind the same calls.
    """

    def __init__(self, name: str = NAME) -> None:
        super().__init__(name)
        self._status = StatusReporter(self)
        self.params = declare_parameters(self, name, on_change=self._on_parameters_set)
        pose = self.params["initial_pose"]
        q0 = self.params["initial_positions"] if pose == "custom" else NAMED_POSES[pose]
        limits = default_limits()
        try:
            self._arm = self._make_arm(limits, np.asarray(q0, dtype=float))
        except ValueError as exc:
            from rclpy.exceptions import InvalidParameterValueException

            raise InvalidParameterValueException("initial_positions", list(q0), str(exc)) from None
        self._gripper = self._make_gripper()
        self._lock = threading.Lock()  # the arm and gripper state (timer vs action threads)
        self._motion = 0  # id of the latest accepted motion (topic or action)
        self._done = 0  # id of the last motion that ran to its end
        self._ended: dict[int, str] = {}  # motion id -> why it ended early (stop, replaced)
        self._grip = 0  # id of the latest gripper command
        self._sample = self._arm.step(0.0)  # the state at the last tick
        self._names = list(limits.names) + ([GRIPPER_JOINT] if self.params["publish_gripper"]
                                            else [])
        self._counts = {"received": 0, "executed": 0, "rejected": 0, "preempted": 0}
        self._last: dict[str, Any] = {}
        self._pub = self.create_publisher(JointState, self.params["joint_states_topic"],
                                          DEFAULT_QOS)
        self.create_subscription(JointTrajectory, self.params["trajectory_topic"],
                                 self._on_trajectory, DEFAULT_QOS)
        self.create_timer(1.0 / self.params["rate"], self._tick)
        self._servers: list[Any] = []
        served = self._serve_actions()
        self._report("info", "idle", f"holding {pose} {np.round(self._arm.step(0.0).positions, 4)}"
                     f" rad; listening on {self.params['trajectory_topic']}{served}")

    def _serve_actions(self) -> str:
        """Create the action servers when control_msgs is there; the text saying which."""
        actions = control_actions()
        if actions.missing:
            self.get_logger().warning(f"{actions.missing}: serving the trajectory topic only "
                                      "(no FollowJointTrajectory, no gripper action)")
            return ""
        group = ReentrantCallbackGroup()
        name = self.params["action_name"]
        self._servers.append(ActionServer(self, actions.follow, name, self._execute_trajectory,
                     goal_callback=lambda goal: GoalResponse.ACCEPT,
                     cancel_callback=lambda handle: CancelResponse.ACCEPT,
                     callback_group=group))
        served = f" and serving {name}"
        if self.params["publish_gripper"]:
            kind = self.params["gripper_action_type"]
            gripper = self.params["gripper_action_name"]
            self._servers.append(ActionServer(
                self, actions.gripper(kind), gripper, self._execute_gripper,
                goal_callback=self._gripper_goal,
                cancel_callback=lambda handle: CancelResponse.ACCEPT, callback_group=group))
            served += f", {gripper} ({kind})"
        return served

    def destroy_node(self) -> None:
        """Destroy the action servers too (rclpy's destroy_node leaves them in the graph)."""
        for server in self._servers:
            server.destroy()
        super().destroy_node()

    def _make_arm(self, limits: Any, q0: np.ndarray) -> Any:
        """The arm behind the controller: here the mock hardware's controller itself."""
        return SimulatedController(limits, q0, self.params["acceptance"])

    def _make_gripper(self) -> Any:
        """The gripper: here the stand-in knuckle moving at constant speed."""
        return SimulatedGripper(self.params["gripper_position"], self.params["gripper_speed"])

    # ------------------------------------------------------------------ helpers
    def _now(self) -> float:
        return self.get_clock().now().nanoseconds / NS

    def _report(self, level: str, state: str, message: str, **fields: Any) -> None:
        self._status.report(level, state, message, **self._counts, **self._last, **fields)

    def _on_parameters_set(self, changed: dict[str, Any]) -> None:
        if "acceptance" in changed:
            self._arm.acceptance = changed["acceptance"]
        if "gripper_position" in changed:
            with self._lock:
                self._grip += 1
                self._gripper.set(changed["gripper_position"])

    # ------------------------------------------------------------------ callbacks
    def _tick(self) -> None:
        now_ns = self.get_clock().now().nanoseconds
        with self._lock:
            sample = self._sample = self._arm.step(now_ns / NS)
            knuckle = self._gripper.step(now_ns / NS)
            if sample.finished is not None:
                self._done = self._motion
        q, qd = sample.positions, sample.velocities
        if self.params["publish_gripper"]:
            q = np.append(q, knuckle)
            qd = np.append(qd, 0.0)
        msg = joint_state_msg(self._names, q, qd, stamp_ns=now_ns)
        if not publish_unless_shut_down(self, self._pub, msg):
            return
        if sample.finished is not None:
            done = sample.finished
            self._counts["executed"] += 1
            self._last = {"final_error": done.error, "final_positions": done.final,
                          "target": done.target}
            self._report("info", "idle", f"trajectory executed in {done.duration:.3f} s; final "
                         f"error {done.error:.2e} rad against its last point")

    def _on_trajectory(self, msg: JointTrajectory) -> None:
        self._counts["received"] += 1
        if not msg.points:
            with self._lock:
                moving = self._end_motion("stopped by an empty trajectory on the topic")
            self._report("info", "idle", "empty trajectory received (the JTC's stop): "
                         + ("the arm holds where it is" if moving else "the arm was at rest"))
            return
        self._receive(self._check(msg), msg, "on the topic")

    def _receive(self, verdict: Verdict, msg: JointTrajectory, how: str) -> int:
        """Report what the controller did with a trajectory; its motion id (0 if rejected)."""
        if not verdict.accepted:
            self._counts["rejected"] += 1
            first = verdict.rejections[0]
            more = f" (+{len(verdict.rejections) - 1} more)" if len(verdict.rejections) > 1 else ""
            state = "executing" if self._arm.executing else "idle"
            self._report("error", state, f"trajectory {how} rejected {first}{more}; the arm "
                         f"{'continues its motion' if state == 'executing' else 'stays put'}",
                         rule=first.rule, point=first.point,
                         rules=[v.rule for v in verdict.rejections])
            return 0
        with self._lock:
            previous = self._motion
            self._motion += 1
            self._ended = {k: v for k, v in self._ended.items() if k > previous - 8}
            self._ended[previous] = PREEMPTED
            motion = self._motion
            if not self._arm.executing:  # a single point at t = 0: already there
                self._done = motion
        if verdict.preempted:
            self._counts["preempted"] += 1
        for warning in verdict.warnings:
            self.get_logger().warning(f"accepted despite {warning} (acceptance=controller)")
        n, duration = len(msg.points), to_seconds(msg.points[-1].time_from_start)
        self._report("info", "executing", f"executing a trajectory of {n} points, {duration:.3f} s"
                     + (" (replacing the motion in progress)" if verdict.preempted else "")
                     + ("" if how == "on the topic" else f" ({how})"),
                     warnings=[v.rule for v in verdict.warnings])
        return motion

    def _end_motion(self, why: str) -> bool:
        """Hold the arm (caller holds the lock); True if it was moving."""
        moving = self._arm.stop(self._now())
        self._ended[self._motion] = why
        self._motion += 1
        self._done = self._motion
        return moving

    def _check(self, msg: JointTrajectory, goal: Any = None) -> Verdict:
        """Convert and check ``msg`` (of ``goal``, if given); message faults: point_sizes."""
        if any(len(p.effort) for p in msg.points):
            return _refused("point_sizes", "effort must be empty (the Gen3 JTC has no effort "
                            "command interface)")
        try:
            plan = joint_trajectory_to_plan(msg) if goal is None else goal_to_plan(goal)
        except ValueError as exc:
            return _refused("point_sizes", str(exc))
        with self._lock:
            return self._arm.receive(plan, self._now())

    # ------------------------------------------------------------------ FollowJointTrajectory
    def _execute_trajectory(self, handle: Any) -> Any:
        """Run one goal to its end: aborted if invalid or replaced, canceled, or SUCCESSFUL."""
        action = control_actions().follow
        trajectory = handle.request.trajectory
        verdict = self._check(trajectory, handle.request)
        motion = self._receive(verdict, trajectory, "as an action goal")
        if not motion:
            return _finish(handle.abort, action, *jtc_error(verdict.rejections))
        period = 1.0 / self.params["action_monitor_rate"]
        names = list(self._arm.joint_names)
        started = time.monotonic()
        while True:
            with self._lock:
                current, done = self._motion, self._done
                if handle.is_cancel_requested and current == motion:
                    self._end_motion("canceled")
                    current = self._motion
            if handle.is_cancel_requested:
                self._report("info", "idle", "trajectory goal canceled: the arm holds where it is")
                return _finish(handle.canceled, action, 0, "canceled")
            if current != motion and done != motion:
                return _finish(handle.abort, action, 0, self._ended.pop(motion, PREEMPTED))
            if done == motion:
                return _finish(handle.succeed, action, 0, "")
            if STOP.is_set() or not self.context.ok():
                return _finish(handle.abort, action, 0, "the controller is shutting down")
            sample = self._sample  # the timer's: a step here could take its `finished`
            state = (sample.positions, sample.velocities)
            stamp = self.get_clock().now().to_msg()
            handle.publish_feedback(trajectory_feedback(action, names, state, state, stamp,
                                                        time.monotonic() - started))
            time.sleep(period)

    # ------------------------------------------------------------------ gripper
    def _gripper_position(self, goal: Any) -> float:
        if self.params["gripper_action_type"] == "parallel":
            return gripper_goal_position(goal, GRIPPER_JOINT)
        return float(goal.command.position)

    def _gripper_goal(self, goal: Any) -> GoalResponse:
        try:
            position = self._gripper_position(goal)
        except ValueError as exc:
            reason = str(exc)
        else:
            reason = knuckle_refusal(position)
        if reason:
            self._report("error", "idle", f"gripper goal refused: {reason}")
            return GoalResponse.REJECT
        return GoalResponse.ACCEPT

    def _execute_gripper(self, handle: Any) -> Any:
        """Move the knuckle to the goal's position; succeed there, or canceled/replaced."""
        action = control_actions().gripper(self.params["gripper_action_type"])
        target = self._gripper_position(handle.request)
        with self._lock:
            self._grip += 1
            mine = self._grip
            self._gripper.command(target, self._now())
        self._report("info", "gripper", f"gripper moving to {target:.3f} rad")
        period = 1.0 / self.params["action_monitor_rate"]
        while True:
            with self._lock:
                position = self._gripper.step(self._now())
                reached, current = self._gripper.reached, self._grip
                if handle.is_cancel_requested and current == mine:
                    self._gripper.stop(self._now())
            result = self._gripper_message(action.Result(), position, reached)
            if handle.is_cancel_requested:
                handle.canceled()
                return result
            if current != mine or STOP.is_set():
                handle.abort()
                return result
            if reached:
                handle.succeed()
                self._report("info", "gripper", f"gripper at {position:.3f} rad")
                return result
            handle.publish_feedback(self._gripper_message(action.Feedback(), position, False))
            time.sleep(period)

    def _gripper_message(self, msg: Any, position: float, reached: bool) -> Any:
        """A gripper result or feedback of either action type."""
        if hasattr(msg, "state"):
            return gripper_state(msg, GRIPPER_JOINT, position, self.get_clock().now().to_msg(),
                                 reached if hasattr(msg, "reached_goal") else None)
        msg.position, msg.reached_goal = float(position), bool(reached)
        return msg


def _finish(transition: Any, action: Any, code: int, text: str) -> Any:
    """Set the goal's terminal state with ``transition`` and return its result."""
    transition()
    return action.Result(error_code=int(code), error_string=text)


def _refused(rule: str, message: str) -> Verdict:
    return Verdict(False, [Violation(rule, None, message)], [])


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``ros2 run tref6_ros arm_sim_node``."""
    parser = help_parser(NAME, "Stand-in Kinova Gen3 behind a joint_trajectory_controller: "
                         "checks and executes JointTrajectory messages, publishes /joint_states.",
                         INTERFACES)
    return run_node(ArmSimNode, parser, argv, num_threads=6)


if __name__ == "__main__":
    raise SystemExit(main())
