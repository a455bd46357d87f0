"""node_support: CallbackGuard (destroy_node waits for running callbacks, then refuses new
ones); StatusReporter (~/status, ~/state, /diagnostics, repeats, secrets, plain numbers)."""

import json
import threading
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from ros_helpers import status_of
from std_msgs.msg import String

from msg_adapters.diagnostics import diagnostic_to_dict
from tref6_ros import secrets
from tref6_ros.nodes.node_support import (
    DEFAULT_QOS,
    LATCHED_QOS,
    STATUS_QOS,
    CallbackGuard,
    RepeatFilter,
    StatusReporter,
    guarded,
    ros_param_args,
)


class _Node:
    def __init__(self) -> None:
        self._guard = CallbackGuard()
        self.calls: list[str] = []

    @guarded
    def on_tick(self, value: str) -> None:
        self.calls.append(value)


def test_close_waits_for_a_running_callback_and_refuses_new_ones():
    guard = CallbackGuard()
    inside, release, finished = threading.Event(), threading.Event(), []

    def long_callback() -> None:
        with guard.running() as running:
            assert running
            inside.set()
            release.wait(5.0)
            finished.append(time.monotonic())

    worker = threading.Thread(target=long_callback)
    worker.start()
    assert inside.wait(5.0)
    threading.Timer(0.3, release.set).start()
    started = time.monotonic()
    assert guard.close(timeout=5.0, grace=0.0)
    closed = time.monotonic()
    worker.join(5.0)
    assert finished and finished[0] <= closed  # close returned only after the callback ended
    assert closed - started >= 0.2
    with guard.running() as running:
        assert not running


def test_close_gives_up_after_its_timeout():
    guard = CallbackGuard()
    stop = threading.Event()

    def stuck() -> None:
        with guard.running():
            stop.wait(5.0)

    worker = threading.Thread(target=stuck)
    worker.start()
    time.sleep(0.05)
    assert not guard.close(timeout=0.1, grace=0.0)
    stop.set()
    worker.join(5.0)


def test_guarded_callbacks_stop_running_once_closed():
    node = _Node()
    node.on_tick("before")
    node._guard.close(timeout=1.0, grace=0.0)
    node.on_tick("after")
    assert node.calls == ["before"]


def test_a_node_process_is_told_from_a_test_runner_or_an_importer():
    from tref6_ros.nodes.stopping import started_as_node

    assert started_as_node(["python", "-m", "tref6_ros.nodes.dmp_node", "--ros-args"])
    assert started_as_node(["python3", "/opt/ws/lib/tref6_ros/record_node"],
                           "/opt/ws/lib/tref6_ros/record_node")
    assert not started_as_node(["python", "-m", "pytest", "-q"], "/usr/bin/pytest")
    assert not started_as_node(["python", "-m", "tref6_ros.nodes.node_support"])
    assert not started_as_node(["python", "-m", "other.nodes.dmp_node"])
    assert not started_as_node(["python", "/usr/bin/tref6-demo"], "/usr/bin/tref6-demo")
    assert not started_as_node()  # this process: a test runner


def test_no_guarded_callback_starts_once_the_process_is_stopping():
    from tref6_ros.nodes.stopping import STOP

    node = _Node()
    node.on_tick("before")
    STOP.set()
    try:
        node.on_tick("stopping")
    finally:
        STOP.clear()
    node.on_tick("after")  # (a test process goes on; a node process would be gone)
    assert node.calls == ["before", "after"]


def test_repeat_filter_counts_repeats_within_the_window():
    repeats = RepeatFilter(window=5.0)
    assert repeats.admit(("warn", "s", "no depth"), 0.0, "r0") == 0
    assert [repeats.admit(("warn", "s", "no depth"), t, f"r{t}") for t in (1.0, 2.0, 4.9)] == [
        None, None, None]
    assert repeats.admit(("warn", "s", "other"), 1.0) == 0  # another message is shown at once
    assert repeats.expired(4.99) == []
    assert repeats.expired(5.0) == [("r4.9", 3)]  # the last repeat, with how many were held
    assert repeats.admit(("warn", "s", "no depth"), 6.0) is None  # window restarted at 5.0
    assert repeats.admit(("warn", "s", "no depth"), 10.0) == 1
    assert repeats.expired(100.0) == [] and repeats.expired(200.0) == []


@pytest.fixture
def reporter(graph):
    import rclpy

    node = rclpy.create_node("reporter_test", context=graph.context)
    status = StatusReporter(node, hardware_id="test-rig", repeat_window=0.6)
    graph.executor.add_node(node)
    yield node, status
    graph.executor.remove_node(node)
    node.destroy_node()
    secrets.forget_all()


def test_status_state_and_diagnostics(graph, reporter):
    node, status = reporter
    key = "sk-reporter-test-0123456789"
    secrets.register(key)
    lines = graph.subscribe("/reporter_test/status", String, STATUS_QOS)
    diagnostics = graph.subscribe("/diagnostics", DiagnosticArray, DEFAULT_QOS)
    time.sleep(1.0)  # discovery
    status.report("info", "idle", f"waiting, origin {[np.float64(-0.8), np.float64(0.25)]}",
                  gain=np.float64(2.5))
    for _ in range(20):  # a warning several times a second: shown once
        status.report("warn", "waiting", "no depth image")
    status.report("error", "error", f"401 Incorrect API key provided: Bearer {key}",
                  last_error=f"echo {key}", counts=[np.int64(3)])
    # The repeats come out once the window has passed, with their count.
    summary = lines.wait_for(lambda m: status_of(m).get("repeated"), timeout=10.0)
    assert summary is not None
    reports = [status_of(m) for m in lines.snapshot()]
    assert [(r["level"], r["message"]) for r in reports] == [
        ("info", "waiting, origin [-0.8, 0.25]"),
        ("warn", "no depth image"),
        ("error", "401 Incorrect API key provided: Bearer [secret]"),
        ("warn", "no depth image"),
    ]
    assert reports[0]["gain"] == 2.5 and reports[3]["repeated"] == 19
    assert reports[2]["last_error"] == "echo [secret]" and reports[2]["counts"] == [3]
    # A late joiner of ~/state gets the current state only: the error, not the first line.
    state = graph.subscribe("/reporter_test/state", String, LATCHED_QOS).wait_for(timeout=10.0)
    assert state is not None and status_of(state)["level"] == "error"
    assert status_of(state)["message"] == "401 Incorrect API key provided: Bearer [secret]"
    assert status.current["message"] == status_of(state)["message"]
    # /diagnostics: one status per node, now and every second.
    assert diagnostics.wait_count(3, timeout=10.0)
    arrays = [m for m in diagnostics.snapshot()
              if m.status and m.status[0].name == "reporter_test"]
    assert len(arrays) >= 3 and all(len(m.status) == 1 for m in arrays)
    levels = [diagnostic_to_dict(m.status[0])["level"] for m in arrays]
    assert levels[0] == "info" and levels[-1] == "error"
    last = diagnostic_to_dict(arrays[-1].status[0])
    assert last["hardware_id"] == "test-rig"
    assert last["message"] == "401 Incorrect API key provided: Bearer [secret]"
    assert last["values"]["state"] == "error"
    assert last["values"]["last_error"] == "echo [secret]"
    assert json.loads(last["values"]["counts"]) == [3]
    everything = [m.data for m in lines.snapshot()] + [state.data] + [
        str(m) for m in diagnostics.snapshot()]
    assert not any(key in text for text in everything)


def test_ros_param_args_types_values_as_ros_parses_them():
    args = ros_param_args({"a": True, "b": 30.0, "c": "", "d": "/x", "e": [1.0, 2.0]})
    assert args == ["-p", "a:=true", "-p", "b:=30.0", "-p", "c:=''", "-p", "d:=/x",
                    "-p", "e:=[1.0,2.0]"]
