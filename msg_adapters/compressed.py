"""sensor_msgs/CompressedImage <-> numpy, as image_transport's compressed plugins write them.

Colour (``compressed`` transport): ``format`` is ``"<encoding>; jpeg compressed bgr8"`` or
``"<encoding>; png compressed <...>"``; the data is a JPEG/PNG file (decoded with OpenCV).
Depth (``compressedDepth`` transport): ``format`` is ``"16UC1; compressedDepth png"`` (or 32FC1);
the data is a 12-byte ConfigHeader (int32 format, float32 depthParam[2], little-endian) followed
by a PNG. 16UC1 depth is stored as is; 32FC1 depth is stored as quantised inverse depth
``q = A / z + B`` and decoded as ``z = A / (q - B)``, with ``q = 0`` meaning no reading.
"""

from __future__ import annotations

import struct
from typing import Any

import cv2
import numpy as np

from msg_adapters.header import header_msg
from msg_adapters.image import depth_array_to_metres, encoding_layout, metres_to_depth_array
from msg_adapters.types import RCLPY, MessageFactory

_CONFIG_HEADER = struct.Struct("<iff")
_INV_DEPTH = 0


def _data_bytes(msg: Any) -> np.ndarray:
    data = np.frombuffer(memoryview(msg.data).cast("B"), dtype=np.uint8)
    if data.size == 0:
        raise ValueError("compressed image has no data")
    return data


def parse_format(fmt: str) -> tuple[str | None, str, bool]:
    """Split a CompressedImage ``format`` into (original encoding or None, codec, is_depth).

    ``codec`` is ``"jpeg"`` or ``"png"``; ``is_depth`` is True for compressedDepth.
    """
    text = str(fmt).strip()
    encoding, _, rest = text.partition(";") if ";" in text else ("", "", text)
    encoding = encoding.strip() or None
    rest = rest.strip().lower()
    is_depth = "compresseddepth" in rest
    if is_depth:
        codec = rest.replace("compresseddepth", "").strip() or "png"
    elif "jpeg" in rest or "jpg" in rest:
        codec = "jpeg"
    elif "png" in rest:
        codec = "png"
    else:
        raise ValueError(f"unsupported CompressedImage format {fmt!r} (expected jpeg or png)")
    if codec != "png" and is_depth:
        raise ValueError(f"unsupported compressedDepth codec {codec!r} (only png is supported)")
    return encoding, codec, is_depth


def _imdecode(buffer: np.ndarray, what: str) -> np.ndarray:
    pixels = cv2.imdecode(buffer, cv2.IMREAD_UNCHANGED)
    if pixels is None:
        raise ValueError(f"could not decode the {what} data ({buffer.size} bytes): corrupt image")
    return pixels


def compressed_to_numpy(msg: Any) -> tuple[np.ndarray, str]:
    """Decode a CompressedImage (colour or compressedDepth) to ``(pixels, encoding)``.

    Returns
    -------
    pixels, encoding
        Colour images in their original encoding's channel order (rgb8 -> RGB, bgr8 -> BGR,
        mono8 -> (H, W)); 16UC1 depth as uint16 millimetres; 32FC1 depth as float32 metres
        with NaN for no reading.
    """
    encoding, _, is_depth = parse_format(msg.format)
    data = _data_bytes(msg)
    if is_depth:
        return _decode_depth(data, encoding or "16UC1")
    pixels = _imdecode(data, "compressed image")
    if pixels.ndim == 2:
        return pixels, encoding or ("mono16" if pixels.dtype == np.uint16 else "mono8")
    if pixels.shape[2] == 4:
        pixels = cv2.cvtColor(pixels, cv2.COLOR_BGRA2BGR)
    if encoding in ("rgb8", "rgba8"):
        return cv2.cvtColor(pixels, cv2.COLOR_BGR2RGB), "rgb8"
    if encoding in ("mono8", "8UC1"):
        return cv2.cvtColor(pixels, cv2.COLOR_BGR2GRAY), encoding
    return pixels, "bgr8"


def compressed_to_rgb(msg: Any) -> np.ndarray:
    """Decode a colour CompressedImage to (H, W, 3) uint8 RGB."""
    pixels, encoding = compressed_to_numpy(msg)
    if encoding in ("16UC1", "32FC1", "mono16"):
        raise ValueError(f"CompressedImage holds depth ({encoding}), not colour")
    if pixels.ndim == 2:
        return cv2.cvtColor(pixels, cv2.COLOR_GRAY2RGB)
    return pixels if encoding == "rgb8" else cv2.cvtColor(pixels, cv2.COLOR_BGR2RGB)


def compressed_depth_to_metres(msg: Any) -> np.ndarray:
    """Decode a compressedDepth CompressedImage to (H, W) float32 metres, NaN for no reading."""
    pixels, encoding = compressed_to_numpy(msg)
    if encoding not in ("16UC1", "mono16", "32FC1"):
        raise ValueError(f"CompressedImage holds {encoding}, not depth")
    return depth_array_to_metres(pixels, encoding)


def _decode_depth(data: np.ndarray, encoding: str) -> tuple[np.ndarray, str]:
    if data.size <= _CONFIG_HEADER.size:
        raise ValueError(f"compressedDepth data too short ({data.size} bytes)")
    _, quant_a, quant_b = _CONFIG_HEADER.unpack(data[: _CONFIG_HEADER.size].tobytes())
    pixels = _imdecode(data[_CONFIG_HEADER.size :], "compressedDepth PNG")
    if pixels.dtype != np.uint16 or pixels.ndim != 2:
        raise ValueError(f"compressedDepth PNG must be 16-bit single channel, got {pixels.dtype}")
    if encoding == "32FC1":
        metres = np.full(pixels.shape, np.nan, dtype=np.float32)
        valid = pixels > 0
        metres[valid] = np.float32(quant_a) / (
            pixels[valid].astype(np.float32) - np.float32(quant_b)
        )
        return metres, "32FC1"
    if encoding not in ("16UC1", "mono16"):
        raise ValueError(f"unsupported compressedDepth encoding {encoding!r}")
    return pixels, encoding


def numpy_to_compressed(
    pixels: np.ndarray,
    encoding: str,
    codec: str = "jpeg",
    *,
    quality: int = 90,
    frame_id: str = "",
    stamp: float | None = None,
    stamp_ns: int | None = None,
    types: MessageFactory = RCLPY,
) -> Any:
    """Encode a colour image (rgb8, bgr8 or mono8 array) into a CompressedImage (jpeg or png)."""
    dtype, channels = encoding_layout(encoding)
    pixels = np.asarray(pixels)
    if encoding not in ("rgb8", "bgr8", "mono8") or pixels.dtype != dtype:
        raise ValueError(
            f"compressed colour needs rgb8/bgr8/mono8 uint8, got {encoding} {pixels.dtype}"
        )
    if (channels == 1) != (pixels.ndim == 2) or (channels == 3 and pixels.shape[-1] != 3):
        raise ValueError(f"{encoding} needs {channels} channel(s), got shape {pixels.shape}")
    if codec not in ("jpeg", "png"):
        raise ValueError(f"codec must be 'jpeg' or 'png', got {codec!r}")
    bgr = cv2.cvtColor(pixels, cv2.COLOR_RGB2BGR) if encoding == "rgb8" else pixels
    params = [cv2.IMWRITE_JPEG_QUALITY, int(quality)] if codec == "jpeg" else []
    ok, buffer = cv2.imencode(".jpg" if codec == "jpeg" else ".png", bgr, params)
    if not ok:
        raise ValueError(f"OpenCV could not encode the image as {codec}")
    coded = "mono8" if channels == 1 else "bgr8"
    return types.new(
        "sensor_msgs/msg/CompressedImage",
        header=header_msg(frame_id, stamp, stamp_ns=stamp_ns, types=types),
        format=f"{encoding}; {codec} compressed {coded}",
        data=buffer.reshape(-1),
    )


def depth_to_compressed(
    depth_m: np.ndarray,
    encoding: str = "16UC1",
    *,
    depth_max: float = 10.0,
    depth_quantization: float = 100.0,
    frame_id: str = "",
    stamp: float | None = None,
    stamp_ns: int | None = None,
    types: MessageFactory = RCLPY,
) -> Any:
    """Encode float metres (NaN = no reading) as a compressedDepth PNG CompressedImage.

    ``16UC1`` stores millimetres losslessly (readings beyond ``depth_max`` dropped, as the
    transport does); ``32FC1`` stores quantised inverse depth with ``depth_quantization``.
    """
    depth_m = np.asarray(depth_m, dtype=np.float64)
    if encoding in ("16UC1", "mono16"):
        raw = metres_to_depth_array(np.where(depth_m > depth_max, np.nan, depth_m), encoding)
        quant_a = quant_b = 0.0
    elif encoding == "32FC1":
        if depth_m.ndim != 2:
            raise ValueError(f"depth must be (H, W), got shape {depth_m.shape}")
        quant_a = depth_quantization * (depth_quantization + 1.0)
        quant_b = 1.0 - quant_a / depth_max
        valid = np.isfinite(depth_m) & (depth_m > 0) & (depth_m < depth_max)
        raw = np.zeros(depth_m.shape, dtype=np.uint16)
        raw[valid] = np.clip(quant_a / depth_m[valid] + quant_b, 1, 65535).astype(np.uint16)
    else:
        raise ValueError(f"compressedDepth needs 16UC1 or 32FC1, got {encoding!r}")
    ok, buffer = cv2.imencode(".png", raw)
    if not ok:
        raise ValueError("OpenCV could not encode the depth image as PNG")
    header = _CONFIG_HEADER.pack(_INV_DEPTH, quant_a, quant_b)
    data = np.concatenate([np.frombuffer(header, dtype=np.uint8), buffer.reshape(-1)])
    return types.new(
        "sensor_msgs/msg/CompressedImage",
        header=header_msg(frame_id, stamp, stamp_ns=stamp_ns, types=types),
        format=f"{encoding}; compressedDepth png",
        data=data,
    )
