"""ground_node: VLM + segmentation grounding of the demonstration and of new scenes.

Thin wrapper over :mod:`tref6_ros.perception.grounding`:

- Demonstration: once the influence point (``/tref6/influence_point``), the demonstration path
  (``/tref6/demo/path``) and the start-state snapshot of record_node
  (``<snapshot_prefix>/color/image_raw`` or ``.../compressed``, ``depth/image_raw`` or
  ``.../compressedDepth``, ``color/camera_info``, and ``joint_states`` for a wrist camera) are
  all there and none changed for ``settle_time`` s, ``describe()`` (two-phase VLM query) and
  ``extract_task_frame()`` run in the work group; out go ``/tref6/features`` (JSON
  ``{"task_label", "feature", "interaction"}``), ``/tref6/demo/refined_point``,
  ``/tref6/demo_frame`` and the debug image. A change of any of those inputs (a new
  demonstration) grounds again. With ``match_influence_stamp`` the influence point is used
  only when its stamp equals the path's header stamp (infer_node stamps it so), so a new path
  is never grounded with the previous demonstration's point. The path (tool poses, record_node's
  convention) is drawn for the VLM. The offline stand-in takes the interaction start from the
  pose where the gripper signal (``/tref6/demo/gripper``, optional) first closes
  (:func:`tref6_ros.skill.reading.read_demonstration`); without one, from the path's first
  pose (grounding.yaml's ``interaction_index``).
- New scenes: after the demonstration is grounded, the live camera stream is grounded with the
  demonstration's descriptions (``influence_point=None``: the feature's own anchor point) and
  ``/tref6/scene_points`` (the depth image in base_link, voxel-downsampled: dmp_node's
  obstacles), ``/tref6/interaction_point`` then ``/tref6/task_frame`` go out with one shared
  stamp (the colour image's), plus the debug image. Only frames that ARRIVED AFTER the
  demonstration's grounding finished count, so a demonstration frame still buffered is never
  taken for the new scene. ``~/ground_scene`` grounds the newest such frame (waiting up to
  ``scene_wait`` s for one). With ``auto_ground_scene``, the first such frame is grounded
  automatically, once per demonstration grounding (a failed attempt is retried on newer
  frames); with ``continuous`` every newer frame is, at most once per ``scene_period`` s.
- Frames: colour, depth and colour CameraInfo are paired by header stamp (within
  ``sync_tolerance``). The depth image must be aligned to the colour image (registered depth,
  same size and optical frame; the colour CameraInfo is used for both). Camera pose:
  ``camera_mount=fixed`` takes the static pose of ``config/cameras.yaml`` (``camera_name``),
  ``wrist`` the forward kinematics of the joint state nearest the image's stamp (the
  snapshot's joint state for the demonstration) and Kinova's mounting.
- Bad input (sizes that disagree, depth missing or not depth, a NaN point, a one-pose path,
  quality-gate failures, VLM errors) is logged with the reason and reported on ``~/status``;
  nothing is published for it and the node keeps running.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from geometry_msgs.msg import PointStamped, PoseStamped
from nav_msgs.msg import Path as PathMsg
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.node import Node
from sensor_msgs.msg import CameraInfo, CompressedImage, Image, JointState, PointCloud2
from std_msgs.msg import Float64MultiArray, String
from std_srvs.srv import Trigger

from msg_adapters import joint_state
from msg_adapters.camera_info import camera_from_info
from msg_adapters.frames import task_frame_to_pose_stamped
from msg_adapters.image import numpy_to_image
from msg_adapters.path import path_to_arrays, point_stamped_msg, point_stamped_to_array
from msg_adapters.point_cloud import points_to_cloud
from msg_adapters.rgbd import colour_problem, depth_problem, rgbd_from_msgs
from msg_adapters.skill_io import features_msg, gripper_signal_to_array
from msg_adapters.time import to_nanoseconds
from tref6_ros.nodes import lean_open3d  # noqa: F401 - before open3d: no plotly/dash
from tref6_ros.nodes.node_support import (
    DEFAULT_QOS,
    LATCHED_QOS,
    SENSOR_QOS,
    CallbackGuard,
    StatusReporter,
    declare_parameters,
    guarded,
    help_parser,
    outgoing_text,
    publish_unless_shut_down,
    run_node,
)
from tref6_ros.perception.frame_buffer import (
    FrameBuffer,
    Incomplete,
    LatestInputs,
    Received,
    SceneSchedule,
    closest,
)
from tref6_ros.perception.grounding import extract_task_frame, overlays
from tref6_ros.perception.grounding.backends import GroundingBackends, ground_demonstration
from tref6_ros.perception.grounding.vlm import key_env_names, register_keys
from tref6_ros.perception.scene_points import scene_points
from tref6_ros.skill.reading import read_demonstration

NAME = "ground_node"
WORK_PERIOD = 0.1  # s, how often the work group looks for something to ground
LIVE_TOPICS = {
    "colour": ("/camera/color/image_raw", Image),
    "colour_compressed": ("/camera/color/image_raw/compressed", CompressedImage),
    "depth": ("/camera/depth/image_raw", Image),
    "depth_compressed": ("/camera/depth/image_raw/compressedDepth", CompressedImage),
    "info": ("/camera/color/camera_info", CameraInfo),
}
# snapshot key -> (topic suffix under snapshot_prefix, message class), as record_node names them
SNAPSHOT_TOPICS = {
    "colour": ("color/image_raw", Image),
    "colour_compressed": ("color/image_raw/compressed", CompressedImage),
    "depth": ("depth/image_raw", Image),
    "depth_compressed": ("depth/image_raw/compressedDepth", CompressedImage),
    "info": ("color/camera_info", CameraInfo),
    "joints": ("joint_states", JointState),
}


INTERFACES = """\
topics (remap with -r, e.g. -r /camera/depth/image_raw:=/camera/depth_registered/image_rect):
  subscribes  /tref6/influence_point  geometry_msgs/PointStamped (latched)
  subscribes  /tref6/demo/path  nav_msgs/Path (latched)
  subscribes  /tref6/demo/gripper  std_msgs/Float64MultiArray, optional, one value per path pose
              (0 open .. 1 closed): the offline stand-in's interaction start (latched)
  subscribes  <snapshot_prefix>/{color/image_raw[/compressed], depth/image_raw[/compressedDepth],
              color/camera_info, joint_states}  the demonstration's start state (latched)
  subscribes  /camera/color/image_raw (rgb8) or /camera/color/image_raw/compressed,
              /camera/depth/image_raw (16UC1 mm or 32FC1 m, ALIGNED TO COLOUR) or
              /camera/depth/image_raw/compressedDepth, /camera/color/camera_info (sensor QoS)
  subscribes  /joint_states  sensor_msgs/JointState (camera_mount=wrist only)
  publishes   /tref6/features  std_msgs/String JSON {task_label, feature, interaction} (latched)
  publishes   /tref6/demo_frame  geometry_msgs/PoseStamped, the demonstration's task frame
  publishes   /tref6/demo/refined_point  geometry_msgs/PointStamped (latched)
  publishes   /tref6/task_frame  geometry_msgs/PoseStamped, the new scene's (latched)
  publishes   /tref6/interaction_point  geometry_msgs/PointStamped, same stamp (latched)
  publishes   /tref6/scene_points  sensor_msgs/PointCloud2, the scene's points in base_link,
              one per scene_points_voxel, same stamp (latched): dmp_node's obstacles
  publishes   /tref6/debug_image  sensor_msgs/Image rgb8: masks, points, frame axes (latched)
  publishes   /tref6/vlm/{trajectory_image,point_image}  sensor_msgs/Image (publish_vlm_images)
  publishes   ~/status  std_msgs/String, JSON status lines (reliable, last 10 latched)
services:
  ~/ground_scene  std_srvs/Trigger: ground the newest camera frame received after the
                  demonstration's grounding (waits up to scene_wait s for one)
  ~/ground_demo   std_srvs/Trigger: ground the demonstration again with the current parameters"""


# ---------------------------------------------------------------------- ROS-free helpers
def _stamp_or_now(stamp_ns: int, node: Node) -> int:
    return stamp_ns if stamp_ns else node.get_clock().now().nanoseconds


# ---------------------------------------------------------------------- the node
class GroundNode(Node):
    """Grounds the demonstration's influence point and the new scenes' task frames."""

    def __init__(self, **node_options: Any) -> None:
        super().__init__(NAME, **node_options)
        self._inputs = MutuallyExclusiveCallbackGroup()
        self._work = MutuallyExclusiveCallbackGroup()
        self._status = StatusReporter(self)
        self.params = declare_parameters(self, NAME, on_change=self._on_params)
        self._register_keys()
        self._lock = threading.Lock()
        self._guard = CallbackGuard()  # destroy_node waits for a running grounding
        self._demo = LatestInputs()  # demonstration inputs (written by subscriptions)
        self._waiting_note = ""
        # what the last demonstration grounding gave (None: not grounded)
        self._features: dict[str, str] | None = None
        self._demo_summary: dict[str, Any] | None = None
        # scene state
        self._frames = FrameBuffer()
        self._joints: deque[Received] = deque(maxlen=500)
        self._schedule = SceneSchedule()
        self._scene_note = ""
        self._last_scene: dict[str, Any] | None = None
        # status bookkeeping
        self._errors = 0
        self._last_error = ""
        self._input_errors: dict[str, float] = {}
        self._frame_notes: set[str] = set()
        self._backends = GroundingBackends(self.params)
        self._create_interfaces()
        missing = self._missing_demo()
        self._report("info", "waiting", "waiting for: " + ", ".join(missing), waiting_for=missing)
        self.create_timer(WORK_PERIOD, self._tick, callback_group=self._work)

    def _create_interfaces(self) -> None:
        pub = self.create_publisher
        self._pub = {
            "features": pub(String, "/tref6/features", LATCHED_QOS),
            "demo_frame": pub(PoseStamped, "/tref6/demo_frame", LATCHED_QOS),
            "refined_point": pub(PointStamped, "/tref6/demo/refined_point", LATCHED_QOS),
            "task_frame": pub(PoseStamped, "/tref6/task_frame", LATCHED_QOS),
            "interaction_point": pub(PointStamped, "/tref6/interaction_point", LATCHED_QOS),
            "scene_points": pub(PointCloud2, "/tref6/scene_points", LATCHED_QOS),
            "debug_image": pub(Image, "/tref6/debug_image", LATCHED_QOS),
            "vlm_trajectory": pub(Image, "/tref6/vlm/trajectory_image", LATCHED_QOS),
            "vlm_point": pub(Image, "/tref6/vlm/point_image", LATCHED_QOS),
        }
        sub = self.create_subscription
        group = self._inputs
        sub(PointStamped, "/tref6/influence_point", self._on_influence_point, LATCHED_QOS,
            callback_group=group)
        sub(PathMsg, "/tref6/demo/path", self._on_path, LATCHED_QOS, callback_group=group)
        sub(Float64MultiArray, "/tref6/demo/gripper", self._on_gripper, LATCHED_QOS,
            callback_group=group)
        prefix = self.params["snapshot_prefix"].rstrip("/")
        self._snapshot_topics = {}
        for key, (suffix, cls) in SNAPSHOT_TOPICS.items():
            if key == "joints" and self.params["camera_mount"] != "wrist":
                continue
            topic = f"{prefix}/{suffix}"
            self._snapshot_topics[key] = topic
            sub(cls, topic, self._snapshot_callback(key), LATCHED_QOS, callback_group=group)
        self._live_topics = {}
        for key, (topic, cls) in LIVE_TOPICS.items():
            s = sub(cls, topic, self._live_callback(key), SENSOR_QOS, callback_group=group)
            self._live_topics[key] = s.topic_name
        if self.params["camera_mount"] == "wrist":
            sub(JointState, "/joint_states", self._on_joint_state, DEFAULT_QOS,
                callback_group=group)
        self.create_service(Trigger, "~/ground_scene", self._on_ground_scene,
                            callback_group=self._work)
        self.create_service(Trigger, "~/ground_demo", self._on_ground_demo,
                            callback_group=self._work)

    # ------------------------------------------------------------------ the VLM key
    def _on_params(self, changed: dict[str, Any]) -> None:
        if "vlm_api_key_env" in changed:
            self._register_keys()

    def _register_keys(self) -> None:
        """Scrub the values of the variables ``vlm_api_key_env`` names from every output."""
        try:
            register_keys(key_env_names(self.params["vlm_api_key_env"]))
        except ValueError:
            pass  # not variable names: the grounding that needs the key says so

    # ------------------------------------------------------------------ status
    def _report(self, level: str, state: str, message: str, **fields: Any) -> None:
        if level == "error":
            self._errors += 1
            self._last_error = message
        self._status.report(
            level,
            state,
            message,
            waiting_for=fields.pop("waiting_for", []),
            demo_grounded=self._features is not None,
            features=self._features,
            demo=self._demo_summary,
            last_scene=self._last_scene,
            errors=self._errors,
            last_error=self._last_error,
            **fields,
        )

    def _input_error(self, key: str, message: str) -> None:
        """Report a bad live message, at most once per 5 s per stream and text."""
        now = time.monotonic()
        if now - self._input_errors.get(key + message, -np.inf) >= 5.0:
            self._input_errors[key + message] = now
            self._report("error", "error", message)

    # ------------------------------------------------------------------ demonstration inputs
    def _set_demo(self, key: str, item: Received | None) -> None:
        self._demo.set(key, item, time.monotonic())

    def _on_influence_point(self, msg: PointStamped) -> None:
        _, xyz, frame_id = point_stamped_to_array(msg)
        base = self.params["base_frame"]
        problem = None
        if not np.all(np.isfinite(xyz)):
            problem = f"influence point {xyz.tolist()} is not finite"
        elif (frame_id or base) != base:
            problem = f"influence point is in frame {frame_id!r}, not {base!r} (no tf lookup here)"
        if problem:
            self._set_demo("point", None)
            self._invalidate_demo()
            self._report("error", "error", f"{problem}: refused; the demonstration stays "
                         "ungrounded until a valid influence point arrives")
            return
        self._set_demo("point", Received(msg, time.monotonic(), to_nanoseconds(msg.header.stamp)))

    def _on_path(self, msg: PathMsg) -> None:
        self._set_demo("path", Received(msg, time.monotonic(), to_nanoseconds(msg.header.stamp)))

    def _on_gripper(self, msg: Float64MultiArray) -> None:
        self._set_demo("gripper", Received(msg, time.monotonic(), 0))

    def _snapshot_callback(self, key: str) -> Any:
        def on_message(msg: Any) -> None:
            self._on_snapshot(key, msg)

        return on_message

    def _on_snapshot(self, key: str, msg: Any) -> None:
        kind = key.split("_")[0]  # colour_compressed -> colour: the newest of either form wins
        check = {"colour": colour_problem, "depth": depth_problem}.get(kind)
        problem = check(msg) if check else None
        if problem:
            self._set_demo(kind, None)
            self._report("error", "error", f"demo snapshot {self._snapshot_topics[key]} refused: "
                         f"{problem}")
            return
        self._set_demo(kind, Received(msg, time.monotonic(), to_nanoseconds(msg.header.stamp)))

    def _invalidate_demo(self) -> None:
        with self._lock:
            self._features, self._demo_summary = None, None
            self._schedule.pending = False

    def _missing_demo(self) -> list[str]:
        """What the demonstration grounding still waits for (empty: ready)."""
        prefix = self.params["snapshot_prefix"].rstrip("/")
        needed = [
            ("point", "influence point (/tref6/influence_point)"),
            ("path", "demo path (/tref6/demo/path)"),
            ("colour", f"demo snapshot colour image ({prefix}/color/image_raw[/compressed])"),
            ("depth", f"demo snapshot depth image ({prefix}/depth/image_raw[/compressedDepth])"),
            ("info", f"demo snapshot camera_info ({prefix}/color/camera_info)"),
        ]
        if self.params["camera_mount"] == "wrist":
            needed.append(("joints", f"demo snapshot joint state ({prefix}/joint_states)"))
        return self._demo.missing(needed, self.params["match_influence_stamp"])

    # ------------------------------------------------------------------ live inputs
    def _live_callback(self, key: str) -> Any:
        kind = key.split("_")[0]
        check = {"colour": colour_problem, "depth": depth_problem}.get(kind)

        def on_message(msg: Any) -> None:
            problem = check(msg) if check else None
            if problem:
                self._input_error(key, f"{self._live_topics[key]} ignored: {problem}")
                return
            self._frames.add(kind, Received(msg, time.monotonic(),
                                            to_nanoseconds(msg.header.stamp)))

        return on_message

    def _on_joint_state(self, msg: JointState) -> None:
        if any(name in joint_state.ARM_JOINTS for name in msg.name):  # not a gripper-only one
            with self._lock:
                self._joints.append(Received(msg, time.monotonic(),
                                             to_nanoseconds(msg.header.stamp)))

    def _live_joints(self, stamp_ns: int) -> Any:
        """The joint state nearest ``stamp_ns`` (the latest for an unstamped image)."""
        with self._lock:
            joints = list(self._joints)
        if not joints:
            raise ValueError("wrist camera: no /joint_states received, the camera pose is unknown")
        if stamp_ns == 0:
            return joints[-1].msg
        tolerance = int(self.params["sync_tolerance"] * 1e9)
        best = closest(joints, stamp_ns, tolerance)
        if best is None:
            nearest = min(joints, key=lambda j: abs(j.stamp_ns - stamp_ns))
            raise ValueError(
                f"wrist camera: the nearest joint state is "
                f"{abs(nearest.stamp_ns - stamp_ns) * 1e-9:.3f} s from the image (more than "
                f"sync_tolerance {self.params['sync_tolerance']} s): the camera pose is unknown"
            )
        return best.msg

    # ------------------------------------------------------------------ work group
    def destroy_node(self) -> None:
        """Refuse new work, wait (at most CALLBACK_WAIT s) for a running grounding, destroy.

        A VLM request still running then is abandoned: run_node ends the process without
        waiting for it (the openai call cannot be interrupted).
        """
        self._guard.close()
        super().destroy_node()

    @guarded
    def _tick(self) -> None:
        if self._demo.settled(self.params["settle_time"], time.monotonic()):
            missing = self._missing_demo()
            if missing:
                self._invalidate_demo()
                note = "waiting for: " + ", ".join(missing)
                if note != self._waiting_note:
                    self._waiting_note = note
                    self._report("info", "waiting", note, waiting_for=missing)
                return
            self._waiting_note = ""
            self._ground_demo("new demonstration input")
            return
        if self._scene_due():
            self._auto_scene()

    def _scene_due(self) -> bool:
        p = self.params
        return (
            self._features is not None
            and p["auto_ground_scene"]
            and self._schedule.due(time.monotonic(), p["continuous"], p["scene_period"])
        )

    def _auto_scene(self) -> None:
        tolerance = int(self.params["sync_tolerance"] * 1e9)
        schedule = self._schedule
        try:
            frame_set = self._frames.pick(schedule.colour_after(), schedule.grounded_at, tolerance)
        except Incomplete as exc:
            note = f"demonstration grounded; waiting for a new camera frame: {exc}"
            if note != self._scene_note:
                self._scene_note = note
                # The note names the newest image's stamp: repeats are told apart by what lacks.
                self._report("info", "waiting", note, waiting_for=exc.missing,
                             repeat_key="waiting for a new frame: " + ", ".join(exc.missing))
            return
        self._scene_note = ""
        ok, _ = self._ground_scene(frame_set, "automatic")
        if ok:
            self._schedule.pending = False

    def _on_ground_scene(self, request: Trigger.Request, response: Trigger.Response
                         ) -> Trigger.Response:
        with self._guard.running() as running:
            response.success, response.message = (
                self._requested_scene() if running else (False, "ground_node is shutting down"))
        response.message = outgoing_text(response.message)
        return response

    def _requested_scene(self) -> tuple[bool, str]:
        if self._features is None:
            text = ("~/ground_scene refused: no demonstration grounded yet (waiting for: "
                    + (", ".join(self._missing_demo()) or "its grounding") + ")")
            self._report("error", "error", text)
            return False, text
        tolerance = int(self.params["sync_tolerance"] * 1e9)
        after = self._schedule.grounded_at
        try:
            frame_set = self._frames.wait_pick(after, after, tolerance, self.params["scene_wait"])
        except Incomplete as exc:
            text = (f"~/ground_scene: no complete RGB-D frame received after the "
                    f"demonstration's grounding within {self.params['scene_wait']} s: "
                    f"{exc} (waiting for: {', '.join(exc.missing)})")
            self._report("error", "error", text, waiting_for=exc.missing)
            return False, text
        ok, text = self._ground_scene(frame_set, "~/ground_scene")
        if ok:
            self._schedule.pending = False
        return ok, text

    def _on_ground_demo(self, request: Trigger.Request, response: Trigger.Response
                        ) -> Trigger.Response:
        with self._guard.running() as running:
            if not running:
                response.success, response.message = False, "ground_node is shutting down"
                return response
            response = self._ground_demo_request(response)
        response.message = outgoing_text(response.message)
        return response

    def _ground_demo_request(self, response: Trigger.Response) -> Trigger.Response:
        missing = self._missing_demo()
        if missing:
            response.success = False
            response.message = "~/ground_demo refused: waiting for: " + ", ".join(missing)
            self._report("error", "error", response.message, waiting_for=missing)
            return response
        response.success, response.message = self._ground_demo("~/ground_demo")
        return response

    # ------------------------------------------------------------------ backends
    def _camera(self, info: Any, joints: Any) -> Any:
        camera, note = camera_from_info(
            info, self.params["camera_mount"], camera_name=self.params["camera_name"],
            joints=joints,
        )
        if note and note not in self._frame_notes:
            self._frame_notes.add(note)
            self._report("warn", "grounding", note)
        return camera

    # ------------------------------------------------------------------ demonstration
    def _ground_demo(self, trigger: str) -> tuple[bool, str]:
        demo = self._demo.items()
        self._invalidate_demo()
        self._report("info", "grounding_demo", f"{trigger}: grounding the demonstration")
        started = time.perf_counter()
        try:
            outcome = self._demo_grounding(demo)
        except ValueError as exc:
            text = f"{trigger}: demonstration grounding failed: {exc}"
            self._report("error", "error", text)
            return False, text
        except Exception as exc:  # noqa: BLE001 - a fault in the core must not kill the node
            text = (f"{trigger}: demonstration grounding crashed: {type(exc).__name__}: {exc}")
            self._report("error", "error", text)
            return False, text
        descriptions, result, camera, rgb, positions, stamp_ns, interaction_index = outcome
        features = descriptions.features()
        base = self.params["base_frame"]
        debug = result.debug_image(rgb, camera, positions)
        publish = self._publish
        publish("features", features_msg(features))
        publish("refined_point", point_stamped_msg(result.refined_point, frame_id=base,
                                                   stamp_ns=stamp_ns))
        publish("demo_frame", task_frame_to_pose_stamped(result.frame, stamp_ns=stamp_ns))
        publish("debug_image", numpy_to_image(debug, "rgb8", frame_id=camera.frame_id,
                                              stamp_ns=stamp_ns))
        if self.params["publish_vlm_images"]:
            for key, image in (("vlm_trajectory", descriptions.trajectory_image),
                               ("vlm_point", descriptions.point_image)):
                publish(key, numpy_to_image(image, "rgb8", frame_id=camera.frame_id,
                                            stamp_ns=stamp_ns))
        self._save_png("debug_demo.png", debug)
        summary = {**result.summary(), "stamp_ns": stamp_ns, "vlm_backend": descriptions.backend,
                   "interaction_index": interaction_index}
        with self._lock:
            self._features, self._demo_summary = features, summary
            self._schedule.demo_grounded(time.monotonic())
        text = (
            f"{trigger}: demonstration grounded in {time.perf_counter() - started:.2f} s "
            f"({descriptions.backend}): task {features['task_label']!r}, feature "
            f"{features['feature']!r}, interaction {features['interaction']!r}; demo frame at "
            f"{summary['origin']} z {summary['z_axis']}"
        )
        self._report("info", "demo_grounded", text)
        return True, text

    def _demo_grounding(self, demo: dict[str, Received]) -> tuple:
        missing = self._missing_demo()
        if missing:
            raise ValueError("waiting for: " + ", ".join(missing))
        base = self.params["base_frame"]
        arrays = path_to_arrays(demo["path"].msg)
        if len(arrays.positions) < 2:
            raise ValueError(f"the demo path has {len(arrays.positions)} pose(s); the VLM needs "
                             "a trajectory of at least 2")
        if (arrays.frame_id or base) != base:
            raise ValueError(f"the demo path is in frame {arrays.frame_id!r}, not {base!r}")
        reading = read_demonstration(arrays.positions, arrays.quaternions,
                                     self._gripper_signal(demo.get("gripper")))
        if reading.note:
            self._report("warn", "grounding_demo", f"/tref6/demo/gripper ignored: {reading.note} "
                         "(another demonstration's?)")
        positions, interaction_index = reading.positions, reading.close
        _, point, _ = point_stamped_to_array(demo["point"].msg)
        if not np.all(np.isfinite(point)):
            raise ValueError(f"influence point {point.tolist()} is not finite")
        frame = rgbd_from_msgs(demo["colour"].msg, demo["depth"].msg, demo["info"].msg)
        joints = demo["joints"].msg if "joints" in demo else None
        camera = self._camera(demo["info"].msg, joints)
        descriptions, result = ground_demonstration(
            self._backends, frame.rgb, frame.depth, camera, positions, point,
            interaction_index=interaction_index, save_dir=self.params["save_dir"] or None)
        stamp_ns = _stamp_or_now(demo["colour"].stamp_ns, self)
        return descriptions, result, camera, frame.rgb, positions, stamp_ns, interaction_index

    def _gripper_signal(self, gripper: Received | None) -> np.ndarray | None:
        """The demonstration's gripper signal (None: none, or one that cannot be read)."""
        if gripper is None:
            return None
        try:
            return gripper_signal_to_array(gripper.msg)
        except ValueError as exc:
            self._report("warn", "grounding_demo", f"/tref6/demo/gripper ignored: {exc}")
            return None

    # ------------------------------------------------------------------ new scene
    def _ground_scene(self, frame_set: tuple[Received, Received, Received], trigger: str
                      ) -> tuple[bool, str]:
        colour, depth, info = frame_set
        with self._lock:
            features = self._features
            self._schedule.attempted(colour.arrival, time.monotonic())
        started = time.perf_counter()
        try:
            frame = rgbd_from_msgs(colour.msg, depth.msg, info.msg)
            joints = (self._live_joints(colour.stamp_ns)
                      if self.params["camera_mount"] == "wrist" else None)
            camera = self._camera(info.msg, joints)
            result = extract_task_frame(frame.rgb, frame.depth, camera, None,
                                        features["feature"], features["interaction"],
                                        segmenter=self._backends.segmenter())
            points = scene_points(frame.depth, camera, self.params["scene_points_voxel"])
        except ValueError as exc:
            text = f"{trigger}: scene grounding failed: {exc}"
            self._report("error", "error", text)
            return False, text
        except Exception as exc:  # noqa: BLE001 - a fault in the core must not kill the node
            text = f"{trigger}: scene grounding crashed: {type(exc).__name__}: {exc}"
            self._report("error", "error", text)
            return False, text
        stamp_ns = _stamp_or_now(colour.stamp_ns, self)
        base = self.params["base_frame"]
        debug = result.debug_image(frame.rgb, camera)
        # Points and point first: dmp_node plans when the frame arrives, pairs them by stamp.
        self._publish("scene_points", points_to_cloud(points, frame_id=base, stamp_ns=stamp_ns))
        self._publish("interaction_point", point_stamped_msg(
            result.interaction_point, frame_id=base, stamp_ns=stamp_ns))
        self._publish("task_frame", task_frame_to_pose_stamped(result.frame, stamp_ns=stamp_ns))
        self._publish("debug_image", numpy_to_image(debug, "rgb8", frame_id=camera.frame_id,
                                                    stamp_ns=stamp_ns))
        self._save_png("debug_scene.png", debug)
        self._last_scene = {**result.summary(), "stamp_ns": stamp_ns, "trigger": trigger}
        text = (f"{trigger}: scene grounded in {time.perf_counter() - started:.2f} s (image "
                f"stamp {stamp_ns} ns): task "
                f"frame at {self._last_scene['origin']} z {self._last_scene['z_axis']}, "
                f"interaction point {self._last_scene['interaction_point']}")
        self._report("info", "scene_grounded", text)
        return True, text

    # ------------------------------------------------------------------ outputs
    def _publish(self, key: str, msg: Any) -> None:
        publish_unless_shut_down(self, self._pub[key], msg)

    def _save_png(self, name: str, image: np.ndarray) -> None:
        if not self.params["save_dir"]:
            return
        path = Path(self.params["save_dir"]).expanduser() / name
        try:
            overlays.save_png(path, image)
        except (OSError, ValueError) as exc:
            self._report("warn", "grounding", f"could not save {path}: {exc}")


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``ros2 run tref6_ros ground_node``."""
    parser = help_parser(
        NAME,
        "Ground the demonstration's influence point with a VLM and segmentation (TReF-6) and "
        "find the same feature's task frame in new scenes.",
        INTERFACES,
    )
    return run_node(GroundNode, parser, argv, num_threads=3)


if __name__ == "__main__":
    raise SystemExit(main())
