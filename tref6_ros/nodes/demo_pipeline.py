"""``tref6-demo``: the whole TReF-6 system as separate ROS 2 processes, on the shipped bags.

One fresh ROS_DOMAIN_ID (discovery on loopback, the Fast DDS profile of
``config/fastdds_profile.xml`` for the 640x480 frames) holds record_node, infer_node,
ground_node (offline backends), frame_node, dmp_node and two replay_nodes. The stages:

1. ``start``: every node up (its ``~/status`` or its services seen over DDS).
2. ``record``: record_node ``~/start``; replay_node plays the demonstration bag; ``~/stop``
   once playback ended: the demo path, gripper signal and start-state snapshot go out.
3. ``infer``: infer_node's influence point for that path.
4. ``ground_demo``: ground_node's demo frame (VLM stand-in + segmentation on the snapshot).
5. ``learn``: dmp_node's skill.
6. ``arm``: arm_sim_node starts at the new scene's start joint state (``scene.json``); it
   never runs during the demo replay (both would publish ``/joint_states``).
7. ``ground_scene``: the new-scene bag's camera topics only are played; ground_node's task
   frame and interaction point.
8. ``plan``: dmp_node's validated JointTrajectory (and rollout).
9. ``execute``: arm_sim_node executes it.

The runner observes everything with an rclpy node of its own and writes under ``--out``:
``demo_bag/`` (a rosbag2 MCAP bag of the pipeline's topics, ``/joint_states`` from the arm's
start on), ``demo.png`` (3D figure) and ``summary.json`` (errors against the scenes' ground
truth, the constraint check of the executed motion, stage wall times, each node's peak
resident memory, DDS message counts); node logs go to ``logs/``. Every child is stopped
(SIGINT, then SIGKILL) on success, failure, timeout and Ctrl-C; a failure names the stage and
prints the tail of the responsible node's log. Exit code 0 only when a validated trajectory
for the new scene was executed and the three files exist.

The motion is judged by :mod:`tref6_ros.pipeline.success` (ROS-free, thresholds in
``config/success.yaml``); rclpy is imported only when a run starts, so ``tref6-demo --help``
needs no ROS graph.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import shlex
import shutil
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

from tref6_ros.nodes.domain import claim_domain_id
from tref6_ros.nodes.node_support import ros_param_args, wait_for_server
from tref6_ros.pipeline.success import (
    door_report,
    frame_errors,
    load_criteria,
    peg_report,
    phase_window,
    report_line,
    wiping_report,
)

PROG = "tref6-demo"
REPO = Path(__file__).resolve().parents[2]
TASKS = ("door", "peg", "wiping")
CAMERAS = ("fixed", "wrist")
TRAJECTORY_TOPIC = "/joint_trajectory_controller/joint_trajectory"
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
#: Topics the runner observes and writes to the run bag: (topic, message type, QoS kind).
PIPELINE_TOPICS = (
    ("/tref6/demo/path", "nav_msgs/msg/Path", "latched"),
    ("/tref6/demo/gripper", "std_msgs/msg/Float64MultiArray", "latched"),
    ("/tref6/influence_point", "geometry_msgs/msg/PointStamped", "latched"),
    ("/tref6/features", "std_msgs/msg/String", "latched"),
    ("/tref6/demo/refined_point", "geometry_msgs/msg/PointStamped", "latched"),
    ("/tref6/demo_frame", "geometry_msgs/msg/PoseStamped", "latched"),
    ("/tref6/task_frame", "geometry_msgs/msg/PoseStamped", "latched"),
    ("/tref6/interaction_point", "geometry_msgs/msg/PointStamped", "latched"),
    ("/tref6/debug_image", "sensor_msgs/msg/Image", "latched"),
    ("/tref6/frame_markers", "visualization_msgs/msg/MarkerArray", "latched"),
    ("/tref6/frame_transforms", "geometry_msgs/msg/TransformStamped", "latched"),
    ("/tref6/rollout", "nav_msgs/msg/Path", "latched"),
    (TRAJECTORY_TOPIC, "trajectory_msgs/msg/JointTrajectory", "default"),
    ("/joint_states", "sensor_msgs/msg/JointState", "default"),
)
CAMERA_TOPICS = (  # counted, not recorded (they are in the input bags)
    ("/camera/color/image_raw/compressed", "sensor_msgs/msg/CompressedImage", "sensor"),
    ("/camera/color/camera_info", "sensor_msgs/msg/CameraInfo", "sensor"),
    ("/camera/depth/image_raw", "sensor_msgs/msg/Image", "sensor"),
    ("/camera/depth/camera_info", "sensor_msgs/msg/CameraInfo", "sensor"),
)
STAGES = ("start", "record", "infer", "ground_demo", "learn", "arm", "ground_scene", "plan",
          "execute")


class StageFailed(RuntimeError):
    """A stage did not complete: ``stage``, the responsible ``node`` and the reason."""

    def __init__(self, stage: str, node: str | None, reason: str) -> None:
        self.stage, self.node = stage, node
        super().__init__(reason)


# ============================================================================ configuration
def load_demo_config() -> dict:
    """``config/demo_pipeline.yaml`` as a mapping."""
    from tref6_ros.config import load_yaml

    return load_yaml("demo_pipeline.yaml")


def bags_dir(configured: str | Path | None = None) -> Path:
    """The shipped bags: ``configured``, else ``bags/`` of the source checkout, else ``./bags``."""
    if configured:
        return Path(configured).expanduser()
    for candidate in (REPO / "bags", Path.cwd() / "bags"):
        if candidate.is_dir():
            return candidate
    return REPO / "bags"


@dataclass
class DemoOptions:
    """What to run: task, camera, new scene, output folder, time limits.

    Attributes
    ----------
    task, camera
        ``door|peg|wiping``, ``fixed|wrist``.
    scene
        New-scene bag name (in ``bags_dir``) or path; None = the configured default.
    out
        Output folder (created).
    timeout
        Seconds for the whole run; None = ``config/demo_pipeline.yaml``.
    demo_rate
        Replay speed of the demonstration bag; None = the configured one.
    bags
        Folder of the shipped bags; None = the configured / default one.
    domain_id
        ROS_DOMAIN_ID of the run; None = a free one.
    """

    task: str = "door"
    camera: str = "fixed"
    scene: str | None = None
    out: Path = Path("out")
    timeout: float | None = None
    demo_rate: float | None = None
    bags: Path | None = None
    domain_id: int | None = None

    def __post_init__(self) -> None:
        if self.task not in TASKS:
            raise ValueError(f"task must be one of {', '.join(TASKS)}, got {self.task!r}")
        if self.camera not in CAMERAS:
            raise ValueError(f"camera must be one of {', '.join(CAMERAS)}, got {self.camera!r}")
        for name in ("timeout", "demo_rate"):
            value = getattr(self, name)
            if value is not None and not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number of seconds/factor, got "
                                 f"{value!r}")
        if self.domain_id is not None and not 0 <= int(self.domain_id) <= 232:
            raise ValueError(f"domain_id must be in 0..232, got {self.domain_id}")
        self.out = Path(self.out)


def resolve_bags(options: DemoOptions, cfg: dict) -> tuple[Path, Path]:
    """The demonstration bag and the new-scene bag of a run (both must exist).

    Raises
    ------
    ValueError
        Naming the missing bag and the bags that exist.
    """
    root = bags_dir(options.bags or cfg.get("bags_dir"))
    demo = root / f"{options.task}_demo_{options.camera}"
    name = options.scene or cfg["scenes"][options.camera][options.task]
    scene = Path(name).expanduser()
    if not scene.is_dir():
        scene = root / name
    for bag, what in ((demo, "demonstration"), (scene, "new-scene")):
        if not (bag / "scene.json").is_file():
            have = sorted(p.name for p in root.glob("*") if (p / "scene.json").is_file())
            raise ValueError(f"{what} bag {bag} not found (or it has no scene.json); bags in "
                             f"{root}: {have}")
    truth = json.loads((scene / "scene.json").read_text())
    if truth["bag"].get("task") != options.task:
        raise ValueError(f"new-scene bag {scene.name} is a {truth['bag'].get('task')} scene, "
                         f"not {options.task}")
    if truth["bag"].get("camera") != options.camera:
        raise ValueError(f"new-scene bag {scene.name} was taken with the "
                         f"{truth['bag'].get('camera')} camera, not the {options.camera} one")
    return demo, scene


# ============================================================================ child processes
def node_environment(domain_id: int) -> dict[str, str]:
    """A node process's environment: ``domain_id``, discovery on loopback, the DDS profile.

    ``FASTRTPS_DEFAULT_PROFILES_FILE`` is ``config/fastdds_profile.xml`` (a 16 MB shared-memory
    segment: 640x480 frames go through shared memory instead of fragmented UDP); output is
    unbuffered so the logs are complete when a node is killed.
    """
    env = dict(os.environ)
    env.update({
        "ROS_DOMAIN_ID": str(int(domain_id)),
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
        "PYTHONUNBUFFERED": "1",
        "RCUTILS_LOGGING_BUFFERED_STREAM": "0",
        "RCUTILS_COLORIZED_OUTPUT": "0",
    })
    env.pop("ROS_STATIC_PEERS", None)
    profile = fastdds_profile()
    if profile is not None:
        env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(profile)
    return env


@contextlib.contextmanager
def scoped_environ(values: dict[str, str]) -> Iterator[None]:
    """Set environment variables for the duration of a ``with`` block, then restore them."""
    saved = {k: os.environ.get(k) for k in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


def fastdds_profile() -> Path | None:
    """``config/fastdds_profile.xml`` (None when the configuration does not hold it)."""
    from tref6_ros.config import config_file

    try:
        return config_file("fastdds_profile.xml")
    except FileNotFoundError:
        return None


def read_memory_kb(pid: int) -> tuple[int, int, int]:
    """``(VmRSS, VmHWM, RssAnon)`` of a process in kB from ``/proc/<pid>/status`` (0s when gone).

    RssAnon is the process's private memory (heap, arrays); the rest of VmRSS is pages of
    mapped files (the shared libraries), shared between processes and more of them resident
    when the files are fresh in the page cache (just installed).
    """
    values = {"VmRSS:": 0, "VmHWM:": 0, "RssAnon:": 0}
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            key = line.split(maxsplit=1)[0] if line else ""
            if key in values:
                values[key] = int(line.split()[1])
    except (OSError, ValueError, IndexError):
        pass
    return values["VmRSS:"], values["VmHWM:"], values["RssAnon:"]


class NodeProcess:
    """A tref6_ros node run as ``python -m tref6_ros.nodes.<module>``, output in a log file.

    Parameters
    ----------
    name
        Node name (the module's own name, or a remap ``-r __node:=name``).
    module
        Module of ``tref6_ros.nodes``.
    params
        ``-p`` parameters (after ``--params-file config/<module>.yaml`` when the node keeps the
        module's name, so they win).
    log_dir, env
        Where ``<name>.log`` goes; the process environment.
    """

    def __init__(self, name: str, module: str, params: dict[str, Any], log_dir: Path,
                 env: dict[str, str]) -> None:
        self.name = name
        cmd = [sys.executable, "-m", f"tref6_ros.nodes.{module}", "--ros-args"]
        if name == module:
            from tref6_ros.config import config_file

            try:
                cmd += ["--params-file", str(config_file(f"{module}.yaml"))]
            except FileNotFoundError:
                pass
        else:
            cmd += ["-r", f"__node:={name}"]
        cmd += ros_param_args(params)
        self.command = cmd
        self.log_path = log_dir / f"{name}.log"
        self._log = open(self.log_path, "wb")  # closed in stop()
        self.started = time.monotonic()
        cwd = REPO if REPO.is_dir() else Path.cwd()
        self.proc = subprocess.Popen(cmd, stdout=self._log, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL, env=env, cwd=str(cwd))
        self.pid = self.proc.pid
        self.peak_kb = 0
        self.rss_kb = 0
        self.private_peak_kb = 0

    def alive(self) -> bool:
        """True while the process runs."""
        return self.proc.poll() is None

    def sample_memory(self) -> int:
        """Read the current and peak resident memory; return the current (kB)."""
        if self.alive():
            rss, hwm, anon = read_memory_kb(self.pid)
            self.rss_kb = rss
            self.peak_kb = max(self.peak_kb, hwm, rss)
            self.private_peak_kb = max(self.private_peak_kb, anon)
        else:
            self.rss_kb = 0
        return self.rss_kb

    def tail(self, lines: int = 25) -> str:
        """The last ``lines`` lines of the log."""
        try:
            text = self.log_path.read_text(errors="replace")
        except OSError:
            return ""
        return "\n".join(text.rstrip().splitlines()[-lines:])

    def interrupt(self) -> None:
        """Send SIGINT (Ctrl-C) if it still runs, after a last memory reading."""
        self.sample_memory()
        if self.alive():
            try:
                self.proc.send_signal(signal.SIGINT)
            except ProcessLookupError:
                pass

    def stop(self, timeout: float = 10.0) -> int | None:
        """SIGINT, wait up to ``timeout`` s, then SIGKILL; return the exit code."""
        self.interrupt()
        try:
            self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            try:
                self.proc.wait(5.0)
            except subprocess.TimeoutExpired:
                pass
        self._log.close()
        return self.proc.returncode


class MemoryMonitor:
    """Samples every child's resident memory (and the runner's) twice a second.

    Keeps each process's peak (VmHWM) and the peak of the simultaneous sum.
    """

    def __init__(self, children: dict[str, NodeProcess], period: float = 0.5) -> None:
        self._children = children
        self._period = period
        self._stop = threading.Event()
        self.peak_total_kb = 0
        self.runner_peak_kb = 0
        self._thread = threading.Thread(target=self._run, daemon=True, name="memory")
        self._thread.start()

    def sample(self) -> None:
        """One reading of every process."""
        total = sum(child.sample_memory() for child in list(self._children.values()))
        rss, hwm, _ = read_memory_kb(os.getpid())
        self.runner_peak_kb = max(self.runner_peak_kb, hwm)
        self.peak_total_kb = max(self.peak_total_kb, total + rss)

    def _run(self) -> None:
        while not self._stop.wait(self._period):
            self.sample()

    def close(self) -> None:
        """Stop sampling (after a last reading)."""
        self.sample()
        self._stop.set()
        self._thread.join(2.0)


# ============================================================================ the observer
@dataclass
class Received:
    """One message as the observer got it: wall-clock arrival (ns) and CDR bytes."""

    arrival_ns: int
    data: bytes


class Observer:
    """The runner's rclpy node: subscribes to the pipeline's topics, counts, records, serves.

    Runs in its own rclpy Context on ``domain_id``, spun by a thread. Every message of
    :data:`PIPELINE_TOPICS` and of the nodes' ``~/status`` topics is kept (raw) and written to
    the run bag; ``/joint_states`` only once :attr:`record_joint_states` is set (the arm's
    motion, not the demonstration replay); camera topics are only counted.
    """

    def __init__(self, domain_id: int, bag_path: Path, status_nodes: Sequence[str]) -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor

        from tref6_ros.bags import BagWriter

        self.context = Context()
        # The observer's participant joins the nodes' loopback discovery and shared memory
        # (read when the context and the participant are created).
        isolation = {k: v for k, v in node_environment(domain_id).items()
                     if k in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "FASTRTPS_DEFAULT_PROFILES_FILE")}
        with scoped_environ(isolation):
            rclpy.init(context=self.context, domain_id=int(domain_id))
            self.node = rclpy.create_node(f"tref6_demo_{os.getpid()}", context=self.context)
        self._lock = threading.Lock()
        self._clients: dict[str, Any] = {}
        self.writer = BagWriter(bag_path)
        self.record_joint_states = False
        self.keep_joint_states = False
        self.counts: dict[str, int] = {}
        self.messages: dict[str, list[Received]] = {}
        self.types: dict[str, type] = {}
        topics = [(t, m, q, True) for t, m, q in PIPELINE_TOPICS]
        topics += [(f"/{n}/status", "std_msgs/msg/String", "latched", True) for n in status_nodes]
        topics += [(t, m, q, False) for t, m, q in CAMERA_TOPICS]
        for topic, msgtype, qos, record in topics:
            self._subscribe(topic, msgtype, qos, record)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, daemon=True, name="observer")
        self._thread.start()

    def _subscribe(self, topic: str, msgtype: str, qos_kind: str, record: bool) -> None:
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

        from msg_adapters.types import rclpy_message_class
        from tref6_ros.nodes.node_support import SENSOR_QOS

        cls = rclpy_message_class(msgtype)
        self.types[topic] = cls
        self.counts[topic] = 0
        self.messages[topic] = []
        if qos_kind == "sensor":
            qos = SENSOR_QOS
        else:
            durability = (DurabilityPolicy.TRANSIENT_LOCAL if qos_kind == "latched"
                          else DurabilityPolicy.VOLATILE)
            qos = QoSProfile(depth=200, reliability=ReliabilityPolicy.RELIABLE,
                             durability=durability)
        if record:
            self.writer.add_topic(topic, msgtype, qos_kind)

        def on_message(data: bytes) -> None:
            self._on_message(topic, record, data)

        self.node.create_subscription(cls, topic, on_message, qos, raw=True)

    def _on_message(self, topic: str, record: bool, data: bytes) -> None:
        now = time.time_ns()
        with self._lock:
            self.counts[topic] += 1
            joint_states = topic == "/joint_states"
            if not record or (joint_states and not self.keep_joint_states):
                return
            self.messages[topic].append(Received(now, bytes(data)))
            if joint_states and not self.record_joint_states:
                return
            if self.writer is not None:
                self.writer.write_raw(topic, now, data)

    def _spin(self) -> None:
        from rclpy.executors import ExternalShutdownException

        try:
            self.executor.spin()
        except ExternalShutdownException:
            pass

    # ------------------------------------------------------------------ reading
    def received(self, topic: str, since_ns: int = 0) -> list[Received]:
        """Raw messages of ``topic`` that arrived at or after ``since_ns``."""
        with self._lock:
            return [m for m in self.messages[topic] if m.arrival_ns >= since_ns]

    def decoded(self, topic: str, since_ns: int = 0) -> list[tuple[int, Any]]:
        """``(arrival ns, rclpy message)`` of ``topic`` since ``since_ns``."""
        from rclpy.serialization import deserialize_message

        cls = self.types[topic]
        return [(m.arrival_ns, deserialize_message(m.data, cls))
                for m in self.received(topic, since_ns)]

    def last(self, topic: str, since_ns: int = 0) -> Any:
        """The newest decoded message of ``topic`` since ``since_ns`` (None: none yet)."""
        items = self.received(topic, since_ns)
        if not items:
            return None
        from rclpy.serialization import deserialize_message

        return deserialize_message(items[-1].data, self.types[topic])

    def statuses(self, node: str, since_ns: int = 0) -> list[dict]:
        """The JSON status lines of ``node`` since ``since_ns`` (oldest first)."""
        out = []
        for _, msg in self.decoded(f"/{node}/status", since_ns):
            try:
                out.append(json.loads(msg.data))
            except ValueError:
                continue
        return out

    # ------------------------------------------------------------------ services and graph
    def trigger(self, service: str, timeout: float) -> tuple[bool, str]:
        """Call a std_srvs/Trigger service; ``(success, message)``, (False, why) on timeout."""
        from std_srvs.srv import Trigger

        just_made = service not in self._clients
        client = self._client(service)
        if not wait_for_server(client, timeout, just_made):
            return False, f"service {service} not available after {timeout:.0f} s"
        future = client.call_async(Trigger.Request())
        deadline = time.monotonic() + timeout
        while not future.done() and time.monotonic() < deadline:
            time.sleep(0.02)
        if not future.done():
            return False, f"service {service} did not answer within {timeout:.0f} s"
        response = future.result()
        return bool(response.success), str(response.message)

    def service_ready(self, service: str) -> bool:
        """True once the runner's client of ``service`` is matched with a server."""
        return self._client(service).service_is_ready()

    def _client(self, service: str) -> Any:
        """The one Trigger client of ``service``, made on first use and kept (the start-up
        stage waits on these clients, so both sides are matched long before a call; see
        :func:`~tref6_ros.nodes.node_support.wait_for_server`).
        """
        from std_srvs.srv import Trigger

        with self._lock:
            client = self._clients.get(service)
            if client is None:
                client = self._clients[service] = self.node.create_client(Trigger, service)
        return client

    def close(self) -> None:
        """Stop spinning, close the bag, shut the context down."""
        self.executor.shutdown(timeout_sec=2.0)
        self._thread.join(5.0)
        with self._lock:
            writer, self.writer = self.writer, None
        if writer is not None:
            writer.close()
        self.node.destroy_node()
        self.context.try_shutdown()


# ============================================================================ the run
@dataclass
class StageRecord:
    """Wall time and outcome of one stage."""

    name: str
    seconds: float = 0.0
    ok: bool = False
    detail: str = ""


@dataclass
class DemoResult:
    """Outcome of :func:`run_demo`: exit code, the failing stage (if any), files, summary."""

    exit_code: int
    failed_stage: str | None
    message: str
    summary: dict = field(default_factory=dict)
    out: Path = Path("out")

    @property
    def bag(self) -> Path:
        """The run's rosbag2 bag."""
        return self.out / "demo_bag"

    @property
    def figure(self) -> Path:
        """The 3D figure."""
        return self.out / "demo.png"

    @property
    def summary_path(self) -> Path:
        """The JSON summary."""
        return self.out / "summary.json"


def _stamp_ns(msg: Any) -> int:
    from msg_adapters.time import to_nanoseconds

    return int(to_nanoseconds(msg.header.stamp))


class DemoRun:
    """One run of the pipeline: children, observer, stages, results (see :func:`run_demo`)."""

    def __init__(self, options: DemoOptions, log: Callable[[str], None] = print) -> None:
        self.options = options
        self.cfg = load_demo_config()
        self._log = log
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
        self.facts: dict[str, Any] = {}  # what the stages found (times, messages, replies)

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
        self._log(f"[{time.monotonic() - self.t0:6.1f} s] {text}")

    def start_child(self, name: str, params: dict[str, Any]) -> NodeProcess:
        """Start the node process ``name`` (see :data:`NODE_MODULES`)."""
        child = NodeProcess(name, NODE_MODULES[name], params, self.out / "logs",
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
            "task_label": str(self.cfg["task_labels"][task]), "auto_ground_scene": True,
            "continuous": False, "save_dir": str(out / "grounding")})
        self.start_child("frame_node", {})
        self.start_child("dmp_node", {"dry_run": False, "auto_execute": True})
        demo_topics = _bag_topics(self.demo_bag, with_joint_states=True)
        self.start_child("replay_demo", _replay_params(self.demo_bag, demo_topics, self.rate,
                                                       float(self.cfg["replay_start_delay"])))
        self.facts["topics"] = {"demo": demo_topics,
                                "scene": _bag_topics(self.scene_bag, with_joint_states=False)}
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
        self.facts["record_stop_ns"] = time.time_ns()
        ok, text = obs.trigger("/record_node/stop", 30.0)
        if not ok:
            raise StageFailed("record", "record_node", f"~/stop refused: {text}")
        recording = json.loads(text)
        self.facts["replay_demo"] = replay
        self.facts["recording"] = recording
        self.retired.add("replay_demo")  # its job is done: free its memory
        self.children["replay_demo"].stop()
        if not recording.get("path_poses"):
            raise StageFailed("record", "record_node", f"no end-effector path: "
                              f"{recording.get('path')}")
        path = self.wait("record", "record_node", "the demo path on /tref6/demo/path",
                         lambda: obs.last("/tref6/demo/path", self.facts["record_stop_ns"]),
                         30.0)
        self.facts["path"] = path
        joints = recording["counts"].get("/joint_states", 0)
        in_bag = _topic_count(self.demo_bag, "/joint_states")
        return (f"{replay['messages']} messages replayed at rate {self.rate:g} "
                f"({replay['messages_per_s']:.0f} msg/s, lateness p95 "
                f"{replay['lateness_p95_ms']:.1f} ms); recorded {joints} of the bag's {in_bag} "
                f"joint states, path of {recording['path_poses']} poses")

    def stage_infer(self) -> str:
        """infer_node's influence point of the recorded path."""
        from msg_adapters.path import point_stamped_to_array

        stamp = _stamp_ns(self.facts["path"])
        since = self.facts["record_stop_ns"]

        def point() -> Any:
            for _, msg in reversed(self.observer.decoded("/tref6/influence_point", since)):
                if _stamp_ns(msg) == stamp:
                    return msg
            return None

        msg = self.wait("infer", "infer_node", "influence point for the demo path", point,
                        self.stage_timeout("infer"), self.error_since("infer_node", since, ""))
        self.facts["influence"] = point_stamped_to_array(msg)[1]
        error = np.linalg.norm(self.facts["influence"] - self.truth_view("demo").influence_point)
        return (f"influence point {np.round(self.facts['influence'], 3).tolist()} m, "
                f"{error * 100:.1f} cm from the truth")

    def stage_ground_demo(self) -> str:
        """ground_node's demonstration frame."""
        from msg_adapters.frames import pose_stamped_to_task_frame

        since = self.facts["record_stop_ns"]
        msg = self.wait("ground_demo", "ground_node", "demo frame on /tref6/demo_frame",
                        lambda: self.observer.last("/tref6/demo_frame", since),
                        self.stage_timeout("ground_demo"),
                        self.error_since("ground_node", since, "demonstration grounding"))
        frame = pose_stamped_to_task_frame(msg)
        self.facts["demo_frame"] = frame
        err = frame_errors(frame.origin, frame.rotation, self.truth_view("demo"))
        features = self.observer.last("/tref6/features", since)
        feat = json.loads(features.data) if features is not None else {}
        return (f"demo frame {err['origin_m'] * 100:.1f} cm / {err['z_angle_deg']:.1f} deg "
                f"from the truth ({feat.get('feature')!r} / {feat.get('interaction')!r})")

    def stage_learn(self) -> str:
        """dmp_node's skill."""
        since = self.facts["record_stop_ns"]

        def learned() -> dict | None:
            done = [s for s in self.observer.statuses("dmp_node", since)
                    if s.get("state") == "learned"]
            return done[-1] if done else None

        status = self.wait("learn", "dmp_node", "learned skill", learned,
                           self.stage_timeout("learn"),
                           self.error_since("dmp_node", since, "learning"))
        self.facts["skill"] = status
        return status.get("message", "")

    def stage_arm(self) -> str:
        """arm_sim_node at the new scene's start joint state; replay_scene up (not playing)."""
        from msg_adapters.joint_state import ARM_JOINTS, GRIPPER_JOINT, joint_state_to_arrays

        start = self.scene_json["start_joint_state"]
        index = {n: i for i, n in enumerate(start["name"])}
        q0 = [float(start["position"][index[j]]) for j in ARM_JOINTS]
        gripper = float(start["position"][index[GRIPPER_JOINT]]) if GRIPPER_JOINT in index else 0.0
        since = time.time_ns()
        self.observer.keep_joint_states = True
        self.observer.record_joint_states = True
        self.start_child("arm_sim_node", {"initial_pose": "custom", "initial_positions": q0,
                                          "gripper_position": gripper})
        # The scene's camera frames meet the stand-in arm's live joint states: restamped.
        self.start_child("replay_scene", {**_replay_params(self.scene_bag,
                                                           self.facts["topics"]["scene"], 1.0,
                                                           float(self.cfg["replay_start_delay"])),
                                          "restamp": True})

        def holding() -> Any:
            states = self.observer.decoded("/joint_states", since)
            return states if len(states) >= 50 else None

        states = self.wait("arm", "arm_sim_node", "50 joint states of the stand-in arm", holding,
                           self.stage_timeout("arm"))
        q = joint_state_to_arrays(states[-1][1], ARM_JOINTS).positions
        gap = float(np.max(np.abs(_wrap(q - np.asarray(q0)))))
        if gap > 1e-6:
            raise StageFailed("arm", "arm_sim_node", f"/joint_states is {gap:.3g} rad off the "
                              "start state: another node publishes /joint_states")
        self.facts["q0"] = np.asarray(q0)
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
        replay_done = self._replay_done("replay_scene", since)

        def given_up() -> str | None:
            # Each frame of the scene gets a try; fail once playback is over and ground_node
            # reported a failure with no frame published.
            if replay_done() and time.time_ns() - replay_done()["_arrival"] > 5e9:
                return self.error_since("ground_node", since, "scene grounding")()
            return None

        msg = self.wait("ground_scene", "ground_node", "task frame on /tref6/task_frame",
                        lambda: self.observer.last("/tref6/task_frame", since), timeout,
                        given_up)
        self.facts["task_frame_arrival"] = time.time_ns()
        frame = pose_stamped_to_task_frame(msg)
        self.facts["task_frame"] = frame
        self.facts["task_frame_stamp"] = _stamp_ns(msg)
        err = frame_errors(frame.origin, frame.rotation, self.truth_view("scene"))
        return (f"task frame {err['origin_m'] * 100:.1f} cm / {err['z_angle_deg']:.1f} deg from "
                f"the truth")

    def _replay_done(self, node: str, since: int) -> Callable[[], dict | None]:
        def done() -> dict | None:
            for arrival, msg in self.observer.decoded(f"/{node}/status", since):
                status = json.loads(msg.data)
                if status.get("state") == "done":
                    return {**status, "_arrival": arrival}
            return None

        return done

    def stage_plan(self) -> str:
        """dmp_node's validated JointTrajectory for the new scene."""
        since = self.facts["task_frame_arrival"] - int(2e9)
        obs = self.observer

        def trajectory() -> tuple[int, Any] | None:
            items = obs.decoded(TRAJECTORY_TOPIC, since)
            return items[-1] if items else None

        arrival, msg = self.wait("plan", "dmp_node", f"JointTrajectory on {TRAJECTORY_TOPIC}",
                                 trajectory, self.stage_timeout("plan"),
                                 self.error_since("dmp_node", since, "no trajectory",
                                                  "refused", "crashed", "no motion planned"))
        self.facts["trajectory"] = msg
        self.facts["trajectory_arrival"] = arrival
        start_gap = self._start_gap(msg, arrival)
        if start_gap > 0.01:
            raise StageFailed("plan", "dmp_node", f"the JointTrajectory's first point is "
                              f"{start_gap:.3f} rad from the arm's state when it arrived: "
                              "dmp_node planned from another joint state (an old /joint_states "
                              "message, e.g. the demonstration's last)")
        rollout = self.wait("plan", "dmp_node", "rollout on /tref6/rollout",
                            lambda: obs.last("/tref6/rollout", since), 10.0)
        self.facts["rollout"] = rollout
        planned = [s for s in obs.statuses("dmp_node", since) if s.get("state") == "planned"]
        self.facts["planned"] = planned[-1] if planned else {}
        duration = _duration_s(msg.points[-1].time_from_start)
        return (f"JointTrajectory of {len(msg.points)} points, {duration:.2f} s; rollout of "
                f"{len(rollout.poses)} poses")

    def stage_execute(self) -> str:
        """arm_sim_node executes the trajectory."""
        msg = self.facts["trajectory"]
        since = self.facts["trajectory_arrival"] - int(1e9)
        duration = _duration_s(msg.points[-1].time_from_start)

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
        self.facts["executed"] = status
        time.sleep(0.2)  # the last joint states
        return (f"executed {duration:.2f} s; final error {status['final_error']:.2e} rad "
                "against the last point")

    # ------------------------------------------------------------------ the whole run
    def run(self) -> DemoResult:
        """Run every stage, then write the outputs; always stop the children."""
        self._prepare_out()
        opts = self.options
        self.say(f"{PROG}: task {opts.task}, {opts.camera} camera; demonstration "
                 f"{self.demo_bag.name} -> new scene {self.scene_bag.name}; ROS_DOMAIN_ID "
                 f"{self.domain_id}; output {self.out}")
        failed: StageFailed | None = None
        interrupted = False
        try:
            for name in STAGES:
                self.run_stage(name, getattr(self, f"stage_{name}"))
        except StageFailed as exc:
            failed = exc
        except KeyboardInterrupt:
            interrupted = True
            running = self.stages[-1].name if self.stages else "start"
            failed = StageFailed(running, None, "interrupted (Ctrl-C)")
        finally:
            self._shutdown()
        if failed is not None:
            self._report_failure(failed)
        summary = self._write_outputs(failed)
        if interrupted:
            raise KeyboardInterrupt
        return self._result(failed, summary)

    def _prepare_out(self) -> None:
        self.out.mkdir(parents=True, exist_ok=True)
        old = self.out / "demo_bag"
        if old.exists():
            if not (old / "metadata.yaml").is_file():
                raise ValueError(f"{old} exists and is not a bag of an earlier run: not "
                                 "overwriting it")
            shutil.rmtree(old)
        for name in ("demo.png", "summary.json"):
            (self.out / name).unlink(missing_ok=True)
        (self.out / "logs").mkdir(exist_ok=True)

    def _shutdown(self) -> None:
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

    def _report_failure(self, failed: StageFailed) -> None:
        self.say(f"FAILED at stage {failed.stage}: {failed}")
        child = self.children.get(failed.node or "")
        if child is not None:
            self._log(f"--- last lines of {child.name}'s log ({child.log_path}) ---")
            self._log(child.tail(25))
            self._log("---")

    def _result(self, failed: StageFailed | None, summary: dict) -> DemoResult:
        files = [self.out / "demo_bag" / "metadata.yaml", self.out / "demo.png",
                 self.out / "summary.json"]
        executed = failed is None and bool(self.facts.get("executed"))
        validated = bool(summary.get("trajectory", {}).get("revalidated"))
        ok = executed and validated and all(f.is_file() for f in files)
        if failed is not None:
            message = f"failed at stage {failed.stage}: {failed}"
        elif not ok:
            message = "trajectory not re-validated or an output file is missing"
        else:
            message = "validated trajectory for the new scene executed"
        return DemoResult(0 if ok else 1, failed.stage if failed else None, message, summary,
                          self.out)

    # ------------------------------------------------------------------ outputs
    def _write_outputs(self, failed: StageFailed | None) -> dict:
        summary = self._summary(failed)
        try:
            figure_note = write_figure(self.out / "demo.png", self.figure_data(), self.title())
        except Exception as exc:  # noqa: BLE001 - the summary must still be written
            figure_note = f"figure failed: {type(exc).__name__}: {exc}"
        summary["figure"] = figure_note
        (self.out / "summary.json").write_text(json.dumps(_jsonable(summary), indent=2) + "\n")
        self._print_summary(summary)
        return summary

    def title(self) -> str:
        """Figure title."""
        return (f"TReF-6 {self.options.task} ({self.options.camera} camera): demonstration "
                f"{self.demo_bag.name} -> new scene {self.scene_bag.name}")

    def _summary(self, failed: StageFailed | None) -> dict:
        from tref6_ros.sim.demos.truth_io import jsonable

        summary: dict[str, Any] = {
            "ok": failed is None,
            "failed_stage": failed.stage if failed else None,
            "failure": str(failed) if failed else None,
            "task": self.options.task,
            "camera": self.options.camera,
            "demo_bag": str(self.demo_bag),
            "scene_bag": str(self.scene_bag),
            "ros_domain_id": self.domain_id,
            "demo_rate": self.rate,
            "wall_time_s": time.monotonic() - self.t0,
            "stages": [vars(s) for s in self.stages],
        }
        for section, build in (("errors", self._errors), ("trajectory", self._trajectory),
                               ("execution", self._execution), ("constraint", self._constraint),
                               ("memory_mb", self._memory), ("dds", self._dds)):
            try:
                summary[section] = build()
            except Exception as exc:  # noqa: BLE001 - a missing stage output leaves a note
                summary[section] = {"unavailable": f"{type(exc).__name__}: {exc}"}
        return jsonable(summary)

    def _errors(self) -> dict:
        from msg_adapters.path import point_stamped_to_array

        out: dict[str, Any] = {}
        f = self.facts
        if "influence" in f:
            out["influence_point_m"] = float(np.linalg.norm(
                f["influence"] - self.demo_truth.influence_point))
            out["influence_point"] = f["influence"]
            out["influence_point_true"] = self.demo_truth.influence_point
        since = f.get("record_stop_ns", 0)
        refined = self.observer.last("/tref6/demo/refined_point", since) if self.observer else None
        if refined is not None:
            p = point_stamped_to_array(refined)[1]
            out["refined_point_m"] = float(np.linalg.norm(p - self.demo_truth.influence_point))
        if "demo_frame" in f:
            out["demo_frame"] = frame_errors(f["demo_frame"].origin, f["demo_frame"].rotation,
                                             self.demo_truth)
        if "task_frame" in f:
            out["task_frame"] = frame_errors(f["task_frame"].origin, f["task_frame"].rotation,
                                             self.scene_truth)
            point = self.observer.last("/tref6/interaction_point", since)
            if point is not None and _stamp_ns(point) == f["task_frame_stamp"]:
                p = point_stamped_to_array(point)[1]
                out["interaction_point_m"] = float(np.linalg.norm(
                    p - self.scene_truth.interaction_point))
        out["tolerances_note"] = ("frame origin vs the true influence point, z vs the true "
                                  "surface normal, rotation vs the frame built from the true "
                                  "influence point, normal and interaction point")
        return out

    def _trajectory(self) -> dict:
        """Re-validate the received JointTrajectory (from the arm's state at receipt)."""
        from msg_adapters.trajectory import joint_trajectory_to_plan
        from tref6_ros.robot import TrajectoryRejected, validate_trajectory

        msg = self.facts["trajectory"]
        plan = joint_trajectory_to_plan(msg)
        q_start = self._arm_state_at(self.facts["trajectory_arrival"])
        with_start = type(plan)(plan.joint_names, plan.positions, plan.velocities, plan.times,
                                plan.stamp, start_positions=_in_order(q_start, plan.joint_names),
                                accelerations=plan.accelerations)
        out = {"points": plan.n_points, "duration_s": plan.duration,
               "joint_names": list(plan.joint_names)}
        try:
            validate_trajectory(with_start)
            out.update(revalidated=True, violations=[])
        except TrajectoryRejected as exc:
            out.update(revalidated=False, violations=[str(v) for v in exc.violations[:10]])
        planned = self.facts.get("planned", {}).get("last_trajectory") or {}
        out["dmp_node"] = {k: planned.get(k) for k in ("mode", "goal_scaling", "goal_scale",
                                                       "task_start_time", "validated")}
        return out

    def _start_gap(self, msg: Any, arrival_ns: int) -> float:
        """Largest joint distance (rad) from the arm's state at arrival to the first point."""
        q = self._arm_state_at(arrival_ns)
        first = np.asarray(msg.points[0].positions, dtype=float)
        return float(np.max(np.abs(_wrap(first - _in_order(q, msg.joint_names)))))

    def _arm_state_at(self, arrival_ns: int) -> np.ndarray:
        """The arm's joint positions (ARM_JOINTS order) last received before ``arrival_ns``."""
        from msg_adapters.joint_state import joint_state_to_arrays

        before = [m for t, m in self.observer.decoded("/joint_states") if t <= arrival_ns]
        if not before:
            return self.facts["q0"]
        return joint_state_to_arrays(before[-1]).positions

    def executed_motion(self) -> tuple[np.ndarray, np.ndarray]:
        """The arm's motion: times (s from the trajectory's arrival) and joint positions."""
        from msg_adapters.joint_state import joint_states_to_arrays

        start = self.facts["trajectory_arrival"]
        msgs = [m for _, m in self.observer.decoded("/joint_states")]
        series = joint_states_to_arrays(msgs)
        t = series.times - start * 1e-9
        return t, series.positions

    def _execution(self) -> dict:
        from tref6_ros.robot import TOOL_FRAME, Gen3

        status = self.facts["executed"]
        msg = self.facts["trajectory"]
        t, q = self.executed_motion()
        last = np.asarray(msg.points[-1].positions)
        model = Gen3()
        q_end = q[-1]
        target_tool = model.fk(_from_order(last, msg.joint_names), TOOL_FRAME)[:3, 3]
        return {
            "arm_sim_final_error_rad": status.get("final_error"),
            "final_joint_error_rad": float(np.max(np.abs(_wrap(
                q_end - _from_order(last, msg.joint_names))))),
            "final_tool_error_m": float(np.linalg.norm(
                model.fk(q_end, TOOL_FRAME)[:3, 3] - target_tool)),
            "joint_state_samples": int(np.sum(t >= 0)),
            "trajectory_s": _duration_s(msg.points[-1].time_from_start),
        }

    def task_window_poses(self) -> tuple[np.ndarray, np.ndarray, dict]:
        """Executed tool poses (N, 4, 4) with times, of the task phase; and the window facts."""
        from tref6_ros.robot import TOOL_FRAME, Gen3

        rollout = self.facts["rollout"]
        stamps = np.array([_stamp_ns(p) for p in rollout.poses], dtype=np.int64)
        plan_t = (stamps - stamps[0]) * 1e-9 + _duration_s(
            self.facts["trajectory"].points[0].time_from_start)
        task_t = (self.facts.get("planned", {}).get("last_trajectory") or {}).get(
            "task_start_time")
        k = int(np.argmin(np.abs(plan_t - task_t))) if task_t is not None else 0
        t, q = self.executed_motion()
        poses = np.asarray(Gen3().fk(q, TOOL_FRAME)).reshape(-1, 4, 4)
        window = {"rollout_task_start": k, "rollout_samples": len(stamps),
                  "task_start_s": float(plan_t[k])}
        lo_t, hi_t = plan_t[k], plan_t[-1] + 1.0
        if self.options.task == "wiping":
            demo = self.demo_json["demonstration"]
            wipe = demo["phases"]["wipe"]
            skill = self.facts.get("skill", {})
            demo_start = int(skill.get("task_start_index") or demo["task_start_index"])
            samples = int(self.facts["recording"]["path_poses"])
            lo, hi = phase_window((wipe["start"], wipe["stop"]), demo_start, samples, k,
                                  len(stamps))
            lo_t, hi_t = plan_t[lo], plan_t[hi]
            window.update(stroke_rollout=[lo, hi], stroke_s=[float(lo_t), float(hi_t)])
        keep = (t >= lo_t) & (t <= hi_t)
        return t[keep], poses[keep], window

    def _constraint(self) -> dict:
        t, poses, window = self.task_window_poses()
        task, truth = self.options.task, self.scene_truth
        if task == "door":
            out = door_report(poses[:, :3, 3], truth, self.criteria)
        elif task == "peg":
            out = peg_report(poses[:, :3, 3], truth, self.criteria)
        else:
            height = float(self.demo_json["demonstration"]["geometry"]["brush_height"])
            out = wiping_report(poses, truth, height, self.criteria)
        out["window"] = window
        return out

    def _memory(self) -> dict:
        nodes = {name: round(child.peak_kb / 1024, 1) for name, child in self.children.items()}
        private = {name: round(child.private_peak_kb / 1024, 1)
                   for name, child in self.children.items()}
        runner = round((self.memory.runner_peak_kb if self.memory else 0) / 1024, 1)
        evaluation = round(read_memory_kb(os.getpid())[1] / 1024, 1)
        return {
            "peak_rss_per_process": nodes,
            "peak_private_per_process": private,
            "runner": runner,
            "runner_with_evaluation": evaluation,
            "sum_of_node_peaks": round(sum(nodes.values()), 1),
            "sum_of_peaks_with_runner": round(sum(nodes.values()) + runner, 1),
            "peak_simultaneous_total": round((self.memory.peak_total_kb if self.memory else 0)
                                             / 1024, 1),
            "largest_node": max(nodes, key=nodes.get) if nodes else None,
            "note": "VmHWM from /proc/<pid>/status, sampled every 0.5 s and before each stop "
                    "(private: the peak of RssAnon, the rest is shared-library pages); the "
                    "runner's evaluation (truth, FK, figure) runs after the nodes stopped",
        }

    def _dds(self) -> dict:
        received = dict(self.observer.counts) if self.observer else {}
        out: dict[str, Any] = {"received_by_runner": received}
        for key in ("replay_demo", "recording"):
            if key in self.facts:
                out[key] = self.facts[key]
        if self.observer is not None:
            scene = self._replay_done("replay_scene", 0)()
            if scene:
                out["replay_scene"] = {k: v for k, v in scene.items() if k != "_arrival"}
        return out

    def figure_data(self) -> dict:
        """What the figure shows (whatever the run got to)."""
        from msg_adapters.path import path_to_arrays, point_stamped_to_array
        from msg_adapters.skill_io import path_to_demonstration
        from tref6_ros.robot import TOOL_FRAME, Gen3

        f, data = self.facts, {"demo_truth": self.demo_truth, "scene_truth": self.scene_truth,
                               "task": self.options.task}
        model = Gen3()
        if "path" in f:
            demo, _ = path_to_demonstration(f["path"], tool_offset=model.tool_offset)
            data["demo"] = demo.positions
        if "influence" in f:
            data["influence"] = f["influence"]
        if self.observer is not None:
            refined = self.observer.last("/tref6/demo/refined_point", f.get("record_stop_ns", 0))
            if refined is not None:
                data["refined"] = point_stamped_to_array(refined)[1]
        for key in ("demo_frame", "task_frame"):
            if key in f:
                data[key] = f[key]
        if "rollout" in f:
            data["rollout"] = path_to_arrays(f["rollout"]).positions
        if "executed" in f:
            t, q = self.executed_motion()
            data["executed"] = np.asarray(model.fk(q[t >= 0], TOOL_FRAME)).reshape(-1, 4, 4)[
                :, :3, 3]
        return data

    def _print_summary(self, s: dict) -> None:
        lines = [f"{PROG} summary ({s['wall_time_s']:.1f} s wall time):"]
        e = s.get("errors", {})
        if "influence_point_m" in e:
            lines.append(f"  influence point   {e['influence_point_m'] * 100:5.1f} cm from the "
                         "truth")
        for key, what in (("demo_frame", "demo frame"), ("task_frame", "new task frame")):
            if key in e:
                lines.append(f"  {what:<17} {e[key]['origin_m'] * 100:5.1f} cm, z "
                             f"{e[key]['z_angle_deg']:.1f} deg from the truth")
        tr = s.get("trajectory", {})
        if "revalidated" in tr:
            lines.append(f"  trajectory        {tr['points']} points, {tr['duration_s']:.2f} s, "
                         f"re-validated: {tr['revalidated']}")
        c = s.get("constraint", {})
        if "ok" in c:
            lines.append(f"  constraint        {'met' if c['ok'] else 'NOT met'}: "
                         f"{report_line(self.options.task, c)}")
        m = s.get("memory_mb", {})
        if "peak_rss_per_process" in m:
            worst = m["largest_node"]
            lines.append(f"  memory            largest node {worst} "
                         f"{m['peak_rss_per_process'][worst]:.0f} MB resident "
                         f"({m['peak_private_per_process'][worst]:.0f} MB private), all nodes "
                         f"+ runner at once {m['peak_simultaneous_total']:.0f} MB")
        lines.append(f"  files             {self.out / 'demo_bag'}, {self.out / 'demo.png'}, "
                     f"{self.out / 'summary.json'}")
        for line in lines:
            self._log(line)


def _wrap(angles: np.ndarray) -> np.ndarray:
    return (np.asarray(angles) + np.pi) % (2 * np.pi) - np.pi


def _in_order(q_arm: np.ndarray, names: Sequence[str]) -> np.ndarray:
    """Arm positions (ARM_JOINTS order) rearranged into ``names``' order."""
    from msg_adapters.joint_state import ARM_JOINTS

    index = {n: i for i, n in enumerate(ARM_JOINTS)}
    return np.asarray([q_arm[index[n]] for n in names])


def _from_order(q: np.ndarray, names: Sequence[str]) -> np.ndarray:
    """Positions in ``names``' order rearranged into ARM_JOINTS order."""
    from msg_adapters.joint_state import ARM_JOINTS

    index = {str(n): i for i, n in enumerate(names)}
    return np.asarray([q[index[j]] for j in ARM_JOINTS])


def _duration_s(duration: Any) -> float:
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


def _jsonable(value: Any) -> Any:
    """JSON-ready values; NaN/inf become None."""
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, np.generic):
        return _jsonable(value.item())
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value


# ============================================================================ figure
def write_figure(path: Path, data: dict, title: str) -> str:
    """The run in 3D (metres, base_link): demonstration, points, frames, rollout, execution.

    Returns a note listing what was drawn.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(13, 8))
    ax = fig.add_subplot(projection="3d")
    drawn = []
    points = []

    def line(key: str, label: str, **style: Any) -> None:
        if key in data and len(data[key]):
            p = np.asarray(data[key])
            ax.plot(p[:, 0], p[:, 1], p[:, 2], label=label, **style)
            points.append(p)
            drawn.append(key)

    def marker(p: np.ndarray, label: str, **style: Any) -> None:
        p = np.asarray(p, dtype=float)
        ax.scatter([p[0]], [p[1]], [p[2]], label=label, s=60, depthshade=False, **style)
        points.append(p[None])

    line("demo", "demonstration (tool point)", color="tab:blue", lw=1.5)
    line("rollout", "generalised rollout (dmp_node)", color="tab:orange", lw=1.5, ls="--")
    line("executed", "executed (FK of /joint_states)", color="tab:green", lw=2.5, alpha=0.7)
    demo_truth, scene_truth = data["demo_truth"], data["scene_truth"]
    marker(demo_truth.influence_point, "influence point, true (demo)", color="black",
           marker="+")
    if "influence" in data:
        marker(data["influence"], "influence point, inferred", color="tab:red", marker="x")
        drawn.append("influence")
    if "refined" in data:
        marker(data["refined"], "refined point (ground_node)", color="tab:purple", marker="^")
        drawn.append("refined")
    marker(scene_truth.influence_point, "influence point, true (new scene)", color="grey",
           marker="P")
    _draw_constraint(ax, scene_truth, data["task"], points)
    colours = ("tab:red", "tab:green", "tab:blue")
    for key, name, length, width in (("demo_frame", "demo frame", 0.08, 2.5),
                                     ("task_frame", "new task frame", 0.06, 1.2)):
        frame = data.get(key)
        if frame is None:
            continue
        for i, axis_name in enumerate("xyz"):
            v = frame.rotation[:, i] * length
            ax.quiver(*frame.origin, *v, color=colours[i], lw=width,
                      label=f"{name} {axis_name} ({length * 100:.0f} cm)")
        points.append(frame.origin[None])
        drawn.append(key)
    allp = np.vstack(points)
    centre = (allp.max(0) + allp.min(0)) / 2
    half = max(float((allp.max(0) - allp.min(0)).max()) / 2, 0.05)
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x (m, base_link)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_title(title, fontsize=10)
    ax.legend(loc="upper left", fontsize=8, bbox_to_anchor=(1.05, 1.0))
    fig.subplots_adjust(left=0.0, right=0.72, top=0.93, bottom=0.04)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return "drew " + ", ".join(drawn)


def _draw_constraint(ax: Any, truth: Any, task: str, points: list) -> None:
    """The new scene's constraint: the hinge arc, the rod axis, or the board's outline."""
    c = truth.constraint
    if task == "door":
        handle = truth.interaction_point - c.point
        h0 = handle @ c.vector
        v0 = handle - h0 * c.vector
        w = np.cross(c.vector, v0)
        a = np.radians(np.linspace(0, 90, 50))[:, None]
        arc = c.point + h0 * c.vector + np.cos(a) * v0 + np.sin(a) * w
        ax.plot(*arc.T, color="grey", lw=1, label="true arc of the new handle")
        axis = c.point + np.outer([-0.15, 0.15], c.vector)
        ax.plot(*axis.T, color="grey", lw=1, ls="-.", label="true hinge axis (new scene)")
        points.append(arc)
    elif task == "peg":
        axis = c.point + np.outer([-0.2, 0.05], c.vector)
        ax.plot(*axis.T, color="grey", lw=3, label="true rod (new scene)")
        points.append(axis)
    else:
        n = c.vector
        u = np.cross(n, [0.0, 1.0, 0.0]) if abs(n[1]) < 0.9 else np.cross(n, [1.0, 0.0, 0.0])
        u /= np.linalg.norm(u)
        v = np.cross(n, u)
        corners = np.array([c.point + 0.1 * (a * u + b * v)
                            for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1), (-1, -1))])
        ax.plot(*corners.T, color="grey", lw=1, label="true board plane (new scene, 20 cm)")
        points.append(corners)


# ============================================================================ entry points
def run_demo(options: DemoOptions, log: Callable[[str], None] = print) -> DemoResult:
    """Run the whole pipeline once (see the module docstring); never leaves a child running.

    Raises
    ------
    ValueError
        For bad options or missing bags (before anything starts).
    KeyboardInterrupt
        After the cleanup, when interrupted.
    """
    return DemoRun(options, log).run()


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Run the whole TReF-6 system (record_node, infer_node, ground_node, "
                    "frame_node, dmp_node, replay_node, arm_sim_node) as separate ROS 2 "
                    "processes on the shipped bags: demonstration in, validated trajectory for "
                    "a new scene executed by the stand-in arm.",
        epilog="Writes OUT/demo_bag (rosbag2 MCAP), OUT/demo.png, OUT/summary.json and "
               "OUT/logs/<node>.log. Exit code 0 only when a validated trajectory for the new "
               "scene was executed and the three files exist.")
    parser.add_argument("--task", choices=TASKS, default="door", help="default: door")
    parser.add_argument("--camera", choices=CAMERAS, default="fixed", help="default: fixed")
    parser.add_argument("--scene", default=None, help="new-scene bag name (in bags/) or path; "
                        "default: config/demo_pipeline.yaml's per task and camera")
    parser.add_argument("--out", type=Path, default=Path("out"), help="output folder "
                        "(default: out/)")
    parser.add_argument("--timeout", type=float, default=None, help="seconds for the whole run "
                        "(default: config/demo_pipeline.yaml, 480)")
    parser.add_argument("--rate", type=float, default=None, help="replay speed of the "
                        "demonstration bag (default 1.0, real time)")
    parser.add_argument("--bags", type=Path, default=None, help="folder of the shipped bags")
    parser.add_argument("--domain-id", type=int, default=None, help="ROS_DOMAIN_ID (default: "
                        "a free one)")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``tref6-demo``; the exit code (0: validated trajectory executed)."""
    args = _parser().parse_args(sys.argv[1:] if argv is None else list(argv))
    try:
        options = DemoOptions(args.task, args.camera, args.scene, args.out, args.timeout,
                              args.rate, args.bags, args.domain_id)
    except ValueError as exc:
        print(f"{PROG}: {exc}", file=sys.stderr)
        return 2

    def on_term(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, on_term)
    try:
        result = run_demo(options)
    except ValueError as exc:
        print(f"{PROG}: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted; every node was stopped", file=sys.stderr)
        return 130
    finally:
        signal.signal(signal.SIGTERM, previous)
    print(f"{PROG}: {result.message} (exit {result.exit_code}); command: "
          f"{shlex.join([PROG, *(sys.argv[1:] if argv is None else argv)])}")
    return result.exit_code


if __name__ == "__main__":
    raise SystemExit(main())
