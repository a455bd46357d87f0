"""Where the task phase of a demonstration starts.

As the authors do, a demonstration splits where the gripper closes: a reach phase, then the
task phase. Without a gripper signal, the first switch found by the influence engine's
``tref6_ros.influence.detect_switches(positions, times)`` is taken instead.
"""

from __future__ import annotations

import numpy as np

from tref6_ros.dmp.linear import MIN_SAMPLES
from tref6_ros.skill.trajectory import Demonstration


def gripper_close_index(gripper: np.ndarray, threshold: float) -> int:
    """First sample at which ``gripper`` reaches ``threshold`` (0 open, 1 closed).

    Raises
    ------
    ValueError
        If the gripper never closes.
    """
    closed = np.flatnonzero(gripper >= threshold)
    if closed.size == 0:
        raise ValueError(f"gripper never closes (never reaches {threshold}); pass "
                         "task_start_index or a demonstration without a gripper signal")
    return int(closed[0])


def switch_index(demo: Demonstration) -> int:
    """First switch of ``detect_switches`` (0 when it finds none).

    Raises
    ------
    ValueError
        When ``tref6_ros.influence.detect_switches`` is not available.
    """
    try:
        from tref6_ros.influence import detect_switches
    except ImportError as exc:
        raise ValueError("the demonstration has no gripper signal and "
                         "tref6_ros.influence.detect_switches is not available; pass "
                         "task_start_index") from exc
    switches = np.atleast_1d(np.asarray(detect_switches(demo.positions, demo.times)))
    return int(switches[0]) if switches.size else 0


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
