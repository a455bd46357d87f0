"""Message factories: build ROS messages as rclpy objects or as rosbags typestore objects.

Adapters that *read* messages duck-type on field names, which rclpy and rosbags share. Adapters
that *build* messages take a factory, so one function serves live topics (rclpy classes) and bag
writing (rosbags classes). rclpy classes fill missing fields with defaults; rosbags dataclasses
require every field, so the rosbags factory fills the missing ones from the typestore's field
definitions.
"""

from __future__ import annotations

import array
import importlib
from functools import lru_cache
from typing import Any, Protocol

import numpy as np

_NUMPY_DTYPES = {
    "bool": np.bool_,
    "byte": np.uint8,
    "char": np.uint8,
    "int8": np.int8,
    "uint8": np.uint8,
    "int16": np.int16,
    "uint16": np.uint16,
    "int32": np.int32,
    "uint32": np.uint32,
    "int64": np.int64,
    "uint64": np.uint64,
    "float32": np.float32,
    "float64": np.float64,
}
_ARRAY_TYPECODES = {
    "int8": "b",
    "uint8": "B",
    "int16": "h",
    "uint16": "H",
    "int32": "i",
    "uint32": "I",
    "int64": "q",
    "uint64": "Q",
    "float": "f",
    "double": "d",
}


def normalize_msgtype(msgtype: str) -> str:
    """Return the full ``pkg/msg/Name`` form of a message type name.

    Parameters
    ----------
    msgtype
        ``"sensor_msgs/msg/Image"``, ``"sensor_msgs/Image"`` or ``"sensor_msgs.msg.Image"``.
    """
    parts = msgtype.replace(".", "/").split("/")
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3 or not all(parts):
        raise ValueError(f"malformed message type name {msgtype!r} (expected 'pkg/msg/Name')")
    return "/".join(parts)


def msgtype_of(msg: Any) -> str:
    """Return the ``pkg/msg/Name`` type of an rclpy or rosbags message object."""
    name = getattr(msg, "__msgtype__", None)
    if isinstance(name, str):
        return name
    module = type(msg).__module__.split(".")
    if len(module) >= 2 and module[1] in ("msg", "srv", "action"):
        return f"{module[0]}/{module[1]}/{type(msg).__name__}"
    raise ValueError(f"{type(msg).__name__} is not a ROS message object")


class MessageFactory(Protocol):
    """Builds message objects by type name."""

    def new(self, msgtype: str, **fields: Any) -> Any:
        """Return a ``msgtype`` message with ``fields`` set and every other field at its default."""
        ...


class RclpyFactory:
    """Factory for rclpy message classes (imported from the generated Python packages)."""

    def cls(self, msgtype: str) -> type:
        """Return the rclpy class of ``msgtype`` (``'sensor_msgs/msg/Image'`` -> ``Image``)."""
        return rclpy_message_class(msgtype)

    def new(self, msgtype: str, **fields: Any) -> Any:
        """Return an rclpy ``msgtype`` message; numpy arrays converted to the field's storage."""
        cls = self.cls(msgtype)
        spec = cls.get_fields_and_field_types()
        converted = {}
        for name, value in fields.items():
            if name not in spec:
                raise ValueError(f"{msgtype} has no field {name!r}")
            converted[name] = _to_rclpy_value(spec[name], value)
        return cls(**converted)


def _to_rclpy_value(field_type: str, value: Any) -> Any:
    """Convert numpy arrays to what rclpy's setters take quickly (bytes / array.array)."""
    if not isinstance(value, np.ndarray):
        return value
    if field_type.startswith("sequence<") and field_type.endswith(">"):
        inner = field_type[len("sequence<") : -1].split(",")[0]
        if inner in ("uint8", "octet", "byte"):
            return np.ascontiguousarray(value, dtype=np.uint8).tobytes()
        code = _ARRAY_TYPECODES.get(inner)
        if code is not None:
            out = array.array(code)
            out.frombytes(np.ascontiguousarray(value, dtype=np.dtype(code)).tobytes())
            return out
        return value.tolist()
    return value


@lru_cache(maxsize=256)
def rclpy_message_class(msgtype: str) -> type:
    """Import the rclpy message class named ``msgtype``.

    Raises
    ------
    ValueError
        If the package or the class is not installed.
    """
    pkg, kind, name = normalize_msgtype(msgtype).split("/")
    try:
        module = importlib.import_module(f"{pkg}.{kind}")
    except ImportError as exc:
        raise ValueError(f"message package {pkg!r} for {msgtype!r} is not installed") from exc
    try:
        return getattr(module, name)
    except AttributeError as exc:
        raise ValueError(f"unknown message type {msgtype!r}: {pkg}.{kind} has no {name}") from exc


class RosbagsFactory:
    """Factory for rosbags typestore classes (the objects ``Typestore.deserialize_cdr`` returns)."""

    def __init__(self, typestore: Any) -> None:
        self.typestore = typestore

    def cls(self, msgtype: str) -> type:
        """Return the typestore class of ``msgtype``."""
        full = normalize_msgtype(msgtype)
        try:
            return self.typestore.types[full]
        except KeyError as exc:
            raise ValueError(f"unknown message type {full!r} (not in the typestore)") from exc

    def new(self, msgtype: str, **fields: Any) -> Any:
        """Return a rosbags ``msgtype`` message; missing fields get ROS defaults."""
        full = normalize_msgtype(msgtype)
        cls = self.cls(full)
        _, defs = self.typestore.fielddefs[full]
        names = {name for name, _ in defs}
        unknown = set(fields) - names
        if unknown:
            raise ValueError(f"{full} has no field(s) {sorted(unknown)}")
        values = {}
        for name, desc in defs:
            if name in fields:
                values[name] = self._coerce(desc, fields[name])
            else:
                values[name] = self._default(desc)
        return cls(**values)

    def _default(self, desc: tuple) -> Any:
        kind, detail = desc
        kind = int(kind)
        if kind == 1:  # BASE
            base = detail[0]
            if base in ("string", "wstring"):
                return ""
            if base == "bool":
                return False
            if base in ("float32", "float64"):
                return 0.0
            return 0
        if kind == 2:  # NAME
            return self.new(detail)
        inner, length = detail
        if int(inner[0]) == 1 and inner[1][0] in _NUMPY_DTYPES:
            return np.zeros(length if kind == 3 else 0, dtype=_NUMPY_DTYPES[inner[1][0]])
        if kind == 3:  # ARRAY of strings or messages
            return [self._default(inner) for _ in range(length)]
        return []

    def _coerce(self, desc: tuple, value: Any) -> Any:
        kind, detail = desc
        kind = int(kind)
        if kind in (3, 4):
            inner, length = detail
            if int(inner[0]) == 1 and inner[1][0] in _NUMPY_DTYPES:
                if isinstance(value, bytes | bytearray | memoryview):
                    return np.frombuffer(value, dtype=np.uint8).copy()
                return np.ascontiguousarray(value, dtype=_NUMPY_DTYPES[inner[1][0]])
            return list(value)
        return value


RCLPY = RclpyFactory()
"""The default factory: rclpy message classes."""


def rosbags_factory(typestore: Any | None = None) -> RosbagsFactory:
    """Return a factory over ``typestore`` (default: tref6_ros.bags' Jazzy typestore)."""
    if typestore is None:
        from tref6_ros.bags import jazzy_typestore

        typestore = jazzy_typestore()
    return RosbagsFactory(typestore)
