"""A stand-in Robotiq 2F-85 behind its gripper action controller (ROS-free).

The knuckle (``robotiq_85_left_knuckle_joint``) moves at a constant ``speed`` towards the
commanded position inside :data:`tref6_ros.robot.execution.KNUCKLE_RANGE` and holds there; a
command out of range is refused with the reason. Nothing is grasped, so it never stalls.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from tref6_ros.robot.execution import knuckle_refusal


@dataclass
class SimulatedGripper:
    """The knuckle's position over time, moving at ``speed`` (rad/s) to the last command."""

    position: float = 0.0  # rad, 0.0 open .. 0.8 closed
    speed: float = 1.0  # rad/s
    _target: float = field(default=0.0, init=False)
    _time: float | None = field(default=None, init=False)

    def __post_init__(self) -> None:
        reason = knuckle_refusal(self.position)
        if reason:
            raise ValueError(reason)
        self._target = self.position

    @property
    def target(self) -> float:
        """The position commanded last (rad)."""
        return self._target

    def command(self, position: float, now: float) -> str:
        """Move towards ``position`` from ``now`` (s); the refusal reason, '' when accepted."""
        reason = knuckle_refusal(position)
        if not reason:
            self.step(now)
            self._target = float(position)
        return reason

    def set(self, position: float) -> None:
        """Put the knuckle at ``position`` at once (a parameter change), holding it there."""
        self.position = self._target = float(position)

    def stop(self, now: float) -> None:
        """Hold where the knuckle is at ``now``."""
        self.step(now)
        self._target = self.position

    def step(self, now: float) -> float:
        """Advance to ``now`` (s); the knuckle position there (rad)."""
        if self._time is not None and now > self._time:
            gap = self._target - self.position
            move = min(abs(gap), self.speed * (now - self._time))
            self.position += float(np.sign(gap)) * move
        self._time = now if self._time is None else max(self._time, now)
        return self.position

    @property
    def reached(self) -> bool:
        """Whether the knuckle is at the commanded position."""
        return abs(self._target - self.position) < 1e-9
