"""Depth image encodings of ROS: ``16UC1`` (millimetres, 0 = no reading) and ``32FC1`` (metres).

Inside the core every depth image is float32 metres with NaN for "no reading"; these functions
convert at the boundary (messages, bags, files).
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "ENCODINGS",
    "decode_depth",
    "depth_from_16uc1",
    "depth_from_32fc1",
    "depth_to_16uc1",
    "depth_to_32fc1",
    "encode_depth",
    "noise_at_one_metre",
    "to_metres",
]

#: The depth encodings of ``sensor_msgs/Image`` handled here.
ENCODINGS = ("16UC1", "32FC1")


def _check_image(depth: np.ndarray, name: str) -> np.ndarray:
    depth = np.asarray(depth)
    if depth.ndim != 2:
        raise ValueError(f"{name} must be a 2-D (H, W) image, got shape {depth.shape}")
    return depth


def depth_from_16uc1(depth_mm: np.ndarray) -> np.ndarray:
    """16UC1 millimetres to float32 metres; 0 (no reading) becomes NaN."""
    depth_mm = _check_image(depth_mm, "16UC1 depth")
    if depth_mm.dtype != np.uint16:
        raise ValueError(f"16UC1 depth must be uint16, got {depth_mm.dtype}")
    out = depth_mm.astype(np.float32) / np.float32(1000.0)
    out[depth_mm == 0] = np.nan
    return out


def depth_to_16uc1(depth_m: np.ndarray) -> np.ndarray:
    """Float metres to 16UC1 millimetres (rounded to the nearest mm).

    NaN, infinite, values that round to 0 mm and values beyond 65.535 m (not representable)
    become 0 = no reading.
    Negative depths are a bug upstream and raise ``ValueError``.
    """
    depth_m = _check_image(depth_m, "depth")
    if not np.issubdtype(depth_m.dtype, np.floating):
        raise ValueError(f"depth in metres must be floating point, got {depth_m.dtype}")
    d = depth_m.astype(np.float64)
    finite = np.isfinite(d)
    if np.any(d[finite] < 0):
        raise ValueError("depth image has negative values; depth must be >= 0 metres")
    mm = np.where(finite, np.rint(d * 1000.0), 0.0)
    ok = (mm >= 1) & (mm <= np.iinfo(np.uint16).max)
    out = np.zeros(d.shape, dtype=np.uint16)
    out[ok] = mm[ok].astype(np.uint16)
    return out


def depth_from_32fc1(depth_m: np.ndarray) -> np.ndarray:
    """32FC1 metres to the core's float32 metres: 0, inf and negative values become NaN.

    Drivers differ on how they mark missing readings in 32FC1 (NaN, 0 or inf); all of them
    mean "no reading".
    """
    depth_m = _check_image(depth_m, "32FC1 depth")
    if not np.issubdtype(depth_m.dtype, np.floating):
        raise ValueError(f"32FC1 depth must be floating point, got {depth_m.dtype}")
    out = depth_m.astype(np.float32, copy=True)
    with np.errstate(invalid="ignore"):
        out[~(np.isfinite(out) & (out > 0))] = np.nan
    return out


def depth_to_32fc1(depth_m: np.ndarray) -> np.ndarray:
    """Float metres to 32FC1 (float32, NaN = no reading); 0 and inf become NaN."""
    return depth_from_32fc1(depth_m)


def to_metres(depth: np.ndarray) -> np.ndarray:
    """Either encoding to float32 metres with NaN, chosen by dtype (uint16 = millimetres)."""
    depth = np.asarray(depth)
    if depth.dtype == np.uint16:
        return depth_from_16uc1(depth)
    if np.issubdtype(depth.dtype, np.floating):
        return depth_from_32fc1(depth)
    raise ValueError(
        f"depth must be uint16 millimetres (16UC1) or float metres (32FC1), got {depth.dtype}"
    )


def decode_depth(data: np.ndarray, encoding: str) -> np.ndarray:
    """Image payload in a ROS depth encoding to float32 metres with NaN."""
    if encoding == "16UC1" or encoding == "mono16":
        return depth_from_16uc1(data)
    if encoding == "32FC1":
        return depth_from_32fc1(data)
    raise ValueError(f"unsupported depth encoding {encoding!r}; handled: {ENCODINGS}")


def encode_depth(depth_m: np.ndarray, encoding: str) -> np.ndarray:
    """Float metres to the array of a ROS depth encoding (``16UC1`` or ``32FC1``)."""
    if encoding == "16UC1":
        return depth_to_16uc1(depth_m)
    if encoding == "32FC1":
        return depth_to_32fc1(depth_m)
    raise ValueError(f"unsupported depth encoding {encoding!r}; handled: {ENCODINGS}")


def noise_at_one_metre(depth_m: np.ndarray) -> float:
    """Robust estimate of a depth image's noise (m), scaled to 1 m by range squared.

    Stereo depth noise grows with the square of range, so each pixel's noise is divided by
    max(1, z^2) (the rule every depth tolerance of grounding follows). The estimate is the
    median absolute three-point second difference along rows and columns over pixels with
    three readings: on smooth surfaces it is noise alone (variance 6 sigma^2), and depth
    edges, a minority of pixels, do not move a median. NaN when fewer than 100 such triples.
    """
    depth = np.asarray(_check_image(depth_m, "depth"), dtype=np.float32)
    scale = np.maximum(np.float32(1.0), np.nan_to_num(depth * depth, nan=1.0))
    rows = (depth[:, 2:] - 2 * depth[:, 1:-1] + depth[:, :-2]) / scale[:, 1:-1]
    cols = (depth[2:, :] - 2 * depth[1:-1, :] + depth[:-2, :]) / scale[1:-1, :]
    second = np.abs(np.concatenate([rows[np.isfinite(rows)], cols[np.isfinite(cols)]]))
    if second.size < 100:
        return float("nan")
    return float(1.4826 * np.median(second) / np.sqrt(6.0))
