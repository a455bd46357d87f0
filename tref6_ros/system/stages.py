"""The stages of a ``tref6-demo`` run and the state they hand on.

:class:`DemoRun` holds one run's children (:class:`~tref6_ros.system.processes.NodeProcess`),
its :class:`~tref6_ros.system.observer.Observer` and the nine stages of :data:`STAGES`, each a
method ``stage_<name>`` that waits for its node's output and puts what it found in
:class:`StageState`; a stage that does not complete raises :class:`StageFailed` naming the
responsible node.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np

from tref6_ros.config import task_label
from tref6_ros.pipeline.success import frame_errors, load_criteria
from tref6_ros.system.observer import TRAJECTORY_TOPIC, Observer
from tref6_ros.system.options import DemoOptions, load_demo_config, resolve_bags
from tref6_ros.system.physical import PHYSICAL_START_GAP, arm_module, arm_parameters
from tref6_ros.system.processes import MemoryMonitor, NodeProcess, claim_domain_id, node_environment

NODE_MODULES = {  # process name -> module of tref6_ros.nodes
    "record_node": "record_node",
    "infer_node": "infer_node",
    "ground_node": "ground_node",
    "frame_node": "frame_node",
    "dmp_node": "dmp_node",
    "replay_demo": "replay_node",
    "replay_scene": "replay_node",
    "arm_sim_node": "arm_sim_node",
}
STAGES = ("start", "record", "infer", "ground_demo", "learn", "arm", "ground_scene", "plan",
          "execute")
T = TypeVar("T")

if TYPE_CHECKING:
    from tref6_ros.frames import TaskFrame


class StageFailed(RuntimeError):
    """A stage did not complete: ``stage``, the responsible ``node`` and the reason."""

    def __init__(self, stage: str, node: str | None, reason: str) -> None:
        self.stage, self.node = stage, node
        super().__init__(reason)


@dataclass
class StageRecord:
    """Wall time and outcome of one stage."""

    name: str
    seconds: float = 0.0
    ok: bool = False
    detail: str = ""


@dataclass
class StageState:
    """What the stages found, for the later stages and the summary (None: not reached).

    Times are wall-clock ns (``time.time_ns``), messages are rclpy messages as received.

    Attributes
    ----------
    scene_topics
        The new-scene bag's topics that replay_scene plays (its camera's).
    record_stop_ns
        When the demonstration recording was stopped (later stages look at messages since).
    replay_demo, recording
        replay_demo's pass summary and record_node's ``~/stop`` reply.
    path
        The demonstration path (nav_msgs/Path) on ``/tref6/demo/path``.
    influence
        infer_node's influence point (m, base_link).
    demo_frame
        ground_node's demonstration frame.
    skill
        dmp_node's ``learned`` status.
    q0
        The new scene's start joint positions (ARM_JOINTS order).
    task_frame, task_frame_stamp, task_frame_arrival
        ground_node's new task frame, its header stamp and when it arrived.
    trajectory, trajectory_arrival
        dmp_node's JointTrajectory and when it arrived.
    rollout, planned
        dmp_node's rollout (nav_msgs/Path) and its ``planned`` status.
    executed
        arm_sim_node's status at the end of the execution.
    """

    scene_topics: list[str] = field(default_factory=list)
    record_stop_ns: int = 0
    replay_demo: dict | None = None
    recording: dict | None = None
    path: Any = None
    influence: np.ndarray | None = None
    demo_frame: TaskFrame | None = None
    skill: dict = field(default_factory=dict)
    q0: np.ndarray | None = None
    task_frame: TaskFrame | None = None
    task_frame_stamp: int = 0
    task_frame_arrival: int = 0
    trajectory: Any = None
    trajectory_arrival: int = 0
    rollout: Any = None
    planned: dict = field(default_factory=dict)
    executed: dict | None = None


def need(value: T | None, name: str) -> T:
    """``value``, or KeyError(``name``) when its stage did not get that far."""
    if value is None:
        raise KeyError(name)
    return value


class DemoRun:
    """One run of the pipeline: children, observer, stages, results (see :func:`run_demo`)."""

    def __init__(self, options: DemoOptions, log: Callable[[str], None] = print) -> None:
        self.options = options
        self.cfg = load_demo_config()
        self.log = log
        self.t0 = time.monotonic()
        self.deadline = self.t0 + float(options.timeout or self.cfg["timeout"])
        self.demo_bag, self.scene_bag = resolve_bags(options, self.cfg)
        self.demo_json = json.loads((self.demo_bag / "scene.json").read_text())
        self.scene_json = json.loads((self.scene_bag / "scene.json").read_text())
        self._truths: dict[str, Any] = {}
        self.criteria = load_criteria()
        self.rate = float(options.demo_rate or self.cfg["demo_rate"])
        self.out = options.out.expanduser().resolve()
        self.domain_id = (int(options.domain_id) if options.domain_id is not None else
                          claim_domain_id())
        self.children: dict[str, NodeProcess] = {}
        self.retired: set[str] = set()  # children stopped on purpose once their job was done
        self.stages: list[StageRecord] = []
        self.observer: Observer | None = None
        self.memory: MemoryMonitor | None = None
        self.state = StageState()

    # ------------------------------------------------------------------ helpers
    @property
    def demo_truth(self) -> Any:
        """The demonstration scene's ``SceneTruth`` (built on first use)."""
        return self._truth("demo", self.demo_json)

    @property
    def scene_truth(self) -> Any:
        """The new scene's ``SceneTruth`` (built on first use)."""
        return self._truth("scene", self.scene_json)

    def truth_view(self, which: str) -> Any:
        """The three truth vectors of ``"demo"`` or ``"scene"`` straight from scene.json.

        Enough for :func:`frame_errors` in the progress lines, without building the
        ``SceneTruth`` (see :meth:`_truth`).
        """
        data = (self.demo_json if which == "demo" else self.scene_json)["truth"]
        return SimpleNamespace(**{k: np.asarray(data[k], dtype=float) for k in
                                  ("influence_point", "surface_normal", "interaction_point")})

    def _truth(self, key: str, data: dict) -> Any:
        # truth_io pulls in the demo generator (~200 MB): built for the evaluation, after the
        # nodes stopped, so it never adds to the running system's memory.
        if key not in self._truths:
            from tref6_ros.sim.demos.truth_io import truth_from_dict

            self._truths[key] = truth_from_dict(data["truth"])
        return self._truths[key]

    def say(self, text: str) -> None:
        """One progress line, stamped with the seconds since the start."""
        self.log(f"[{time.monotonic() - self.t0:6.1f} s] {text}")

    def start_child(self, name: str, params: dict[str, Any], module: str | None = None
                    ) -> NodeProcess:
        """Start the node process ``name`` (module: :data:`NODE_MODULES`' unless given)."""
        child = NodeProcess(name, module or NODE_MODULES[name], params, self.out / "logs",
                            node_environment(self.domain_id))
        self.children[name] = child
        return child

    def stage_timeout(self, stage: str, extra: float = 0.0) -> float:
        """Seconds ``stage`` may take: its configured limit, cut to what the run has left."""
        left = self.deadline - time.monotonic()
        if left <= 0:
            raise StageFailed(stage, None, f"the run's timeout "
                              f"({self.options.timeout or self.cfg['timeout']:.0f} s) is spent")
        return min(float(self.cfg["stage_timeouts"][stage]) + extra, left)

    def wait(self, stage: str, node: str | None, what: str, predicate: Callable[[], Any],
             timeout: float, fail: Callable[[], str | None] | None = None) -> Any:
        """Poll ``predicate`` until it returns a truthy value; StageFailed on timeout.

        ``fail`` returns a reason to give up early (a node reported an error); a child that
        exits also fails the stage.
        """
        deadline = time.monotonic() + timeout
        while True:
            value = predicate()
            if value:
                return value
            for child in self.children.values():
                if child.name not in self.retired and not child.alive():
                    raise StageFailed(stage, child.name, f"{child.name} exited with code "
                                      f"{child.proc.returncode} while waiting for {what}")
            reason = fail() if fail is not None else None
            if reason:
                raise StageFailed(stage, node, reason)
            if time.monotonic() >= deadline:
                raise StageFailed(stage, node, f"no {what} within {timeout:.0f} s"
                                  + self._last_status_note(node))
            time.sleep(0.05)

    def _last_status_note(self, node: str | None) -> str:
        if node is None or self.observer is None or f"/{node}/status" not in self.observer.types:
            return ""
        statuses = self.observer.statuses(node)
        if not statuses:
            return f" ({node} published no status)"
        errors = [s for s in statuses if s.get("level") == "error"]
        last = errors[-1] if errors else statuses[-1]
        return f" (last {'error' if errors else 'status'} of {node}: {last.get('message')})"

    def error_since(self, node: str, since_ns: int, *needles: str) -> Callable[[], str | None]:
        """A ``fail`` callback: the first error status of ``node`` since ``since_ns``.

        Only errors whose message holds one of ``needles`` count ("" matches every error).
        """
        def check() -> str | None:
            for status in self.observer.statuses(node, since_ns):
                message = str(status.get("message", ""))
                if status.get("level") == "error" and any(n in message for n in needles):
                    return f"{node}: {message}"
            return None

        return check

    # ------------------------------------------------------------------ stages
    def run_stage(self, name: str, body: Callable[[], str]) -> None:
        """Run one stage, timing it and printing its line."""
        record = StageRecord(name)
        self.stages.append(record)
        started = time.monotonic()
        try:
            record.detail = body()
            record.ok = True
        finally:
            record.seconds = time.monotonic() - started
        self.say(f"{name:<12} {record.seconds:6.1f} s  {record.detail}")

    def stage_start(self) -> str:
        """Start the nodes (all but the arm) and the observer; wait until each is up."""
        out = self.out
        task = self.options.task
        camera = self.options.camera
        self.start_child("record_node", {"output_dir": str(out / "recordings"),
                                         "bag_prefix": f"{task}_demo", "autostart": False})
        self.start_child("infer_node", {})
        self.start_child("ground_node", {
            "vlm_backend": "offline", "segmenter": "offline", "camera_mount": camera,
            "task_label": task_label(task), "auto_ground_scene": True,
            "continuous": False, "save_dir": str(out / "grounding")})
        self.start_child("frame_node", {})
        # The topic, not the action: the runner checks and records the JointTrajectory sent.
        self.start_child("dmp_node", {"dry_run": False, "auto_execute": True, "action_name": ""})
        demo_topics = _bag_topics(self.demo_bag, with_joint_states=True)
        self.start_child("replay_demo", _replay_params(self.demo_bag, demo_topics, self.rate,
                                                       float(self.cfg["replay_start_delay"])))
        self.state.scene_topics = _bag_topics(self.scene_bag, with_joint_states=False)
        self.memory = MemoryMonitor(self.children)
        self.observer = Observer(self.domain_id, out / "demo_bag", list(NODE_MODULES))
        status_nodes = ("record_node", "infer_node", "ground_node", "frame_node", "dmp_node")
        services = ("/record_node/start", "/record_node/stop", "/infer_node/infer",
                    "/ground_node/ground_scene", "/dmp_node/execute", "/replay_demo/play")

        def up() -> bool:
            return (all(self.observer.statuses(n) for n in status_nodes)
                    and all(self.observer.service_ready(s) for s in services))

        def missing() -> str:
            late = [n for n in status_nodes if not self.observer.statuses(n)]
            late += [s for s in services if not self.observer.service_ready(s)]
            return ", ".join(late)

        try:
            self.wait("start", None, "node start-up", up, self.stage_timeout("start"))
        except StageFailed as exc:
            raise StageFailed("start", exc.node, f"{exc} (still missing: {missing()})") from None
        return f"{len(self.children)} nodes up on ROS_DOMAIN_ID {self.domain_id}"

    def stage_record(self) -> str:
        """record_node records while replay_demo plays the demonstration bag."""
        obs = self.observer
        timeout = self.stage_timeout("record", _bag_duration(self.demo_bag) / self.rate)
        ok, text = obs.trigger("/record_node/start", timeout)
        if not ok:
            raise StageFailed("record", "record_node", f"~/start refused: {text}")
        since = time.time_ns()
        ok, text = obs.trigger("/replay_demo/play", timeout)
        if not ok:
            raise StageFailed("record", "replay_demo", f"~/play refused: {text}")

        def done() -> dict | None:
            finished = [s for s in obs.statuses("replay_demo", since) if s.get("state") == "done"]
            return finished[-1] if finished else None

        replay = self.wait("record", "replay_demo", "end of the demonstration replay", done,
                           timeout, self.error_since("replay_demo", since, ""))
        time.sleep(float(self.cfg["settle"]))
        self.state.record_stop_ns = time.time_ns()
        ok, text = obs.trigger("/record_node/stop", 30.0)
        if not ok:
            raise StageFailed("record", "record_node", f"~/stop refused: {text}")
        recording = json.loads(text)
        self.state.replay_demo = replay
        self.state.recording = recording
        self.retired.add("replay_demo")  # its job is done: free its memory
        self.children["replay_demo"].stop()
        if not recording.get("path_poses"):
            raise StageFailed("record", "record_node", f"no end-effector path: "
                              f"{recording.get('path')}")
        path = self.wait("record", "record_node", "the demo path on /tref6/demo/path",
                         lambda: obs.last("/tref6/demo/path", self.state.record_stop_ns),
                         30.0)
        self.state.path = path
        joints = recording["counts"].get("/joint_states", 0)
        in_bag = _topic_count(self.demo_bag, "/joint_states")
        return (f"{replay['messages']} messages replayed at rate {self.rate:g} "
                f"({replay['messages_per_s']:.0f} msg/s, lateness p95 "
                f"{replay['lateness_p95_ms']:.1f} ms); recorded {joints} of the bag's {in_bag} "
                f"joint states, path of {recording['path_poses']} poses")

    def stage_infer(self) -> str:
        """infer_node's influence point of the recorded path."""
        from msg_adapters.path import point_stamped_to_array

        stamp = stamp_ns(self.state.path)
        since = self.state.record_stop_ns

        def point() -> Any:
            for _, msg in reversed(self.observer.decoded("/tref6/influence_point", since)):
                if stamp_ns(msg) == stamp:
                    return msg
            return None

        msg = self.wait("infer", "infer_node", "influence point for the demo path", point,
                        self.stage_timeout("infer"), self.error_since("infer_node", since, ""))
        self.state.influence = point_stamped_to_array(msg)[1]
        error = np.linalg.norm(self.state.influence - self.truth_view("demo").influence_point)
        return (f"influence point {np.round(self.state.influence, 3).tolist()} m, "
                f"{error * 100:.1f} cm from the truth")

    def stage_ground_demo(self) -> str:
        """ground_node's demonstration frame."""
        from msg_adapters.frames import pose_stamped_to_task_frame

        since = self.state.record_stop_ns
        msg = self.wait("ground_demo", "ground_node", "demo frame on /tref6/demo_frame",
                        lambda: self.observer.last("/tref6/demo_frame", since),
                        self.stage_timeout("ground_demo"),
                        self.error_since("ground_node", since, "demonstration grounding"))
        frame = pose_stamped_to_task_frame(msg)
        self.state.demo_frame = frame
        err = frame_errors(frame.origin, frame.rotation, self.truth_view("demo"))
        features = self.observer.last("/tref6/features", since)
        feat = json.loads(features.data) if features is not None else {}
        return (f"demo frame {err['origin_m'] * 100:.1f} cm / {err['z_angle_deg']:.1f} deg "
                f"from the truth ({feat.get('feature')!r} / {feat.get('interaction')!r})")

    def stage_learn(self) -> str:
        """dmp_node's skill."""
        since = self.state.record_stop_ns

        def learned() -> dict | None:
            done = [s for s in self.observer.statuses("dmp_node", since)
                    if s.get("state") == "learned"]
            return done[-1] if done else None

        status = self.wait("learn", "dmp_node", "learned skill", learned,
                           self.stage_timeout("learn"),
                           self.error_since("dmp_node", since, "learning"))
        self.state.skill = status
        return status.get("message", "")

    def stage_arm(self) -> str:
        """arm_sim_node at the new scene's start joint state; replay_scene up (not playing).

        With ``world`` mujoco the arm is mujoco_sim_node under arm_sim_node's name, with the
        new scene's task objects.
        """
        from msg_adapters.joint_state import ARM_JOINTS, GRIPPER_JOINT, joint_state_to_arrays

        start = self.scene_json["start_joint_state"]
        index = {n: i for i, n in enumerate(start["name"])}
        q0 = [float(start["position"][index[j]]) for j in ARM_JOINTS]
        gripper = float(start["position"][index[GRIPPER_JOINT]]) if GRIPPER_JOINT in index else 0.0
        since = time.time_ns()
        self.observer.keep_joint_states = True
        self.observer.record_joint_states = True
        world = self.options.world
        self.start_child("arm_sim_node", {"initial_pose": "custom", "initial_positions": q0,
                                          "gripper_position": gripper,
                                          **arm_parameters(world, self.scene_json)},
                         arm_module(world))
        # The scene's camera frames meet the stand-in arm's live joint states: restamped.
        self.start_child("replay_scene", {**_replay_params(self.scene_bag,
                                                           self.state.scene_topics, 1.0,
                                                           float(self.cfg["replay_start_delay"])),
                                          "restamp": True})

        def holding() -> Any:
            states = self.observer.decoded("/joint_states", since)
            return states if len(states) >= 50 else None

        states = self.wait("arm", "arm_sim_node", "50 joint states of the stand-in arm", holding,
                           self.stage_timeout("arm"))
        q = joint_state_to_arrays(states[-1][1], ARM_JOINTS).positions
        gap = float(np.max(np.abs(wrap(q - np.asarray(q0)))))
        if gap > (PHYSICAL_START_GAP if world == "mujoco" else 1e-6):
            raise StageFailed("arm", "arm_sim_node", f"/joint_states is {gap:.3g} rad off the "
                              "start state: another node publishes /joint_states")
        self.state.q0 = np.asarray(q0)
        self.wait("arm", "replay_scene", "service /replay_scene/play",
                  lambda: self.observer.service_ready("/replay_scene/play"),
                  self.stage_timeout("arm"))
        # That the runner hears the arm says nothing of dmp_node <-> arm_sim_node: a pair of
        # participants that missed each other's first announcements matches at the next one
        # (Fast DDS: every 3 s). Until then dmp_node holds the demo's last joint state and
        # arm_sim_node would miss the (volatile) JointTrajectory.
        first_heard = states[0][0]
        margin = float(self.cfg["discovery_margin"])
        time.sleep(max(0.0, margin - (time.time_ns() - first_heard) * 1e-9))
        return f"holding the new scene's start state {np.round(q0, 3).tolist()} rad"

    def stage_ground_scene(self) -> str:
        """replay_scene plays the new scene's camera topics; ground_node's task frame."""
        from msg_adapters.frames import pose_stamped_to_task_frame

        since = time.time_ns()
        timeout = self.stage_timeout("ground_scene", _bag_duration(self.scene_bag))
        ok, text = self.observer.trigger("/replay_scene/play", timeout)
        if not ok:
            raise StageFailed("ground_scene", "replay_scene", f"~/play refused: {text}")
        replay_done = self.replay_done("replay_scene", since)

        def given_up() -> str | None:
            # Each frame of the scene gets a try; fail once playback is over and ground_node
            # reported a failure with no frame published.
            if replay_done() and time.time_ns() - replay_done()["_arrival"] > 5e9:
                return self.error_since("ground_node", since, "scene grounding")()
            return None

        msg = self.wait("ground_scene", "ground_node", "task frame on /tref6/task_frame",
                        lambda: self.observer.last("/tref6/task_frame", since), timeout,
                        given_up)
        self.state.task_frame_arrival = time.time_ns()
        frame = pose_stamped_to_task_frame(msg)
        self.state.task_frame = frame
        self.state.task_frame_stamp = stamp_ns(msg)
        err = frame_errors(frame.origin, frame.rotation, self.truth_view("scene"))
        return (f"task frame {err['origin_m'] * 100:.1f} cm / {err['z_angle_deg']:.1f} deg from "
                f"the truth")

    def replay_done(self, node: str, since: int) -> Callable[[], dict | None]:
        """A predicate: ``node``'s first ``done`` status since ``since`` (with its arrival)."""

        def done() -> dict | None:
            for arrival, msg in self.observer.decoded(f"/{node}/status", since):
                status = json.loads(msg.data)
                if status.get("state") == "done":
                    return {**status, "_arrival": arrival}
            return None

        return done

    def stage_plan(self) -> str:
        """dmp_node's validated JointTrajectory for the new scene."""
        since = self.state.task_frame_arrival - int(2e9)
        obs = self.observer

        def trajectory() -> tuple[int, Any] | None:
            items = obs.decoded(TRAJECTORY_TOPIC, since)
            return items[-1] if items else None

        arrival, msg = self.wait("plan", "dmp_node", f"JointTrajectory on {TRAJECTORY_TOPIC}",
                                 trajectory, self.stage_timeout("plan"),
                                 self.error_since("dmp_node", since, "no trajectory",
                                                  "refused", "crashed", "no motion planned"))
        self.state.trajectory = msg
        self.state.trajectory_arrival = arrival
        start_gap = self._start_gap(msg, arrival)
        if start_gap > 0.01:
            raise StageFailed("plan", "dmp_node", f"the JointTrajectory's first point is "
                              f"{start_gap:.3f} rad from the arm's state when it arrived: "
                              "dmp_node planned from another joint state (an old /joint_states "
                              "message, e.g. the demonstration's last)")
        rollout = self.wait("plan", "dmp_node", "rollout on /tref6/rollout",
                            lambda: obs.last("/tref6/rollout", since), 10.0)
        self.state.rollout = rollout
        planned = [s for s in obs.statuses("dmp_node", since) if s.get("state") == "planned"]
        self.state.planned = planned[-1] if planned else {}
        duration = duration_s(msg.points[-1].time_from_start)
        return (f"JointTrajectory of {len(msg.points)} points, {duration:.2f} s; rollout of "
                f"{len(rollout.poses)} poses")

    def stage_execute(self) -> str:
        """arm_sim_node executes the trajectory."""
        msg = self.state.trajectory
        since = self.state.trajectory_arrival - int(1e9)
        duration = duration_s(msg.points[-1].time_from_start)

        def received() -> bool:
            return any(s.get("received", 0) >= 1
                       for s in self.observer.statuses("arm_sim_node", since))

        try:
            self.wait("execute", "arm_sim_node", "the arm taking the trajectory", received,
                      min(5.0, self.stage_timeout("execute")))
        except StageFailed as exc:
            raise StageFailed("execute", "arm_sim_node", f"{exc}: arm_sim_node never received "
                              f"the JointTrajectory the runner received (no DDS match between "
                              f"dmp_node and arm_sim_node when it was published)") from None

        def executed() -> dict | None:
            done = [s for s in self.observer.statuses("arm_sim_node", since)
                    if s.get("executed", 0) >= 1 and "final_error" in s]
            return done[-1] if done else None

        status = self.wait("execute", "arm_sim_node", "the end of the execution", executed,
                           self.stage_timeout("execute", duration),
                           self.error_since("arm_sim_node", since, "rejected"))
        self.state.executed = status
        time.sleep(0.2)  # the last joint states
        return (f"executed {duration:.2f} s; final error {status['final_error']:.2e} rad "
                "against the last point")

    def _start_gap(self, msg: Any, arrival_ns: int) -> float:
        """Largest joint distance (rad) from the arm's state at arrival to the first point."""
        q = self.arm_state_at(arrival_ns)
        first = np.asarray(msg.points[0].positions, dtype=float)
        return float(np.max(np.abs(wrap(first - in_order(q, msg.joint_names)))))

    def arm_state_at(self, arrival_ns: int) -> np.ndarray:
        """The arm's joint positions (ARM_JOINTS order) last received before ``arrival_ns``."""
        from msg_adapters.joint_state import joint_state_to_arrays

        before = [m for t, m in self.observer.decoded("/joint_states") if t <= arrival_ns]
        if not before:
            return need(self.state.q0, "q0")
        return joint_state_to_arrays(before[-1]).positions

    def executed_motion(self) -> tuple[np.ndarray, np.ndarray]:
        """The arm's motion: times (s from the trajectory's arrival) and joint positions."""
        from msg_adapters.joint_state import joint_states_to_arrays

        start = self.state.trajectory_arrival
        msgs = [m for _, m in self.observer.decoded("/joint_states")]
        series = joint_states_to_arrays(msgs)
        t = series.times - start * 1e-9
        return t, series.positions

    # ------------------------------------------------------------------ stopping
    def shutdown(self) -> None:
        """SIGINT to every child at once, then wait for each (SIGKILL after 10 s)."""
        if self.memory is not None:
            self.memory.sample()
        for child in self.children.values():
            child.interrupt()
        for child in self.children.values():
            child.stop(10.0)
        if self.memory is not None:
            self.memory.close()
        if self.observer is not None:
            self.observer.close()


def stamp_ns(msg: Any) -> int:
    """A stamped message's header stamp in ns."""
    from msg_adapters.time import to_nanoseconds

    return int(to_nanoseconds(msg.header.stamp))


def wrap(angles: np.ndarray) -> np.ndarray:
    """Angles (rad) wrapped into [-pi, pi)."""
    return (np.asarray(angles) + np.pi) % (2 * np.pi) - np.pi


def in_order(q_arm: np.ndarray, names: Sequence[str]) -> np.ndarray:
    """Arm positions (ARM_JOINTS order) rearranged into ``names``' order."""
    from msg_adapters.joint_state import ARM_JOINTS

    index = {n: i for i, n in enumerate(ARM_JOINTS)}
    return np.asarray([q_arm[index[n]] for n in names])


def from_order(q: np.ndarray, names: Sequence[str]) -> np.ndarray:
    """Positions in ``names``' order rearranged into ARM_JOINTS order."""
    from msg_adapters.joint_state import ARM_JOINTS

    index = {str(n): i for i, n in enumerate(names)}
    return np.asarray([q[index[j]] for j in ARM_JOINTS])


def duration_s(duration: Any) -> float:
    """A builtin_interfaces Duration in seconds."""
    from msg_adapters.time import to_seconds

    return float(to_seconds(duration))


def _bag_topics(bag: Path, with_joint_states: bool) -> list[str]:
    """The topics to replay: the camera's, and ``/joint_states`` when asked."""
    from tref6_ros.bags import BagReader

    with BagReader(bag) as reader:
        topics = sorted(reader.topics)
    keep = [t for t in topics if t.startswith("/camera/")]
    if with_joint_states and "/joint_states" in topics:
        keep.insert(0, "/joint_states")
    return keep


def _topic_count(bag: Path, topic: str) -> int:
    from tref6_ros.bags import BagReader

    with BagReader(bag) as reader:
        summary = reader.topics.get(topic)
    return summary.count if summary else 0


def _bag_duration(bag: Path) -> float:
    from tref6_ros.bags import BagReader

    with BagReader(bag) as reader:
        return reader.duration


def _replay_params(bag: Path, topics: Sequence[str], rate: float, start_delay: float
                   ) -> dict[str, Any]:
    return {"bag_path": str(bag), "topics": ",".join(topics), "rate": float(rate),
            "autostart": False, "loop": False, "start_delay": start_delay,
            "wait_for_subscribers": True, "subscriber_timeout": 10.0}
