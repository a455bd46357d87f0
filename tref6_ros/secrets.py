"""Secret values (API keys) that must never leave a node: a registry and :func:`scrub`.

Whoever reads a secret registers its VALUE (:func:`register`, e.g. the VLM backend when it
takes the key from its environment variable); every string a node logs, publishes or returns
then goes through :func:`scrub`, which replaces each registered value by :data:`MASK`. The
value is matched itself, not its variable's name, so an endpoint that echoes the key in an
error body ("Incorrect API key provided: sk-...") cannot carry it into a log, a status line or
a service reply. ROS-free: the VLM client scrubs its exception texts at the source, the ROS
shell (node_support.StatusReporter, service replies) once more on the way out.
"""

from __future__ import annotations

import threading
from typing import Any
from urllib.parse import quote

__all__ = ["MASK", "MIN_LENGTH", "forget_all", "register", "scrub", "scrub_value"]

MASK = "[secret]"
"""What a secret's value is replaced by."""
MIN_LENGTH = 4
"""Values shorter than this are not registered: scrubbing "x" would garble every text (a
local server that checks no key accepts any non-empty value)."""

_lock = threading.Lock()
_values: tuple[str, ...] = ()


def register(value: str | None) -> None:
    """Scrub ``value`` (and its URL-encoded form) from every text from now on.

    Empty values and values shorter than :data:`MIN_LENGTH` characters are ignored.
    """
    global _values
    value = (value or "").strip()
    if len(value) < MIN_LENGTH:
        return
    forms = {value, quote(value, safe="")}
    with _lock:
        # Longest first: a key that contains another registered key is masked whole.
        _values = tuple(sorted(set(_values) | forms, key=len, reverse=True))


def forget_all() -> None:
    """Drop every registered value (for tests)."""
    global _values
    with _lock:
        _values = ()


def scrub(text: Any) -> str:
    """``text`` as a string with every registered secret value replaced by :data:`MASK`."""
    text = str(text)
    for value in _values:
        if value in text:
            text = text.replace(value, MASK)
    return text


def scrub_value(value: Any) -> Any:
    """``value`` with :func:`scrub` applied to every string inside (mappings, lists, tuples).

    Mapping keys are scrubbed too; other values are returned as they are.
    """
    if not _values:
        return value
    if isinstance(value, str):
        return scrub(value)
    if isinstance(value, dict):
        return {scrub_value(k): scrub_value(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [scrub_value(v) for v in value]
    return value
