"""Node parameter schemas: the one source of each node parameter (ROS-free).

Each node has ``config/schema/<node>.yaml`` in generate_parameter_library's format: the top key
is the node name; each parameter has ``type`` (bool, int, double, string, string_array,
double_array), ``default_value``, ``description``, optional ``read_only`` and ``validation``
with ``one_of<>: [[...]]``, ``bounds<>: [lo, hi]`` and named validators of
:data:`VALIDATORS` (``absolute_topic: []``). :func:`node_specs` parses a schema into
:class:`ParamSpec` rows, :func:`defaults` gives their values and :func:`params_file_text` the
``--params-file`` YAML that ``setup.py`` installs and ``<node> --print-params`` prints.
``tref6_ros.nodes.node_support`` turns the specs into ROS declarations.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from tref6_ros.config import config_file

TYPES: dict[str, tuple[type, ...]] = {
    "bool": (bool,),
    "int": (int,),
    "double": (float,),
    "string": (str,),
    "string_array": (str,),
    "double_array": (float,),
}
"""Schema type -> Python type of the value (of each element, for arrays)."""
KEYS = {"type", "default_value", "description", "read_only", "validation"}


def _absolute_topic(value: str) -> str | None:
    return None if value.startswith("/") and len(value) > 1 else "must be an absolute topic name"


def _absolute_topic_or_empty(value: str) -> str | None:
    return None if value == "" else _absolute_topic(value)


def _tf_frame_name(value: str) -> str | None:
    return None if value and not value.startswith("/") else "must be a tf frame name"


def _file_name(value: str) -> str | None:
    return None if value and "/" not in value else "must be a non-empty name without '/'"


def _names(kind: str, topics: bool) -> Callable[[Sequence[str]], str | None]:
    """A check of a non-empty list of distinct, well-formed ``kind`` names."""

    def check(value: Sequence[str]) -> str | None:
        names = list(value)
        if not names:
            return f"needs at least one {kind}"
        if len(set(names)) != len(names):
            return f"{kind}s must be distinct"
        for name in names:
            if not name or any(c.isspace() for c in name):
                return f"{kind} {name!r} is empty or contains whitespace"
            if not topics and name.startswith("/"):
                return f"tf frame names have no leading '/', got {name!r}"
        return None

    return check


def _joint_positions(value: Sequence[float]) -> str | None:
    q = list(value)
    if len(q) != 7 or not all(math.isfinite(float(v)) for v in q):
        return f"needs 7 finite joint angles (rad), got {len(q)} values"
    return None


VALIDATORS: dict[str, Callable[[Any], str | None]] = {
    "absolute_topic": _absolute_topic,
    "absolute_topic_or_empty": _absolute_topic_or_empty,
    "tf_frame_name": _tf_frame_name,
    "file_name": _file_name,
    "topic_list": _names("topic", topics=True),
    "frame_name_list": _names("frame name", topics=False),
    "joint_positions": _joint_positions,
}
"""Named validators a schema's ``validation`` may use: value -> reason to refuse, or None."""


@dataclass(frozen=True)
class ParamSpec:
    """One node parameter as its schema declares it.

    Parameters
    ----------
    name, type, default, description
        As declared; ``type`` is a key of :data:`TYPES` and ``default`` has that type.
    choices
        Allowed values (``one_of<>``).
    min_value, max_value
        Inclusive range (``bounds<>``), of the parameter's type; enforced by rclpy.
    read_only
        Settable only at start-up (``-p`` or ``--params-file``).
    validators
        Names of :data:`VALIDATORS` the value must pass.
    """

    name: str
    type: str
    default: Any
    description: str
    choices: tuple[Any, ...] | None = None
    min_value: float | None = None
    max_value: float | None = None
    read_only: bool = False
    validators: tuple[str, ...] = ()

    def reason_to_refuse(self, value: Any) -> str | None:
        """Why ``value`` is not acceptable (None if it is): choices, then the validators."""
        if self.choices is not None and value not in self.choices:
            return f"{self.name}={value!r} refused: must be one of {', '.join(self.choices)}"
        for name in self.validators:
            reason = VALIDATORS[name](value)
            if reason:
                return f"{self.name}={value!r} refused: {reason}"
        return None

    def limits(self) -> str:
        """Choices, range and read-only flag in words, e.g. ``"{a|b}; start-up only"``."""
        extra = []
        if self.choices:
            extra.append("{" + "|".join(self.choices) + "}")
        if self.min_value is not None or self.max_value is not None:
            extra.append(f"range [{self.min_value}, {self.max_value}]")
        if self.read_only:
            extra.append("start-up only")
        return "; ".join(extra)

    def help_line(self) -> str:
        """One line for ``--help``."""
        suffix = f" ({self.limits()})" if self.limits() else ""
        return f"  {self.name} (default {self.default!r}){suffix}: {self.description}"


def schema_path(node: str) -> Path:
    """``config/schema/<node>.yaml``, found as every config file is (:func:`config_file`)."""
    return config_file(f"schema/{node}.yaml")


@functools.cache
def node_specs(node: str) -> tuple[ParamSpec, ...]:
    """The parameters of ``node``, in schema order, from its schema file."""
    return parse_schema(node, yaml.safe_load(schema_path(node).read_text(encoding="utf-8")))


def defaults(node: str) -> dict[str, Any]:
    """Default value of each parameter of ``node``, in schema order."""
    return {s.name: s.default for s in node_specs(node)}


def parse_schema(node: str, data: Any) -> tuple[ParamSpec, ...]:
    """The specs of a parsed schema ``{node: {param: {type, default_value, ...}}}``.

    Raises
    ------
    ValueError
        On a missing node key, an unknown key, type or validator, or a default that does not
        have the declared type or breaks its own validation.
    """
    if not isinstance(data, dict) or not isinstance(data.get(node), dict):
        raise ValueError(f"schema of {node}: expected a mapping under the key {node!r}")
    return tuple(_spec(node, name, entry) for name, entry in data[node].items())


def _spec(node: str, name: str, entry: Any) -> ParamSpec:
    where = f"schema of {node}, parameter {name}"
    if not isinstance(entry, dict) or not {"type", "default_value", "description"} <= set(entry):
        raise ValueError(f"{where}: needs type, default_value and description")
    if set(entry) - KEYS:
        raise ValueError(f"{where}: unknown keys {sorted(set(entry) - KEYS)}")
    kind = entry["type"]
    if kind not in TYPES:
        raise ValueError(f"{where}: unknown type {kind!r} (one of {', '.join(TYPES)})")
    default = _typed(where, kind, entry["default_value"])
    fields: dict[str, Any] = {}
    for rule, args in (entry.get("validation") or {}).items():
        if rule == "one_of<>":
            fields["choices"] = tuple(args[0])
        elif rule == "bounds<>":
            fields["min_value"], fields["max_value"] = (TYPES[kind][0](v) for v in args)
        elif rule in VALIDATORS:
            fields.setdefault("validators", ())
            fields["validators"] += (rule,)
        else:
            raise ValueError(f"{where}: unknown validation {rule!r}")
    spec = ParamSpec(name, kind, default, str(entry["description"]).strip(),
                     read_only=bool(entry.get("read_only", False)), **fields)
    reason = spec.reason_to_refuse(default)
    if reason:
        raise ValueError(f"{where}: default_value {reason}")
    return spec


def _typed(where: str, kind: str, value: Any) -> Any:
    """``value`` as the schema type ``kind`` (an int is accepted for a double)."""
    python = TYPES[kind][0]
    items = value if kind.endswith("_array") else [value]
    if kind.endswith("_array") and not (isinstance(value, list) and value):
        raise ValueError(f"{where}: default_value of a {kind} must be a non-empty list")
    out = []
    for item in items:
        if python is float and isinstance(item, int) and not isinstance(item, bool):
            item = float(item)
        if type(item) is not python:
            raise ValueError(f"{where}: default_value {item!r} is not a {kind}")
        out.append(item)
    return out if kind.endswith("_array") else out[0]


def params_file_text(node: str) -> str:
    """A ``--params-file`` YAML of ``node``'s defaults, each line with its description."""
    lines = [
        f"# Defaults of {node}, generated from config/schema/{node}.yaml. Edit a copy and run",
        f"#   ros2 run tref6_ros {node} --ros-args --params-file {node}.yaml",
        f"{node}:",
        "  ros__parameters:",
    ]
    for spec in node_specs(node):
        limits = f" ({spec.limits()})" if spec.limits() else ""
        lines.append(f"    # {spec.description}{limits}")
        lines.append(f"    {spec.name}: {_flow(spec.default)}")
    return "\n".join(lines) + "\n"


def _flow(value: Any) -> str:
    text = yaml.safe_dump(value, default_flow_style=True, width=10_000).strip()
    return text.removesuffix("...").strip()


def write_params_files(nodes: Sequence[str], out_dir: str | Path) -> list[str]:
    """Write ``<out_dir>/<node>.yaml`` (:func:`params_file_text`) per node; return the paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for node in nodes:
        path = out / f"{node}.yaml"
        path.write_text(params_file_text(node), encoding="utf-8")
        paths.append(str(path))
    return paths
