"""builtin_interfaces Time/Duration <-> float seconds and integer nanoseconds."""

from __future__ import annotations

import math
from typing import Any

from msg_adapters.types import RCLPY, MessageFactory

_NS = 1_000_000_000


def to_nanoseconds(stamp: Any) -> int:
    """Return a Time or Duration message (fields ``sec``, ``nanosec``) as integer nanoseconds."""
    return int(stamp.sec) * _NS + int(stamp.nanosec)


def to_seconds(stamp: Any) -> float:
    """Return a Time or Duration message (fields ``sec``, ``nanosec``) as float seconds."""
    return int(stamp.sec) + int(stamp.nanosec) * 1e-9


def _split(nanoseconds: int) -> tuple[int, int]:
    sec, nanosec = divmod(int(nanoseconds), _NS)
    return sec, nanosec


def seconds_to_nanoseconds(seconds: float, what: str = "time") -> int:
    """Float seconds to integer ns, splitting off whole seconds first (epoch times keep ns)."""
    if not math.isfinite(seconds):
        raise ValueError(f"{what} must be finite, got {seconds!r}")
    whole = math.floor(seconds)
    return int(whole) * _NS + round((seconds - whole) * _NS)


def time_msg(
    seconds: float | None = None, *, nanoseconds: int | None = None, types: MessageFactory = RCLPY
) -> Any:
    """Return a ``builtin_interfaces/msg/Time`` for ``seconds`` (or ``nanoseconds``) since epoch.

    Raises
    ------
    ValueError
        For a negative or non-finite time (Time cannot be negative).
    """
    ns = nanoseconds if nanoseconds is not None else seconds_to_nanoseconds(seconds or 0.0, "time")
    if ns < 0:
        raise ValueError(f"a ROS Time cannot be negative, got {ns} ns")
    sec, nanosec = _split(ns)
    if sec >= 2**31:
        raise ValueError(f"time {sec} s does not fit builtin_interfaces/Time (int32 seconds)")
    return types.new("builtin_interfaces/msg/Time", sec=sec, nanosec=nanosec)


def duration_msg(
    seconds: float | None = None, *, nanoseconds: int | None = None, types: MessageFactory = RCLPY
) -> Any:
    """Return a ``builtin_interfaces/msg/Duration``; negative values use ROS's floor convention."""
    ns = (
        nanoseconds
        if nanoseconds is not None
        else seconds_to_nanoseconds(seconds or 0.0, "duration")
    )
    sec, nanosec = _split(ns)
    if not -(2**31) <= sec < 2**31:
        raise ValueError(f"duration {sec} s does not fit builtin_interfaces/Duration")
    return types.new("builtin_interfaces/msg/Duration", sec=sec, nanosec=nanosec)
