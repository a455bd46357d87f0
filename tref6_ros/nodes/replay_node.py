"""replay_node: plays a rosbag2 MCAP bag into the graph (the arm and camera stand-in).

Each topic is published with its recorded type (the rclpy class imported from the type name)
as the recorded CDR bytes, on the recorded timing scaled by ``rate`` (``rate`` > 1 is faster
than real time, 0 publishes as fast as possible). QoS: sensor-data for camera streams,
reliable transient-local for paths, points, poses and frames (and any topic recorded as
transient-local), reliable volatile otherwise. The reliable volatile publishers keep a
history as deep as the topic's message count (bounded by ``MAX_BURST_DEPTH``), so neither a
burst (``rate`` 0) nor a subscriber stalled for a moment on a loaded machine (at ``rate`` 4 a
depth of 10 held 25 ms of joint states) loses samples it has not acknowledged (a subscriber's
own KEEP_LAST history can still overflow if it takes messages too slowly).

Before the first message, after ``start_delay`` (and ``wait_for_subscribers``), the node waits
up to ``match_timeout`` until each publisher has matched as many subscriptions as the graph
reports on its topic, the counts unchanged for ``match_settle`` s: graph discovery and
endpoint matching finish at different times, and a subscriber seen but not yet matched would
miss the first messages.

``restamp``: messages whose first field is a ``std_msgs/Header`` are deserialised and
published with ``header.stamp + offset``, where ``offset`` is constant over one pass: the
node's clock when the pass starts minus the bag time it starts at (bag start +
``start_offset``). A constant offset, not the per-message publication time, keeps the
recorded stamp relations: colour, depth and camera info recorded with one stamp keep one
(new) stamp, so consumers that pair them by stamp still can. At ``rate`` 1 the new stamps
track the clock; at other rates they keep the recorded spacing. Zero (unset) stamps stay
zero; only the top-level header is changed (not, e.g., a Path's pose headers); ``/clock``
keeps bag time. Messages without a header are published as recorded.

Playback runs in its own thread; status (messages/s, lateness against the recorded schedule)
goes to the log and ``~/status``. An MCAP chunk that fails its CRC check is named in a
warning and its messages are skipped, not played.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger

from msg_adapters.time import time_msg, to_nanoseconds
from msg_adapters.types import rclpy_message_class
from tref6_ros.nodes.node_support import (
    DEFAULT_QOS,
    LATCHED_QOS,
    SENSOR_QOS,
    StatusReporter,
    declare_parameters,
    help_parser,
    outgoing_text,
    publish_unless_shut_down,
    run_node,
)

NAME = "replay_node"
CAMERA_TYPES = frozenset(
    {
        "sensor_msgs/msg/Image",
        "sensor_msgs/msg/CompressedImage",
        "sensor_msgs/msg/CameraInfo",
        "sensor_msgs/msg/PointCloud2",
    }
)
LATCHED_TYPES = frozenset(
    {
        "nav_msgs/msg/Path",
        "geometry_msgs/msg/PointStamped",
        "geometry_msgs/msg/PoseStamped",
        "geometry_msgs/msg/TransformStamped",
        "visualization_msgs/msg/MarkerArray",
    }
)
MAX_BURST_DEPTH = 10_000
"""Deepest publisher history used at rate 0 (messages per topic)."""
INTERFACES = """\
topics:
  publishes   every topic of the bag (or of `topics`), with its recorded type
  publishes   /clock  rosgraph_msgs/Clock when publish_clock is true
  publishes   ~/status  std_msgs/String, JSON status lines (reliable, last 10 latched)
services:
  ~/play  std_srvs/Trigger: (re)start playback from start_offset with the current parameters
  ~/stop  std_srvs/Trigger: stop playback"""


def qos_for(topic: str, msgtype: str, latched_in_bag: bool) -> Any:
    """QoS a replayed topic is published with."""
    if msgtype in CAMERA_TYPES:
        return SENSOR_QOS
    if latched_in_bag or msgtype in LATCHED_TYPES or topic == "/tf_static":
        return LATCHED_QOS
    return DEFAULT_QOS


def delivery_qos(qos: Any, count: int) -> Any:
    """``qos`` for publishing ``count`` messages that every reliable subscriber must receive.

    A reliable volatile KEEP_LAST 10 writer overwrites samples before slower subscribers have
    acknowledged them; its history is deepened to ``count`` (at most ``MAX_BURST_DEPTH``).
    Best-effort and transient-local profiles are returned unchanged (transient-local depth is
    what a late joiner receives).
    """
    if (
        qos.reliability != ReliabilityPolicy.RELIABLE
        or qos is LATCHED_QOS
        or qos.history != HistoryPolicy.KEEP_LAST
        or count <= qos.depth
    ):
        return qos
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=min(int(count), MAX_BURST_DEPTH),
        reliability=qos.reliability,
        durability=qos.durability,
    )


def header_class(cls: type) -> type | None:
    """``cls`` if its first field is a ``std_msgs/Header`` (so it can be restamped), else None."""
    fields = iter(cls.get_fields_and_field_types().items())
    first = next(fields, None)
    return cls if first == ("header", "std_msgs/Header") else None


def restamped(data: bytes, cls: type, offset_ns: int) -> Any:
    """The message ``data`` (CDR of ``cls``) with ``header.stamp`` moved by ``offset_ns``.

    A zero (unset) stamp, or one the offset would make negative, is kept as recorded.
    """
    msg = deserialize_message(bytes(data), cls)
    ns = to_nanoseconds(msg.header.stamp)
    if ns > 0 and ns + offset_ns >= 0:
        msg.header.stamp = time_msg(nanoseconds=ns + offset_ns)
    return msg


class PlaybackStats:
    """Messages published and lateness (actual - scheduled publication time) of one pass."""

    def __init__(self) -> None:
        self.count = 0
        self.lateness: list[float] = []
        self.started = time.monotonic()
        self.window_count = 0
        self.window_start = self.started

    def add(self, lateness: float | None) -> None:
        """Record one published message."""
        self.count += 1
        self.window_count += 1
        if lateness is not None:
            self.lateness.append(lateness)

    def window_rate(self) -> float:
        """Messages/s since the last call; starts a new window."""
        now = time.monotonic()
        rate = self.window_count / max(now - self.window_start, 1e-9)
        self.window_count, self.window_start = 0, now
        return rate

    def summary(self) -> dict[str, float]:
        """Totals: count, messages/s, lateness mean/p95/max in ms (0 when unscheduled)."""
        elapsed = max(time.monotonic() - self.started, 1e-9)
        late = np.asarray(self.lateness) * 1e3 if self.lateness else np.zeros(1)
        return {
            "messages": self.count,
            "seconds": elapsed,
            "messages_per_s": self.count / elapsed,
            "lateness_mean_ms": float(late.mean()),
            "lateness_p95_ms": float(np.percentile(late, 95)),
            "lateness_max_ms": float(late.max()),
        }


class ReplayNode(Node):
    """Publishes a bag's messages with their recorded types and timing."""

    def __init__(self) -> None:
        super().__init__(NAME)
        self._status = StatusReporter(self)
        self.params = declare_parameters(self, NAME)
        self._topic_pubs: dict[str, Any] = {}
        self._topic_depth: dict[str, int] = {}
        self._header_cls: dict[str, type | None] = {}
        self._clock_pub = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._lock = threading.Lock()
        self.create_service(Trigger, "~/play", self._on_play)
        self.create_service(Trigger, "~/stop", self._on_stop)
        if self.params["autostart"]:
            if self.params["bag_path"]:
                self.start_playback()
            else:
                self._status.report(
                    "warn",
                    "idle",
                    "no bag_path set: nothing to play (set bag_path, then call ~/play)",
                )

    # ------------------------------------------------------------------ services
    def _on_play(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        success, message = self.start_playback()
        response.success, response.message = success, outgoing_text(message)
        return response

    def _on_stop(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        was_running = self.stop_playback()
        response.success = True
        response.message = "playback stopped" if was_running else "playback was not running"
        return response

    # ------------------------------------------------------------------ playback control
    def start_playback(self) -> tuple[bool, str]:
        """(Re)start playback in a thread; return (success, message)."""
        self.stop_playback()
        from tref6_ros.bags import BagReader

        path = self.params["bag_path"]
        try:
            with BagReader(path) as reader:
                topics = self._select_topics(reader)
                self._make_publishers(reader, topics)
                damaged = reader.damaged_chunks
        except ValueError as exc:
            self._status.report("error", "error", f"cannot play bag: {exc}")
            return False, str(exc)
        if not topics:
            self._status.report("error", "error", f"bag {path}: none of its topics can be played")
            return False, "no playable topics"
        for chunk in damaged:
            self._status.report("warn", "playing", f"bag {path}: {chunk.describe()}; its "
                                "messages are skipped, not played", damaged_chunk=chunk.index)
        self._stop.clear()
        self._thread = threading.Thread(
            target=self._play, args=(path, topics), daemon=True, name="replay"
        )
        self._thread.start()
        return True, f"playing {len(topics)} topic(s) of {path}"

    def stop_playback(self) -> bool:
        """Stop the playback thread; return whether it was running."""
        thread = self._thread
        if thread is None or not thread.is_alive():
            return False
        self._stop.set()
        thread.join(timeout=10.0)
        return True

    def destroy_node(self) -> None:
        """Stop playback before the node goes away."""
        self.stop_playback()
        super().destroy_node()

    def _select_topics(self, reader: Any) -> list[str]:
        available = reader.topics
        wanted = [t.strip() for t in self.params["topics"].split(",") if t.strip()]
        if wanted:
            reader.require(wanted)
            return wanted
        return sorted(available)

    def _make_publishers(self, reader: Any, topics: list[str]) -> None:
        from tref6_ros.bags import is_latched

        summary = reader.topics
        keep = []
        for topic in topics:
            info = summary[topic]
            try:
                cls = rclpy_message_class(info.msgtype)
            except ValueError as exc:
                self._status.report("error", "warn", f"skipping {topic}: {exc}")
                continue
            qos = qos_for(topic, info.msgtype, is_latched(info.qos))
            qos = delivery_qos(qos, info.count)
            if topic in self._topic_pubs and self._topic_depth[topic] != qos.depth:
                self.destroy_publisher(self._topic_pubs.pop(topic))
            if topic not in self._topic_pubs:
                self._topic_pubs[topic] = self.create_publisher(cls, topic, qos)
                self._topic_depth[topic] = qos.depth
                self._header_cls[topic] = header_class(cls)
            keep.append(topic)
        topics[:] = keep
        if self.params["publish_clock"] and self._clock_pub is None:
            self._clock_pub = self.create_publisher(Clock, "/clock", DEFAULT_QOS)

    def _play(self, path: str, topics: list[str]) -> None:
        from tref6_ros.bags import BagReader

        if (
            self._stop.wait(self.params["start_delay"])
            or not self._wait_for_subscribers(topics)
            or not self._wait_for_matching(topics)
        ):
            return
        passes = 0
        last_report = -np.inf
        while not self._stop.is_set():
            passes += 1
            try:
                stats = self._play_once(BagReader, path, topics)
            except ValueError as exc:
                self._status.report("error", "error", f"playback of {path} failed: {exc}")
                return
            if self._stop.is_set() or not self.context.ok():
                return
            looping = bool(self.params["loop"])
            if not looping or time.monotonic() - last_report >= self.params["status_period"]:
                last_report = time.monotonic()
                self._report_pass(path, passes, stats, looping)
            if not looping:
                return

    def _wait_for_subscribers(self, topics: list[str]) -> bool:
        """If asked to, wait until each topic has a subscriber; False if stopped meanwhile."""
        if not self.params["wait_for_subscribers"]:
            return True
        deadline = time.monotonic() + float(self.params["subscriber_timeout"])
        while time.monotonic() < deadline:
            waiting = [t for t in topics if self._topic_pubs[t].get_subscription_count() == 0]
            if not waiting:
                return True
            if self._stop.wait(0.05):
                return False
        self._status.report(
            "warn",
            "playing",
            f"no subscriber on {waiting} after "
            f"{self.params['subscriber_timeout']} s: playing anyway",
        )
        return True

    def _match_counts(self, topics: list[str]) -> dict[str, tuple[int, int]]:
        """Per topic: (subscriptions matched by our publisher, subscriptions in the graph)."""
        return {
            t: (self._topic_pubs[t].get_subscription_count(), self.count_subscribers(t))
            for t in topics
        }

    def _wait_for_matching(self, topics: list[str]) -> bool:
        """Wait until each publisher matched every subscription the graph reports on its topic.

        The counts must agree and stay unchanged for ``match_settle`` s (a subscriber
        discovered late changes them); bounded by ``match_timeout`` (0: no wait). Returns
        False if stopped meanwhile.
        """
        timeout = float(self.params["match_timeout"])
        if timeout <= 0.0:
            return True
        settle = float(self.params["match_settle"])
        start = time.monotonic()
        counts: dict[str, tuple[int, int]] = {}
        since = start
        while True:
            now_counts, now = self._match_counts(topics), time.monotonic()
            if now_counts != counts:
                counts, since = now_counts, now
            unmatched = {t: c for t, c in counts.items() if c[0] != c[1]}
            if not unmatched and now - since >= settle:
                listed = ", ".join(f"{t} {m}" for t, (m, _) in counts.items())
                self._status.report(
                    "info",
                    "starting",
                    f"all subscriptions matched after {now - start:.2f} s "
                    f"(stable {settle:g} s): {listed}",
                    matched={t: m for t, (m, _) in counts.items()},
                )
                return True
            if now - start >= timeout:
                listed = ", ".join(f"{t} {m} of {g}" for t, (m, g) in unmatched.items())
                self._status.report(
                    "warn",
                    "starting",
                    f"after {timeout:g} s, publishers matched fewer subscriptions than the "
                    f"graph reports (QoS incompatible?): {listed or 'counts still changing'}; "
                    "playing anyway",
                )
                return True
            if self._stop.wait(0.02):
                return False

    def _report_pass(self, path: str, passes: int, stats: PlaybackStats, looping: bool) -> None:
        s = stats.summary()
        timing = (
            f"lateness mean {s['lateness_mean_ms']:.2f} ms, p95 {s['lateness_p95_ms']:.2f} "
            f"ms, max {s['lateness_max_ms']:.2f} ms"
            if stats.lateness
            else "unscheduled (rate 0: as fast as possible)"
        )
        self._status.report(
            "info",
            "looping" if looping else "done",
            f"pass {passes} of {path}: {s['messages']} messages in {s['seconds']:.2f} s "
            f"({s['messages_per_s']:.1f} msg/s), {timing}",
            passes=passes,
            rate=float(self.params["rate"]),
            **s,
        )

    def _play_once(self, reader_cls: type, path: str, topics: list[str]) -> PlaybackStats:
        rate = float(self.params["rate"])
        restamp = bool(self.params["restamp"])
        period = float(self.params["status_period"])
        clock_period = 1.0 / float(self.params["clock_rate"])
        stats = PlaybackStats()
        next_status = time.monotonic() + period
        last_clock = -np.inf
        with reader_cls(path) as reader:
            first_ns = reader.start_ns + int(self.params["start_offset"] * 1e9)
            wall0 = time.monotonic()
            offset_ns = self.get_clock().now().nanoseconds - first_ns
            for m in reader.messages(topics, start_ns=first_ns, decode=False):
                lateness = None
                if rate > 0.0:
                    target = wall0 + (m.timestamp - first_ns) * 1e-9 / rate
                    if self._stop.wait(max(0.0, target - time.monotonic())):
                        break
                    lateness = time.monotonic() - target
                elif self._stop.is_set():
                    break
                if self._clock_pub is not None and self.params["publish_clock"]:
                    now = time.monotonic()
                    if now - last_clock >= clock_period:
                        clock = Clock(clock=time_msg(nanoseconds=m.timestamp))
                        publish_unless_shut_down(self, self._clock_pub, clock)
                        last_clock = now
                cls = self._header_cls[m.topic] if restamp else None
                out = m.data if cls is None else restamped(m.data, cls, offset_ns)
                if not publish_unless_shut_down(self, self._topic_pubs[m.topic], out):
                    self._stop.set()
                    break
                stats.add(lateness)
                if time.monotonic() >= next_status:
                    next_status += period
                    self._report_progress(stats, m.timestamp - reader.start_ns, reader.duration)
        return stats

    def _report_progress(self, stats: PlaybackStats, bag_ns: int, duration: float) -> None:
        late = stats.lateness[-200:]
        late_ms = float(np.mean(late) * 1e3) if late else 0.0
        self._status.report(
            "info",
            "playing",
            f"playing: {stats.window_rate():.1f} msg/s, at {bag_ns * 1e-9:.2f}/{duration:.2f} s "
            f"of the bag, recent lateness {late_ms:.2f} ms",
            messages=stats.count,
            bag_time=bag_ns * 1e-9,
            lateness_recent_ms=late_ms,
        )


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``ros2 run tref6_ros replay_node``."""
    parser = help_parser(
        NAME,
        "Play a rosbag2 MCAP bag into the ROS graph with its recorded "
        "timing (the arm and camera stand-in).",
        INTERFACES,
    )
    return run_node(ReplayNode, parser, argv)


if __name__ == "__main__":
    raise SystemExit(main())
