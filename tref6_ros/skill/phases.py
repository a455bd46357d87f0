"""Where the task phase of a demonstration starts.

As the authors do, a demonstration splits where the gripper closes: a reach phase, then the
task phase. Without a gripper signal, the first switch found by the influence engine's
``tref6_ros.influence.detect_switches(positions, times)`` is taken instead.
"""

from __future__ import annotations

import math

import numpy as np

from tref6_ros.dmp.linear import MIN_SAMPLES
from tref6_ros.skill.trajectory import Demonstration


def gripper_events(gripper: np.ndarray, threshold: float) -> tuple[int | None, int | None]:
    """Where the gripper first closes and where it next reopens: ``(close, reopen)``.

    The one gripper rule of the project: a sample is closed when its signal (0 open,
    1 closed) is at least ``threshold``. ``close`` is the first closed sample, ``reopen`` the
    first open sample after it; each is ``None`` when it does not happen.
    """
    closed = np.asarray(gripper) >= threshold
    if not closed.any():
        return None, None
    close = int(np.argmax(closed))
    reopened = np.flatnonzero(~closed[close:])
    return close, (close + int(reopened[0]) if reopened.size else None)


def gripper_close_index(gripper: np.ndarray, threshold: float) -> int:
    """First sample at which ``gripper`` reaches ``threshold`` (0 open, 1 closed).

    Raises
    ------
    ValueError
        If the gripper never closes.
    """
    close, _ = gripper_events(gripper, threshold)
    if close is None:
        raise ValueError(f"gripper never closes (never reaches {threshold}); pass "
                         "task_start_index or a demonstration without a gripper signal")
    return close


def switch_index(demo: Demonstration, max_samples: int | None = None) -> int:
    """First switch of ``detect_switches`` (0 when it finds none).

    With ``max_samples``, ``detect_switches`` runs on every k-th pose, k = ceil(len(demo) /
    max_samples) (its search grows with the square of the samples), and its first switch is
    mapped back to the full demonstration.

    Raises
    ------
    ValueError
        When ``tref6_ros.influence.detect_switches`` is not available, or cannot judge the
        path (such as a straight line).
    """
    try:
        from tref6_ros.influence import detect_switches
    except ImportError as exc:
        raise ValueError("the demonstration has no gripper signal and "
                         "tref6_ros.influence.detect_switches is not available; pass "
                         "task_start_index") from exc
    stride = 1 if max_samples is None else max(1, math.ceil(len(demo) / max_samples))
    index = np.arange(0, len(demo), stride)
    positions, times = ((demo.positions, demo.times) if stride == 1
                        else (demo.positions[index], demo.times[index]))
    switches = np.atleast_1d(np.asarray(detect_switches(positions, times)))
    return int(index[switches[0]]) if switches.size else 0


def task_start_index(demo: Demonstration, threshold: float, index: int | None = None) -> int:
    """Index of the first task-phase sample: ``index`` if given, else gripper close or switch.

    Raises
    ------
    ValueError
        If the index is out of range or leaves fewer than ``MIN_SAMPLES`` task samples.
    """
    if index is None:
        index = (gripper_close_index(demo.gripper, threshold) if demo.gripper is not None
                 else switch_index(demo))
    if int(index) != index or not 0 <= index <= len(demo) - MIN_SAMPLES:
        raise ValueError(f"task phase must start at an index in [0, {len(demo) - MIN_SAMPLES}] "
                         f"(at least {MIN_SAMPLES} task samples), got {index}")
    return int(index)


def anchor_start_index(
    times: np.ndarray, positions: np.ndarray, fraction: float, rest_fraction: float
) -> int | None:
    """First sample of the part of a task phase worked near the influence point, or ``None``.

    ``positions`` (T, 3) are the task phase in its task frame, so the influence point p* is the
    origin. The part begins where the tool, having come within ``fraction`` of its task-start
    distance from p*, next comes to rest (speed at most ``rest_fraction`` of the phase's peak;
    the slowest sample of that slow run). Why this rule: the paper's x0 is "where a brush
    first makes contact", i.e. the task proper happens close to p*; relative to the start
    distance it needs no length scale per task; and a DMP starts and ends at rest, so the
    split falls where the demonstration itself paused (end of the peg's carry before the
    swing, end of the brush's carry before it is pressed on the board), leaving no velocity
    jump between the two parts. Returns 0 when the task starts at p*, and ``None`` when the
    tool never closes in (a door handle circling its hinge) or no rest leaves both parts at
    least ``MIN_SAMPLES`` long (the whole phase is then one transfer).
    """
    distance = np.linalg.norm(positions, axis=1)
    near = np.flatnonzero(distance <= fraction * distance[0])
    if distance[0] < 1e-6:
        near = np.array([0])
    if near.size == 0:
        return None
    speed = np.linalg.norm(np.gradient(positions, times, axis=0, edge_order=2), axis=1)
    slow = speed <= rest_fraction * speed.max()
    rest = np.flatnonzero(slow[near[0]:])
    if rest.size == 0:
        return None
    first = near[0] + int(rest[0])
    fast = np.flatnonzero(~slow[first:])
    last = first + int(fast[0]) if fast.size else len(speed)
    index = int(first + np.argmin(speed[first:last]))
    if index < MIN_SAMPLES - 1:
        return 0
    if len(positions) - index < MIN_SAMPLES:
        return None
    return index
