"""diagnostic_msgs DiagnosticStatus / DiagnosticArray <-> a node's status report (a dict).

A status report is what node_support.StatusReporter publishes as JSON on ``~/status``:
``{"node", "level", "state", "message", ...fields}`` with ``level`` ``info``, ``warn`` or
``error``. On ``/diagnostics`` it becomes one DiagnosticStatus: the level as OK / WARN / ERROR,
the message, and every other field as a key-value pair of plain strings (numbers as Python
prints them, lists and mappings as JSON), which rqt_robot_monitor and Foxglove show as they are.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from typing import Any

from msg_adapters.time import time_msg
from tref6_ros.jsonable import jsonable

LEVELS = {"info": 0, "warn": 1, "error": 2}
"""Report level -> DiagnosticStatus level (OK, WARN, ERROR; STALE = 3 is not used)."""
_NAMES = {v: k for k, v in LEVELS.items()}


def _text(value: Any) -> str:
    value = jsonable(value)
    if isinstance(value, str):
        return value
    if value is None:
        return ""
    if isinstance(value, bool | int | float):
        return str(value)
    return json.dumps(value)


def report_to_diagnostic(report: Mapping[str, Any], name: str, hardware_id: str = "") -> Any:
    """The DiagnosticStatus of ``report`` (a status dict), named ``name``.

    ``level``, ``message`` and ``node`` go to their own fields (the level as OK/WARN/ERROR,
    an unknown level as ERROR); every other field, ``state`` first, becomes a KeyValue.
    """
    from diagnostic_msgs.msg import DiagnosticStatus, KeyValue

    level = LEVELS.get(str(report.get("level", "")), LEVELS["error"])
    values = [KeyValue(key=str(k), value=_text(v)) for k, v in report.items()
              if k not in ("level", "message", "node")]
    return DiagnosticStatus(
        level=bytes([level]),
        name=str(name),
        message=str(report.get("message", "")),
        hardware_id=str(hardware_id),
        values=values,
    )


def diagnostic_array_msg(statuses: Iterable[Any], stamp_ns: int = 0) -> Any:
    """A DiagnosticArray of ``statuses`` (DiagnosticStatus messages) stamped ``stamp_ns``."""
    from diagnostic_msgs.msg import DiagnosticArray
    from std_msgs.msg import Header

    return DiagnosticArray(header=Header(stamp=time_msg(nanoseconds=stamp_ns)),
                           status=list(statuses))


def diagnostic_to_dict(status: Any) -> dict[str, Any]:
    """A DiagnosticStatus as ``{"name", "hardware_id", "level", "message", "values"}``.

    ``level`` is the report level (``info``, ``warn``, ``error``, or ``stale``); ``values`` the
    key-value pairs as a dict of strings.
    """
    raw = status.level
    level = raw[0] if isinstance(raw, bytes | bytearray) else int(raw)
    return {
        "name": str(status.name),
        "hardware_id": str(status.hardware_id),
        "level": _NAMES.get(level, "stale"),
        "message": str(status.message),
        "values": {str(kv.key): str(kv.value) for kv in status.values},
    }


__all__ = ["LEVELS", "diagnostic_array_msg", "diagnostic_to_dict", "report_to_diagnostic"]
