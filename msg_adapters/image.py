"""sensor_msgs/Image <-> numpy: colour (rgb8, bgr8, rgba8, bgra8, mono8), depth (16UC1, 32FC1).

Depth conventions: 16UC1/mono16 hold millimetres with 0 meaning "no reading" (as the Kinova and
RealSense drivers publish it); 32FC1 holds metres with 0 or NaN meaning "no reading".
``depth_to_metres`` returns float32 metres with NaN wherever there is no reading.
"""

from __future__ import annotations

import sys
from typing import Any

import cv2
import numpy as np

from msg_adapters.header import header_msg
from msg_adapters.types import RCLPY, MessageFactory

# encoding -> (dtype, channels)
ENCODINGS: dict[str, tuple[np.dtype, int]] = {
    "rgb8": (np.dtype(np.uint8), 3),
    "bgr8": (np.dtype(np.uint8), 3),
    "rgba8": (np.dtype(np.uint8), 4),
    "bgra8": (np.dtype(np.uint8), 4),
    "mono8": (np.dtype(np.uint8), 1),
    "8UC1": (np.dtype(np.uint8), 1),
    "8UC3": (np.dtype(np.uint8), 3),
    "mono16": (np.dtype(np.uint16), 1),
    "16UC1": (np.dtype(np.uint16), 1),
    "32FC1": (np.dtype(np.float32), 1),
}
COLOR_ENCODINGS = ("rgb8", "bgr8", "rgba8", "bgra8", "mono8", "8UC1", "8UC3")
DEPTH_ENCODINGS = ("16UC1", "mono16", "32FC1")
_TO_RGB = {
    "bgr8": cv2.COLOR_BGR2RGB,
    "8UC3": cv2.COLOR_BGR2RGB,
    "rgba8": cv2.COLOR_RGBA2RGB,
    "bgra8": cv2.COLOR_BGRA2RGB,
    "mono8": cv2.COLOR_GRAY2RGB,
    "8UC1": cv2.COLOR_GRAY2RGB,
}


def encoding_layout(encoding: str) -> tuple[np.dtype, int]:
    """Return ``(dtype, channels)`` of an image encoding; ValueError if it is not supported."""
    try:
        return ENCODINGS[encoding]
    except KeyError:
        raise ValueError(
            f"unsupported image encoding {encoding!r} (supported: {', '.join(ENCODINGS)})"
        ) from None


def image_to_numpy(msg: Any) -> np.ndarray:
    """Return the pixels of a sensor_msgs/Image as an array in the message's own encoding.

    Returns
    -------
    numpy.ndarray
        (H, W) for single-channel encodings, (H, W, C) otherwise; a copy in native byte order,
        row padding (``step``) removed.

    Raises
    ------
    ValueError
        For an unsupported encoding or a data buffer that disagrees with height/step.
    """
    dtype, channels = encoding_layout(str(msg.encoding))
    height, width, step = int(msg.height), int(msg.width), int(msg.step)
    row_bytes = width * channels * dtype.itemsize
    if height == 0 or width == 0:
        raise ValueError(f"image is empty ({width}x{height})")
    if step < row_bytes:
        raise ValueError(f"image step {step} is smaller than width*channels*bytes = {row_bytes}")
    raw = np.frombuffer(memoryview(msg.data).cast("B"), dtype=np.uint8)
    if raw.size < height * step:
        raise ValueError(
            f"image data has {raw.size} bytes, expected height*step = {height * step} "
            f"({width}x{height} {msg.encoding})"
        )
    rows = raw[: height * step].reshape(height, step)[:, :row_bytes]
    big = bool(msg.is_bigendian)
    pixels = np.ascontiguousarray(rows).view(dtype.newbyteorder(">" if big else "<"))
    pixels = pixels.astype(dtype, copy=True)  # native byte order, detached from the message
    shape = (height, width) if channels == 1 else (height, width, channels)
    return pixels.reshape(shape)


def image_to_rgb(msg: Any) -> np.ndarray:
    """Return a colour sensor_msgs/Image as (H, W, 3) uint8 RGB (bgr8, rgba8, mono8 converted)."""
    encoding = str(msg.encoding)
    if encoding not in COLOR_ENCODINGS:
        raise ValueError(f"image encoding {encoding!r} is not a colour encoding")
    pixels = image_to_numpy(msg)
    code = _TO_RGB.get(encoding)
    return pixels if code is None else cv2.cvtColor(pixels, code)


def depth_to_metres(msg: Any) -> np.ndarray:
    """Return a depth sensor_msgs/Image as (H, W) float32 metres, NaN where there is no reading."""
    encoding = str(msg.encoding)
    if encoding not in DEPTH_ENCODINGS:
        raise ValueError(
            f"image encoding {encoding!r} is not a depth encoding ({', '.join(DEPTH_ENCODINGS)})"
        )
    return depth_array_to_metres(image_to_numpy(msg), encoding)


def depth_array_to_metres(depth: np.ndarray, encoding: str) -> np.ndarray:
    """Convert raw depth (uint16 millimetres or float32 metres) to float32 metres, NaN holes."""
    if encoding in ("16UC1", "mono16"):
        metres = depth.astype(np.float32) * np.float32(1e-3)
        metres[depth == 0] = np.nan
        return metres
    if encoding == "32FC1":
        metres = depth.astype(np.float32, copy=True)
        metres[~np.isfinite(metres) | (metres <= 0)] = np.nan
        return metres
    raise ValueError(f"{encoding!r} is not a depth encoding ({', '.join(DEPTH_ENCODINGS)})")


def metres_to_depth_array(depth_m: np.ndarray, encoding: str = "16UC1") -> np.ndarray:
    """Convert float metres (NaN/<=0 = no reading) to 16UC1 millimetres or 32FC1 metres."""
    depth_m = np.asarray(depth_m, dtype=np.float64)
    if depth_m.ndim != 2:
        raise ValueError(f"depth must be (H, W), got shape {depth_m.shape}")
    valid = np.isfinite(depth_m) & (depth_m > 0)
    if encoding in ("16UC1", "mono16"):
        mm = np.zeros(depth_m.shape, dtype=np.uint16)
        scaled = np.rint(depth_m[valid] * 1000.0)
        if scaled.size and scaled.max() > np.iinfo(np.uint16).max:
            raise ValueError(f"depth {scaled.max() / 1000:.3f} m exceeds 16UC1's 65.535 m")
        mm[valid] = scaled.astype(np.uint16)
        return mm
    if encoding == "32FC1":
        out = np.full(depth_m.shape, np.nan, dtype=np.float32)
        out[valid] = depth_m[valid]
        return out
    raise ValueError(f"{encoding!r} is not a depth encoding ({', '.join(DEPTH_ENCODINGS)})")


def numpy_to_image(
    pixels: np.ndarray,
    encoding: str,
    *,
    frame_id: str = "",
    stamp: float | None = None,
    stamp_ns: int | None = None,
    types: MessageFactory = RCLPY,
) -> Any:
    """Return a sensor_msgs/Image holding ``pixels`` in ``encoding`` (dtype and channels checked).

    Parameters
    ----------
    pixels
        (H, W) or (H, W, C) array whose dtype and channel count match ``encoding``.
    encoding
        One of :data:`ENCODINGS`.
    frame_id, stamp, stamp_ns
        Header fields (stamp in seconds or nanoseconds since epoch).
    types
        Message factory (rclpy by default; ``rosbags_factory()`` for bags).
    """
    dtype, channels = encoding_layout(encoding)
    pixels = np.asarray(pixels)
    got_channels = 1 if pixels.ndim == 2 else (pixels.shape[2] if pixels.ndim == 3 else -1)
    if got_channels != channels:
        raise ValueError(
            f"{encoding} needs {channels} channel(s), got an array of shape {pixels.shape}"
        )
    if pixels.dtype != dtype:
        raise ValueError(f"{encoding} needs dtype {dtype}, got {pixels.dtype}")
    height, width = pixels.shape[:2]
    data = np.ascontiguousarray(pixels).reshape(-1).view(np.uint8)
    return types.new(
        "sensor_msgs/msg/Image",
        header=header_msg(frame_id, stamp, stamp_ns=stamp_ns, types=types),
        height=int(height),
        width=int(width),
        encoding=encoding,
        is_bigendian=int(sys.byteorder == "big" and dtype.itemsize > 1),
        step=int(width * channels * dtype.itemsize),
        data=data,
    )


def depth_to_image(
    depth_m: np.ndarray,
    encoding: str = "16UC1",
    *,
    frame_id: str = "",
    stamp: float | None = None,
    stamp_ns: int | None = None,
    types: MessageFactory = RCLPY,
) -> Any:
    """Return a depth sensor_msgs/Image (16UC1 mm or 32FC1 m) from metres (NaN = no reading)."""
    return numpy_to_image(
        metres_to_depth_array(depth_m, encoding),
        encoding,
        frame_id=frame_id,
        stamp=stamp,
        stamp_ns=stamp_ns,
        types=types,
    )
