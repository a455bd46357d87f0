"""Judging a motion's task phase against the scene's ground truth, from plain arrays.

One reading of "did the motion do the task" for the in-process chain
(:func:`tref6_ros.pipeline.chain.judge`, on the planned motion) and the whole-system runner
(``tref6-demo``, on the executed one): which samples are the task phase (wiping: the
demonstrated stroke's share of it) and the task's criterion on the tool poses there
(:mod:`tref6_ros.pipeline.success`, thresholds in ``config/success.yaml``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from tref6_ros.pipeline.success import door_report, peg_report, phase_window, wiping_report

__all__ = ["judge_poses", "task_report", "task_window"]


def task_window(task: str, task_start: int, samples: int, wipe: tuple[int, int] | None = None,
                demo_task_start: int = 0, demo_samples: int = 0) -> tuple[int, int]:
    """The judged part of a motion of ``samples`` samples: indices ``(lo, hi)``.

    The task phase runs from ``task_start`` to the end (``hi = samples``); for wiping it is the
    demonstrated stroke (``wipe``: its demo sample range, the demo of ``demo_samples`` samples
    with its task phase from ``demo_task_start``), mapped by the task phase's progress
    (:func:`~tref6_ros.pipeline.success.phase_window`, so ``hi < samples``).
    """
    if task != "wiping":
        return task_start, samples
    if wipe is None:
        raise ValueError("the wiping task is judged over the demonstrated stroke: give wipe")
    return phase_window(wipe, demo_task_start, demo_samples, task_start, samples)


def task_report(task: str, tool_poses: np.ndarray, truth: Any, criteria: dict,
                brush_height: float = 0.0) -> dict[str, Any]:
    """The task's criterion on tool poses (N, 4, 4) of its judged window.

    Door and peg look at the tool point only; wiping at the whole pose (the brush's contact
    point is ``brush_height`` below the tool point along its z axis).
    """
    poses = np.asarray(tool_poses)
    if task == "door":
        return door_report(poses[:, :3, 3], truth, criteria)
    if task == "peg":
        return peg_report(poses[:, :3, 3], truth, criteria)
    return wiping_report(poses, truth, float(brush_height), criteria)


def judge_poses(task: str, tool_poses: np.ndarray, truth: Any, criteria: dict, *,
                task_start: int, wipe: tuple[int, int] | None = None, demo_task_start: int = 0,
                demo_samples: int = 0, brush_height: float = 0.0
                ) -> tuple[dict[str, Any], np.ndarray]:
    """The criterion on a motion's tool poses (one per sample): ``(report, judged poses)``.

    The window is :func:`task_window`'s ``lo .. hi`` (``hi`` excluded).
    """
    lo, hi = task_window(task, task_start, len(tool_poses), wipe, demo_task_start, demo_samples)
    judged = np.asarray(tool_poses)[lo:hi]
    return task_report(task, judged, truth, criteria, brush_height), judged
