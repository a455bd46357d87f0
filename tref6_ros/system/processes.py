"""The whole-system runner's child processes: node processes, their memory, the environment.

:class:`NodeProcess` runs one tref6_ros node as ``python -m tref6_ros.nodes.<module>`` with its
output in a log file; :class:`MemoryMonitor` samples every child's resident memory;
:func:`node_environment` is a child's environment (its ROS_DOMAIN_ID, discovery on loopback,
the Fast DDS profile); :func:`claim_domain_id` chooses a ROS_DOMAIN_ID no other run on this
machine uses.

Imports nothing from ROS at module level, so the tests' conftest can pick the run's domain
before any ROS library loads (the core's tests run without ROS).
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import random
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import IO, Any

from tref6_ros.config import config_file

#: The source checkout (the nodes run with it as their working directory when it exists).
REPO = Path(__file__).resolve().parents[2]


# ============================================================================ domain ids
# Domain ids whose Fast DDS ports (7400 + 250 d ...) stay clear of Linux's ephemeral range.
DOMAIN_IDS = range(1, 102)
_claims: list[IO[str]] = []


def bound_domain_ids() -> set[int]:
    """Domains with a bound Fast DDS port, read from ``/proc/net/udp{,6}`` (empty if unreadable)."""
    used: set[int] = set()
    for table in ("/proc/net/udp", "/proc/net/udp6"):
        try:
            lines = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            port = int(line.split()[1].rsplit(":", 1)[1], 16)
            if port >= 7400:
                used.add((port - 7400) // 250)
    return used


def _lock(domain: int) -> bool:
    """Take this process's claim on ``domain``; False if another process holds it."""
    path = os.path.join(tempfile.gettempdir(), f"tref6_ros_domain_{domain}.lock")
    handle = open(path, "a")  # noqa: SIM115 -- kept open: the lock lasts as long as the process
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        handle.close()
        return False
    _claims.append(handle)
    return True


def claim_domain_id(exclude: Sequence[int] | None = None) -> int:
    """A domain in 1..101 that nobody has bound ports on and no other claimant holds.

    ``exclude`` defaults to this process's own ROS_DOMAIN_ID (a runner's children get a
    domain of their own).

    The claim is an exclusive lock on a file in the temporary directory, held until the
    process exits (its children inherit the domain through the environment): two runs
    started at the same moment, before either has opened a port, still get different
    domains. When every domain is taken, a random unbound one (or any) is returned rather
    than none.
    """
    if exclude is None:
        exclude = [int(os.environ.get("ROS_DOMAIN_ID", "0"))]
    ids = [d for d in DOMAIN_IDS if d not in set(exclude)] or list(DOMAIN_IDS)
    random.SystemRandom().shuffle(ids)
    bound = bound_domain_ids()
    unbound = [d for d in ids if d not in bound]
    for domain in unbound:
        if _lock(domain):
            return domain
    return (unbound or ids)[0]


# ============================================================================ environment
def node_environment(domain_id: int) -> dict[str, str]:
    """A node process's environment: ``domain_id``, discovery on loopback, the DDS profile.

    ``FASTRTPS_DEFAULT_PROFILES_FILE`` is ``config/fastdds_profile.xml`` (a 16 MB shared-memory
    segment: 640x480 frames go through shared memory instead of fragmented UDP); output is
    unbuffered so the logs are complete when a node is killed.
    """
    env = dict(os.environ)
    env.update({
        "ROS_DOMAIN_ID": str(int(domain_id)),
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
        "PYTHONUNBUFFERED": "1",
        "RCUTILS_LOGGING_BUFFERED_STREAM": "0",
        "RCUTILS_COLORIZED_OUTPUT": "0",
    })
    env.pop("ROS_STATIC_PEERS", None)
    profile = fastdds_profile()
    if profile is not None:
        env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(profile)
    return env


@contextlib.contextmanager
def scoped_environ(values: dict[str, str]) -> Iterator[None]:
    """Set environment variables for the duration of a ``with`` block, then restore them."""
    saved = {k: os.environ.get(k) for k in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


def fastdds_profile() -> Path | None:
    """``config/fastdds_profile.xml`` (None when the configuration does not hold it)."""
    try:
        return config_file("fastdds_profile.xml")
    except FileNotFoundError:
        return None


def read_memory_kb(pid: int) -> tuple[int, int, int]:
    """``(VmRSS, VmHWM, RssAnon)`` of a process in kB from ``/proc/<pid>/status`` (0s when gone).

    RssAnon is the process's private memory (heap, arrays); the rest of VmRSS is pages of
    mapped files (the shared libraries), shared between processes and more of them resident
    when the files are fresh in the page cache (just installed).
    """
    values = {"VmRSS:": 0, "VmHWM:": 0, "RssAnon:": 0}
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            key = line.split(maxsplit=1)[0] if line else ""
            if key in values:
                values[key] = int(line.split()[1])
    except (OSError, ValueError, IndexError):
        pass
    return values["VmRSS:"], values["VmHWM:"], values["RssAnon:"]


class NodeProcess:
    """A tref6_ros node run as ``python -m tref6_ros.nodes.<module>``, output in a log file.

    Parameters
    ----------
    name
        Node name (the module's own name, or a remap ``-r __node:=name``).
    module
        Module of ``tref6_ros.nodes``.
    params
        ``-p`` parameters, over the node's own defaults (its schema, config/schema/<module>.yaml).
    log_dir, env
        Where ``<name>.log`` goes; the process environment.
    """

    def __init__(self, name: str, module: str, params: dict[str, Any], log_dir: Path,
                 env: dict[str, str]) -> None:
        from tref6_ros.nodes.node_support import ros_param_args  # imports rclpy

        self.name = name
        cmd = [sys.executable, "-m", f"tref6_ros.nodes.{module}", "--ros-args"]
        if name != module:
            cmd += ["-r", f"__node:={name}"]
        cmd += ros_param_args(params)
        self.command = cmd
        self.log_path = log_dir / f"{name}.log"
        self._log = open(self.log_path, "wb")  # closed in stop()
        self.started = time.monotonic()
        cwd = REPO if REPO.is_dir() else Path.cwd()
        self.proc = subprocess.Popen(cmd, stdout=self._log, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL, env=env, cwd=str(cwd))
        self.pid = self.proc.pid
        self.peak_kb = 0
        self.rss_kb = 0
        self.private_peak_kb = 0

    def alive(self) -> bool:
        """True while the process runs."""
        return self.proc.poll() is None

    def sample_memory(self) -> int:
        """Read the current and peak resident memory; return the current (kB)."""
        if self.alive():
            rss, hwm, anon = read_memory_kb(self.pid)
            self.rss_kb = rss
            self.peak_kb = max(self.peak_kb, hwm, rss)
            self.private_peak_kb = max(self.private_peak_kb, anon)
        else:
            self.rss_kb = 0
        return self.rss_kb

    def tail(self, lines: int = 25) -> str:
        """The last ``lines`` lines of the log."""
        try:
            text = self.log_path.read_text(errors="replace")
        except OSError:
            return ""
        return "\n".join(text.rstrip().splitlines()[-lines:])

    def interrupt(self) -> None:
        """Send SIGINT (Ctrl-C) if it still runs, after a last memory reading."""
        self.sample_memory()
        if self.alive():
            try:
                self.proc.send_signal(signal.SIGINT)
            except ProcessLookupError:
                pass

    def stop(self, timeout: float = 10.0) -> int | None:
        """SIGINT, wait up to ``timeout`` s, then SIGKILL; return the exit code."""
        self.interrupt()
        try:
            self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            try:
                self.proc.wait(5.0)
            except subprocess.TimeoutExpired:
                pass
        self._log.close()
        return self.proc.returncode


class MemoryMonitor:
    """Samples every child's resident memory (and the runner's) twice a second.

    Keeps each process's peak (VmHWM) and the peak of the simultaneous sum.
    """

    def __init__(self, children: dict[str, NodeProcess], period: float = 0.5) -> None:
        self._children = children
        self._period = period
        self._stop = threading.Event()
        self.peak_total_kb = 0
        self.runner_peak_kb = 0
        self._thread = threading.Thread(target=self._run, daemon=True, name="memory")
        self._thread.start()

    def sample(self) -> None:
        """One reading of every process."""
        total = sum(child.sample_memory() for child in list(self._children.values()))
        rss, hwm, _ = read_memory_kb(os.getpid())
        self.runner_peak_kb = max(self.runner_peak_kb, hwm)
        self.peak_total_kb = max(self.peak_total_kb, total + rss)

    def _run(self) -> None:
        while not self._stop.wait(self._period):
            self.sample()

    def close(self) -> None:
        """Stop sampling (after a last reading)."""
        self.sample()
        self._stop.set()
        self._thread.join(2.0)
