"""What ground_node keeps of its inputs, ROS-free.

- :class:`FrameBuffer`: the last few live camera messages, and the set of colour, depth and
  camera_info that belong together (paired by header stamp).
- :class:`LatestInputs`: the latest message of each demonstration input, what is still
  missing, and whether they settled (none changed for a while).
- :class:`SceneSchedule`: when a new scene is grounded, and which camera frames count as new.

The messages are opaque payloads, each kept with its arrival time (monotonic s) and its header
stamp (ns); the node fills these from its subscriptions.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np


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

    def wait_pick(self, colour_after: float, others_after: float, tolerance_ns: int,
                  timeout: float, poll: float = 0.05) -> tuple[Received, Received, Received]:
        """:meth:`pick`, trying every ``poll`` s for up to ``timeout`` s.

        Raises :class:`Incomplete` (that of the last try) at the deadline.
        """
        deadline = time.monotonic() + timeout
        while True:
            try:
                return self.pick(colour_after, others_after, tolerance_ns)
            except Incomplete:
                if time.monotonic() >= deadline:
                    raise
            time.sleep(poll)


def closest(items: list[Received], stamp_ns: int, tolerance_ns: int) -> Received | None:
    """The item nearest ``stamp_ns`` within ``tolerance_ns`` (zero stamps match anything)."""
    best, best_gap = None, None
    for item in items:
        gap = 0 if (item.stamp_ns == 0 or stamp_ns == 0) else abs(item.stamp_ns - stamp_ns)
        if gap <= tolerance_ns and (best_gap is None or gap <= best_gap):
            best, best_gap = item, gap
    return best


class LatestInputs:
    """The latest message of each named input and the time (monotonic s) of the last change.

    ``"point"`` and ``"path"`` are the influence point and the demonstration path: the point
    belongs to the path when their header stamps agree (infer_node stamps it so).
    """

    def __init__(self) -> None:
        self._items: dict[str, Received] = {}
        self._changed = 0.0  # 0: nothing new since the last settled()
        self._lock = threading.Lock()

    def set(self, key: str, item: Received | None, now: float) -> None:
        """Keep ``item`` as the latest ``key`` (``None`` forgets it); either way a change."""
        with self._lock:
            if item is None:
                self._items.pop(key, None)
            else:
                self._items[key] = item
            self._changed = now

    def items(self) -> dict[str, Received]:
        """A copy of the latest inputs by key."""
        with self._lock:
            return dict(self._items)

    def settled(self, settle_time: float, now: float) -> bool:
        """True once after a change, when nothing changed for ``settle_time`` s."""
        with self._lock:
            if not self._changed or now - self._changed < settle_time:
                return False
            self._changed = 0.0
            return True

    def missing(self, needed: Sequence[tuple[str, str]], match_stamps: bool) -> list[str]:
        """The descriptions of the ``needed`` (key, description) inputs not there yet.

        With ``match_stamps``, an influence point whose stamp is not the (stamped) path's is
        missing too: it belongs to another demonstration.
        """
        items = self.items()
        missing = [text for key, text in needed if key not in items]
        point, path = items.get("point"), items.get("path")
        if (match_stamps and point is not None and path is not None and path.stamp_ns != 0
                and point.stamp_ns != path.stamp_ns):
            missing.append(f"the influence point of the current demo path (stamp {path.stamp_ns} "
                           f"ns; the point has {point.stamp_ns} ns)")
        return missing


@dataclass
class SceneSchedule:
    """When a new scene is grounded, and which camera frames count as new (monotonic s).

    Only frames that arrived after the demonstration's grounding are new scenes; after a
    grounding one automatic attempt is ``pending`` (a failed attempt is retried on newer
    frames), and in continuous mode every newer frame is due, at most once per period.
    """

    grounded_at: float = 0.0  # end of the last demonstration grounding
    pending: bool = False  # the automatic one-shot after a demonstration grounding is due
    last_attempt: float = -np.inf
    last_colour_arrival: float = 0.0  # arrival of the last colour image grounded

    def demo_grounded(self, now: float) -> None:
        """A demonstration was grounded at ``now``: frames from then on are new scenes."""
        self.grounded_at, self.pending = now, True
        self.last_colour_arrival, self.last_attempt = 0.0, -np.inf

    def due(self, now: float, continuous: bool, period: float) -> bool:
        """Whether an automatic scene grounding is due at ``now``."""
        return (self.pending or continuous) and now - self.last_attempt >= period

    def colour_after(self) -> float:
        """Arrival cutoff of the next automatic scene's colour image (never one grounded)."""
        return max(self.grounded_at, self.last_colour_arrival)

    def attempted(self, colour_arrival: float, now: float) -> None:
        """A scene grounding of the colour image that arrived at ``colour_arrival`` started."""
        self.last_attempt = now
        self.last_colour_arrival = max(self.last_colour_arrival, colour_arrival)


__all__ = ["FrameBuffer", "Incomplete", "LatestInputs", "Received", "SceneSchedule", "closest"]
