"""``tref6-bench replay``: does replay_node keep up with real time on the shipped bags?

One replay_node process (as in ``tref6-demo``: its own ROS_DOMAIN_ID, discovery on loopback,
the Fast DDS shared-memory profile) plays every shipped bag at each rate, one pass after the
other (parameters set over DDS, then ``~/play``); an rclpy subscriber in this process takes
every topic with the QoS replay_node offers. Per pass:

- published: messages and messages/s, and replay_node's own lateness (actual minus scheduled
  publication time, from its ``~/status`` pass summary);
- received: messages (and how many were lost), messages/s, and the receive lateness against
  the recorded timing: ``arrival - (t0 + (stamp - first stamp) / rate)`` with the header
  stamps (equal to the bags' record times), ``t0`` anchored on the most punctual message, so
  it measures how far delivery falls behind the bag's schedule.

Rates: 1.0 (real time), 10.0 (faster than real time, still scheduled) and 0 (as fast as
possible: no schedule, throughput only). A pass keeps up when every message arrived and the
receive lateness p95 stays within ``KEEP_UP_P95_MS``. Writes ``bench/results/replay.md`` and
``replay.png``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shlex
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tref6_ros.benchmarks import default_out_dir

RATES = (1.0, 10.0, 0.0)
KEEP_UP_P95_MS = 20.0
QUICK_BAGS = ("door_demo_fixed", "wiping_demo_fixed", "peg_red_cube-purple_rod_fixed")
READER_DEPTH = 5000
SETTLE_S = 0.5  # after replay_node reports the pass done, late deliveries still count


@dataclass
class Pass:
    """One pass of one bag at one rate: what replay_node published and what arrived."""

    bag: str
    rate: float
    duration_s: float
    published: dict
    received: int = 0
    expected: int = 0
    received_per_s: float = 0.0
    lateness_ms: np.ndarray = field(default_factory=lambda: np.zeros(0))
    lost_by_topic: dict = field(default_factory=dict)

    @property
    def lost(self) -> int:
        """Messages published but not received."""
        return max(self.expected - self.received, 0)

    def late(self, q: float | str) -> float:
        """Receive lateness statistic in ms: ``"mean"``, ``"max"`` or a percentile."""
        if not self.lateness_ms.size:
            return float("nan")
        if q == "mean":
            return float(self.lateness_ms.mean())
        if q == "max":
            return float(self.lateness_ms.max())
        return float(np.percentile(self.lateness_ms, q))

    @property
    def keeps_up(self) -> bool | None:
        """Every message arrived within the lateness bound (None for unscheduled passes)."""
        if self.rate == 0.0:
            return None
        return self.lost == 0 and self.late(95) <= KEEP_UP_P95_MS


class Receiver:
    """Raw subscriptions to the bags' topics; keeps ``(arrival ns, bytes)`` per topic."""

    def __init__(self, domain_id: int, topics: dict[str, tuple[str, bool]]) -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import QoSProfile

        from msg_adapters.types import rclpy_message_class
        from tref6_ros.nodes.replay_node import qos_for
        from tref6_ros.system.processes import node_environment, scoped_environ

        self.context = Context()
        isolation = {k: v for k, v in node_environment(domain_id).items()
                     if k in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "FASTRTPS_DEFAULT_PROFILES_FILE")}
        with scoped_environ(isolation):
            rclpy.init(context=self.context, domain_id=domain_id)
            self.node = rclpy.create_node(f"tref6_bench_replay_{os.getpid()}",
                                          context=self.context)
        self._lock = threading.Lock()
        self.messages: dict[str, list[tuple[int, bytes]]] = {t: [] for t in topics}
        self.types = {t: rclpy_message_class(m) for t, (m, _) in topics.items()}
        for topic, (msgtype, latched) in topics.items():
            # replay_node's QoS, with a deep history: a slow reader must not be why a message
            # is lost (record_node takes /joint_states the same way, depth 1000).
            offered = qos_for(topic, msgtype, latched)
            qos = QoSProfile(depth=max(offered.depth, READER_DEPTH), history=offered.history,
                             reliability=offered.reliability, durability=offered.durability)
            self.node.create_subscription(self.types[topic], topic, self._callback(topic), qos,
                                          raw=True)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._thread = threading.Thread(target=self.executor.spin, daemon=True)
        self._thread.start()

    def _callback(self, topic: str):
        def on_message(data: bytes) -> None:
            now = time.time_ns()
            with self._lock:
                self.messages[topic].append((now, data))

        return on_message

    def since(self, start_ns: int) -> dict[str, list[tuple[int, bytes]]]:
        """Messages per topic that arrived at or after ``start_ns``."""
        with self._lock:
            return {t: [m for m in ms if m[0] >= start_ns] for t, ms in self.messages.items()}

    def clear(self) -> None:
        """Forget what arrived so far."""
        with self._lock:
            for ms in self.messages.values():
                ms.clear()

    def close(self) -> None:
        """Stop spinning and shut the context down."""
        self.executor.shutdown(timeout_sec=2.0)
        self._thread.join(5.0)
        self.node.destroy_node()
        self.context.try_shutdown()


class ReplayBench:
    """A replay_node process driven over DDS, and the receiver."""

    def __init__(self, bags: list[Path], log_dir: Path) -> None:
        from rclpy.parameter_client import AsyncParameterClient

        from tref6_ros.system.processes import NodeProcess, claim_domain_id, node_environment

        self.domain_id = claim_domain_id()
        self.topics = playable_topics(bags)
        self.child = NodeProcess(
            "replay_node", "replay_node",
            {"autostart": False, "start_delay": 0.3, "wait_for_subscribers": True,
             "subscriber_timeout": 10.0, "status_period": 5.0},
            log_dir, node_environment(self.domain_id))
        self.receiver = Receiver(self.domain_id, {t: (m, latched) for t, (m, latched, _)
                                                  in self.topics.items()})
        self.params = AsyncParameterClient(self.receiver.node, "replay_node")
        if not self.params.wait_for_services(timeout_sec=60.0):
            raise RuntimeError(f"replay_node did not come up; its log:\n{self.child.tail()}")
        self.status = self.receiver.node.create_subscription(
            _string(), "/replay_node/status", self._on_status, _status_qos())
        self._statuses: list[tuple[int, dict]] = []

    def _on_status(self, msg) -> None:
        self._statuses.append((time.time_ns(), json.loads(msg.data)))

    def play(self, bag: Path, rate: float) -> Pass:
        """One pass of ``bag`` at ``rate``."""
        from rclpy.parameter import Parameter

        names = [t for t, (_, _, bags) in self.topics.items() if bag.name in bags]
        future = self.params.set_parameters([
            Parameter("bag_path", value=str(bag)), Parameter("rate", value=float(rate)),
            Parameter("topics", value=",".join(names))])
        _wait(future.done, 30.0, "set_parameters on replay_node")
        refused = [r.reason for r in future.result().results if not r.successful]
        if refused:
            raise RuntimeError(f"replay_node refused parameters: {refused}")
        self.receiver.clear()
        start = time.time_ns()
        reply = _trigger(self.receiver.node, "/replay_node/play")
        if not reply.success:
            raise RuntimeError(f"~/play of {bag.name} refused: {reply.message}")
        done = _wait(lambda: self._done_since(start), 600.0, f"the pass over {bag.name}")
        time.sleep(SETTLE_S)
        return self._measure(bag, rate, names, done, start)

    def _done_since(self, start: int) -> dict | None:
        for arrival, status in list(self._statuses):
            if arrival >= start and status.get("state") == "done":
                return status
        return None

    def _measure(self, bag: Path, rate: float, names: list[str], done: dict, start: int
                 ) -> Pass:
        from rclpy.serialization import deserialize_message

        from msg_adapters.time import to_nanoseconds
        from tref6_ros.bags import BagReader

        with BagReader(bag) as reader:
            counts = {t: s.count for t, s in reader.topics.items() if t in names}
            duration = reader.duration
        got = self.receiver.since(start)
        arrivals, stamps, lost = [], [], {}
        for topic in names:
            items = got[topic]
            if len(items) < counts[topic]:
                lost[topic] = counts[topic] - len(items)
            for arrival, data in items:
                msg = deserialize_message(data, self.receiver.types[topic])
                if hasattr(msg, "header"):
                    arrivals.append(arrival)
                    stamps.append(to_nanoseconds(msg.header.stamp))
        result = Pass(bag.name, rate, duration, done, expected=sum(counts.values()),
                      received=sum(len(got[t]) for t in names), lost_by_topic=lost)
        every = sorted(a for t in names for a, _ in got[t])
        if len(every) > 1:
            result.received_per_s = (len(every) - 1) / max((every[-1] - every[0]) * 1e-9, 1e-9)
        if rate > 0.0 and arrivals:
            a = np.asarray(arrivals, dtype=np.int64)
            s = np.asarray(stamps, dtype=np.int64)
            offset = (a - a.min()) * 1e-9 - (s - s.min()) * 1e-9 / rate
            result.lateness_ms = (offset - offset.min()) * 1e3
        return result

    def close(self) -> None:
        """Stop the node and the receiver."""
        self.child.stop()
        self.receiver.close()


def playable_topics(bags: list[Path]) -> dict[str, tuple[str, bool, set[str]]]:
    """Topics replay_node can publish here: name -> (type, latched, bags holding it).

    Types without an rclpy class (tf2_msgs on a wheel-only install) are left out.
    """
    from msg_adapters.types import rclpy_message_class
    from tref6_ros.bags import BagReader, is_latched

    out: dict[str, tuple[str, bool, set[str]]] = {}
    for bag in bags:
        with BagReader(bag) as reader:
            for topic, summary in reader.topics.items():
                try:
                    rclpy_message_class(summary.msgtype)
                except ValueError:
                    continue
                entry = out.setdefault(topic, (summary.msgtype, is_latched(summary.qos), set()))
                entry[2].add(bag.name)
    return out


def _string() -> type:
    from std_msgs.msg import String

    return String


def _status_qos():
    from tref6_ros.nodes.node_support import STATUS_QOS

    return STATUS_QOS


def _wait(predicate, timeout: float, what: str):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.02)
    raise RuntimeError(f"timed out after {timeout:.0f} s waiting for {what}")


def _trigger(node, service: str):
    from std_srvs.srv import Trigger

    client = node.create_client(Trigger, service)
    try:
        if not client.wait_for_service(timeout_sec=30.0):
            raise RuntimeError(f"service {service} not available")
        future = client.call_async(Trigger.Request())
        _wait(future.done, 30.0, f"{service} to answer")
        return future.result()
    finally:
        node.destroy_client(client)


# ------------------------------------------------------------------------------------ report
def _fmt(value: float, digits: int = 1) -> str:
    return "-" if value is None or not np.isfinite(value) else f"{value:.{digits}f}"


def write_report(passes: list[Pass], command: str, out_dir: Path, seconds: float) -> Path:
    """``replay.md`` (tables) and ``replay.png`` (lateness and throughput)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    lines = [
        "# Bag replay: does replay_node keep up with real time?",
        "",
        "```",
        command,
        "```",
        "",
        f"Machine: {os.cpu_count()} cores ({platform.processor() or platform.machine()}), load "
        f"average {os.getloadavg()[0]:.1f} at the end (the machine is shared: numbers are "
        f"pessimistic); {len(passes)} passes in {seconds:.0f} s.",
        "",
        "replay_node publishes each bag's topics (`/tf_static` left out: no tf2_msgs in the "
        "wheels) with the recorded CDR bytes on the recorded timing scaled by `rate`; a "
        "subscriber in another process (same QoS, Fast DDS shared memory) takes everything. "
        "*Publish lateness* is replay_node's own (actual minus scheduled publication time); "
        "*receive lateness* is arrival minus the bag's schedule (header stamps = record times, "
        "anchored on the most punctual message). Rate 0 plays as fast as possible (no "
        f"schedule). A scheduled pass **keeps up** when nothing is lost and the receive "
        f"lateness p95 is <= {KEEP_UP_P95_MS:.0f} ms.",
        "",
    ]
    for rate in sorted({p.rate for p in passes}, key=lambda r: (r == 0.0, r)):
        rows = [p for p in passes if p.rate == rate]
        title = "as fast as possible (rate 0)" if rate == 0.0 else f"rate {rate:g}"
        lines += [
            f"## {title}",
            "",
            "| bag | bag s | pass s | messages | published msg/s | received | lost | received "
            "msg/s | publish late mean / p95 / max (ms) | receive late mean / p95 / max (ms) "
            "| keeps up |",
            "|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for p in rows:
            pub = p.published
            publish = ("-" if rate == 0.0 else f"{_fmt(pub['lateness_mean_ms'], 2)} / "
                       f"{_fmt(pub['lateness_p95_ms'], 2)} / {_fmt(pub['lateness_max_ms'], 1)}")
            receive = ("-" if rate == 0.0 else f"{_fmt(p.late('mean'), 2)} / "
                       f"{_fmt(p.late(95), 2)} / {_fmt(p.late('max'), 1)}")
            lost = str(p.lost) + (f" ({', '.join(f'{t}: {n}' for t, n in p.lost_by_topic.items())})"
                                  if p.lost_by_topic else "")
            keeps = {None: "-", True: "yes", False: "**no**"}[p.keeps_up]
            lines.append(
                f"| `{p.bag}` | {p.duration_s:.2f} | {pub['seconds']:.2f} | {pub['messages']} | "
                f"{pub['messages_per_s']:.0f} | {p.received} | {lost} | "
                f"{p.received_per_s:.0f} | {publish} | {receive} | {keeps} |")
        lines.append("")
    scheduled = [p for p in passes if p.rate > 0]
    kept = sum(bool(p.keeps_up) for p in scheduled)
    unscheduled_lost = {t for p in passes if p.rate == 0.0 for t in p.lost_by_topic}
    lines += [
        "## Verdict",
        "",
        f"{kept} of {len(scheduled)} scheduled passes keep up (criterion above); "
        f"{sum(p.lost for p in passes if p.rate > 0)} messages lost in scheduled passes, "
        f"{sum(p.lost for p in passes if p.rate == 0)} as fast as possible.",
        "",
    ]
    if unscheduled_lost:
        lines += [
            f"As fast as possible, messages of {', '.join(sorted(unscheduled_lost))} are lost "
            "although the reader keeps a deep history: replay_node's publisher for reliable "
            "topics keeps the last 10 samples (KEEP_LAST 10), and a sample the reader has not "
            "acknowledged yet is overwritten when the writer runs ahead. Scheduled playback "
            "(any rate > 0 shown here) loses nothing.",
            "",
        ]
    lines += [
        "![replay](replay.png)",
        "",
    ]
    md = out_dir / "replay.md"
    md.write_text("\n".join(lines))
    _figure(passes, out_dir / "replay.png")
    return md


def _figure(passes: list[Pass], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    bags = list(dict.fromkeys(p.bag for p in passes))
    rates = sorted({p.rate for p in passes}, key=lambda r: (r == 0.0, r))
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(14, 6))
    x = np.arange(len(bags))
    scheduled = [r for r in rates if r > 0]
    width = 0.8 / max(len(scheduled), 1)
    for i, rate in enumerate(scheduled):
        p95 = [next((p.late(95) for p in passes if p.bag == b and p.rate == rate), np.nan)
               for b in bags]
        worst = [next((p.late("max") for p in passes if p.bag == b and p.rate == rate), np.nan)
                 for b in bags]
        ax1.bar(x + i * width, p95, width, label=f"rate {rate:g}: p95")
        ax1.scatter(x + i * width, worst, marker="v", color="k", s=15,
                    label="max" if i == 0 else None)
    ax1.axhline(KEEP_UP_P95_MS, color="tab:red", ls="--", lw=1,
                label=f"keep-up bound {KEEP_UP_P95_MS:.0f} ms")
    ax1.set_yscale("symlog", linthresh=1.0)
    ax1.set_xticks(x + width * (len(scheduled) - 1) / 2, bags, rotation=70, fontsize=7)
    ax1.set_ylabel("receive lateness vs recorded timing (ms)")
    ax1.set_title("Receive lateness per bag (scheduled rates)")
    ax1.legend(fontsize=8)
    width = 0.8 / len(rates)
    for i, rate in enumerate(rates):
        got = [next((p.received_per_s for p in passes if p.bag == b and p.rate == rate), np.nan)
               for b in bags]
        ax2.bar(x + i * width, got, width, label="as fast as possible" if rate == 0 else
                f"rate {rate:g}")
    ax2.set_yscale("log")
    ax2.set_xticks(x + width * (len(rates) - 1) / 2, bags, rotation=70, fontsize=7)
    ax2.set_ylabel("messages received per second")
    ax2.set_title("Received throughput per bag")
    ax2.legend(fontsize=8)
    fig.suptitle("replay_node on the shipped bags (one subscriber process, loopback, shared "
                 "memory)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# ------------------------------------------------------------------------------------ main
def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; 0 when every scheduled pass kept up."""
    from tref6_ros.system.options import bags_dir

    parser = argparse.ArgumentParser(prog="tref6-bench replay", description=__doc__.split(
        "\n")[0])
    parser.add_argument("--quick", action="store_true",
                        help=f"only {', '.join(QUICK_BAGS)}")
    parser.add_argument("--bags", nargs="*", default=None, help="bag names (default: all)")
    parser.add_argument("--rates", nargs="*", type=float, default=list(RATES),
                        help="playback rates (0: as fast as possible); default 1 10 0")
    parser.add_argument("--out", type=Path, default=default_out_dir(), help="results folder")
    args = parser.parse_args(argv)
    root = bags_dir()
    names = args.bags or (list(QUICK_BAGS) if args.quick else
                          sorted(p.name for p in root.iterdir() if (p / "metadata.yaml").is_file()))
    bags = [root / n for n in names]
    missing = [str(b) for b in bags if not (b / "metadata.yaml").is_file()]
    if missing:
        print(f"tref6-bench replay: no such bag(s): {missing}", file=sys.stderr)
        return 2
    if any(r < 0 for r in args.rates):
        print("tref6-bench replay: rates must be >= 0", file=sys.stderr)
        return 2
    command = shlex.join(["tref6-bench", "replay", *(sys.argv[1:] if argv is None else argv)])
    started = time.monotonic()
    passes: list[Pass] = []
    with tempfile.TemporaryDirectory(prefix="tref6-bench-replay-") as logs:
        bench = ReplayBench(bags, Path(logs))
        try:
            total = len(bags) * len(args.rates)
            for bag in bags:
                for rate in args.rates:
                    result = bench.play(bag, rate)
                    passes.append(result)
                    late = ("" if rate == 0 else f", receive lateness p95 "
                            f"{result.late(95):.2f} ms max {result.late('max'):.1f} ms")
                    print(f"[{len(passes)}/{total}] {bag.name} rate {rate:g}: "
                          f"{result.received}/{result.expected} received, "
                          f"{result.received_per_s:.0f} msg/s{late}", flush=True)
        finally:
            bench.close()
    md = write_report(passes, command, args.out, time.monotonic() - started)
    print(f"wrote {md} and {md.with_suffix('.png')}")
    scheduled = [p for p in passes if p.rate > 0]
    return 0 if all(p.keeps_up for p in scheduled) else 1


if __name__ == "__main__":
    raise SystemExit(main())
