"""frame_node: publishes the task frames for RViz and tf (thin wrapper over tref6_ros.frames).

Input: one geometry_msgs/PoseStamped topic per frame (``frame_topics``, reliable
transient-local), each naming a child frame (``child_frames``). Outputs, all reliable
transient-local so late joiners get every known frame:

- ``/tref6/frame_markers`` (visualization_msgs/MarkerArray): per frame, x/y/z arrows (red,
  green, blue) and a text label, in the frame's parent (the pose's header.frame_id);
- ``/tref6/frame_transforms`` (geometry_msgs/TransformStamped): parent -> child per frame, each
  update republishing every known frame (history depth = number of frames);
- ``/tf_static`` through tf2_ros's StaticTransformBroadcaster where tf2_ros imports (a real
  ROS 2 install); elsewhere one log line says that frames go out as TransformStamped only.

A bad pose (NaN, zero quaternion, a child named like its parent) is logged as an error and
dropped; the last good frame stays published.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from geometry_msgs.msg import PoseStamped, TransformStamped
from rclpy.node import Node
from rclpy.qos import QoSProfile
from visualization_msgs.msg import MarkerArray

from msg_adapters.frames import pose_stamped_to_task_frame, task_frame_to_transform_stamped
from msg_adapters.markers import frame_markers, marker_array_msg
from msg_adapters.time import to_nanoseconds
from tref6_ros.nodes.node_support import (
    LATCHED_QOS,
    StatusReporter,
    declare_parameters,
    help_parser,
    run_node,
)

NAME = "frame_node"
TF_MISSING = ("tf2_ros is not installed: task frames are published as "
              "geometry_msgs/TransformStamped on {topic} only (no /tf_static)")


INTERFACES = """\
topics:
  subscribes  <frame_topics>  geometry_msgs/PoseStamped (reliable, transient-local)
  publishes   <markers_topic>  visualization_msgs/MarkerArray (reliable, transient-local)
  publishes   <transforms_topic>  geometry_msgs/TransformStamped (reliable, transient-local)
  publishes   /tf_static  tf2_msgs/TFMessage, where tf2_ros is installed
  publishes   ~/status  std_msgs/String, JSON status lines (reliable, last 10 latched)"""


class FrameNode(Node):
    """Republishes each received task frame as markers, a TransformStamped and tf."""

    def __init__(self) -> None:
        super().__init__(NAME)
        self._status = StatusReporter(self)
        self.params = declare_parameters(self, NAME, on_change=self._on_parameters_set)
        topics, children = self.params["frame_topics"], self.params["child_frames"]
        if len(topics) != len(children):
            from rclpy.exceptions import InvalidParameterValueException

            raise InvalidParameterValueException(
                "child_frames", list(children),
                f"{len(children)} child frame names for {len(topics)} frame_topics "
                "(one name per topic)")
        self._order = list(children)
        self._frames: dict[str, tuple[Any, Any]] = {}  # child -> (TaskFrame, TransformStamped)
        self._markers_pub = self.create_publisher(MarkerArray, self.params["markers_topic"],
                                                  LATCHED_QOS)
        history = QoSProfile(depth=len(children), history=LATCHED_QOS.history,
                             reliability=LATCHED_QOS.reliability,
                             durability=LATCHED_QOS.durability)
        self._transforms_pub = self.create_publisher(
            TransformStamped, self.params["transforms_topic"], history)
        self._tf = self._tf_broadcaster()
        for topic, child in zip(topics, children, strict=True):
            self.create_subscription(PoseStamped, topic,
                                     lambda msg, t=topic, c=child: self._on_pose(msg, t, c),
                                     LATCHED_QOS)
        pairs = ", ".join(f"{t} -> {c}" for t, c in zip(topics, children, strict=True))
        self._status.report("info", "idle", f"waiting for task frames: {pairs}",
                            tf_static=self._tf is not None)

    def _tf_broadcaster(self) -> Any:
        """tf2_ros's StaticTransformBroadcaster, or None (disabled, or tf2_ros not installed)."""
        if not self.params["publish_tf_static"]:
            return None
        try:
            from tf2_ros.static_transform_broadcaster import StaticTransformBroadcaster
        except ImportError:
            self.get_logger().warning(TF_MISSING.format(topic=self.params["transforms_topic"]))
            return None
        return StaticTransformBroadcaster(self)

    # ------------------------------------------------------------------ callbacks
    def _on_parameters_set(self, changed: dict[str, Any]) -> None:
        if self._frames:
            self._publish_markers()

    def _on_pose(self, msg: PoseStamped, topic: str, child: str) -> None:
        try:
            frame = pose_stamped_to_task_frame(msg, self.params["default_frame"])
            stamp_ns = to_nanoseconds(msg.header.stamp) or self.get_clock().now().nanoseconds
            transform = task_frame_to_transform_stamped(frame, child, stamp_ns=stamp_ns)
        except ValueError as exc:
            kept = "the last good one stays published" if child in self._frames else "none yet"
            self._status.report("error", "error", f"frame {child} from {topic} refused: {exc} "
                                f"({kept})", frame=child, topic=topic)
            return
        self._frames[child] = (frame, transform)
        self._publish_markers()
        self._publish_transforms()
        o, q = frame.pose()
        self._status.report(
            "info", "ok",
            f"{child}: origin ({o[0]:.4f}, {o[1]:.4f}, {o[2]:.4f}) m, quaternion xyzw "
            f"({q[0]:.4f}, {q[1]:.4f}, {q[2]:.4f}, {q[3]:.4f}) in {frame.frame_id}",
            frame=child, parent=frame.frame_id, origin=o, quaternion=q,
            frames=len(self._frames), tf_static=self._tf is not None)

    # ------------------------------------------------------------------ publishing
    def _known(self) -> list[str]:
        return [c for c in self._order if c in self._frames]

    def _publish_markers(self) -> None:
        markers = []
        for child in self._known():
            markers += frame_markers(self._frames[child][0], namespace=child,
                                     axis_length=self.params["axis_length"],
                                     shaft_diameter=self.params["axis_diameter"],
                                     text_height=self.params["text_height"])
        self._markers_pub.publish(marker_array_msg(markers))

    def _publish_transforms(self) -> None:
        transforms = [self._frames[c][1] for c in self._known()]
        for transform in transforms:
            self._transforms_pub.publish(transform)
        if self._tf is not None:
            self._tf.sendTransform(transforms)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``ros2 run tref6_ros frame_node``."""
    parser = help_parser(NAME, "Publishes TReF-6 task frames as RViz markers, "
                         "TransformStamped and /tf_static.", INTERFACES)
    return run_node(FrameNode, parser, argv)


if __name__ == "__main__":
    raise SystemExit(main())
