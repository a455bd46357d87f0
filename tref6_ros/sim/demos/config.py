"""The demonstrations' and bags' settings, ``config/demos.yaml``."""

from __future__ import annotations

from pathlib import Path

from tref6_ros.config import load_yaml

__all__ = ["load_demo_config", "number"]

_SECTIONS = ("rates", "timing", "tremor", "start", "peg", "door", "wiping", "bags", "gripper")


def load_demo_config(path: str | Path | None = None) -> dict:
    """A copy of the demos configuration (``config/demos.yaml`` unless ``path`` is given)."""
    cfg = load_yaml(path if path else "demos.yaml")
    missing = [s for s in _SECTIONS if s not in cfg]
    if missing:
        raise ValueError(f"{path or 'demos.yaml'} lacks section(s) {missing}")
    return cfg


def number(section: dict, key: str, name: str, minimum: float = 0.0) -> float:
    """``section[key]`` as a finite float >= ``minimum``, with a clear error otherwise."""
    try:
        value = float(section[key])
    except KeyError:
        raise ValueError(f"demos config {name!r} lacks {key!r}") from None
    except (TypeError, ValueError):
        raise ValueError(
            f"demos config {name}.{key} must be a number, got {section[key]!r}") from None
    if not value >= minimum or value == float("inf"):
        raise ValueError(f"demos config {name}.{key} must be finite and >= {minimum}, got {value}")
    return value
