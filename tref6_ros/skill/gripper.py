"""The demonstration's grasp and release, as gripper events a motion carries in time.

A :class:`GripperEvent` is a time (s) and a Robotiq 2F-85 knuckle position (rad, 0 open ..
:data:`KNUCKLE_CLOSED` closed, the ``robotiq_85_left_knuckle_joint`` of the Gen3 driver).
:func:`demonstration_events` reads them from a demonstration's gripper signal (0 open ..
1 closed) with the project's one gripper rule (:func:`~tref6_ros.skill.phases.gripper_events`):
the grasp where the signal first reaches the closed threshold, the release where it next
falls below it, each at the position the demonstration held after it (the median of the
signal over the samples until the next event: a grasp on a thick handle closes less than
an empty one). Their times are relative to the task phase's first sample, so a skill keeps
them wherever its reach starts; :func:`on_trajectory` places them on a generalised path and
:func:`retime` carries them onto the time-parameterised plan's time axis.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from tref6_ros.skill.phases import gripper_events

#: Knuckle position (rad) of the closed Robotiq 2F-85; 0 is open.
KNUCKLE_CLOSED = 0.8


@dataclass(frozen=True)
class GripperEvent:
    """Command the gripper to knuckle ``position`` (rad, 0 open .. 0.8 closed) at ``time`` (s)."""

    time: float
    position: float

    def to_dict(self) -> dict[str, float]:
        """Plain data for a skill file."""
        return {"time": float(self.time), "position": float(self.position)}

    @classmethod
    def from_dict(cls, data: Any) -> GripperEvent:
        """Inverse of :meth:`to_dict`, with a clear error for anything else."""
        try:
            time, position = float(data["time"]), float(data["position"])
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"a gripper event needs a numeric time and position, got {data!r}"
                             ) from exc
        if not (np.isfinite(time) and 0.0 <= position <= KNUCKLE_CLOSED):
            raise ValueError(f"gripper event {data!r}: time must be finite and position in "
                             f"[0, {KNUCKLE_CLOSED}] rad")
        return cls(time, position)


def demonstration_events(
    times: np.ndarray, gripper: np.ndarray | None, threshold: float, task_start_index: int
) -> tuple[GripperEvent, ...]:
    """The grasp and release of a demonstration, times relative to its task start (s).

    ``times`` (N,) and ``gripper`` (N,, 0 open .. 1 closed; None: no events) are the
    demonstration's; ``threshold`` is the closed threshold.
    """
    if gripper is None:
        return ()
    signal = np.clip(np.asarray(gripper, dtype=float), 0.0, 1.0)
    times = np.asarray(times, dtype=float)
    close, reopen = gripper_events(signal, threshold)
    if close is None:
        return ()
    t0 = times[int(task_start_index)]
    end = len(signal) if reopen is None else reopen
    events = [GripperEvent(float(times[close] - t0),
                           KNUCKLE_CLOSED * float(np.median(signal[close:end])))]
    if reopen is not None:
        events.append(GripperEvent(float(times[reopen] - t0),
                                   KNUCKLE_CLOSED * float(np.median(signal[reopen:]))))
    return tuple(events)


def on_trajectory(events: tuple[GripperEvent, ...], times: np.ndarray, task_start_index: int,
                  stretch: float = 1.0) -> tuple[GripperEvent, ...]:
    """``events`` (task-start relative) on a path's time axis ``times`` (N,), s.

    ``stretch`` is the task phase's temporal scaling; times are kept inside the path.
    """
    times = np.asarray(times, dtype=float)
    t0 = times[int(task_start_index)]
    return tuple(GripperEvent(float(np.clip(t0 + stretch * e.time, times[0], times[-1])),
                              e.position) for e in events)


def retime(events: tuple[GripperEvent, ...], path_times: np.ndarray, plan_times: np.ndarray
           ) -> tuple[GripperEvent, ...]:
    """``events`` on ``path_times`` (N,) moved to ``plan_times`` (N,), sample by sample.

    The time parameterisation only stretches segments, so each event keeps its place between
    the same two waypoints (linear in between).
    """
    path_times = np.asarray(path_times, dtype=float)
    plan_times = np.asarray(plan_times, dtype=float)
    if path_times.shape != plan_times.shape:
        raise ValueError(f"path times {path_times.shape} and plan times {plan_times.shape} "
                         "must be of the same waypoints")
    return tuple(GripperEvent(float(np.interp(e.time, path_times, plan_times)), e.position)
                 for e in events)
