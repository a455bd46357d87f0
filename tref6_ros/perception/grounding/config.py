"""Grounding configuration: sections of ``config/grounding.yaml`` and checked construction.

Files are found and read by the package-wide :mod:`tref6_ros.config`.
"""

from __future__ import annotations

import copy
import inspect
from collections.abc import Callable
from typing import Any

from tref6_ros.config import load_yaml

__all__ = ["build", "load_yaml", "merged", "section"]

def merged(defaults: dict[str, Any], overrides: dict[str, Any] | None) -> dict[str, Any]:
    """Deep copy of ``defaults`` with ``overrides`` merged in (nested dicts merged key by key)."""
    out = copy.deepcopy(defaults)
    for key, value in (overrides or {}).items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = merged(out[key], value)
        else:
            out[key] = value
    return out


def section(name: str, overrides: dict[str, Any] | None = None) -> dict[str, Any]:
    """One top-level section of ``config/grounding.yaml`` with ``overrides`` merged in."""
    data = load_yaml("grounding.yaml")
    if name not in data:
        raise ValueError(f"grounding.yaml has no section {name!r}")
    return merged(data[name], overrides)


def build(cls: Callable[..., Any], params: dict[str, Any], what: str) -> Any:
    """``cls(**params)``, rejecting parameters its constructor does not take by name."""
    accepted = inspect.signature(cls).parameters
    unknown = sorted(set(params) - set(accepted))
    if unknown:
        known = sorted(k for k, p in accepted.items() if p.kind is not p.VAR_KEYWORD)
        raise ValueError(f"unknown {what} parameters {unknown}; known: {known}")
    return cls(**params)
