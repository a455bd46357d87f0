"""sensor_msgs/PointCloud2 <-> (N, 3) numpy points (the x, y, z fields, float32).

Written clouds are unorganised (height 1), dense, little- or big-endian as the machine is, with
three FLOAT32 fields x, y, z (point_step 12). Read clouds may have any further fields, padding,
float64 coordinates, either byte order or rows (height > 1); points with a non-finite
coordinate are dropped.
"""

from __future__ import annotations

import sys
from typing import Any

import numpy as np

from msg_adapters.header import header_msg
from msg_adapters.time import to_nanoseconds
from msg_adapters.types import RCLPY, MessageFactory

#: sensor_msgs/PointField datatypes of coordinates this module reads.
_FLOAT_TYPES = {7: "f4", 8: "f8"}  # FLOAT32, FLOAT64


def points_to_cloud(points: np.ndarray, *, frame_id: str, stamp_ns: int | None = None,
                    types: MessageFactory = RCLPY) -> Any:
    """A PointCloud2 of ``points`` (N, 3) m, x, y, z as FLOAT32.

    Raises
    ------
    ValueError
        When ``points`` is not (N, 3) finite numbers.
    """
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3 or not np.all(np.isfinite(pts)):
        raise ValueError(f"points must be (N, 3) finite numbers, got shape {pts.shape}")
    fields = [types.new("sensor_msgs/msg/PointField", name=name, offset=4 * i, datatype=7,
                        count=1) for i, name in enumerate("xyz")]
    data = np.ascontiguousarray(pts.astype(np.float32)).reshape(-1).view(np.uint8)
    return types.new(
        "sensor_msgs/msg/PointCloud2",
        header=header_msg(frame_id, stamp_ns=stamp_ns, types=types),
        height=1,
        width=len(pts),
        fields=fields,
        is_bigendian=sys.byteorder == "big",
        point_step=12,
        row_step=12 * len(pts),
        data=data,
        is_dense=True,
    )


def cloud_to_points(msg: Any) -> tuple[int, str, np.ndarray]:
    """``(stamp ns, frame_id, points (N, 3) float64)`` of a PointCloud2.

    Raises
    ------
    ValueError
        When x, y or z is missing or not FLOAT32/FLOAT64, or the data is shorter than the
        sizes say.
    """
    fields = {f.name: f for f in msg.fields}
    missing = [name for name in "xyz" if name not in fields]
    if missing:
        raise ValueError(f"PointCloud2 has no field {missing} (fields {sorted(fields)})")
    order = ">" if msg.is_bigendian else "<"
    formats = {}
    for name in "xyz":
        kind = _FLOAT_TYPES.get(int(fields[name].datatype))
        if kind is None:
            raise ValueError(f"PointCloud2 field {name!r} has datatype {fields[name].datatype}, "
                             "expected FLOAT32 (7) or FLOAT64 (8)")
        formats[name] = (order + kind, int(fields[name].offset))
    step, rows, width = int(msg.point_step), int(msg.height), int(msg.width)
    row_step = int(msg.row_step)
    raw = np.frombuffer(memoryview(msg.data).cast("B"), dtype=np.uint8)
    short = raw.size < (rows - 1) * row_step + width * step or row_step < width * step
    if rows * width and short:
        raise ValueError(f"PointCloud2 data has {raw.size} bytes for {rows} x {width} points of "
                         f"{step} bytes (row_step {row_step})")
    dtype = np.dtype({"names": list(formats), "formats": [f for f, _ in formats.values()],
                      "offsets": [o for _, o in formats.values()], "itemsize": step})
    out = np.empty((rows * width, 3))
    for r in range(rows):
        row = np.frombuffer(raw, dtype=dtype, count=width, offset=r * row_step)
        out[r * width:(r + 1) * width] = np.column_stack([row[n] for n in "xyz"])
    out = out[np.all(np.isfinite(out), axis=1)]
    return to_nanoseconds(msg.header.stamp), str(msg.header.frame_id), out


__all__ = ["cloud_to_points", "points_to_cloud"]
