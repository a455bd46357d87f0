"""RViz markers (visualization_msgs/Marker, MarkerArray) for the core's task frames.

A frame is drawn as three ARROW markers from its origin along its x (red), y (green) and z
(blue) axes, plus a TEXT_VIEW_FACING label above the origin. Arrows are given by their two end
points in the parent frame (``points[0]`` tail, ``points[1]`` tip), so ``scale.x`` is the shaft
diameter, ``scale.y`` the head diameter and ``scale.z`` the head length. Markers carry a zero
stamp (RViz then uses the latest transform of the parent frame) and no lifetime (they stay).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from msg_adapters.header import header_msg
from msg_adapters.path import pose_msg
from msg_adapters.types import RCLPY, MessageFactory

AXIS_COLORS: tuple[tuple[float, float, float, float], ...] = (
    (1.0, 0.0, 0.0, 1.0),
    (0.0, 1.0, 0.0, 1.0),
    (0.0, 0.0, 1.0, 1.0),
)
"""RGBA of the x, y, z axis arrows (the RViz convention: x red, y green, z blue)."""
LABEL_COLOR = (1.0, 1.0, 1.0, 1.0)
ARROW = 0  # visualization_msgs/Marker.ARROW
TEXT_VIEW_FACING = 9  # visualization_msgs/Marker.TEXT_VIEW_FACING
ADD = 0  # visualization_msgs/Marker.ADD
LABEL_ID = 3
"""Marker id of the label; the arrows are ids 0, 1, 2 (x, y, z) in the frame's namespace."""


def _point(types: MessageFactory, p: np.ndarray) -> Any:
    return types.new("geometry_msgs/msg/Point", x=float(p[0]), y=float(p[1]), z=float(p[2]))


def _color(types: MessageFactory, rgba: Sequence[float]) -> Any:
    r, g, b, a = (float(c) for c in rgba)
    return types.new("std_msgs/msg/ColorRGBA", r=r, g=g, b=b, a=a)


def _positive(value: float, name: str) -> float:
    value = float(value)
    if not np.isfinite(value) or value <= 0.0:
        raise ValueError(f"{name} must be a positive length in metres, got {value!r}")
    return value


def frame_markers(
    frame: Any,
    *,
    namespace: str,
    label: str | None = None,
    axis_length: float = 0.1,
    shaft_diameter: float = 0.008,
    text_height: float = 0.025,
    types: MessageFactory = RCLPY,
) -> list[Any]:
    """Return the four Markers (x, y, z arrows and a label) that draw a ``TaskFrame``.

    Parameters
    ----------
    frame
        A ``tref6_ros.frames.TaskFrame``; markers are in its parent frame (``frame.frame_id``).
    namespace
        Marker namespace (``ns``), one per frame so frames replace only their own markers.
    label
        Text shown above the origin (default: ``namespace``).
    axis_length, shaft_diameter, text_height
        Arrow length, arrow shaft diameter and label height, metres.
    types
        Message factory (rclpy by default).

    Raises
    ------
    ValueError
        If a size is not a positive finite number.
    """
    length = _positive(axis_length, "axis_length")
    shaft = _positive(shaft_diameter, "shaft_diameter")
    height = _positive(text_height, "text_height")
    origin = np.asarray(frame.origin, dtype=np.float64)
    header = header_msg(frame.frame_id, stamp_ns=0, types=types)
    identity = pose_msg(np.zeros(3), types=types)
    markers = []
    for axis in range(3):
        tip = origin + length * np.asarray(frame.rotation, dtype=np.float64)[:, axis]
        markers.append(
            types.new(
                "visualization_msgs/msg/Marker",
                header=header,
                ns=str(namespace),
                id=axis,
                type=ARROW,
                action=ADD,
                pose=identity,
                scale=types.new("geometry_msgs/msg/Vector3", x=shaft, y=2.0 * shaft, z=3.0 * shaft),
                color=_color(types, AXIS_COLORS[axis]),
                points=[_point(types, origin), _point(types, tip)],
            )
        )
    text_at = origin + np.array([0.0, 0.0, length + height])
    markers.append(
        types.new(
            "visualization_msgs/msg/Marker",
            header=header,
            ns=str(namespace),
            id=LABEL_ID,
            type=TEXT_VIEW_FACING,
            action=ADD,
            pose=pose_msg(text_at, types=types),
            scale=types.new("geometry_msgs/msg/Vector3", x=0.0, y=0.0, z=height),
            color=_color(types, LABEL_COLOR),
            text=str(namespace if label is None else label),
        )
    )
    return markers


def marker_array_msg(markers: Sequence[Any], *, types: MessageFactory = RCLPY) -> Any:
    """Return a MarkerArray of ``markers``."""
    return types.new("visualization_msgs/msg/MarkerArray", markers=list(markers))


def marker_arrow_ends(marker: Any) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(tail (3,), tip (3,))`` of an ARROW marker given by two points."""
    points = list(marker.points)
    if int(marker.type) != ARROW or len(points) != 2:
        raise ValueError(f"marker {marker.ns}/{marker.id} is not a two-point ARROW")
    tail, tip = (np.array([p.x, p.y, p.z], dtype=np.float64) for p in points)
    return tail, tip
