"""Whether a task frame may be executed now: at most once, only when fresh, never overlapping.

:class:`ExecutionGate` holds dmp_node's rules for a task frame (identified by its header
stamp, the time of its grounding, ROS clock nanoseconds):

- at most once: a frame whose motion was sent is never sent again (dry runs send nothing and
  neither count nor are refused as repeats);
- fresh: its stamp is at most ``max_frame_age`` s old (and not that far in the future: the
  clocks of the grounding machine and this one disagree);
- grounded after the skill: a new frame is executed on its own (``auto_execute``) only when it
  was grounded after the skill was learned, or loaded at start-up. A frame grounded before
  (one that waited for a skill, or the latched frame of an earlier run that a restarted node
  receives again) needs a new grounding or an explicit ``~/execute``.

:class:`MotionWatch` tells whether the arm moves from its measured joint states (the
``/joint_states`` path; the action path asks the action client), and for
:data:`START_LATENCY` s after a trajectory was sent (before the arm is seen to move): the
speed of each joint, from
the message's velocities or from differences of its positions, against a threshold that is
the larger of :data:`SPEED_FLOOR` and :data:`NOISE_SIGMAS` times that joint's speed noise,
measured on the recent samples (robust scale of sample-to-sample speed changes, which a
smooth motion hardly has and sensor noise has at every sample).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np

NS = 1_000_000_000
#: rad/s: below this a joint counts as still whatever the noise (1 % of the Gen3's limits).
SPEED_FLOOR = 0.012
#: A joint moves when its recent mean speed exceeds this many noise standard deviations.
NOISE_SIGMAS = 4.0
#: Samples the noise is measured on, and samples averaged for the current speed.
NOISE_WINDOW = 20
SPEED_SAMPLES = 3
#: 1 / Phi^-1(3/4): median absolute value to standard deviation of a normal distribution.
MAD_TO_SIGMA = 1.4826
#: s after a trajectory was sent during which the arm counts as moving even if not seen to.
START_LATENCY = 0.5


@dataclass
class ExecutionGate:
    """The at-most-once and freshness rules of task frames (see the module docstring)."""

    _armed_ns: int | None = None
    _armed_by: str = ""
    _executed: dict[int, int] = field(default_factory=dict)

    def arm(self, now_ns: int, by: str) -> None:
        """A skill became usable at ``now_ns`` (``by``: "learned", "loaded at start-up")."""
        self._armed_ns, self._armed_by = int(now_ns), by

    def executed(self, stamp_ns: int, now_ns: int) -> None:
        """The motion for the frame stamped ``stamp_ns`` was sent at ``now_ns``."""
        self._executed[int(stamp_ns)] = int(now_ns)

    def was_executed(self, stamp_ns: int) -> bool:
        """Whether a motion for the frame stamped ``stamp_ns`` was sent."""
        return int(stamp_ns) in self._executed

    def refusal(self, stamp_ns: int, now_ns: int, *, max_age: float, explicit: bool,
                sending: bool) -> str:
        """Why the frame stamped ``stamp_ns`` may not be executed now; '' when it may.

        ``max_age``: ``max_frame_age`` (s); ``explicit``: an ``~/execute`` call (it may
        execute a frame grounded before the skill); ``sending``: the motion would be sent
        (not a dry run).
        """
        stamp_ns, now_ns = int(stamp_ns), int(now_ns)
        if sending and stamp_ns in self._executed:
            ago = (now_ns - self._executed[stamp_ns]) / NS
            return (f"the task frame stamped {stamp_ns} ns was already executed {ago:.1f} s ago "
                    "(at most once per frame): ground the scene again for a new motion")
        if stamp_ns <= 0:
            return "the task frame is unstamped: its age is unknown (ground_node stamps it)"
        age = (now_ns - stamp_ns) / NS
        if age > max_age:
            return (f"the task frame is {age:.1f} s old (max_frame_age {max_age:g} s): the "
                    "scene may have changed, ground it again")
        if -age > max_age:
            return (f"the task frame is stamped {-age:.1f} s in the future (more than "
                    f"max_frame_age {max_age:g} s): the clocks disagree")
        if not explicit and self._armed_ns is not None and stamp_ns < self._armed_ns:
            before = (self._armed_ns - stamp_ns) / NS
            return (f"the task frame was grounded {before:.1f} s before the skill was "
                    f"{self._armed_by} (a frame that waited for a skill, or the latched frame "
                    "of an earlier run): not executed on its own; ground the scene again or "
                    "call ~/execute")
        return ""


class MotionWatch:
    """Whether the arm moves, from its measured joint states (see the module docstring)."""

    def __init__(self, names: tuple[str, ...] = (), window: int = NOISE_WINDOW) -> None:
        self.names = tuple(names)
        self._sent = -np.inf  # time.monotonic() of the last trajectory sent
        self._samples: deque[tuple[float, np.ndarray, np.ndarray | None]] = deque(
            maxlen=max(window, SPEED_SAMPLES + 2))

    def add(self, t: float, positions: np.ndarray, velocities: np.ndarray | None) -> None:
        """One joint state at time ``t`` (s): positions (rad), velocities (rad/s) or None."""
        positions = np.asarray(positions, dtype=float)
        if velocities is not None:
            velocities = np.asarray(velocities, dtype=float)
            if velocities.shape != positions.shape or not np.all(np.isfinite(velocities)):
                velocities = None
        if self._samples and t <= self._samples[-1][0]:
            return  # a repeated or reordered message adds nothing
        self._samples.append((float(t), positions, velocities))

    def sent(self, now: float) -> None:
        """A trajectory was sent at ``now`` (``time.monotonic()``)."""
        self._sent = now

    def busy(self, now: float) -> str:
        """:meth:`moving`, or that a trajectory was sent less than START_LATENCY s before."""
        moving = self.moving()
        if moving or now - self._sent >= START_LATENCY:
            return moving
        return (f"a trajectory was sent {now - self._sent:.2f} s ago (the arm may not be seen "
                "moving yet)")

    def speeds(self) -> np.ndarray:
        """Joint speeds (n, joints) of the kept samples: measured, or position differences."""
        samples = list(self._samples)
        if all(v is not None for _, _, v in samples):
            return np.array([v for _, _, v in samples])
        if len(samples) < 2:
            return np.zeros((0, len(samples[0][1]) if samples else 0))
        t = np.array([s[0] for s in samples])
        q = np.array([s[1] for s in samples])
        return np.diff(q, axis=0) / np.diff(t)[:, None]

    def moving(self) -> str:
        """Which joint moves and how fast, in words; '' when the arm is still (or unknown)."""
        v = self.speeds()
        if len(v) < SPEED_SAMPLES:
            return ""
        current = np.abs(v[-SPEED_SAMPLES:].mean(axis=0))
        noise = np.zeros(v.shape[1])
        if len(v) > SPEED_SAMPLES + 1:
            noise = MAD_TO_SIGMA * np.median(np.abs(np.diff(v, axis=0)), axis=0) / np.sqrt(2.0)
        threshold = np.maximum(SPEED_FLOOR, NOISE_SIGMAS * noise / np.sqrt(SPEED_SAMPLES))
        over = np.flatnonzero(current > threshold)
        if not over.size:
            return ""
        j = int(over[np.argmax(current[over] / threshold[over])])
        name = self.names[j] if j < len(self.names) else f"joint {j}"
        return (f"the arm is moving ({name} at {current[j]:.3f} rad/s; still is below "
                f"{threshold[j]:.3f} rad/s)")
