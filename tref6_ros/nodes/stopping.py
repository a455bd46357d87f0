"""How a node process stops: SIGINT or SIGTERM at any moment, however often, exits 0 at once.

``ros2 launch`` sends every node SIGINT twice on Ctrl-C (the terminal's to the process group,
then its own, 20-300 ms apart), and SIGTERM if a node is slow. So:

- :func:`catch_stop_signals` runs first thing in a node process (``tref6_ros.nodes`` calls it
  on import when :func:`started_as_node`): before :func:`spinning`, a signal ends the process
  at once with exit code 0 (nothing to clean up yet; the imports alone take seconds). Only a
  signal in the interpreter's own start-up, before any tref6_ros code runs (about 0.15 s),
  still meets Python's defaults.
- Once the node spins, a signal only sets :data:`STOP`: the spin loop of
  :func:`~tref6_ros.nodes.node_support.run_node` shuts the node down in order and long work
  polls :data:`STOP` (``stop=STOP.is_set``) to give up. Repeated signals change nothing.
- :func:`exit_process` ends the process without the interpreter's teardown: no wait for a
  thread stuck in a request, no window in which Python has restored the default SIGINT action
  (which made a second SIGINT kill the process with -2), no executor task garbage-collected
  into "The following exception was never retrieved".
"""

from __future__ import annotations

import os
import signal
import sys
import threading
from pathlib import Path
from typing import Any, NoReturn

STOP = threading.Event()
"""Set by the first SIGINT or SIGTERM once the node spins: the process is stopping."""
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
_spinning = threading.Event()


def _on_signal(signum: int, frame: Any) -> None:
    if not _spinning.is_set():
        exit_process(0)
    STOP.set()


def catch_stop_signals() -> None:
    """Handle SIGINT and SIGTERM as this module says (idempotent)."""
    for signum in STOP_SIGNALS:
        signal.signal(signum, _on_signal)


def spinning() -> None:
    """From now on a stop signal sets :data:`STOP` instead of ending the process at once."""
    _spinning.set()


def started_as_node(orig_argv: list[str] | None = None, script: str | None = None) -> bool:
    """Whether this process runs a tref6_ros node as its program.

    ``python -m tref6_ros.nodes.<x>_node`` (``orig_argv``, default ``sys.orig_argv``) or a
    console script named after a node (``ros2 run tref6_ros <x>_node``; ``script``, default
    ``sys.argv[0]``); never a test runner or a program that imports a node's module.
    """
    here = Path(__file__).parent
    orig_argv = list(sys.orig_argv if orig_argv is None else orig_argv)
    if "-m" in orig_argv[:-1]:
        package, _, name = orig_argv[orig_argv.index("-m") + 1].rpartition(".")
        return package == __package__ and _is_node(here, name)
    return _is_node(here, Path(sys.argv[0] if script is None else script).name)


def _is_node(folder: Path, name: str) -> bool:
    return name.endswith("_node") and (folder / f"{name}.py").is_file()


def exit_process(code: int) -> NoReturn:
    """Flush Python's and C's output streams, then end the process with ``code`` at once."""
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (AttributeError, OSError, ValueError):
            pass
    try:
        import ctypes  # here: the module is imported first thing in a node process

        ctypes.CDLL(None).fflush(None)  # rcutils logs through C stdio
    except (OSError, AttributeError):
        pass
    os._exit(code)
