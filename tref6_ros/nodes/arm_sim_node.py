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
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from msg_adapters.joint_state import GRIPPER_JOINT, joint_state_msg
from msg_adapters.time import to_seconds
from msg_adapters.trajectory import joint_trajectory_to_plan
from tref6_ros.nodes.node_support import (
    DEFAULT_QOS,
    StatusReporter,
    declare_parameters,
    help_parser,
    publish_unless_shut_down,
    run_node,
)
from tref6_ros.robot.limits import default_limits
from tref6_ros.robot.model import NAMED_POSES
from tref6_ros.robot.validator import Violation
from tref6_ros.sim.arm import SimulatedController, Verdict

NAME = "arm_sim_node"
NS = 1_000_000_000


INTERFACES = """\
topics:
  subscribes  <trajectory_topic>  trajectory_msgs/JointTrajectory (reliable, volatile)
  publishes   <joint_states_topic>  sensor_msgs/JointState at `rate` Hz (reliable, volatile)
  publishes   ~/status  std_msgs/String, JSON status lines (last 10 latched): counts, final error"""


class ArmSimNode(Node):
    """Simulated Gen3 + joint_trajectory_controller on mock hardware."""

    def __init__(self) -> None:
        super().__init__(NAME)
        self._status = StatusReporter(self)
        self.params = declare_parameters(self, NAME, on_change=self._on_parameters_set)
        pose = self.params["initial_pose"]
        q0 = self.params["initial_positions"] if pose == "custom" else NAMED_POSES[pose]
        limits = default_limits()
        try:
            self._arm = SimulatedController(limits, np.asarray(q0, dtype=float),
                                            self.params["acceptance"])
        except ValueError as exc:
            from rclpy.exceptions import InvalidParameterValueException

            raise InvalidParameterValueException("initial_positions", list(q0), str(exc)) from None
        self._names = list(limits.names) + ([GRIPPER_JOINT] if self.params["publish_gripper"]
                                            else [])
        self._counts = {"received": 0, "executed": 0, "rejected": 0, "preempted": 0}
        self._last: dict[str, Any] = {}
        self._pub = self.create_publisher(JointState, self.params["joint_states_topic"],
                                          DEFAULT_QOS)
        self.create_subscription(JointTrajectory, self.params["trajectory_topic"],
                                 self._on_trajectory, DEFAULT_QOS)
        self.create_timer(1.0 / self.params["rate"], self._tick)
        self._report("info", "idle", f"holding {pose} {np.round(self._arm.step(0.0).positions, 4)}"
                     f" rad; listening on {self.params['trajectory_topic']}")

    # ------------------------------------------------------------------ helpers
    def _now(self) -> float:
        return self.get_clock().now().nanoseconds / NS

    def _report(self, level: str, state: str, message: str, **fields: Any) -> None:
        self._status.report(level, state, message, **self._counts, **self._last, **fields)

    def _on_parameters_set(self, changed: dict[str, Any]) -> None:
        if "acceptance" in changed:
            self._arm.acceptance = changed["acceptance"]

    # ------------------------------------------------------------------ callbacks
    def _tick(self) -> None:
        now_ns = self.get_clock().now().nanoseconds
        sample = self._arm.step(now_ns / NS)
        q, qd = sample.positions, sample.velocities
        if self.params["publish_gripper"]:
            q = np.append(q, self.params["gripper_position"])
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
        verdict = self._check(msg)
        if not verdict.accepted:
            self._counts["rejected"] += 1
            first = verdict.rejections[0]
            more = f" (+{len(verdict.rejections) - 1} more)" if len(verdict.rejections) > 1 else ""
            state = "executing" if self._arm.executing else "idle"
            self._report("error", state, f"trajectory rejected {first}{more}; the arm "
                         f"{'continues its motion' if state == 'executing' else 'stays put'}",
                         rule=first.rule, point=first.point,
                         rules=[v.rule for v in verdict.rejections])
            return
        if verdict.preempted:
            self._counts["preempted"] += 1
        for warning in verdict.warnings:
            self.get_logger().warning(f"accepted despite {warning} (acceptance=controller)")
        n, duration = len(msg.points), to_seconds(msg.points[-1].time_from_start)
        self._report("info", "executing", f"executing a trajectory of {n} points, {duration:.3f} s"
                     + (" (replacing the motion in progress)" if verdict.preempted else ""),
                     warnings=[v.rule for v in verdict.warnings])

    def _check(self, msg: JointTrajectory) -> Verdict:
        """Convert and check ``msg``; message-level faults become a point_sizes rejection."""
        if any(len(p.effort) for p in msg.points):
            return _refused("point_sizes", "effort must be empty (the Gen3 JTC has no effort "
                            "command interface)")
        try:
            plan = joint_trajectory_to_plan(msg)
        except ValueError as exc:
            return _refused("point_sizes", str(exc))
        return self._arm.receive(plan, self._now())


def _refused(rule: str, message: str) -> Verdict:
    return Verdict(False, [Violation(rule, None, message)], [])


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``ros2 run tref6_ros arm_sim_node``."""
    parser = help_parser(NAME, "Stand-in Kinova Gen3 behind a joint_trajectory_controller: "
                         "checks and executes JointTrajectory messages, publishes /joint_states.",
                         INTERFACES)
    return run_node(ArmSimNode, parser, argv)


if __name__ == "__main__":
    raise SystemExit(main())
