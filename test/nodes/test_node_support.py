"""node_support.CallbackGuard: destroy_node waits for running callbacks, then refuses new ones."""

import threading
import time

from tref6_ros.nodes.node_support import CallbackGuard, guarded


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
