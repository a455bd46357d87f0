"""The last few live camera messages, and the set of colour, depth and camera_info that belong
together (paired by header stamp).

ROS-free: the messages are opaque payloads, each kept with its arrival time (monotonic s) and
its header stamp (ns); ground_node fills the buffer from its subscriptions.
"""

from __future__ import annotations

import threading
from collections import deque
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Received:
    """A message, when it arrived (monotonic s) and its header stamp (ns)."""

    msg: Any
    arrival: float
    stamp_ns: int


class Incomplete(ValueError):
    """No complete RGB-D frame yet; ``missing`` names what is lacking."""

    def __init__(self, missing: list[str], reason: str) -> None:
        self.missing = missing
        super().__init__(reason)


class FrameBuffer:
    """The last few live colour, depth and camera_info messages; picks a matching set.

    A set is the newest colour image that arrived after ``colour_after`` with the depth image
    and the camera_info closest to it in stamp (within ``tolerance_ns``) that arrived after
    ``others_after``. When the newest colour image has no partners yet, an older one is taken
    only if it arrived at most ``FRESH_S`` before the newest (depth may lag colour a little;
    an older set is stale). A zero stamp matches any stamp (the stream is not stamped).
    """

    KINDS = ("colour", "depth", "info")
    FRESH_S = 0.5

    def __init__(self, size: int = 10) -> None:
        self._streams = {k: deque(maxlen=size) for k in self.KINDS}
        self._lock = threading.Lock()

    def add(self, kind: str, item: Received) -> None:
        """Keep ``item`` as the newest message of ``kind``."""
        with self._lock:
            self._streams[kind].append(item)

    def pick(
        self, colour_after: float, others_after: float, tolerance_ns: int
    ) -> tuple[Received, Received, Received]:
        """The newest complete (colour, depth, info) set; :class:`Incomplete` if there is none."""
        with self._lock:
            colours = [c for c in self._streams["colour"] if c.arrival > colour_after]
            depths = [d for d in self._streams["depth"] if d.arrival > others_after]
            infos = [i for i in self._streams["info"] if i.arrival > others_after]
        missing = [
            name
            for name, items in (("colour image", colours), ("depth image", depths),
                                ("camera_info", infos))
            if not items
        ]
        if missing:
            raise Incomplete(missing, f"no new {', '.join(missing)} received")
        fresh = [c for c in colours if c.arrival >= colours[-1].arrival - self.FRESH_S]
        for colour in reversed(fresh):
            depth = closest(depths, colour.stamp_ns, tolerance_ns)
            info = closest(infos, colour.stamp_ns, tolerance_ns)
            if depth is not None and info is not None:
                return colour, depth, info
        newest = colours[-1]
        lacking = [
            name
            for name, items in (("depth image", depths), ("camera_info", infos))
            if closest(items, newest.stamp_ns, tolerance_ns) is None
        ]
        raise Incomplete(
            lacking,
            f"no {' or '.join(lacking)} within {tolerance_ns * 1e-9:.3f} s of the newest colour "
            f"image's stamp {newest.stamp_ns * 1e-9:.3f} s",
        )


def closest(items: list[Received], stamp_ns: int, tolerance_ns: int) -> Received | None:
    """The item nearest ``stamp_ns`` within ``tolerance_ns`` (zero stamps match anything)."""
    best, best_gap = None, None
    for item in items:
        gap = 0 if (item.stamp_ns == 0 or stamp_ns == 0) else abs(item.stamp_ns - stamp_ns)
        if gap <= tolerance_ns and (best_gap is None or gap <= best_gap):
            best, best_gap = item, gap
    return best


__all__ = ["FrameBuffer", "Incomplete", "Received", "closest"]
