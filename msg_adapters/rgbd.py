"""One RGB-D frame from its three messages, whichever transport carried the images.

A colour image arrives as sensor_msgs/Image (``/camera/color/image_raw``) or as
sensor_msgs/CompressedImage (``.../compressed``); a depth image as sensor_msgs/Image (16UC1
millimetres or 32FC1 metres) or as a ``compressedDepth`` CompressedImage. The functions here
tell the two apart by their fields (a CompressedImage has ``format``, an Image ``encoding``),
so rclpy messages and rosbags objects take the same path, and :func:`rgbd_from_msgs` checks
that colour, depth and CameraInfo describe one aligned frame before anything uses them.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from msg_adapters.camera_info import CameraInfoFields, camera_info_fields
from msg_adapters.compressed import compressed_depth_to_metres, compressed_to_rgb, parse_format
from msg_adapters.image import COLOR_ENCODINGS, DEPTH_ENCODINGS, depth_to_metres, image_to_rgb


class RGBDMessages(NamedTuple):
    """An RGB-D frame decoded from messages: colour, depth (aligned) and the CameraInfo fields."""

    rgb: np.ndarray  # (H, W, 3) uint8
    depth: np.ndarray  # (H, W) float32 metres, NaN = no reading
    info: CameraInfoFields


def is_compressed(msg: Any) -> bool:
    """True for a sensor_msgs/CompressedImage, False for a sensor_msgs/Image."""
    return hasattr(msg, "format") and not hasattr(msg, "encoding")


def colour_problem(msg: Any) -> str | None:
    """Why ``msg`` cannot be a colour image (checked without decoding), or None if it can be."""
    if is_compressed(msg):
        try:
            encoding, _, is_depth = parse_format(msg.format)
        except ValueError as exc:
            return str(exc)
        if is_depth or encoding in DEPTH_ENCODINGS:
            return f"CompressedImage format {msg.format!r} holds depth, not colour"
        return None
    encoding = str(msg.encoding)
    if encoding not in COLOR_ENCODINGS:
        return (
            f"image encoding {encoding!r} is not a colour encoding "
            f"({', '.join(COLOR_ENCODINGS)})"
        )
    return None


def depth_problem(msg: Any) -> str | None:
    """Why ``msg`` cannot be a depth image (checked without decoding), or None if it can be."""
    if is_compressed(msg):
        try:
            encoding, _, is_depth = parse_format(msg.format)
        except ValueError as exc:
            return str(exc)
        if not is_depth:
            return f"CompressedImage format {msg.format!r} is not compressedDepth"
        if encoding not in (None, *DEPTH_ENCODINGS):
            return f"compressedDepth encoding {encoding!r} is not 16UC1 or 32FC1"
        return None
    encoding = str(msg.encoding)
    if encoding not in DEPTH_ENCODINGS:
        return (
            f"image encoding {encoding!r} is not a depth encoding ({', '.join(DEPTH_ENCODINGS)}: "
            "16UC1 millimetres or 32FC1 metres)"
        )
    return None


def rgb_from_msg(msg: Any) -> np.ndarray:
    """(H, W, 3) uint8 RGB of a colour Image or CompressedImage."""
    problem = colour_problem(msg)
    if problem:
        raise ValueError(problem)
    return compressed_to_rgb(msg) if is_compressed(msg) else image_to_rgb(msg)


def depth_from_msg(msg: Any) -> np.ndarray:
    """(H, W) float32 metres (NaN = no reading) of a depth Image or compressedDepth image."""
    problem = depth_problem(msg)
    if problem:
        raise ValueError(problem)
    return compressed_depth_to_metres(msg) if is_compressed(msg) else depth_to_metres(msg)


def rgbd_from_msgs(colour: Any, depth: Any, info: Any) -> RGBDMessages:
    """Decode one RGB-D frame and check that its three messages agree.

    The depth image must be aligned to the colour image (registered: same size, same optical
    frame, as RealSense's ``align_depth`` or the Kinova vision module's ``depth_registered``
    give it); the colour CameraInfo then describes both.

    Raises
    ------
    ValueError
        Naming the problem: an encoding that is not colour / depth, a corrupt image, a
        CameraInfo without calibration, a colour image whose size disagrees with the
        CameraInfo, or a depth image of another size than the colour image.
    """
    try:
        rgb = rgb_from_msg(colour)
    except ValueError as exc:
        raise ValueError(f"colour image unusable: {exc}") from None
    try:
        metres = depth_from_msg(depth)
    except ValueError as exc:
        raise ValueError(f"depth image unusable: {exc}") from None
    fields = camera_info_fields(info)
    height, width = rgb.shape[:2]
    if (width, height) != (fields.width, fields.height):
        raise ValueError(
            f"colour image is {width}x{height} but its camera_info says "
            f"{fields.width}x{fields.height}: the intrinsics do not belong to this image"
        )
    if metres.shape != (height, width):
        raise ValueError(
            f"depth image is {metres.shape[1]}x{metres.shape[0]}, colour {width}x{height}: "
            "depth must be aligned to the colour image (registered depth, e.g. RealSense "
            "align_depth or /camera/depth_registered/image_rect)"
        )
    return RGBDMessages(rgb, metres, fields)
