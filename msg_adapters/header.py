"""std_msgs/Header <-> (stamp in seconds, frame_id)."""

from __future__ import annotations

from typing import Any

from msg_adapters.time import time_msg, to_seconds
from msg_adapters.types import RCLPY, MessageFactory


def header_msg(
    frame_id: str = "",
    stamp: float | None = None,
    *,
    stamp_ns: int | None = None,
    types: MessageFactory = RCLPY,
) -> Any:
    """Return a ``std_msgs/msg/Header`` (``stamp`` seconds since epoch, default zero)."""
    return types.new(
        "std_msgs/msg/Header",
        stamp=time_msg(stamp, nanoseconds=stamp_ns, types=types),
        frame_id=str(frame_id),
    )


def header_fields(header: Any) -> tuple[float, str]:
    """Return ``(stamp seconds, frame_id)`` of a Header message."""
    return to_seconds(header.stamp), str(header.frame_id)
