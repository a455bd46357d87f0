"""The whole-system runner's own rclpy node: it watches, records and calls the pipeline.

:class:`Observer` subscribes to the pipeline's topics (:data:`PIPELINE_TOPICS`, the nodes'
``~/status``; :data:`CAMERA_TOPICS` only counted), keeps every message raw, writes the run's
rosbag2 bag and calls the nodes' std_srvs/Trigger services. rclpy is imported when an observer
is made, so importing this module needs no ROS graph.
"""

from __future__ import annotations

import json
import os
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tref6_ros.system.processes import node_environment, scoped_environ

TRAJECTORY_TOPIC = "/joint_trajectory_controller/joint_trajectory"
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
    ("/tref6/sim/object_states", "sensor_msgs/msg/JointState", "default"),  # mujoco world
    ("/tref6/sim/contacts", "std_msgs/msg/String", "default"),  # mujoco world
)
CAMERA_TOPICS = (  # counted, not recorded (they are in the input bags)
    ("/camera/color/image_raw/compressed", "sensor_msgs/msg/CompressedImage", "sensor"),
    ("/camera/color/camera_info", "sensor_msgs/msg/CameraInfo", "sensor"),
    ("/camera/depth/image_raw", "sensor_msgs/msg/Image", "sensor"),
    ("/camera/depth/camera_info", "sensor_msgs/msg/CameraInfo", "sensor"),
)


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

        from tref6_ros.nodes.node_support import wait_for_server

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
