"""What every tref6_ros node shares: QoS profiles, declared parameters, status, the main loop.

- :func:`declare_parameters` declares a node's parameters from its schema
  (``config/schema/<node>.yaml``, read by :mod:`tref6_ros.parameters`) with ParameterDescriptors
  (description, range, allowed values), a validation callback (a bad value set at run time is
  refused with a reason, a bad value at start-up stops the node with a clear message) and the
  one post-set callback that keeps the node's parameter dict current.
- :class:`StatusReporter` publishes JSON status lines on ``~/status`` (std_msgs/String,
  :data:`STATUS_QOS`: reliable, the last ten kept for late joiners), the latest one on
  ``~/state`` (depth 1, latched) and as the node's DiagnosticStatus on ``/diagnostics``, and
  mirrors them to the logger; secrets scrubbed, repeats within :data:`REPEAT_WINDOW` s counted.
- :func:`run_node` parses ``--help`` and ``--print-params`` with argparse *before* rclpy is
  initialised (so ``infer_node --help`` needs no ROS graph), passes ``--ros-args`` through, spins a
  MultiThreadedExecutor and, on SIGINT or SIGTERM, shuts down in order and exits 0 within 2 s
  (:mod:`tref6_ros.nodes.stopping`); SIGUSR1 prints every thread's stack.
"""

from __future__ import annotations

import argparse
import contextlib
import faulthandler
import functools
import json
import signal
import sys
import threading
import time
import traceback
from collections.abc import Callable, Iterator, Sequence
from typing import Any, NoReturn

from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
    qos_profile_sensor_data,
)

from tref6_ros.jsonable import jsonable, plain_numbers
from tref6_ros.nodes import stopping
from tref6_ros.parameters import ParamSpec, node_specs, params_file_text
from tref6_ros.secrets import scrub, scrub_value

LATCHED_QOS = QoSProfile(
    depth=1,
    history=HistoryPolicy.KEEP_LAST,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
"""Reliable, transient-local, depth 1: paths, points, frames (late joiners get the last one)."""
STATUS_QOS = QoSProfile(
    depth=10,
    history=HistoryPolicy.KEEP_LAST,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
"""Reliable, transient-local, depth 10: ``~/status`` lines. A burst of reports (grounded, then
waiting for the scene) all reach a subscriber; depth 1 would replace an unacknowledged line;
a late joiner gets the last ten."""
SENSOR_QOS = qos_profile_sensor_data
"""Best-effort, volatile, depth 5: camera streams."""
MATCH_SETTLE = 0.5
"""s a new service client waits after it sees the server, before its first call."""
SPIN_PERIOD = 0.1
"""s, longest a node's spin loop waits before it looks at a stop signal again."""
CALLBACK_WAIT = 1.0
"""s, longest :meth:`CallbackGuard.close` waits for running callbacks (after ``STOP``, long
work gives up within a few ms; a VLM request cannot and is abandoned)."""
DESTROY_WAIT = 1.5
"""s, longest :func:`run_node` waits for ``destroy_node`` before the process exits anyway."""
DEFAULT_QOS = QoSProfile(
    depth=10,
    history=HistoryPolicy.KEEP_LAST,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
"""Reliable, volatile, depth 10: joint states and everything else."""
REPEAT_WINDOW = 5.0
"""s within which a repeated status report is counted, not logged again."""
DIAGNOSTICS_PERIOD = 1.0
"""s between two ``/diagnostics`` (and ``~/state``, if it changed) publications of a node."""


def descriptor(spec: ParamSpec) -> Any:
    """The ParameterDescriptor of ``spec``: description, read-only flag, range, choices."""
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

    constraints = f"one of {', '.join(spec.choices)}" if spec.choices else ""
    desc = ParameterDescriptor(
        description=spec.description,
        read_only=spec.read_only,
        additional_constraints=constraints,
    )
    if spec.min_value is not None or spec.max_value is not None:
        lo = spec.min_value if spec.min_value is not None else -sys.float_info.max
        hi = spec.max_value if spec.max_value is not None else sys.float_info.max
        if spec.type == "int":
            desc.integer_range = [
                IntegerRange(
                    from_value=int(max(lo, -(2**63))), to_value=int(min(hi, 2**63 - 1)), step=0
                )
            ]
        elif spec.type == "double":
            desc.floating_point_range = [
                FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)
            ]
    return desc


def declare_parameters(
    node: Any, schema: str, on_change: Callable[[dict[str, Any]], None] | None = None
) -> dict[str, Any]:
    """Declare the parameters of ``config/schema/<schema>.yaml`` on ``node``; return their values.

    A validation callback refuses a bad value with its reason. The returned dict is kept up to
    date by one post-set callback, which then calls ``on_change`` with the parameters just set
    (name -> value), for a node's own reaction to a change.

    Raises
    ------
    rclpy.exceptions.InvalidParameterValueException
        If a start-up override (``-p``/``--params-file``) is refused.
    """
    specs = node_specs(schema)
    by_name = {s.name: s for s in specs}

    def validate(params: list) -> Any:
        from rcl_interfaces.msg import SetParametersResult

        for p in params:
            spec = by_name.get(p.name)
            if spec is None:
                continue
            reason = spec.reason_to_refuse(p.value)
            if reason:
                reason = scrub(reason)
                node.get_logger().warning(reason)
                return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(validate)
    for spec in specs:
        node.declare_parameter(spec.name, spec.default, descriptor(spec))
    values = {s.name: node.get_parameter(s.name).value for s in specs}

    def update(params: list) -> None:
        changed = {p.name: p.value for p in params}
        values.update(changed)
        if on_change is not None:
            on_change(changed)

    # After the declarations: rclpy calls post-set callbacks for declared parameters too.
    node.add_post_set_parameters_callback(update)
    return values


def outgoing_text(text: Any) -> str:
    """``text`` on its way out of a node (log, topic, service reply): every registered secret
    masked (:func:`tref6_ros.secrets.scrub`), numpy scalars as plain numbers.
    """
    return plain_numbers(scrub(text))


class RepeatFilter:
    """Which reports are shown and which are counted as repeats (ROS-free).

    A report whose key (level, state, message) was shown less than ``window`` s ago is a
    repeat: it is counted, not shown. Once the window has passed, the next report of that key
    is shown with the count (:meth:`admit`), or :meth:`expired` hands the count out on its own
    so that a warning that stopped still says how often it came.
    """

    def __init__(self, window: float = 5.0) -> None:
        self.window = float(window)
        # key -> [time shown, repeats since, the latest repeated report]
        self._seen: dict[tuple, list] = {}

    def admit(self, key: tuple, now: float, report: Any = None) -> int | None:
        """None if ``report`` (key ``key``, at ``now``) is a repeat; else the repeats since the
        key was last shown (0 for a new one).
        """
        entry = self._seen.get(key)
        if entry is not None and now - entry[0] < self.window:
            entry[1] += 1
            entry[2] = report
            return None
        repeats = entry[1] if entry is not None else 0
        self._seen[key] = [now, 0, None]
        return repeats

    def expired(self, now: float) -> list[tuple[Any, int]]:
        """(latest report, repeats) of each key whose window ended with repeats not yet shown;
        keys long unseen are forgotten.
        """
        out = []
        for key, entry in list(self._seen.items()):
            if now - entry[0] < self.window:
                continue
            if entry[1]:
                out.append((entry[2], entry[1]))
                self._seen[key] = [now, 0, None]
            else:
                del self._seen[key]
        return out


class StatusReporter:
    """A node's health: the event stream ``~/status``, the current ``~/state``, ``/diagnostics``.

    Each report is ``{"node", "level", "state", "message", ...extra fields}``; ``level`` is
    ``info``, ``warn`` or ``error``. It is logged and published as JSON (std_msgs/String) on
    ``~/status`` (:data:`STATUS_QOS`, the last ten latched) and on ``~/state``
    (:data:`LATCHED_QOS`: depth 1, so a late joiner or ``ros2 topic echo --once`` gets the
    CURRENT state), and as the node's one DiagnosticStatus on ``/diagnostics``
    (diagnostic_msgs/DiagnosticArray, what rqt_robot_monitor and Foxglove read) on every new
    report and every :data:`DIAGNOSTICS_PERIOD` s.

    Every text is scrubbed of the registered secrets (:func:`tref6_ros.secrets.scrub`) and
    numpy scalars are shown as plain numbers. Repeats of a report (same level, state and message)
    within :data:`REPEAT_WINDOW` s are counted, not logged or sent on ``~/status``: the next
    one shown, or one line once the window has passed, carries ``repeated`` (how many were
    held back). ``~/state`` and ``/diagnostics`` always hold the latest report.
    """

    def __init__(self, node: Any, topic: str = "~/status", hardware_id: str = "",
                 repeat_window: float = REPEAT_WINDOW) -> None:
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
        from std_msgs.msg import String

        self._node = node
        self._string = String
        self._pub = node.create_publisher(String, topic, STATUS_QOS)
        self._state_pub = node.create_publisher(String, "~/state", LATCHED_QOS)
        self._diag_pub = node.create_publisher(DiagnosticArray, "/diagnostics", DEFAULT_QOS)
        self._name = node.get_fully_qualified_name().lstrip("/")
        self._hardware_id = hardware_id or self._name
        self._lock = threading.Lock()
        self._repeats = RepeatFilter(repeat_window)
        self._current: dict[str, Any] | None = None
        self._current_sent = True  # whether ~/state holds the latest report
        node.create_timer(DIAGNOSTICS_PERIOD, self._tick,
                          callback_group=MutuallyExclusiveCallbackGroup())

    @property
    def current(self) -> dict[str, Any] | None:
        """The latest report (as published on ``~/state``), None before the first."""
        with self._lock:
            return None if self._current is None else dict(self._current)

    def report(self, level: str, state: str, message: str, repeat_key: str | None = None,
               **fields: Any) -> None:
        """Log ``message`` at ``level`` and publish the report (no-op once shut down).

        ``repeat_key`` names what makes two reports the same one (default: the message), for a
        message whose numbers change while it says the same thing (a stamp, an age).
        """
        if not self._node.context.ok():
            return
        payload = {
            "node": self._node.get_name(),
            "level": level,
            "state": state,
            "message": outgoing_text(message),
            **scrub_value(jsonable(fields)),
        }
        key = (level, state, payload["message"] if repeat_key is None else repeat_key)
        with self._lock:
            repeats = self._repeats.admit(key, time.monotonic(), payload)
            self._current = payload
            if repeats is None:
                self._current_sent = False
                return
            if repeats:
                payload["repeated"] = repeats
            self._current_sent = False
            self._show(payload)
            self._send_current()

    def _show(self, payload: dict[str, Any]) -> None:
        log = self._node.get_logger()
        text = payload["message"]
        if payload.get("repeated"):
            text += f" (repeated {payload['repeated']} more times)"
        # One call site per severity: rclpy refuses a call site whose severity changes.
        if payload["level"] == "error":
            log.error(text)
        elif payload["level"] == "warn":
            log.warning(text)
        else:
            log.info(text)
        self._publish(self._pub, self._string(data=json.dumps(payload, default=jsonable)))

    def _send_current(self) -> None:
        """Publish the latest report on ``~/state`` (if not sent yet) and ``/diagnostics``;
        called under the lock.
        """
        from msg_adapters.diagnostics import diagnostic_array_msg, report_to_diagnostic

        current = self._current
        if current is None:
            return
        if not self._current_sent:
            self._current_sent = True
            self._publish(self._state_pub,
                          self._string(data=json.dumps(current, default=jsonable)))
        status = report_to_diagnostic(current, self._name, self._hardware_id)
        stamp = self._node.get_clock().now().nanoseconds
        self._publish(self._diag_pub, diagnostic_array_msg([status], stamp))

    def _tick(self) -> None:
        """Every DIAGNOSTICS_PERIOD s: the repeats held back, the current state, diagnostics."""
        if not self._node.context.ok():
            return
        with self._lock:
            for payload, repeats in self._repeats.expired(time.monotonic()):
                self._show({**payload, "repeated": repeats})
            self._send_current()

    def _publish(self, publisher: Any, msg: Any) -> None:
        publish_unless_shut_down(self._node, publisher, msg)


class CallbackGuard:
    """Counts a node's running callbacks so that ``destroy_node`` can wait for them.

    rclpy Jazzy's executor shutdown does not wait for callbacks still running in its threads
    (IK, learning, a VLM request): a publish after ``destroy_node`` raises InvalidHandle in an
    executor task nobody reads. A node wraps its long callbacks in :meth:`running` (or
    :func:`guarded`) and calls :meth:`close` first thing in ``destroy_node``. Once the process
    is stopping (``stopping.STOP``) no new callback runs either.
    """

    def __init__(self) -> None:
        self._changed = threading.Condition()
        self._active = 0
        self._closing = False

    @contextlib.contextmanager
    def running(self) -> Iterator[bool]:
        """Count the enclosed callback; yields False (and counts nothing) once closing."""
        with self._changed:
            running = not (self._closing or stopping.STOP.is_set())
            self._active += running
        if not running:
            yield False
            return
        try:
            yield True
        finally:
            with self._changed:
                self._active -= 1
                self._changed.notify_all()

    def close(self, timeout: float = CALLBACK_WAIT, grace: float = 0.1) -> bool:
        """Refuse new callbacks and wait up to ``timeout`` s for the running ones to end.

        ``grace`` s more let the executor send a service response after its callback
        returned. Returns whether every callback ended in time.
        """
        with self._changed:
            self._closing = True
            ended = self._changed.wait_for(lambda: self._active == 0, timeout)
        time.sleep(grace)
        return bool(ended)


def guarded(callback: Callable[..., None]) -> Callable[..., None]:
    """A topic or timer callback of a node with a ``_guard`` (:class:`CallbackGuard`): it
    runs, counted, unless the node is being destroyed.
    """

    @functools.wraps(callback)
    def wrapper(self: Any, *args: Any) -> None:
        with self._guard.running() as running:
            if running:
                callback(self, *args)

    return wrapper


def wait_for_server(client: Any, timeout: float, just_made: bool) -> bool:
    """Wait up to ``timeout`` s for ``client``'s service (or action server); False if absent.

    A client made just before its call races discovery: the server can take the request
    before it has matched the client's response reader and drop the response ("failed to
    send response (timeout)"). Callers keep one client per service, and a ``just_made`` one
    waits MATCH_SETTLE s more so the server's side of the match catches up.
    """
    wait = getattr(client, "wait_for_service", None) or client.wait_for_server
    if not wait(timeout_sec=timeout):
        return False
    if just_made:
        time.sleep(MATCH_SETTLE)
    return True


def publish_unless_shut_down(node: Any, publisher: Any, msg: Any) -> bool:
    """Publish ``msg``; return False instead of raising when the context was shut down (Ctrl-C).

    For threads other than the executor's, which can race with rclpy's SIGINT handler.
    """
    try:
        publisher.publish(msg)
        return True
    except RuntimeError:  # rclpy's RCLError: "publisher's context is invalid"
        if node.context.ok():
            raise
        return False


class _PrintParams(argparse.Action):
    """``--print-params``: print the node's params file of defaults and exit."""

    def __call__(self, parser: argparse.ArgumentParser, *args: Any) -> None:
        sys.stdout.write(params_file_text(parser.prog))
        parser.exit()


def help_parser(prog: str, description: str, interfaces: str = "") -> argparse.ArgumentParser:
    """An argparse parser whose ``--help`` documents the parameters of ``prog``'s schema and
    its interfaces, with ``--print-params`` to print a params file of the defaults.
    """
    epilog = "parameters (set with --ros-args -p name:=value or --params-file FILE):\n"
    epilog += "\n".join(s.help_line() for s in node_specs(prog))
    if interfaces:
        epilog += "\n\n" + interfaces.strip("\n")
    epilog += (
        "\n\nhealth (every node):\n"
        "  publishes   ~/state  std_msgs/String JSON, the latest status report (depth 1, latched)\n"
        "  publishes   /diagnostics  diagnostic_msgs/DiagnosticArray, this node's status, 1 Hz "
        "and on change"
    )
    epilog += (
        "\n\nROS arguments follow --ros-args, e.g.\n"
        f"  {prog} --print-params > {prog}.yaml  # the defaults, to edit\n"
        f"  {prog} --ros-args --params-file {prog}.yaml -r __ns:=/robot"
    )
    parser = argparse.ArgumentParser(
        prog=prog,
        description=description,
        epilog=epilog,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument(
        "--print-params",
        nargs=0,
        action=_PrintParams,
        help="print a --params-file YAML of the parameters' defaults and exit",
    )
    return parser


def run_node(
    node_factory: Callable[[], Any],
    parser: argparse.ArgumentParser,
    argv: Sequence[str] | None = None,
    num_threads: int = 3,
    executor: str = "multi",
) -> NoReturn:
    """Parse ``--help``, then init rclpy, spin the node until SIGINT or SIGTERM and end the process.

    The stop (:mod:`tref6_ros.nodes.stopping`): a signal before the node spins exits at once;
    once it spins, a signal sets ``STOP``, the loop ends within SPIN_PERIOD s, long work polls
    ``STOP`` and gives up, ``destroy_node`` gets DESTROY_WAIT s (a node's own clean-up, such as
    closing a recording), rclpy shuts down, and the process exits with code 0 without the
    interpreter's teardown: a callback stuck in a request is abandoned, not waited for.
    Repeated signals change nothing. Exit code 2 for a refused start-up parameter, 1 for a
    fault.

    Parameters
    ----------
    node_factory
        Builds the node (after ``rclpy.init``).
    parser
        From :func:`help_parser`; sees only the non-ROS arguments.
    argv
        Full command line including the program name (default ``sys.argv``).
    num_threads
        Threads of the MultiThreadedExecutor.
    executor
        ``"multi"`` (MultiThreadedExecutor: callback groups run concurrently) or ``"single"``
        (SingleThreadedExecutor: several times less overhead per callback, for nodes that take
        high-rate topics and do their long work in their own threads).
    """
    argv = list(sys.argv if argv is None else argv)
    user_args = argv[1 : argv.index("--ros-args")] if "--ros-args" in argv else argv[1:]
    parser.parse_args(user_args)
    stopping.catch_stop_signals()  # already done on import in a node process; not elsewhere

    import rclpy
    from rclpy.exceptions import InvalidParameterValueException, ParameterException
    from rclpy.executors import (
        ExternalShutdownException,
        MultiThreadedExecutor,
        SingleThreadedExecutor,
    )
    from rclpy.signals import SignalHandlerOptions

    # `kill -USR1 <pid>` prints every thread's Python stack: how a hung node tells where it is.
    faulthandler.register(signal.SIGUSR1, all_threads=True)
    # No rclpy signal handlers: they shut the context down under running callbacks (which then
    # fail on destroyed handles) and hand the signal on to Python's default action.
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    node = spinner = None
    code = 0
    try:
        node = node_factory()
        spinner = (
            MultiThreadedExecutor(num_threads=num_threads)
            if executor == "multi"
            else SingleThreadedExecutor()
        )
        spinner.add_node(node)
        stopping.spinning()
        while not stopping.STOP.is_set() and rclpy.ok():
            spinner.spin_once(timeout_sec=SPIN_PERIOD)
    except (InvalidParameterValueException, ParameterException) as exc:
        print(f"{parser.prog}: {exc}", file=sys.stderr)
        code = 2
    except ExternalShutdownException:  # rclpy.shutdown() from elsewhere: a clean stop
        pass
    except Exception:  # noqa: BLE001 - a fault: its traceback, then the same orderly stop
        traceback.print_exc()
        code = 1
    _shut_down(parser.prog, node)
    # `spinner` is still referenced here: its tasks (some failed on the destroyed node's
    # handles) are never garbage-collected into "The following exception was never retrieved".
    stopping.exit_process(code)


def _shut_down(prog: str, node: Any) -> None:
    """Stop long work, destroy ``node`` (at most DESTROY_WAIT s), shut rclpy down."""
    import rclpy

    stopping.STOP.set()
    if node is None:
        rclpy.try_shutdown()
        return
    destroyer = threading.Thread(target=node.destroy_node, name="destroy_node", daemon=True)
    destroyer.start()
    destroyer.join(DESTROY_WAIT)
    if destroyer.is_alive():
        print(f"{prog}: destroy_node still running after {DESTROY_WAIT} s (a callback that "
              "cannot be cancelled): abandoned", file=sys.stderr)
        return
    rclpy.try_shutdown()


def ros_param_args(params: dict[str, Any]) -> list[str]:
    """``-p name:=value`` arguments typed as ROS parses them (floats keep their dot)."""
    out = []
    for name, value in params.items():
        if isinstance(value, bool):
            text = "true" if value else "false"
        elif isinstance(value, float):
            text = repr(value)
        elif isinstance(value, list | tuple):
            text = "[" + ",".join(json.dumps(v) for v in value) + "]"
        elif value == "":
            text = "''"  # YAML's empty string: `name:=` alone does not parse
        else:
            text = str(value)
        out += ["-p", f"{name}:={text}"]
    return out
