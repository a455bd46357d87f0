"""record_node: records a kinesthetic demonstration into an MCAP bag.

Subscribes ``/joint_states`` and the camera topics (colour raw and compressed, depth raw and
compressedDepth, both camera_info; all remappable with ``-r``). ``~/start`` opens a bag and
records every message as received (raw CDR, receive-time stamps) into ``output_dir``
(default ``~/.ros/tref6/demos``, expanded when a recording starts); ``~/stop`` adds the
end-effector path, closes the bag and publishes, latched, the path on ``/tref6/demo/path`` and
the start-state snapshot (the joint state and camera frames current when recording started)
under ``/tref6/demo/snapshot/``. Messages are written as they arrive, so bad input (a malformed
joint state, a camera without info) never loses what is recorded. A failed ``~/start`` is
reported on ``~/status`` and in the log as well as in the service reply.

With ``auto_record`` the node records one demonstration by itself (no ``~/start``): from the
first joint state until ``auto_stop_topic`` (replay_node's ``~/status``) reports ``done`` and
the joint states have been quiet for ``auto_stop_settle`` s, or until none arrived for
``auto_stop_idle`` s. That is how ``ros2 launch tref6_ros tref6.launch.py mode:=demo`` records.

Joint states that are malformed, or outside the robot model's joint limits, are kept in the
bag but left out of the path, and counted (``bad_joint_states``,
``out_of_limit_joint_states`` in the stop status and reply).

The path holds TOOL poses, the convention every consumer of ``/tref6/demo/path`` relies on
(:mod:`tref6_ros.skill.reading`): the forward kinematics of the recorded joint states through
``tref6_ros.robot.Gen3`` for ``ee_frame``, then, for ``end_effector_link``, the robot model's
tool offset (``tool_offset`` of config/robot.yaml; the identity without a gripper).
"""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Sequence
from datetime import datetime
from pathlib import Path
from typing import Any

import numpy as np
from nav_msgs.msg import Path as PathMsg
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import CameraInfo, CompressedImage, Image, JointState
from std_msgs.msg import Float64MultiArray, String
from std_srvs.srv import Trigger

from msg_adapters.joint_state import ARM_JOINTS, gripper_closure, joint_state_to_arrays
from msg_adapters.path import arrays_to_path
from msg_adapters.skill_io import gripper_signal_msg
from msg_adapters.time import to_nanoseconds
from tref6_ros.nodes.node_support import (
    LATCHED_QOS,
    SENSOR_QOS,
    StatusReporter,
    declare_parameters,
    help_parser,
    run_node,
)

NAME = "record_node"
JOINT_STATES_QOS = QoSProfile(depth=1000)
# key -> (default topic, message class, type name, snapshot topic suffix)
STREAMS: dict[str, tuple[str, type, str, str]] = {
    "joint_states": ("/joint_states", JointState, "sensor_msgs/msg/JointState", "joint_states"),
    "color": ("/camera/color/image_raw", Image, "sensor_msgs/msg/Image", "color/image_raw"),
    "color_compressed": (
        "/camera/color/image_raw/compressed",
        CompressedImage,
        "sensor_msgs/msg/CompressedImage",
        "color/image_raw/compressed",
    ),
    "color_info": (
        "/camera/color/camera_info",
        CameraInfo,
        "sensor_msgs/msg/CameraInfo",
        "color/camera_info",
    ),
    "depth": ("/camera/depth/image_raw", Image, "sensor_msgs/msg/Image", "depth/image_raw"),
    "depth_compressed": (
        "/camera/depth/image_raw/compressedDepth",
        CompressedImage,
        "sensor_msgs/msg/CompressedImage",
        "depth/image_raw/compressedDepth",
    ),
    "depth_info": (
        "/camera/depth/camera_info",
        CameraInfo,
        "sensor_msgs/msg/CameraInfo",
        "depth/camera_info",
    ),
}
CAMERA_KEYS = ("color", "color_compressed", "color_info", "depth", "depth_compressed", "depth_info")
INTERFACES = """\
topics (remap with -r, e.g. -r /camera/color/image_raw:=/wrist/color/image_raw):
  subscribes  /joint_states  sensor_msgs/JointState (reliable, depth 1000)
  subscribes  /camera/color/image_raw, /camera/depth/image_raw  sensor_msgs/Image (sensor QoS)
  subscribes  /camera/color/image_raw/compressed, /camera/depth/image_raw/compressedDepth
              sensor_msgs/CompressedImage (sensor QoS)
  subscribes  /camera/color/camera_info, /camera/depth/camera_info  sensor_msgs/CameraInfo
  publishes   <path_topic>  nav_msgs/Path on stop (latched)
  publishes   <gripper_topic>  std_msgs/Float64MultiArray on stop (latched; with a gripper joint)
  publishes   <snapshot_prefix>/{joint_states,color/image_raw,depth/image_raw,...} on stop (latched)
  publishes   ~/status  std_msgs/String, JSON status lines (reliable, last 10 latched)
  subscribes  <auto_stop_topic>  std_msgs/String JSON status (with auto_record; 'done' stops)
services:
  ~/start  std_srvs/Trigger: open a new bag and start recording
  ~/stop   std_srvs/Trigger: add the end-effector path, close the bag, publish path + snapshot"""


class Recording:
    """State of one recording: the bag writer, counts, joint samples, the snapshot."""

    def __init__(self, path: Path, snapshot: dict[str, bytes]) -> None:
        from tref6_ros.bags import BagWriter

        self.path = path
        self.writer = BagWriter(path)
        self.counts: dict[str, int] = {}
        self.joint_times: list[int] = []
        self.joint_positions: list[np.ndarray] = []
        self.gripper: list[float] = []  # knuckle position per joint sample, NaN when absent
        self.bad_joint_states = 0
        self.out_of_limit_joint_states = 0
        self.snapshot = dict(snapshot)
        self.started = time.monotonic()


class RecordNode(Node):
    """Records demonstrations on ~/start / ~/stop."""

    def __init__(self) -> None:
        super().__init__(NAME)
        self._group = MutuallyExclusiveCallbackGroup()
        self._status = StatusReporter(self)
        self.params = declare_parameters(self, NAME)
        self._lock = threading.Lock()
        self._recording: Recording | None = None
        self._latest: dict[str, bytes] = {}
        self._topics: dict[str, str] = {}
        self._snapshot_pubs: dict[str, Any] = {}
        self._limits: Any = None  # (joint_1..7 lower, upper) of the robot model, False if none
        self._auto = "waiting" if self.params["auto_record"] else "off"
        self._auto_done_seen = False
        self._last_joint_state = time.monotonic()
        self._path_pub = self.create_publisher(PathMsg, self.params["path_topic"], LATCHED_QOS)
        self._gripper_pub = self.create_publisher(
            Float64MultiArray, self.params["gripper_topic"], LATCHED_QOS
        )
        keys = ["joint_states"] + (list(CAMERA_KEYS) if self.params["record_camera"] else [])
        for key in keys:
            topic, cls, _, _ = STREAMS[key]
            qos = JOINT_STATES_QOS if key == "joint_states" else SENSOR_QOS
            sub = self.create_subscription(
                cls, topic, self._callback(key), qos, raw=True, callback_group=self._group
            )
            self._topics[key] = sub.topic_name
        self.create_service(Trigger, "~/start", self._on_start, callback_group=self._group)
        self.create_service(Trigger, "~/stop", self._on_stop, callback_group=self._group)
        streams = ", ".join(self._topics.values())
        # The robot model is loaded now: loaded by ~/start it would hold up the recording
        # while the demonstration's first messages go by.
        self._joint_limits()
        if self._auto == "waiting":
            self._start_auto_stop()
            self._status.report("info", "idle", f"ready: auto_record starts recording on the "
                                f"first joint state ({streams})")
        else:
            self._status.report("info", "idle", f"ready: call ~/start to record ({streams})")
        if self.params["autostart"]:
            self.start()

    def _start_auto_stop(self) -> None:
        """auto_record's end: the status topic's 'done' and a timer watching the joint states."""
        topic = self.params["auto_stop_topic"].strip()
        if topic:
            self.create_subscription(String, topic, self._on_auto_stop_status, 10,
                                     callback_group=self._group)
        self.create_timer(0.1, self._check_auto_stop, callback_group=self._group)

    def _on_auto_stop_status(self, msg: String) -> None:
        try:
            state = json.loads(msg.data).get("state")
        except (ValueError, AttributeError):
            return
        if state == "done" and self._auto == "recording":
            self._auto_done_seen = True

    def _check_auto_stop(self) -> None:
        if self._auto != "recording" or self._recording is None:
            return
        quiet = time.monotonic() - self._last_joint_state
        idle = float(self.params["auto_stop_idle"])
        if self._auto_done_seen and quiet >= float(self.params["auto_stop_settle"]):
            why = f"{self.params['auto_stop_topic']} reported 'done'"
        elif idle > 0.0 and quiet >= idle:
            why = f"no joint state for {idle:g} s"
        else:
            return
        self.get_logger().info(f"auto_record: stopping ({why})")
        self.stop()

    # ------------------------------------------------------------------ incoming messages
    def _callback(self, key: str) -> Any:
        def on_message(data: bytes) -> None:
            self._on_message(key, data)

        return on_message

    def _on_message(self, key: str, data: bytes) -> None:
        if key == "joint_states":
            self._last_joint_state = time.monotonic()
            if self._auto == "waiting":
                self._auto = "recording"
                self.start()
        with self._lock:
            if key not in self._latest:
                self._status.report(
                    "info",
                    "recording" if self._recording else "idle",
                    f"receiving {self._topics[key]}",
                    streams=sorted(self._topics[k] for k in [*self._latest, key]),
                )
            self._latest[key] = data
            rec = self._recording
            if rec is None:
                return
            rec.snapshot.setdefault(key, data)
            topic = self._topics[key]
            try:
                rec.writer.add_topic(
                    topic, STREAMS[key][2], "default" if key == "joint_states" else "sensor"
                )
                rec.writer.write_raw(topic, self.get_clock().now().nanoseconds, data)
            except ValueError as exc:
                self._status.report("error", "recording", f"could not write {topic}: {exc}")
                return
            rec.counts[topic] = rec.counts.get(topic, 0) + 1
            if key == "joint_states":
                self._add_joint_sample(rec, data)

    def _add_joint_sample(self, rec: Recording, data: bytes) -> None:
        msg = deserialize_message(data, JointState)
        try:
            sample = joint_state_to_arrays(msg, ARM_JOINTS)
        except ValueError as exc:
            rec.bad_joint_states += 1
            if rec.bad_joint_states in (1, 10, 100, 1000):
                self.get_logger().warning(
                    f"joint state left out of the end-effector path ({rec.bad_joint_states} so "
                    f"far; still recorded in the bag): {exc}"
                )
            return
        outside = self._outside_limits(sample.positions)
        if outside:
            rec.out_of_limit_joint_states += 1
            if rec.out_of_limit_joint_states in (1, 10, 100, 1000):
                self._status.report(
                    "warn", "recording",
                    f"joint state outside the joint limits left out of the end-effector path "
                    f"({rec.out_of_limit_joint_states} so far; still recorded in the bag): "
                    f"{outside}", out_of_limit_joint_states=rec.out_of_limit_joint_states)
            return
        stamp = to_nanoseconds(msg.header.stamp) or self.get_clock().now().nanoseconds
        rec.joint_times.append(stamp)
        rec.joint_positions.append(sample.positions)
        rec.gripper.append(np.nan if sample.gripper is None else sample.gripper)

    def _joint_limits(self) -> Any:
        """(lower, upper) of joint_1..joint_7, tolerance included (False without a robot model)."""
        if self._limits is None:
            try:
                from tref6_ros.robot import Gen3
                from tref6_ros.robot.limits import LIMIT_TOLERANCE

                limits = Gen3().limits
                index = limits.order_of(ARM_JOINTS)
                self._limits = (limits.lower[index] - LIMIT_TOLERANCE,
                                limits.upper[index] + LIMIT_TOLERANCE)
            except (ImportError, ValueError, OSError) as exc:
                self._limits = False
                self.get_logger().warning(f"robot model unavailable ({exc}): joint states are "
                                          "not checked against the joint limits")
        return self._limits

    def _outside_limits(self, positions: np.ndarray) -> str:
        """'' if ``positions`` (ARM_JOINTS order) are within the limits, else the bad joint."""
        limits = self._joint_limits()
        if not limits:
            return ""
        lower, upper = limits
        bad = np.flatnonzero((positions < lower) | (positions > upper))
        if not bad.size:
            return ""
        j = int(bad[0])
        return (f"{ARM_JOINTS[j]} = {float(positions[j]):.4f} rad, limits "
                f"[{float(lower[j]):.4f}, {float(upper[j]):.4f}]")

    # ------------------------------------------------------------------ services
    def _on_start(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        response.success, response.message = self.start()
        return response

    def _on_stop(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        response.success, response.message = self.stop()
        return response

    def start(self) -> tuple[bool, str]:
        """Open a new bag and start recording; return (success, message).

        A failure is also reported on ``~/status`` and in the log.
        """
        with self._lock:
            if self._recording is not None:
                text = f"~/start refused: already recording to {self._recording.path}"
                self._status.report("warn", "recording", text)
                return False, text
            stamp = datetime.now().strftime("%Y%m%d_%H%M%S_%f")
            path = (
                Path(self.params["output_dir"]).expanduser()
                / f"{self.params['bag_prefix']}_{stamp}"
            )
            try:
                rec = Recording(path, self._latest)
            except (ValueError, OSError) as exc:
                text = f"~/start failed: cannot open a bag under {path.parent}: {exc}"
                self._status.report("error", "error", text, bag=str(path))
                return False, text
            self._recording = rec
        self._status.report("info", "recording", f"recording to {path}", bag=str(path))
        return True, f"recording to {path}"

    def stop(self) -> tuple[bool, str]:
        """Add the end-effector path, close the bag, publish path and snapshot."""
        with self._lock:
            rec, self._recording = self._recording, None
        if rec is None:
            return False, "not recording"
        if self._auto == "recording":
            self._auto = "done"  # one demonstration: later ones on ~/start
        gripper_msg = self._gripper_signal(rec)
        path_msg, path_note = self._finish(rec, gripper_msg)
        gripper_msg = gripper_msg if path_msg is not None else None
        if gripper_msg is not None:
            self._gripper_pub.publish(gripper_msg)
        if path_msg is not None:
            self._path_pub.publish(path_msg)
        published = self._publish_snapshot(rec.snapshot)
        summary = {
            "bag": str(rec.path),
            "seconds": round(time.monotonic() - rec.started, 3),
            "counts": rec.counts,
            "path_poses": len(path_msg.poses) if path_msg else 0,
            "path": path_note,
            "gripper_signal": gripper_msg is not None,
            "snapshot": published,
            "bad_joint_states": rec.bad_joint_states,
            "out_of_limit_joint_states": rec.out_of_limit_joint_states,
        }
        level = "info" if path_msg is not None else "warn"
        self._status.report(level, "stopped", f"recorded {rec.path}: {path_note}", **summary)
        return True, json.dumps(summary)

    # ------------------------------------------------------------------ outputs
    def _finish(self, rec: Recording, gripper_msg: Any = None) -> tuple[Any, str]:
        """Write the end-effector path (and gripper signal) into the bag and close it.

        Returns (path or None, note).
        """
        try:
            path_msg, path_note = self._end_effector_path(rec)
            now = self.get_clock().now().nanoseconds
            if path_msg is not None:
                topic = self.params["path_topic"]
                rec.writer.add_topic(topic, "nav_msgs/msg/Path", "latched")
                rec.writer.write_raw(topic, now, serialize_message(path_msg))
            if path_msg is not None and gripper_msg is not None:
                topic = self.params["gripper_topic"]
                rec.writer.add_topic(topic, "std_msgs/msg/Float64MultiArray", "latched")
                rec.writer.write_raw(topic, now, serialize_message(gripper_msg))
        finally:
            rec.writer.close()
        return path_msg, path_note

    def _end_effector_path(self, rec: Recording) -> tuple[Any, str]:
        """The end-effector nav_msgs/Path of the recording, or (None, why not)."""
        if not rec.joint_positions:
            return None, "no valid joint state recorded: no end-effector path"
        try:
            from tref6_ros.robot import EE_FRAME, Gen3
            from tref6_ros.skill.reading import tool_poses
        except ImportError as exc:
            return None, f"robot model unavailable ({exc}): end-effector path left out"
        from scipy.spatial.transform import Rotation

        try:
            model = Gen3()
            poses = np.asarray(model.fk(np.vstack(rec.joint_positions), self.params["ee_frame"]))
        except (ValueError, KeyError) as exc:
            return None, f"forward kinematics failed ({exc}): end-effector path left out"
        if self.params["ee_frame"] == EE_FRAME:
            poses = tool_poses(poses, model.tool_offset)
        times = np.asarray(rec.joint_times, dtype=np.int64)  # arrival order, as recorded
        quats = Rotation.from_matrix(poses[:, :3, :3]).as_quat()
        msg = arrays_to_path(
            poses[:, :3, 3], quats, stamps_ns=times, frame_id=self.params["base_frame"]
        )
        return msg, f"end-effector path of {len(times)} poses ({self.params['ee_frame']})"

    @staticmethod
    def _gripper_signal(rec: Recording) -> Any:
        """The gripper closure (0 open .. 1 closed) per path pose, or None without a gripper."""
        if not np.any(np.isfinite(rec.gripper)):
            return None
        return gripper_signal_msg(gripper_closure(rec.gripper))

    def _publish_snapshot(self, snapshot: dict[str, bytes]) -> list[str]:
        prefix = self.params["snapshot_prefix"].rstrip("/")
        published = []
        for key, data in snapshot.items():
            _, cls, _, suffix = STREAMS[key]
            topic = f"{prefix}/{suffix}"
            if topic not in self._snapshot_pubs:
                self._snapshot_pubs[topic] = self.create_publisher(cls, topic, LATCHED_QOS)
            self._snapshot_pubs[topic].publish(data)
            published.append(topic)
        return sorted(published)

    def destroy_node(self) -> None:
        """Close an open recording so that nothing recorded is lost on shutdown."""
        with self._lock:
            rec, self._recording = self._recording, None
        if rec is not None:
            self._finish(rec, self._gripper_signal(rec))
        super().destroy_node()


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``ros2 run tref6_ros record_node``."""
    parser = help_parser(
        NAME,
        "Record a kinesthetic demonstration (joint states, RGB-D, "
        "end-effector path) into an MCAP bag.",
        INTERFACES,
    )
    return run_node(RecordNode, parser, argv, executor="single")


if __name__ == "__main__":
    raise SystemExit(main())
