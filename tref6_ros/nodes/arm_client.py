"""The arm's execution client: a validated plan to the Gen3's controllers, and back.

:class:`ArmClient` (used by dmp_node) sends a :class:`~tref6_ros.robot.trajectory.ValidatedPlan`

- through ``control_msgs/action/FollowJointTrajectory`` (``action_name``) when that server
  exists (checked with a wait of ``server_wait`` s before each motion), else on the
  JointTrajectory topic, saying so in ONE log line (again only after the server was seen);
- with gripper events ``(time s from the motion's start, knuckle position 0..0.8)``: on the
  action path the plan is split at the events
  (:func:`tref6_ros.robot.execution.execution_steps`), and each gripper goal's result is
  awaited before the next arm segment; on the topic path the whole plan goes out at once and
  the gripper goals are timed by the clock.

The gripper is ``control_msgs/action/ParallelGripperCommand`` (the current Gen3 driver) or
``control_msgs/action/GripperCommand`` on ``gripper_action_name``: ``gripper_action_type``
``auto`` reads the server's type from the graph (its feedback topic's type). Acceptance,
rejection, feedback (at most one line a second), the result's ``error_code`` /
``error_string`` and every gripper result go to the ``report`` callback. A goal that gets no
answer (accepted or rejected) within ``goal_response_timeout`` s abandons the execution: an
error on status, no further step is sent, the JTC's stop goes out on the topic, and a late
acceptance is cancelled (a driver that hangs must not leave the client waiting, nor move the
arm later).
:meth:`ArmClient.busy` says whether a motion runs; :meth:`ArmClient.stop` cancels the arm goal
and the gripper goal (topic path: the JTC's stop, an empty JointTrajectory). Where
control_msgs is not installed, only the topic is used (said once).
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

from rclpy.action import ActionClient
from trajectory_msgs.msg import JointTrajectory

from msg_adapters.control import gripper_goal, gripper_reached, trajectory_goal
from msg_adapters.joint_state import GRIPPER_JOINT
from msg_adapters.trajectory import plan_to_joint_trajectory
from tref6_ros.nodes.node_support import DEFAULT_QOS, publish_unless_shut_down, wait_for_server
from tref6_ros.robot.execution import ERROR_NAMES, ArmSegment, GripperStep, execution_steps

FEEDBACK_PERIOD = 1.0  # s between two feedback status lines
STOP_SETTLE = 0.2  # s for a cancel request to leave the process before it exits
_STATUS = {4: "succeeded", 5: "canceled", 6: "aborted"}  # action_msgs/GoalStatus
GRIPPER_FEEDBACK = {"control_msgs/action/ParallelGripperCommand_FeedbackMessage": "parallel",
                    "control_msgs/action/GripperCommand_FeedbackMessage": "gripper_command"}
"""A server's type, by the type of its feedback topic (only servers publish it)."""

Report = Callable[..., None]  # report(level, state, message, **fields)


@dataclass(frozen=True)
class ControlActions:
    """The control_msgs action classes, or why they are missing."""

    follow: Any = None
    parallel: Any = None
    gripper_command: Any = None
    missing: str = ""

    def gripper(self, kind: str) -> Any:
        """The gripper action class of ``kind`` ('parallel' or 'gripper_command')."""
        return self.parallel if kind == "parallel" else self.gripper_command


@lru_cache(maxsize=1)
def control_actions() -> ControlActions:
    """control_msgs' FollowJointTrajectory and gripper actions, imported once."""
    try:
        from control_msgs.action import (
            FollowJointTrajectory,
            GripperCommand,
            ParallelGripperCommand,
        )
    except ImportError as exc:
        return ControlActions(missing=f"control_msgs is not installed ({exc})")
    return ControlActions(FollowJointTrajectory, ParallelGripperCommand, GripperCommand)


class ArmClient:
    """Executes validated plans (with gripper events) and stops them; reports through ``report``.

    Parameters
    ----------
    node
        The owning node (its executor runs the action callbacks).
    report
        ``report(level, state, message, **fields)``, e.g. a StatusReporter's ``report``.
    params
        ``action_name``, ``trajectory_topic``, ``gripper_action_name``, ``gripper_action_type``
        (auto, parallel, gripper_command), ``server_wait`` (s) and ``goal_response_timeout``
        (s).
    callback_group
        Group of the action clients' callbacks.
    """

    def __init__(self, node: Any, report: Report, params: dict[str, Any],
                 callback_group: Any = None) -> None:
        self._node = node
        self._report = report
        self._params = params  # live: the node updates it on parameter changes
        self._group = callback_group
        self._lock = threading.RLock()
        self._actions = control_actions()
        self._topic = node.create_publisher(JointTrajectory, params["trajectory_topic"],
                                            DEFAULT_QOS)
        self._follow = (None if self._actions.follow is None or not params["action_name"] else
                        ActionClient(node, self._actions.follow, params["action_name"],
                                     callback_group=callback_group))
        self._grippers: dict[str, Any] = {}
        self._matched: set[Any] = set()  # clients whose server was seen (and match settled)
        if not self._actions.missing and params["gripper_action_type"] != "auto":
            self._gripper_of(params["gripper_action_type"])
        self._run = 0  # id of the current execution; callbacks of older ones are ignored
        self._steps: deque[ArmSegment | GripperStep] = deque()
        self._handle: Any = None  # goal handle of the running arm or gripper goal
        self._gripper_handle: Any = None  # the last gripper goal (either path)
        self._active = False  # an execution is in progress (action path)
        self._topic_until = 0.0  # monotonic end of a motion sent on the topic
        self._timers: list[Any] = []
        self._path = ""  # "action" or "topic": the path of the last execution
        self._noted_topic = False
        self._last_feedback = 0.0
        if self._actions.missing:
            node.get_logger().warning(f"{self._actions.missing}: trajectories go out on "
                                      f"{params['trajectory_topic']} only, no gripper commands")
            self._noted_topic = True

    # ------------------------------------------------------------------ public
    def busy(self) -> bool:
        """Whether a motion runs: an action goal or gripper step, or a topic motion's time."""
        with self._lock:
            return self._active or time.monotonic() < self._topic_until

    def goal_active(self) -> bool:
        """Whether an action-path motion runs (a trajectory goal, or a gripper step of it)."""
        with self._lock:
            return self._active

    @property
    def path(self) -> str:
        """``'action'`` or ``'topic'``: how the last motion was sent ('' before any)."""
        return self._path

    def execute(self, plan: Any, events: Sequence[Any] = ()) -> str:
        """Send ``plan`` (a ValidatedPlan) with gripper ``events``; returns how it was sent.

        ``events``: ``(time, position)`` pairs or objects with those attributes (the motion's
        gripper events): s from the motion's start, knuckle position 0.0 open .. 0.8 closed.

        Replaces a motion in progress (the controller starts the new one from the measured
        state). Raises ValueError for an event out of range (nothing is sent then).
        """
        steps = execution_steps(plan, events)
        if self._follow is not None and self._server_ready(self._follow):
            self._noted_topic = False
            with self._lock:
                self._cancel_timers()
                self._run += 1
                self._steps = deque(steps)
                self._active, self._path, self._topic_until = True, "action", 0.0
                run = self._run
            self._next(run)
            where = f"as a FollowJointTrajectory goal on {self._params['action_name']}"
            if events:
                where += f" in {sum(isinstance(s, ArmSegment) for s in steps)} segments with " \
                         f"{len(events)} gripper events"
            return where
        return self._execute_on_topic(plan, steps)

    def stop(self) -> str:
        """Cancel the running goals (topic path: publish an empty trajectory); what was done."""
        with self._lock:
            self._run += 1
            self._steps.clear()
            handle, self._handle = self._handle, None
            active, self._active = self._active, False
            self._topic_until = 0.0
            self._cancel_timers()
            gripper, self._gripper_handle = self._gripper_handle, None
        done = []
        for goal in {id(g): g for g in (handle, gripper) if g is not None}.values():
            goal.cancel_goal_async()
            done.append("gripper goal cancelled" if goal is gripper else "goal cancelled")
        if handle is None or not active:
            stop = JointTrajectory(joint_names=list(self._joint_names()))
            publish_unless_shut_down(self._node, self._topic, stop)
            done.append(f"empty trajectory (the JTC's stop) on {self._topic.topic_name}")
        return ", ".join(done)

    def _server_ready(self, client: Any) -> bool:
        """Whether ``client``'s server is there (waiting ``server_wait`` s for it)."""
        ready = wait_for_server(client, float(self._params["server_wait"]),
                                just_made=client not in self._matched)
        if ready:
            self._matched.add(client)
        return ready

    def stop_and_settle(self) -> str:
        """:meth:`stop`, then give the requests STOP_SETTLE s to leave (at shutdown)."""
        text = self.stop()
        time.sleep(STOP_SETTLE)
        return text

    # ------------------------------------------------------------------ topic path
    def _execute_on_topic(self, plan: Any, steps: list) -> str:
        name = self._params["action_name"]
        why = self._actions.missing or (f"no FollowJointTrajectory server on {name}" if name
                                        else "action_name is empty")
        if not self._noted_topic:
            self._node.get_logger().warning(f"{why}: sending on {self._topic.topic_name}")
            self._noted_topic = True
        with self._lock:
            self._run += 1
            self._steps.clear()
            self._cancel_timers()
            self._active, self._path = False, "topic"
            self._topic_until = time.monotonic() + plan.duration
            run = self._run
        publish_unless_shut_down(self._node, self._topic, plan_to_joint_trajectory(plan))
        grippers = [s for s in steps if isinstance(s, GripperStep)]
        for step in grippers:
            self._after(step.time, lambda step=step: run == self._run
                        and self._send_gripper(run, step, then_next=False))
        where = f"on {self._topic.topic_name} ({why})"
        return where + (f"; {len(grippers)} gripper events timed by the clock" if grippers
                        else "")

    def _after(self, delay: float, action: Callable[[], Any]) -> None:
        """Run ``action`` once, ``delay`` s from now, on the node's executor."""
        holder: list[Any] = []

        def fire() -> None:
            holder[0].cancel()  # one shot
            action()

        holder.append(self._node.create_timer(max(delay, 1e-3), fire,
                                              callback_group=self._group))
        with self._lock:
            self._timers.append(holder[0])

    def _await_response(self, run: int, future: Any, what: str) -> None:
        """Abandon execution ``run`` if ``future`` (a goal's response) is not done in time."""
        timeout = float(self._params["goal_response_timeout"])

        def check() -> None:
            with self._lock:
                if run != self._run or future.done():
                    return
            self.stop()  # a late acceptance of this run is cancelled (_on_goal)
            self._report("error", "error", f"no answer to the {what} goal within "
                         f"goal_response_timeout ({timeout:g} s): the driver does not respond; "
                         "motion abandoned, nothing more sent",
                         action={"goal": "no response"})

        self._after(timeout, check)

    def _cancel_timers(self) -> None:
        for timer in self._timers:
            timer.cancel()
            self._node.destroy_timer(timer)
        self._timers = []

    # ------------------------------------------------------------------ action path
    def _next(self, run: int) -> None:
        """Start the next step of execution ``run`` (or report the end)."""
        with self._lock:
            if run != self._run:
                return
            if not self._steps:
                was, self._active, self._handle = self._active, False, None
                if was:
                    self._report("info", "done", "motion finished: every trajectory goal "
                                 "SUCCESSFUL", action={"result": "finished"})
                return
            step = self._steps.popleft()
        if isinstance(step, GripperStep):
            self._send_gripper(run, step, then_next=True)
            return
        goal = trajectory_goal(self._actions.follow, step.plan)
        future = self._follow.send_goal_async(
            goal, feedback_callback=lambda fb, run=run: self._on_feedback(run, fb))
        self._await_response(run, future, "trajectory")
        future.add_done_callback(lambda f, run=run, step=step: self._on_goal(run, f, step))

    def _on_goal(self, run: int, future: Any, step: ArmSegment) -> None:
        handle = future.result()
        with self._lock:
            if run != self._run:
                if handle.accepted:  # stopped or replaced while the goal was on its way
                    handle.cancel_goal_async()
                return
            if not handle.accepted:
                self._active, self._steps = False, deque()
        if not handle.accepted:
            self._report("error", "rejected", f"the controller rejected the trajectory goal "
                         f"({step.plan.plan.n_points} points, {step.plan.duration:.2f} s)",
                         action={"goal": "rejected"})
            return
        with self._lock:
            self._handle = handle
        self._report("info", "executing", f"trajectory goal accepted ({step.plan.plan.n_points} "
                     f"points, {step.plan.duration:.2f} s from {step.start:.2f} s)",
                     action={"goal": "accepted", "segment_start": step.start})
        handle.get_result_async().add_done_callback(
            lambda f, run=run: self._on_result(run, f))

    def _on_feedback(self, run: int, message: Any) -> None:
        now = time.monotonic()
        if run != self._run or now - self._last_feedback < FEEDBACK_PERIOD:
            return
        self._last_feedback = now
        feedback = message.feedback
        error = max((abs(e) for e in feedback.error.positions), default=0.0)
        t = feedback.desired.time_from_start
        elapsed = t.sec + t.nanosec * 1e-9
        self._report("info", "executing", f"feedback: {elapsed:.2f} s into the segment, "
                     f"max joint error {error:.2e} rad",
                     action={"feedback": {"time": elapsed, "max_error": error}})

    def _on_result(self, run: int, future: Any) -> None:
        response = future.result()
        status = _STATUS.get(response.status, f"status {response.status}")
        code, text = response.result.error_code, response.result.error_string
        name = ERROR_NAMES.get(code, str(code))
        fields = {"action": {"result": status, "error_code": code, "error_string": text}}
        with self._lock:
            if run != self._run:
                return
            self._handle = None
            ok = status == "succeeded" and code == 0
            if not ok:
                self._active, self._steps = False, deque()
        self._report("info" if ok else "error", "executing" if ok else "error",
                     f"trajectory goal {status}: error_code {code} ({name}) {text}".rstrip(),
                     **fields)
        if ok:
            self._next(run)

    # ------------------------------------------------------------------ gripper
    def _gripper_client(self) -> tuple[Any, str]:
        """The gripper action client and its kind, or (None, why not)."""
        wanted = self._params["gripper_action_type"]
        name = self._params["gripper_action_name"]
        if self._actions.missing:
            return None, self._actions.missing
        if wanted == "auto":
            wanted = self._gripper_server_kind(name)
            if not wanted:
                return None, f"no gripper action server on {name}"
        if self._grippers and wanted not in self._grippers:  # DDS: one type per name
            return None, f"the gripper server on {name} is now a {wanted} one"
        client = self._gripper_of(wanted)
        if not self._server_ready(client):
            return None, f"no {wanted} gripper action server on {name}"
        return client, wanted

    def _gripper_of(self, kind: str) -> Any:
        """The gripper action client of ``kind``, made on first use."""
        with self._lock:
            if kind not in self._grippers:
                self._grippers[kind] = ActionClient(
                    self._node, self._actions.gripper(kind),
                    self._params["gripper_action_name"], callback_group=self._group)
            return self._grippers[kind]

    def _gripper_server_kind(self, name: str) -> str:
        """'parallel' or 'gripper_command' for the server on ``name``; '' if none appears."""
        deadline = time.monotonic() + float(self._params["server_wait"])
        while True:
            infos = self._node.get_publishers_info_by_topic(f"{name}/_action/feedback")
            kinds = [GRIPPER_FEEDBACK[i.topic_type] for i in infos
                     if i.topic_type in GRIPPER_FEEDBACK]
            if kinds or time.monotonic() >= deadline:
                return kinds[0] if kinds else ""
            time.sleep(0.05)

    def _send_gripper(self, run: int, step: GripperStep, then_next: bool) -> None:
        client, kind = self._gripper_client()
        if client is None:
            self._report("error", "error", f"gripper event at {step.time:.2f} s "
                         f"({step.position:.3f} rad) not sent: {kind}"
                         + ("; motion stopped" if then_next else ""),
                         action={"gripper": "missing"})
            if then_next:
                with self._lock:
                    if run == self._run:
                        self._active, self._steps = False, deque()
            return
        goal = gripper_goal(self._actions.gripper(kind), step.position, GRIPPER_JOINT)
        future = client.send_goal_async(goal)
        self._await_response(run, future, f"gripper ({kind})")
        future.add_done_callback(
            lambda f: self._on_gripper_goal(run, f, step, kind, then_next))

    def _on_gripper_goal(self, run: int, future: Any, step: GripperStep, kind: str,
                         then_next: bool) -> None:
        handle = future.result()
        with self._lock:
            late = run != self._run
        if late and handle.accepted:  # stopped, replaced or timed out while on its way
            handle.cancel_goal_async()
            return
        if not handle.accepted:
            self._report("error", "rejected", f"the gripper ({kind}) rejected {step.position:.3f}"
                         " rad" + ("; motion stopped" if then_next else ""),
                         action={"gripper": "rejected"})
            with self._lock:
                if then_next and run == self._run:
                    self._active, self._steps = False, deque()
            return
        with self._lock:
            self._gripper_handle = handle
            if then_next and run == self._run:
                self._handle = handle
        handle.get_result_async().add_done_callback(
            lambda f: self._on_gripper_result(run, f, step, then_next, handle))

    def _on_gripper_result(self, run: int, future: Any, step: GripperStep,
                           then_next: bool, handle: Any) -> None:
        response = future.result()
        with self._lock:
            if self._gripper_handle is handle:  # done: nothing left for stop() to cancel
                self._gripper_handle = None
        status = _STATUS.get(response.status, f"status {response.status}")
        reached, position = gripper_reached(response.result)
        where = "?" if position is None else f"{position:.3f}"
        ok = status == "succeeded"
        self._report("info" if ok else "error", "executing" if ok else "error",
                     f"gripper to {step.position:.3f} rad {status} at {where} rad "
                     f"(reached_goal {reached})",
                     action={"gripper": status, "position": position, "reached_goal": reached})
        if not then_next:
            return
        with self._lock:
            if run != self._run:
                return
            self._handle = None
            if not ok:
                self._active, self._steps = False, deque()
                return
        self._next(run)

    def _joint_names(self) -> tuple[str, ...]:
        from tref6_ros.robot.limits import default_limits

        return default_limits().names
