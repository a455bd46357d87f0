"""Shared helpers for tests that run tref6_ros nodes as processes over real DDS.

Isolation: test/conftest.py sets a unique ROS_DOMAIN_ID per test run and
ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST; node processes inherit both. Timeouts are generous
(discovery and delivery on a loaded 2-core machine); nothing here asserts on speed.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from rclpy.qos import QoSProfile, ReliabilityPolicy

from tref6_ros.nodes.node_support import ros_param_args, wait_for_server
from tref6_ros.parameters import write_params_files

REPO = Path(__file__).resolve().parents[1]
FASTDDS_PROFILE = REPO / "config" / "fastdds_profile.xml"
TIMEOUT = 30.0
# conftest.py picks the run's domain; these defaults only matter outside pytest. The test
# process and the node processes must agree, so both read os.environ.
os.environ.setdefault("ROS_DOMAIN_ID", "42")
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")


RECORDER_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
"""Reliable, depth 1000: a reader that counts deliveries, as a recorder's would. With depth 10
a test process stalled for 100 ms on a loaded machine drops some of a 100 Hz stream."""


def params_file(node: str) -> str:
    """The params file setup.py installs for ``node`` (generated from its schema), in a temp dir."""
    (path,) = write_params_files([node], tempfile.mkdtemp(prefix="tref6-params-"))
    return path


def node_env(extra: dict[str, str] | None = None) -> dict[str, str]:
    """Environment for a node process: the test run's ROS isolation plus unbuffered output."""
    env = dict(os.environ)
    env["PYTHONUNBUFFERED"] = "1"
    env["RCUTILS_LOGGING_BUFFERED_STREAM"] = "0"
    env["RCUTILS_COLORIZED_OUTPUT"] = "0"
    if FASTDDS_PROFILE.is_file():
        env.setdefault("FASTRTPS_DEFAULT_PROFILES_FILE", str(FASTDDS_PROFILE))
    env.update(extra or {})
    return env


def node_help(module: str) -> str:
    """The output of ``<module> --help`` (it must exit 0), run with no ROS graph to reach."""
    result = subprocess.run(
        [sys.executable, "-m", f"tref6_ros.nodes.{module}", "--help"],
        capture_output=True,
        text=True,
        env=node_env({"ROS_DOMAIN_ID": "0", "ROS_LOCALHOST_ONLY": "1"}),
        cwd=REPO,
        timeout=60,
    )
    assert result.returncode == 0, result.stderr
    assert f"usage: {module}" in result.stdout
    return result.stdout


class NodeProcess:
    """A node started as ``python -m tref6_ros.nodes.<name>`` with output captured to files."""

    def __init__(
        self,
        name: str,
        params: dict[str, Any] | None = None,
        ros_args: Iterable[str] = (),
        args: Iterable[str] = (),
        env: dict[str, str] | None = None,
    ) -> None:
        self.name = name
        self._log = tempfile.NamedTemporaryFile(prefix=f"{name}-", suffix=".log", delete=False)
        # -p after --params-file: the later source of a parameter wins.
        cmd = [
            sys.executable,
            "-m",
            f"tref6_ros.nodes.{name}",
            *args,
            "--ros-args",
            *ros_args,
            *ros_param_args(params or {}),
        ]
        self.proc = subprocess.Popen(
            cmd, stdout=self._log, stderr=subprocess.STDOUT, env=node_env(env), cwd=str(REPO)
        )

    def output(self) -> str:
        """Everything the process printed so far."""
        return Path(self._log.name).read_text(errors="replace")

    def alive(self) -> bool:
        """True while the process runs."""
        return self.proc.poll() is None

    def wait_for_output(self, text: str, timeout: float = TIMEOUT) -> bool:
        """Wait until ``text`` appears in the output."""
        return wait_until(lambda: text in self.output(), timeout)

    def stop(self, timeout: float = 15.0) -> int:
        """Ctrl-C the process (SIGINT), kill it if it does not exit; return its exit code."""
        if self.alive():
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.send_signal(signal.SIGUSR1)  # the node prints its threads' stacks
                time.sleep(2.0)
                self.proc.kill()
                self.proc.wait(5)
        self._log.close()
        return self.proc.returncode


def wait_until(
    predicate: Callable[[], bool], timeout: float = TIMEOUT, period: float = 0.05
) -> bool:
    """Poll ``predicate`` until it is true or ``timeout`` seconds passed."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(period)
    return bool(predicate())


class Inbox:
    """Messages received on one subscription, thread-safe."""

    def __init__(self) -> None:
        self.messages: list[Any] = []
        self._lock = threading.Lock()

    def __call__(self, msg: Any) -> None:
        with self._lock:
            self.messages.append(msg)

    def snapshot(self) -> list[Any]:
        """A copy of the messages so far."""
        with self._lock:
            return list(self.messages)

    def wait_for(
        self,
        predicate: Callable[[Any], bool] = lambda m: True,
        timeout: float = TIMEOUT,
        start: int = 0,
    ) -> Any:
        """Wait for a message (index >= ``start``) satisfying ``predicate``; None on timeout."""
        found: list[Any] = []

        def check() -> bool:
            found[:] = [m for m in self.snapshot()[start:] if predicate(m)]
            return bool(found)

        return found[0] if wait_until(check, timeout) else None

    def wait_count(self, n: int, timeout: float = TIMEOUT) -> bool:
        """Wait until at least ``n`` messages arrived."""
        return wait_until(lambda: len(self.snapshot()) >= n, timeout)


class GraphClient:
    """An rclpy node of the test process, spun in a background thread, with test conveniences."""

    def __init__(self, name: str = "test_client") -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor

        self.context = Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(f"{name}_{os.getpid()}", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._param_clients: dict[str, Any] = {}
        self._clients: dict[tuple[type, str], Any] = {}
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        from rclpy.executors import ExternalShutdownException

        try:
            self.executor.spin()
        except ExternalShutdownException:
            pass

    def close(self) -> None:
        """Shut the client down."""
        self.executor.shutdown(timeout_sec=2.0)
        self.node.destroy_node()
        self.context.try_shutdown()
        self._thread.join(5.0)

    def subscribe(self, topic: str, msg_type: type, qos: Any) -> Inbox:
        """Subscribe ``topic``; return the inbox collecting its messages."""
        inbox = Inbox()
        self.node.create_subscription(msg_type, topic, inbox, qos)
        return inbox

    def publisher(self, topic: str, msg_type: type, qos: Any) -> Any:
        """Create a publisher."""
        return self.node.create_publisher(msg_type, topic, qos)

    def wait_for_subscriber(self, publisher: Any, timeout: float = TIMEOUT, count: int = 1) -> bool:
        """Wait until ``publisher`` has matched ``count`` subscriptions."""
        return wait_until(lambda: publisher.get_subscription_count() >= count, timeout)

    def call(self, srv_type: type, name: str, request: Any = None, timeout: float = TIMEOUT) -> Any:
        """Call a service and wait for the response (None on timeout); one client per service
        is kept (see node_support.wait_for_server)."""
        key = (srv_type, name)
        just_made = key not in self._clients
        if just_made:
            self._clients[key] = self.node.create_client(srv_type, name)
        client = self._clients[key]
        if not wait_for_server(client, timeout, just_made):
            return None
        future = client.call_async(request if request is not None else srv_type.Request())
        if not wait_until(future.done, timeout):
            return None
        return future.result()

    def send_goal(self, action_type: type, name: str, goal: Any, timeout: float = TIMEOUT
                  ) -> tuple[Any, list[Any]]:
        """Send an action goal: (its goal handle, None on timeout; the list its feedback fills).

        One action client per (type, name) is kept, as for services."""
        from rclpy.action import ActionClient

        key = (action_type, name)
        just_made = key not in self._clients
        if just_made:
            self._clients[key] = ActionClient(self.node, action_type, name)
        client = self._clients[key]
        feedback: list[Any] = []
        if not wait_for_server(client, timeout, just_made):
            return None, feedback
        future = client.send_goal_async(goal, feedback_callback=lambda m: feedback.append(
            m.feedback))
        if not wait_until(future.done, timeout):
            return None, feedback
        return future.result(), feedback

    def goal_result(self, handle: Any, timeout: float = TIMEOUT) -> Any:
        """Wait for an accepted goal's result (``.status``, ``.result``); None on timeout."""
        future = handle.get_result_async()
        return future.result() if wait_until(future.done, timeout) else None

    def trigger(self, name: str, timeout: float = TIMEOUT) -> Any:
        """Call a std_srvs/Trigger service."""
        from std_srvs.srv import Trigger

        return self.call(Trigger, name, timeout=timeout)

    def set_parameters(
        self, node_name: str, values: dict[str, Any], timeout: float = TIMEOUT
    ) -> list[Any]:
        """Set parameters of a remote node; return its SetParametersResult list."""
        from rclpy.parameter import Parameter

        client = self._parameter_client(node_name, timeout)
        future = client.set_parameters([Parameter(k, value=v) for k, v in values.items()])
        if not wait_until(future.done, timeout):
            raise TimeoutError(f"set_parameters on {node_name} timed out")
        return list(future.result().results)

    def _parameter_client(self, node_name: str, timeout: float) -> Any:
        from rclpy.parameter_client import AsyncParameterClient

        if node_name not in self._param_clients:
            client = AsyncParameterClient(self.node, node_name)
            if not client.wait_for_services(timeout_sec=timeout):
                raise TimeoutError(f"parameter services of {node_name} not found")
            self._param_clients[node_name] = client
        return self._param_clients[node_name]

    def get_parameters(self, node_name: str, names: list[str], timeout: float = TIMEOUT) -> dict:
        """Read parameters of a remote node as python values."""
        from rclpy.parameter import parameter_value_to_python

        client = self._parameter_client(node_name, timeout)
        future = client.get_parameters(names)
        if not wait_until(future.done, timeout):
            raise TimeoutError(f"get_parameters on {node_name} timed out")
        return {
            n: parameter_value_to_python(v)
            for n, v in zip(names, future.result().values, strict=True)
        }


def status_of(msg: Any) -> dict:
    """Decode a ``~/status`` std_msgs/String into its JSON dict."""
    return json.loads(msg.data)


def door_scenes() -> dict[str, Any]:
    """The cabinets of dmp_node's tests: the demonstration's, a new one (hinge 11 cm away,
    5 cm up, turned 25 deg) and another (turned -20 deg)."""
    import numpy as np

    from tref6_ros.skill.synthetic import DoorScene

    shape = {"radius": 0.30, "hinge_point_height": -0.10}
    return {"demo": DoorScene(hinge=(0.55, 0.25, 0.30), **shape),
            "new": DoorScene(hinge=(0.60, 0.15, 0.35), yaw=np.radians(25.0), **shape),
            "other": DoorScene(hinge=(0.55, 0.10, 0.40), yaw=np.radians(-20.0), **shape)}


def dmp_input_publishers(graph: GraphClient, node: NodeProcess) -> dict[str, Any]:
    """Latched publishers of dmp_node's inputs by name, once ``node`` subscribes to each (the
    test plays ground_node and record_node)."""
    from geometry_msgs.msg import PointStamped, PoseStamped
    from nav_msgs.msg import Path as PathMsg
    from std_msgs.msg import Float64MultiArray, String

    from tref6_ros.nodes.node_support import LATCHED_QOS

    pose, names = PoseStamped, ("path", "gripper", "demo_frame", "features", "frame", "point")
    topics = (("/tref6/demo/path", PathMsg), ("/tref6/demo/gripper", Float64MultiArray),
              ("/tref6/demo_frame", pose), ("/tref6/features", String),
              ("/tref6/task_frame", pose), ("/tref6/interaction_point", PointStamped))
    pubs = {key: graph.publisher(topic, cls, LATCHED_QOS)
            for key, (topic, cls) in zip(names, topics, strict=True)}
    for pub in pubs.values():
        assert graph.wait_for_subscriber(pub), node.output()
    return pubs


# ----------------------------------------------------------------------------- test bags
BAG_T0_NS = 1_700_000_000_000_000_000
HOME = (0.0, 0.2618, 3.14159, -2.2689, 0.0, 0.9599, 1.5708)


def joint_trajectory_samples(duration: float, rate_hz: float):
    """Arm joint positions (N, 7) near Kinova's home pose, moving smoothly, and their stamps."""
    import numpy as np

    t = np.arange(int(round(duration * rate_hz))) / rate_hz
    q = np.asarray(HOME) + 0.2 * np.sin(2 * np.pi * 0.25 * t)[:, None] * np.linspace(1, 0.4, 7)
    return t, q


def make_demo_bag(
    path: Path,
    duration: float = 2.0,
    joint_rate: float = 100.0,
    camera_rate: float = 10.0,
    size: tuple[int, int] = (240, 320),
) -> dict:
    """Write a small demonstration bag: joint states (with gripper), colour, depth, camera info
    and one latched path. Pixel (0, 0) of colour frame k holds k; returns what was written."""
    import numpy as np

    from msg_adapters.camera_info import camera_info_msg
    from msg_adapters.compressed import depth_to_compressed
    from msg_adapters.image import numpy_to_image
    from msg_adapters.joint_state import ARM_JOINTS, GRIPPER_JOINT, joint_state_msg
    from msg_adapters.path import arrays_to_path
    from msg_adapters.types import rosbags_factory
    from tref6_ros.bags import BagWriter

    f = rosbags_factory()
    t, q = joint_trajectory_samples(duration, joint_rate)
    h, w = size
    k = np.array([[300.0, 0, w / 2], [0, 300.0, h / 2], [0, 0, 1]])
    names = [GRIPPER_JOINT, *reversed(ARM_JOINTS)]  # not in model order: mapped by name
    frames = 0
    with BagWriter(path) as bag:
        bag.add_topic("/joint_states", "sensor_msgs/msg/JointState")
        bag.add_topic("/camera/color/image_raw", "sensor_msgs/msg/Image", "sensor")
        bag.add_topic("/camera/color/camera_info", "sensor_msgs/msg/CameraInfo", "sensor")
        bag.add_topic(
            "/camera/depth/image_raw/compressedDepth", "sensor_msgs/msg/CompressedImage", "sensor"
        )
        bag.add_topic("/tref6/demo/path", "nav_msgs/msg/Path", "latched")
        camera_every = max(1, int(round(joint_rate / camera_rate)))
        for i, ti in enumerate(t):
            ns = BAG_T0_NS + int(round(ti * 1e9))
            positions = np.r_[0.0, q[i][::-1]]
            bag.write("/joint_states", ns, joint_state_msg(names, positions, stamp_ns=ns, types=f))
            if i % camera_every == 0:
                rgb = np.full((h, w, 3), 40, np.uint8)
                rgb[0, 0] = frames % 256
                bag.write(
                    "/camera/color/image_raw",
                    ns,
                    numpy_to_image(
                        rgb, "rgb8", frame_id="camera_color_frame", stamp_ns=ns, types=f
                    ),
                )
                bag.write(
                    "/camera/color/camera_info",
                    ns,
                    camera_info_msg(k, w, h, frame_id="camera_color_frame", stamp_ns=ns, types=f),
                )
                bag.write(
                    "/camera/depth/image_raw/compressedDepth",
                    ns,
                    depth_to_compressed(
                        np.full((h, w), 0.8), frame_id="camera_depth_frame", stamp_ns=ns, types=f
                    ),
                )
                frames += 1
        line = np.column_stack([np.linspace(0.3, 0.5, 10), np.zeros(10), np.full(10, 0.4)])
        bag.write(
            "/tref6/demo/path",
            BAG_T0_NS,
            arrays_to_path(line, stamps_ns=BAG_T0_NS + np.arange(10) * 10_000_000, types=f),
        )
    return {
        "path": path,
        "t0_ns": BAG_T0_NS,
        "times": t,
        "joints": q,
        "frames": frames,
        "duration": float(t[-1]),
        "joint_count": len(t),
    }


def stand_in_arm_io(graph: GraphClient, node: NodeProcess, timeout: float = TIMEOUT
                    ) -> tuple[Any, Inbox, Inbox]:
    """A stand-in arm's (arm_sim_node, mujoco_sim_node) trajectory publisher, /joint_states and
    ~/status inboxes, once the node listens and publishes.
    """
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String
    from trajectory_msgs.msg import JointTrajectory

    from tref6_ros.nodes.node_support import DEFAULT_QOS, STATUS_QOS

    pub = graph.publisher("/joint_trajectory_controller/joint_trajectory", JointTrajectory,
                          DEFAULT_QOS)
    states = graph.subscribe("/joint_states", JointState, DEFAULT_QOS)
    status = graph.subscribe(f"/{node.name}/status", String, STATUS_QOS)
    assert graph.wait_for_subscriber(pub, timeout=timeout), node.output()
    assert states.wait_count(5, timeout=timeout), node.output()
    return pub, states, status
