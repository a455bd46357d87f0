"""Grounding of the influence point in RGB-D images, and the 6-DoF task frame from depth.

- :func:`extract_task_frame` (the public entry point): segment the influence feature and the
  interaction feature described in words, refine the point onto the feature, take the
  surface normal from depth and build the :class:`~tref6_ros.frames.TaskFrame`.
- :func:`describe`: the paper's two-phase VLM query (task label, then the two descriptions),
  with an ``openai``-compatible backend or the offline stand-in (which is not a VLM).
- :mod:`.overlays`: the images sent to the VLM and a debug view, as arrays and PNGs.
"""

from tref6_ros.perception.grounding.rgbd import RGBD
from tref6_ros.perception.grounding.segmentation import (
    GroundingAmbiguous,
    OfflineSegmenter,
    Segmenter,
    make_segmenter,
)
from tref6_ros.perception.grounding.task_frame import TaskFrameResult, extract_task_frame
from tref6_ros.perception.grounding.vlm import VLM, Descriptions, OpenAIVLM, describe, make_vlm

__all__ = [
    "RGBD",
    "VLM",
    "Descriptions",
    "GroundingAmbiguous",
    "OfflineSegmenter",
    "OpenAIVLM",
    "Segmenter",
    "TaskFrameResult",
    "describe",
    "extract_task_frame",
    "make_segmenter",
    "make_vlm",
]
