"""One bounded, cancellable planning request, run off the caller's thread (ROS-free).

A :class:`PlanningJob` is what dmp_node plans for one task frame. Its :meth:`~PlanningJob.stop`
predicate (passed to :func:`~tref6_ros.pipeline.motion.plan_motion` as ``stop=``) turns true
when the job is past its deadline (``max_planning_time``), cancelled (a newer frame or skill
superseded it) or the process stops, so the IK gives up between waypoints
(:class:`~tref6_ros.robot.PlanningStopped`) instead of running for a minute.

Who has the last word: the worker may send the motion only after :meth:`~PlanningJob.claim`
succeeded, and a caller that stops waiting (a service answering "timed out") first
calls :meth:`~PlanningJob.abandon`. Exactly one of the two wins, so nothing is sent for
a request whose answer already said it failed.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

RUNNING, CLAIMED, ABANDONED = "running", "claimed", "abandoned"


class PlanningJob:
    """A planning request with a deadline, a cancel and a claim/abandon handshake."""

    def __init__(self, label: str, budget: float, stop: Callable[[], bool] | None = None,
                 **facts: Any) -> None:
        self.label = label
        self.budget = float(budget)
        self.facts = facts  # what the request was for (e.g. the frame's stamp)
        self.started = time.monotonic()
        self.deadline = self.started + self.budget
        self._external = stop
        self._lock = threading.Lock()
        self._state = RUNNING
        self._cancelled = ""
        self._done = threading.Event()
        self._result: Any = None

    def stop(self) -> bool:
        """True once the job must give up (the ``stop=`` predicate of the planner)."""
        return bool(self._cancelled or time.monotonic() > self.deadline
                    or self._state == ABANDONED or (self._external and self._external()))

    def why_stopped(self) -> str:
        """Why :meth:`stop` is true, in words."""
        if self._cancelled:
            return self._cancelled
        if self._state == ABANDONED:
            return "the caller stopped waiting"
        if time.monotonic() > self.deadline:
            return (f"planning took longer than max_planning_time ({self.budget:g} s) and was "
                    "cancelled")
        return "the node is shutting down"

    def cancel(self, reason: str) -> None:
        """Ask the job to give up (it ends at the planner's next ``stop`` check)."""
        with self._lock:
            if self._state == RUNNING:
                self._cancelled = reason

    def claim(self) -> bool:
        """The worker is about to send: True unless the job was abandoned or cancelled."""
        with self._lock:
            if self._state != RUNNING or self._cancelled:
                return False
            self._state = CLAIMED
            return True

    def abandon(self) -> bool:
        """The caller stops waiting: True unless the worker already claimed the job."""
        with self._lock:
            if self._state == CLAIMED:
                return False
            self._state = ABANDONED
            return True

    @property
    def done(self) -> bool:
        """Whether :meth:`finish` was called."""
        return self._done.is_set()

    def finish(self, result: Any) -> None:
        """Store the job's outcome and wake the waiting caller."""
        self._result = result
        self._done.set()

    def wait(self, timeout: float | None) -> Any:
        """The outcome, or None if the job did not finish within ``timeout`` s."""
        return self._result if self._done.wait(timeout) else None

    def outcome(self, margin: float) -> Any:
        """The outcome for a caller that waits ``budget + margin`` s; None if it gives up.

        Giving up abandons the job (it never sends). A job the worker claimed just before is
        sending: waited for ``margin`` s more.
        """
        result = self.wait(self.budget + margin)
        if result is None and self.abandon():
            return None
        return self.wait(margin) if result is None else result

    def elapsed(self) -> float:
        """Seconds since the job started."""
        return time.monotonic() - self.started


def start_job(job: PlanningJob, work: Callable[[PlanningJob], Any]) -> threading.Thread:
    """Run ``work(job)`` on a daemon thread; its return value (or exception) finishes the job."""

    def run() -> None:
        try:
            result = work(job)
        except BaseException as exc:  # noqa: BLE001 - the waiting caller must be told
            result = exc
        job.finish(result)

    thread = threading.Thread(target=run, name=f"plan-{job.label}", daemon=True)
    thread.start()
    return thread
