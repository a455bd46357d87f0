"""dmp_node: learns the skill of a demonstration and sends its generalised motion to the arm.

Thin wrapper over :mod:`tref6_ros.skill` and :mod:`tref6_ros.robot`:

- Learning: once the demonstration path (``/tref6/demo/path``) and its task frame
  (``/tref6/demo_frame``) are both there, and no demonstration input changed for
  ``settle_time`` s, ``Skill.learn`` fits the skill (with the optional gripper signal and
  features). The path holds tool poses (record_node's convention). The task phase starts where
  the gripper closes (:func:`tref6_ros.skill.reading.read_demonstration`, as every node reads
  it); without a gripper signal, at the first switch of ``tref6_ros.influence.detect_switches``
  on the path downsampled to at most ``switch_max_samples`` poses (every k-th pose,
  k = ceil(poses / switch_max_samples): the switch search grows with the square of the samples).
- Motion: for each new task frame (``/tref6/task_frame``, when ``auto_execute``) or on
  ``~/execute``: generalise from the tool pose of the latest ``/joint_states`` (FK, tool offset
  of ``config/robot.yaml``), IK along the path (``cartesian_to_joint``), time-parameterise
  from that joint state, validate. Only then is the Cartesian rollout published
  (``/tref6/rollout``, stamped with the plan's times) and, unless ``dry_run``, the one complete
  JointTrajectory built from the ``ValidatedPlan`` (header stamp zero: start now), through
  :class:`tref6_ros.nodes.arm_client.ArmClient`: as a FollowJointTrajectory goal when the
  controller's action server exists (else on the topic, said once), split at the motion's
  gripper events, each gripper result awaited. The goal's acceptance, rejection, feedback and
  result (``error_code`` / ``error_string``) appear on status. ``~/stop`` cancels the motion
  and the gripper (topic path: an empty trajectory, the JTC's stop); so does SIGINT/SIGTERM
  during a motion, before the node exits.
- Which frames go out (:mod:`tref6_ros.pipeline.gate`): each at most once (by stamp), only
  younger than ``max_frame_age``, on its own only when grounded after the skill was learned
  or loaded (a frame that came before the skill, or the latched frame a restarted node gets,
  needs a new grounding or ``~/execute``); never while the arm moves (``arm_busy``: the
  action's state, else the ``/joint_states`` speeds) unless ``~/replace`` asks (re-timed from
  the measured state). A bad task frame (NaN, another frame_id) is refused and clears the
  latest one, so ``~/execute`` never falls back to an older scene. Refusals go on status.
- Planning (:mod:`tref6_ros.pipeline.planning`) runs on its own thread, one job at a time,
  cancelled after ``max_planning_time`` or when a newer frame or skill supersedes it; far
  frames fail ``plan_motion``'s reachability check in milliseconds. ``~/execute`` answers
  within the bound; a job whose caller gave up or has gone never sends.
- Planning uses only a joint state that arrived (node's monotonic clock) less than
  ``max_joint_state_age`` s ago: an older one (say the last of a replayed demonstration bag)
  is not where the arm is. A pending frame waits up to ``fresh_joint_state_wait`` s for a
  fresh one, then is dropped with an error; ``~/execute`` refuses at once.
- The interaction point (``/tref6/interaction_point``) is the new scene's task start (the
  paper's goal scaling) only when its header stamp equals the task frame's: both come from one
  grounding of one scene, and a point of another scene must not be used. Without it, the
  demonstration's task start is carried over through the frames.
- Refusals never publish: the rollout Path and the JointTrajectory go out only for a plan that
  passed IK (every waypoint reached, no branch jump), time parameterisation and the validator.
- Collisions (``collision_check``): the validator's ``collision`` rule checks the plan against
  the table plane (``table_height``), the scene's points (``/tref6/scene_points``, used when its
  stamp equals the task frame's, as the interaction point) and the arm itself
  (:mod:`tref6_ros.robot.clearance`); a refusal names the link, the point and the time.

Learning runs in a mutually-exclusive "work" callback group, subscriptions in another, the
services in a reentrant one, planning on its job's thread: status and parameters are served
while IK runs. ``destroy_node`` waits (bounded) for running callbacks and jobs.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from geometry_msgs.msg import PointStamped, PoseStamped
from nav_msgs.msg import Path as PathMsg
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.node import Node
from sensor_msgs.msg import JointState, PointCloud2
from std_msgs.msg import Float64MultiArray, String
from std_srvs.srv import Trigger

from msg_adapters.frames import pose_stamped_to_task_frame
from msg_adapters.joint_state import joint_state_to_arrays
from msg_adapters.path import point_stamped_to_array
from msg_adapters.point_cloud import cloud_to_points
from msg_adapters.skill_io import (
    features_to_dict,
    gripper_signal_to_array,
    path_to_demonstration,
    pose_trajectory_to_path,
)
from msg_adapters.time import to_nanoseconds
from tref6_ros.frames import TaskFrame
from tref6_ros.nodes.arm_client import ArmClient
from tref6_ros.nodes.node_support import (
    DEFAULT_QOS,
    LATCHED_QOS,
    CallbackGuard,
    StatusReporter,
    declare_parameters,
    guarded,
    help_parser,
    publish_unless_shut_down,
    run_node,
)
from tref6_ros.nodes.stopping import STOP
from tref6_ros.pipeline.gate import ExecutionGate, MotionWatch
from tref6_ros.pipeline.motion import (
    Motion,
    MotionRefused,
    plan_motion,
    retime_from,
    scene_task_start,
    switch_task_start,
)
from tref6_ros.pipeline.planning import PlanningJob, start_job
from tref6_ros.robot import Gen3, PlanningStopped
from tref6_ros.robot.clearance import ClearanceChecker, Obstacles
from tref6_ros.robot.collision import CollisionModel
from tref6_ros.skill import Demonstration, Skill
from tref6_ros.skill.reading import read_demonstration

NAME = "dmp_node"
WORK_PERIOD = 0.05  # s, how often the work group looks for something to learn or plan
RESPONSE_GRACE = 0.1  # s, after the last callback: the executor sends a ~/execute response
ANSWER_MARGIN = 1.0  # s past max_planning_time: the uncancellable steps (timing, validation)


INTERFACES = """\
topics (remap with -r):
  subscribes  /tref6/demo/path  nav_msgs/Path, the demonstration (reliable, transient-local)
  subscribes  /tref6/demo/gripper  std_msgs/Float64MultiArray, optional, one value per path
              pose, 0 open .. 1 closed (reliable, transient-local)
  subscribes  /tref6/demo_frame  geometry_msgs/PoseStamped, the demo's task frame (latched)
  subscribes  /tref6/task_frame  geometry_msgs/PoseStamped, the new scene's task frame (latched)
  subscribes  /tref6/interaction_point  geometry_msgs/PointStamped, optional, the new scene's
              task start, used when its stamp equals the task frame's (latched)
  subscribes  /tref6/features  std_msgs/String, JSON feature descriptions (latched)
  subscribes  /tref6/scene_points  sensor_msgs/PointCloud2, the scene's obstacles, used when
              its stamp equals the task frame's (latched)
  subscribes  /joint_states  sensor_msgs/JointState (reliable, volatile)
  publishes   /tref6/rollout  nav_msgs/Path, the validated motion's tool path (latched)
  publishes   <trajectory_topic>  trajectory_msgs/JointTrajectory, validated, unless dry_run,
              when there is no <action_name> server (and the JTC's stop, an empty one)
  publishes   ~/status  std_msgs/String, JSON status lines (reliable, last 10 latched)
services:
  ~/execute  std_srvs/Trigger: plan for the latest task frame and send it (unless dry_run),
             refused while the arm moves; answers within max_planning_time
  ~/replace  std_srvs/Trigger: the same, replacing a running motion (from the measured state)
  ~/stop  std_srvs/Trigger: cancel the motion and the gripper (topic path: empty trajectory)
actions (clients, with control_msgs installed):
  <action_name>  control_msgs/action/FollowJointTrajectory, the validated motion
  <gripper_action_name>  control_msgs/action/ParallelGripperCommand or GripperCommand
              (gripper_action_type), at the motion's gripper events"""


class DmpNode(Node):
    """Learns the skill and sends its generalised motion, validated, to the arm."""

    def __init__(self, **node_options: Any) -> None:
        super().__init__(NAME, **node_options)
        self._inputs = MutuallyExclusiveCallbackGroup()
        self._work = MutuallyExclusiveCallbackGroup()
        self._service_group = ReentrantCallbackGroup()
        self._status = StatusReporter(self)
        self.params = declare_parameters(self, NAME)
        self._model = Gen3()
        self._collision = CollisionModel(self._model)
        self._cloud: tuple[int, np.ndarray] | None = None  # (stamp ns, (N, 3) base_link)
        self._lock = threading.Lock()
        self._guard = CallbackGuard()  # destroy_node waits for running callbacks
        # demonstration inputs (written by subscriptions, read by the work group)
        self._path: Any = None
        self._gripper: np.ndarray | None = None
        self._demo_frame: TaskFrame | None = None
        self._features: dict[str, Any] = {}
        self._demo_changed = 0.0  # monotonic time of the last change; 0 = nothing new
        self._switch_cache: tuple[Any, int] | None = None  # (path message, task start)
        # scene inputs
        self._frame: TaskFrame | None = None
        self._frame_stamp = 0
        self._frame_error = ""
        self._pending = False  # a task frame waits to be planned
        self._point: tuple[int, str, np.ndarray] | None = None  # (stamp ns, frame_id, xyz)
        self._joints: tuple[Any, float] | None = None  # (JointState, monotonic arrival time)
        self._waiting_note = ""
        self._stale_since = 0.0  # monotonic time a pending frame began waiting; 0 = not waiting
        # outputs
        self._skill: Skill | None = None
        self._skill_source = ""
        self._last: dict[str, Any] | None = None
        # execution: which frames may go out, whether the arm moves, the running plan
        self._gate = ExecutionGate()
        self._watch = MotionWatch(self._model.joint_names)
        self.arm_busy: Any = None  # callable: True while the controller's action goal runs
        self._job: PlanningJob | None = None
        self._start_lock = threading.Lock()

        self._rollout_pub = self.create_publisher(PathMsg, "/tref6/rollout", LATCHED_QOS)
        self._arm = ArmClient(self, self._report, self.params,
                              callback_group=MutuallyExclusiveCallbackGroup())
        self.arm_busy = self._arm.goal_active
        subscriptions = (
            (PathMsg, "/tref6/demo/path", self._on_path, LATCHED_QOS),
            (Float64MultiArray, "/tref6/demo/gripper", self._on_gripper, LATCHED_QOS),
            (PoseStamped, "/tref6/demo_frame", self._on_demo_frame, LATCHED_QOS),
            (String, "/tref6/features", self._on_features, LATCHED_QOS),
            (PoseStamped, "/tref6/task_frame", self._on_task_frame, LATCHED_QOS),
            (PointStamped, "/tref6/interaction_point", self._on_point, LATCHED_QOS),
            (PointCloud2, "/tref6/scene_points", self._on_cloud, LATCHED_QOS),
            (JointState, "/joint_states", self._on_joint_state, DEFAULT_QOS),
        )
        for cls, topic, callback, qos in subscriptions:
            self.create_subscription(cls, topic, callback, qos, callback_group=self._inputs)
        self._execute_srv = self.create_service(Trigger, "~/execute", self._on_execute,
                                                callback_group=self._service_group)
        self._replace_srv = self.create_service(Trigger, "~/replace", self._on_replace,
                                                callback_group=self._service_group)
        self.create_service(Trigger, "~/stop", self._on_stop,
                            callback_group=self._service_group)
        self._load_skill()
        self.create_timer(WORK_PERIOD, self._tick, callback_group=self._work)

    # ------------------------------------------------------------------ status
    def _report(self, level: str, state: str, message: str, **fields: Any) -> None:
        self._status.report(
            level,
            state,
            message,
            skill_learned=self._skill is not None,
            skill_source=self._skill_source,
            task_start_index=None if self._skill is None
            else self._skill.demo_info.get("task_start_index"),
            dry_run=bool(self.params["dry_run"]),
            last_trajectory=self._last,
            **fields,
        )

    def destroy_node(self) -> None:
        """Refuse new callbacks, wait (at most CALLBACK_WAIT s) for running ones, destroy.

        On SIGINT or SIGTERM a running IK gives up between waypoints (``stopping.STOP``), and
        a motion in progress is stopped first.
        """
        if self._job is not None:
            self._job.cancel(f"{NAME} is shutting down")
        if self._arm.busy():
            text = self._arm.stop_and_settle()
            self._report("warn", "stopped", f"shutting down during a motion: {text}")
        self._guard.close(grace=RESPONSE_GRACE)
        super().destroy_node()

    # ------------------------------------------------------------------ inputs
    @guarded
    def _on_path(self, msg: PathMsg) -> None:
        with self._lock:
            self._path, self._demo_changed = msg, time.monotonic()

    @guarded
    def _on_gripper(self, msg: Float64MultiArray) -> None:
        try:
            values = gripper_signal_to_array(msg)
        except ValueError as exc:
            self._report("error", "error", f"gripper signal on /tref6/demo/gripper ignored: {exc}")
            values = None
        with self._lock:
            self._gripper, self._demo_changed = values, time.monotonic()

    @guarded
    def _on_demo_frame(self, msg: PoseStamped) -> None:
        try:
            frame = self._frame_in_base(msg, "demonstration task frame")
        except ValueError as exc:
            self._report("error", "error", f"{exc}: not used")
            return
        with self._lock:
            self._demo_frame, self._demo_changed = frame, time.monotonic()

    @guarded
    def _on_features(self, msg: String) -> None:
        try:
            features = features_to_dict(msg)
        except ValueError as exc:
            self._report("error", "error", f"/tref6/features ignored: {exc}")
            return
        with self._lock:
            self._features, self._demo_changed = features, time.monotonic()

    @guarded
    def _on_task_frame(self, msg: PoseStamped) -> None:
        try:
            frame = self._frame_in_base(msg, "new task frame")
        except ValueError as exc:
            with self._lock:
                self._frame, self._pending, self._frame_error = None, False, str(exc)
            self._report("error", "error", f"{exc}: no motion planned for it")
            return
        auto = bool(self.params["auto_execute"])  # turning it on later plans later frames only
        with self._lock:
            self._frame, self._frame_stamp = frame, to_nanoseconds(msg.header.stamp)
            self._frame_error, self._pending, self._waiting_note = "", auto, ""
            self._stale_since = 0.0
            has_skill = self._skill is not None
        if not has_skill:
            self._report("error", "no_skill", "new task frame received before any skill exists "
                         "(needs the demo path and demo frame): no trajectory; grounded before "
                         "the skill, it is not executed on its own: ground the scene again once "
                         "the skill is learned, or call ~/execute")
        elif not auto:
            self._report("info", "ready", "new task frame received: call ~/execute to plan and "
                         "send (auto_execute is false)")

    @guarded
    def _on_point(self, msg: PointStamped) -> None:
        _, xyz, frame_id = point_stamped_to_array(msg)
        frame_id = frame_id or self.params["base_frame"]
        if not np.all(np.isfinite(xyz)) or frame_id != self.params["base_frame"]:
            with self._lock:
                self._point = None
            problem = ("non-finite" if not np.all(np.isfinite(xyz))
                       else f"in frame {frame_id!r}, not {self.params['base_frame']!r}")
            self._report("error", "error", f"interaction point {xyz.tolist()} is {problem}: "
                         "ignored")
            return
        with self._lock:
            self._point = (to_nanoseconds(msg.header.stamp), frame_id, xyz)

    @guarded
    def _on_cloud(self, msg: PointCloud2) -> None:
        try:
            stamp, frame_id, points = cloud_to_points(msg)
            if (frame_id or self.params["base_frame"]) != self.params["base_frame"]:
                raise ValueError(f"in frame {frame_id!r}, not {self.params['base_frame']!r}")
        except ValueError as exc:
            self._cloud = None  # one reference, replaced whole: no lock needed
            self._report("error", "error", f"/tref6/scene_points ignored: {exc}")
            return
        self._cloud = (stamp, points)

    def _clearance(self, frame_stamp: int) -> tuple[ClearanceChecker | None, str]:
        """The collision check for a plan to the frame stamped ``frame_stamp``, and a note."""
        if not self.params["collision_check"]:
            return None, "collision check off"
        cloud = self._cloud
        if cloud is not None and cloud[0] == frame_stamp:
            points, note = cloud[1], f"collision check: table and {len(cloud[1])} scene points"
        else:
            points, note = np.zeros((0, 3)), ("collision check: table and arm only (no "
                                              "/tref6/scene_points of this task frame)")
        checker = ClearanceChecker(self._collision, Obstacles(points, self.params["table_height"]),
                                   clearance=self.params["clearance"],
                                   contact_radius=self.params["contact_radius"])
        return checker, note

    @guarded
    def _on_joint_state(self, msg: JointState) -> None:
        if not any(name in self._model.joint_names for name in msg.name):  # gripper-only one
            return
        self._joints = (msg, time.monotonic())
        try:
            sample = joint_state_to_arrays(msg, self._model.joint_names)
        except ValueError:
            return  # planning names the problem when it reads this state
        stamp = to_nanoseconds(msg.header.stamp) * 1e-9
        self._watch.add(stamp or time.monotonic(), sample.positions, sample.velocities)

    def _stale_joint_state(self, joints: tuple[Any, float]) -> str:
        """Why the joint state ``(msg, arrival)`` is too old to plan from; '' if fresh."""
        age = time.monotonic() - joints[1]
        limit = self.params["max_joint_state_age"]
        if age <= limit:
            return ""
        return f"no fresh /joint_states (last one {age:.2f} s old, max_joint_state_age {limit} s)"

    def _frame_in_base(self, msg: PoseStamped, what: str) -> TaskFrame:
        base = self.params["base_frame"]
        try:
            frame = pose_stamped_to_task_frame(msg, default_frame=base)
        except ValueError as exc:
            raise ValueError(f"{what} refused: {exc}") from None
        if frame.frame_id != base:
            raise ValueError(f"{what} refused: it is in frame {frame.frame_id!r}, the arm plans "
                             f"in {base!r} (no tf lookup here)")
        return frame

    # ------------------------------------------------------------------ work group
    @guarded
    def _tick(self) -> None:
        with self._lock:
            changed = self._demo_changed
            ready = self._path is not None and self._demo_frame is not None
        if changed and time.monotonic() - changed >= self.params["settle_time"]:
            if ready:
                self._learn()
            else:
                with self._lock:
                    self._demo_changed = 0.0
                missing = "demo path" if self._path is None else "demo frame"
                self._report("info", "waiting", f"demonstration input received; waiting for "
                             f"the {missing} to learn the skill")
        if self._pending and self.params["auto_execute"]:
            self._plan_pending()

    def _plan_pending(self) -> None:
        """Plan the pending frame once a skill and a fresh joint state exist.

        Without any joint state it waits (one note); with a stale one it waits at most
        ``fresh_joint_state_wait`` s for a fresh one, then drops the frame with an error.
        """
        if self._skill is None:
            return
        job = self._job
        if job is not None and not job.done:  # one plan at a time; a newer frame supersedes
            if job.facts["stamp"] != self._frame_stamp:
                job.cancel(f"superseded by the task frame stamped {self._frame_stamp} ns")
            else:
                self._pending = False
            return
        joints = self._joints
        if joints is None:
            self._note_waiting("a task frame is pending but no /joint_states arrived yet: waiting")
            return
        stale = self._stale_joint_state(joints)
        if not stale:
            self._stale_since = 0.0
            self._start("new task frame", explicit=False)
            return
        now, wait = time.monotonic(), self.params["fresh_joint_state_wait"]
        if not self._stale_since:
            self._stale_since = now
            self._note_waiting(f"a task frame is pending but there is {stale}: waiting up to "
                               f"{wait} s for a fresh one")
        if now - self._stale_since < wait:
            return
        with self._lock:
            self._pending, self._stale_since = False, 0.0
        self._last = {"validated": False, "published": False, "error": stale}
        self._report("error", "error", f"new task frame: no trajectory, {stale} after waiting "
                     f"{wait} s; call ~/execute or send the frame again once the arm publishes")

    def _note_waiting(self, note: str) -> None:
        """Report ``note`` as a warning once (until the note changes or a new frame arrives)."""
        if note != self._waiting_note:
            self._waiting_note = note
            self._report("warn", "waiting", note)

    def _learn(self) -> None:
        with self._lock:
            path, gripper, demo_frame = self._path, self._gripper, self._demo_frame
            features, self._demo_changed = dict(self._features), 0.0
        started = time.perf_counter()
        try:
            skill, note = self._fit(path, gripper, demo_frame, features)
        except ValueError as exc:
            keep = f"; keeping the skill from {self._skill_source}" if self._skill else ""
            self._report("error", "error", f"learning failed: {exc}{keep}")
            return
        except Exception as exc:  # noqa: BLE001 - a fault in the core must not kill the node
            self._report("error", "error", f"learning crashed: {type(exc).__name__}: {exc}")
            return
        with self._lock:
            self._skill = skill
            self._skill_source = f"demonstration of {len(path.poses)} poses"
            self._gate.arm(self.get_clock().now().nanoseconds, "learned")
        if self._job is not None:
            self._job.cancel("superseded: a new skill was learned")
        saved = self._save_skill(skill)
        info = skill.demo_info
        self._report(
            "info",
            "learned",
            f"skill learned from {info['n_samples']} poses ({info['duration']:.2f} s), task "
            f"phase from sample {info['task_start_index']} ({note}) in "
            f"{time.perf_counter() - started:.2f} s{saved}",
            features=skill.features,
        )

    def _fit(
        self, path: Any, gripper: np.ndarray | None, frame: TaskFrame, features: dict
    ) -> tuple[Skill, str]:
        base = self.params["base_frame"]
        demo, frame_id = path_to_demonstration(path)
        reading = read_demonstration(demo.positions, demo.quaternions, gripper)
        if reading.note:
            self._report("warn", "learning", f"{reading.note}: ignored, phases from "
                         "detect_switches")
        if (frame_id or base) != base:
            raise ValueError(f"the demo path is in frame {frame_id!r}, the arm plans in {base!r}")
        if reading.gripper is not None:
            demo = Demonstration(demo.times, demo.positions, demo.quaternions, reading.gripper)
            return (Skill.learn(demo, frame, task_start_index=reading.close, features=features),
                    "gripper close")
        if self._switch_cache is None or self._switch_cache[0] is not path:
            index = switch_task_start(demo, int(self.params["switch_max_samples"]))
            self._switch_cache = (path, index)
        index = self._switch_cache[1]
        return (Skill.learn(demo, frame, task_start_index=index, features=features),
                "no gripper signal: first detect_switches switch")

    # ------------------------------------------------------------------ execution
    def _on_execute(self, request: Trigger.Request, response: Trigger.Response
                    ) -> Trigger.Response:
        return self._serve("~/execute", self._execute_srv, response, replace=False)

    def _on_replace(self, request: Trigger.Request, response: Trigger.Response
                    ) -> Trigger.Response:
        return self._serve("~/replace", self._replace_srv, response, replace=True)

    def _serve(self, trigger: str, service: Any, response: Trigger.Response, *, replace: bool
               ) -> Trigger.Response:
        """Start a plan for the latest frame and answer with its outcome, within the bound."""
        with self._guard.running() as running:
            if not running:
                response.success, response.message = False, f"{NAME} is shutting down"
                return response
            ok, text, job = self._start(trigger, explicit=True, replace=replace,
                                        service=service.srv_name)
            if job is not None:
                ok, text = self._answer(job, trigger)
        response.success, response.message = ok, text
        return response

    def _answer(self, job: PlanningJob, trigger: str) -> tuple[bool, str]:
        """The job's outcome; abandoned (it never sends) if it is not there within the bound."""
        result = job.outcome(ANSWER_MARGIN)
        if result is None:
            text = (f"{trigger}: no trajectory, planning did not end within max_planning_time "
                    f"({job.budget:g} s) + {ANSWER_MARGIN:g} s: abandoned, nothing will be sent")
            self._report("error", "refused", text)
            return False, text
        if isinstance(result, tuple):
            return result
        return False, f"{trigger}: planning crashed: {result!r}"

    def _start(self, trigger: str, **how: Any) -> tuple[bool, str, PlanningJob | None]:
        """Check the latest frame and start its plan: (False, refusal, None) or (.., job)."""
        with self._start_lock:  # the executor's threads and the work group: one job at a time
            return self._start_job(trigger, **how)

    def _start_job(self, trigger: str, *, explicit: bool, replace: bool = False,
                   service: str = "") -> tuple[bool, str, PlanningJob | None]:
        with self._lock:
            skill, frame, frame_stamp = self._skill, self._frame, self._frame_stamp
            point, joints, frame_error = self._point, self._joints, self._frame_error
        refusal = None
        if skill is None:
            refusal = "no skill learned yet (needs the demo path and demo frame)"
        elif frame is None:
            refusal = (f"the last task frame was invalid ({frame_error})" if frame_error
                       else "no task frame received on /tref6/task_frame")
        elif joints is None:
            refusal = "no joint state received on /joint_states"
        else:
            refusal = self._stale_joint_state(joints)
            if not refusal:
                with self._lock:  # this attempt serves the pending frame (the latest one)
                    self._pending = False
                refusal = self._execution_refusal(frame_stamp, explicit, replace)
        job = self._job
        if not refusal and job is not None and not job.done:
            refusal = (f"planning in progress ({job.label}, {job.elapsed():.1f} s of "
                       f"max_planning_time {job.budget:g} s)")
        try:
            q_now = None if refusal else joint_state_to_arrays(
                joints[0], self._model.joint_names).positions
        except ValueError as exc:
            refusal = f"joint state unusable: {exc}"
        if refusal:
            text = f"{trigger} refused: {refusal}"
            self._report("error", "refused", text)
            return False, text, None
        budget = float(self.params["max_planning_time"])
        job = PlanningJob(trigger, budget, stop=STOP.is_set, stamp=frame_stamp,
                          explicit=explicit, replace=replace, service=service)
        self._job = job
        self._report("info", "planning", f"{trigger}: planning for the task frame stamped "
                     f"{frame_stamp} ns (cancelled after max_planning_time {budget:g} s)")
        start_job(job, lambda j: self._plan(j, skill, frame, q_now, point))
        return True, "", job

    def _execution_refusal(self, stamp: int, explicit: bool, replace: bool) -> str:
        """Why the frame stamped ``stamp`` may not go out now (gate, moving arm); '' if it may."""
        sending = not self.params["dry_run"]
        refusal = self._gate.refusal(stamp, self.get_clock().now().nanoseconds,
                                     max_age=self.params["max_frame_age"], explicit=explicit,
                                     sending=sending)
        if refusal or not sending or replace:
            return refusal
        busy = self._busy()
        return f"{busy}: no second motion (call ~/replace to replace it)" if busy else ""

    def _busy(self) -> str:
        """Whether the arm executes a motion, in words ('' when it is still)."""
        if self.arm_busy is not None and self.arm_busy():
            return "the arm is executing a motion (the controller's action goal is active)"
        joints = self._joints
        stale = "no joint state received" if joints is None else self._stale_joint_state(joints)
        if stale:
            return f"whether the arm moves is unknown ({stale})"
        return self._watch.busy(time.monotonic())

    def _plan(self, job: PlanningJob, skill: Skill, frame: TaskFrame, q_now: np.ndarray,
              point: tuple | None) -> tuple[bool, str]:
        """The job's work (its own thread): plan, then send unless something forbids it."""
        trigger = job.label
        with self._guard.running() as running:
            if not running:
                return False, f"{trigger}: planning stopped, {NAME} is shutting down"
            task_start, point_note = scene_task_start(point, job.facts["stamp"])
            clearance, clearance_note = self._clearance(job.facts["stamp"])
            point_note = f"{point_note}; {clearance_note}"
            params = dict(self.params)
            started = time.perf_counter()
            try:
                motion = plan_motion(
                    skill, self._model, frame, q_now, mode=params["mode"],
                    goal_scaling=params["goal_scaling"], task_start=task_start, dt=params["dt"],
                    velocity_fraction=params["velocity_fraction"],
                    max_duration=params["max_duration"], stop=job.stop, clearance=clearance,
                )
            except PlanningStopped:
                return self._refuse(trigger, job.why_stopped(), quiet=STOP.is_set())
            except ValueError as exc:
                return self._refuse(trigger, str(exc))
            except Exception as exc:  # noqa: BLE001 - a fault in the core must not kill the node
                return self._refuse(trigger, f"planning crashed: {type(exc).__name__}: {exc}")
            return self._send(job, motion, point_note, time.perf_counter() - started)

    def _refuse(self, trigger: str, reason: str, quiet: bool = False) -> tuple[bool, str]:
        self._last = {"validated": False, "published": False, "error": reason}
        text = f"{trigger}: no trajectory, {reason}"
        if not quiet:
            self._report("error", "error", text)
        return False, text

    def _send(self, job: PlanningJob, motion: Motion, point_note: str, seconds: float
              ) -> tuple[bool, str]:
        """Last checks at sending time (the frame, the arm, the caller), then publish."""
        facts = job.facts
        refusal = self._execution_refusal(facts["stamp"], facts["explicit"], facts["replace"])
        if not refusal and facts["replace"] and not self.params["dry_run"]:
            refusal = self._stale_joint_state(self._joints)
        if not refusal and facts["replace"] and not self.params["dry_run"]:
            try:
                q = joint_state_to_arrays(self._joints[0], self._model.joint_names).positions
                motion = retime_from(motion, self._model, q,
                                     velocity_fraction=self.params["velocity_fraction"],
                                     max_duration=self.params["max_duration"])
            except (ValueError, MotionRefused) as exc:
                refusal = f"the replacement does not fit the measured state: {exc}"
        if not refusal and facts["service"] and not self.count_clients(facts["service"]):
            job.abandon()  # the caller has gone: nobody would learn what was sent
        if not refusal and not job.claim():
            refusal = job.why_stopped()
        if refusal:
            return self._refuse(job.label, refusal)
        return self._publish(motion, job.label, point_note, seconds, facts["stamp"])

    def _publish(self, motion: Motion, trigger: str, point_note: str, seconds: float,
                 stamp: int) -> tuple[bool, str]:
        plan, trajectory = motion.plan, motion.trajectory
        now_ns = self.get_clock().now().nanoseconds
        rollout = pose_trajectory_to_path(trajectory, plan.times, start_ns=now_ns,
                                          frame_id=self.params["base_frame"])
        dry_run = bool(self.params["dry_run"])
        publish_unless_shut_down(self, self._rollout_pub, rollout)
        sent, refused = "dry run: rollout published, trajectory NOT sent", False
        if not dry_run:
            try:
                sent = "sent " + self._arm.execute(plan, motion.gripper_events)
            except ValueError as exc:
                sent, refused = f"trajectory NOT sent: {exc}", True
            else:
                self._gate.executed(stamp, now_ns)
                self._watch.sent(time.monotonic())
        published = not (dry_run or refused)
        self._last = {**motion.summary(), "published": published,
                      "sent_via": self._arm.path if published else "",
                      "mode": self.params["mode"], "goal_scaling": self.params["goal_scaling"]}
        text = (f"{trigger}: validated trajectory of {plan.plan.n_points} points, "
                f"{plan.duration:.2f} s ({self.params['mode']}, {point_note}); {sent} "
                f"[planned in {seconds:.2f} s]")
        self._report("error" if refused else "info", "error" if refused else "planned", text)
        return not refused, text

    def _on_stop(self, request: Trigger.Request, response: Trigger.Response
                 ) -> Trigger.Response:
        text = self._arm.stop()
        self._report("warn", "stopped", f"~/stop: {text}")
        response.success, response.message = True, text
        return response

    # ------------------------------------------------------------------ persistence
    def _load_skill(self) -> None:
        name = self.params["skill_file"]
        if not name or not Path(name).expanduser().is_file():
            note = f" ({name} does not exist yet)" if name else ""
            self._report("info", "idle", f"waiting for a demonstration{note}")
            return
        path = Path(name).expanduser()
        try:
            self._skill = Skill.load(path)
        except (ValueError, OSError) as exc:
            self._report("error", "error", f"cannot load the skill from {path}: {exc}")
            return
        self._skill_source = f"file {path}"
        self._gate.arm(self.get_clock().now().nanoseconds, "loaded at start-up")
        self._report("info", "learned", f"skill loaded from {path}", features=self._skill.features)

    def _save_skill(self, skill: Skill) -> str:
        name = self.params["skill_file"]
        if not name:
            return ""
        path = Path(name).expanduser()
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            skill.save(path)
        except OSError as exc:
            self._report("warn", "learned", f"could not save the skill to {path}: {exc}")
            return ""
        return f"; saved to {path}"


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``ros2 run tref6_ros dmp_node``."""
    parser = help_parser(
        NAME,
        "Learn the TReF-6 skill of a demonstration and send its generalised, validated motion "
        "to the Kinova Gen3's joint_trajectory_controller.",
        INTERFACES,
    )
    return run_node(DmpNode, parser, argv, num_threads=5)


if __name__ == "__main__":
    raise SystemExit(main())
