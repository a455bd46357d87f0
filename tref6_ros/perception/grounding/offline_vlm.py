"""Offline stand-in for the VLM: names the segment under a point by its colour and shape.

This is NOT a vision-language model. It lets the whole pipeline run without a model or a
network: phase 1 returns the task label from the configuration (it cannot infer a task);
phase 2 looks, in the RGB-D frame, for the colour segment nearest in 3D to the influence
point and to the point where the robot starts interacting (a configurable sample of the
demonstrated trajectory, by default its first), and describes each by a colour name and a
shape class measured from its 3D points, in the words the offline segmenter understands:
"vertical thin red pin", "thin blue seam", "blue marker stain", "little metal handle",
"red cube", "green ring", "white block", "white planar board".
"""

from __future__ import annotations

from typing import Any

import cv2
import numpy as np

from tref6_ros.perception.grounding.rgbd import RGBD
from tref6_ros.perception.grounding.segmentation import Candidate, OfflineSegmenter
from tref6_ros.perception.grounding.vlm import VLMRequest
from tref6_ros.perception.grounding.vocabulary import (
    ACHROMATIC,
    COLOUR_RANGES,
    HANDLE,
    OBJECT,
    PLANE,
    ROD,
    STAIN,
    STRIP,
)

#: Segments within this of the nearest one (m) count as equally near; the most salient wins.
TIE_M = 0.01


def _has_hole(mask: np.ndarray, min_fraction: float = 0.1) -> bool:
    """Whether the mask encloses a hole of at least ``min_fraction`` of its own area.

    Smaller holes are depth dropouts inside a part, not a ring's opening.
    """
    contours, hierarchy = cv2.findContours(
        mask.astype(np.uint8), cv2.RETR_CCOMP, cv2.CHAIN_APPROX_SIMPLE
    )
    if hierarchy is None:
        return False
    least = max(6.0, min_fraction * float(np.count_nonzero(mask)))
    return any(
        h[3] >= 0 and cv2.contourArea(c) >= least
        for c, h in zip(contours, hierarchy[0], strict=True)
    )


def _object_noun(candidate: Candidate) -> str:
    """cube, cap or block, from the mask's outline and the 3D extents."""
    seg = candidate.segment
    length, width, _ = seg.extents
    if length > 1.6 * width:
        return "block"
    contours, _ = cv2.findContours(
        seg.mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE
    )
    outline = max(contours, key=cv2.contourArea)
    area, perimeter = cv2.contourArea(outline), cv2.arcLength(outline, True)
    circularity = 4 * np.pi * area / max(perimeter, 1.0) ** 2
    return "cap" if circularity > 0.8 else "cube"


def phrase(candidate: Candidate) -> str:
    """Colour-and-shape description of a segment, in the offline segmenter's words."""
    seg, colour = candidate.segment, candidate.segment.colour or "grey"
    if candidate.shape == ROD:
        vertical = abs(seg.axes[2, 0]) > 0.9
        return f"vertical thin {colour} pin" if vertical else f"thin {colour} rod"
    if candidate.shape == STRIP:
        return f"thin {colour} seam"
    if candidate.shape in (STAIN, OBJECT) and _has_hole(seg.mask):
        return f"{colour} ring"
    if candidate.shape == STAIN:
        return f"{colour} marker stain"
    if candidate.shape == PLANE:
        return f"{colour} planar board"
    if candidate.shape == HANDLE:
        return "little metal handle" if colour == "grey" else f"small {colour} handle"
    if candidate.shape == OBJECT:
        return f"{colour} {_object_noun(candidate)}"
    raise ValueError(f"no phrase for shape class {candidate.shape!r}")


class OfflineVLM:
    """Stand-in VLM backend (see the module docstring: not a model).

    Parameters
    ----------
    task_label : the label phase 1 returns.
    search_radius_m : segments farther than this (3D) from a point are not considered.
    interaction_index : trajectory sample taken as where the robot first interacts.
    segmenter : parameters of the :class:`OfflineSegmenter` used to find the segments.
    """

    name = "offline"

    def __init__(
        self,
        task_label: str,
        search_radius_m: float = 0.06,
        interaction_index: int = 0,
        segmenter: dict[str, Any] | None = None,
    ) -> None:
        if not isinstance(task_label, str) or not task_label.strip():
            raise ValueError("the offline VLM needs a non-empty task_label in its configuration")
        if search_radius_m <= 0:
            raise ValueError(f"search_radius_m must be positive, got {search_radius_m}")
        self.label = task_label.strip()
        self.search_radius_m = float(search_radius_m)
        self.interaction_index = int(interaction_index)
        self.segmenter = OfflineSegmenter(**(segmenter or {}))

    def task_label(self, request: VLMRequest) -> str:
        """Phase 1: the configured label (the stand-in cannot infer a task)."""
        return self.label

    def nearest_segment(self, image: RGBD, point: np.ndarray, what: str) -> Candidate:
        """The most salient colour segment among those nearest (3D) to ``point``.

        Nearest = closest point within ``search_radius_m``; segments within ``TIE_M`` of the
        nearest are equally near, and among them non-planes beat planes, coloured parts beat
        grey, white and black ones (features are marked in colour, like the authors' blue
        tape, not the grey frame beside it), and fewer points beat more (a seam on a door).

        Raises
        ------
        ValueError
            If no segment lies within ``search_radius_m`` of the point.
        """
        image.pixel_of(point, what)
        found = []
        for colour in COLOUR_RANGES:
            for cand in self.segmenter.candidates(image, colour):
                cand.distance = float(np.min(np.linalg.norm(cand.segment.points - point, axis=1)))
                if cand.distance <= self.search_radius_m:
                    found.append(cand)
        if not found:
            raise ValueError(
                f"offline VLM: no segment within {self.search_radius_m} m of the "
                f"{what} {np.round(point, 3).tolist()}"
            )
        nearest = min(c.distance for c in found)
        tied = [c for c in found if c.distance <= nearest + TIE_M]
        return min(
            tied,
            key=lambda c: (c.shape == PLANE, c.segment.colour in ACHROMATIC, c.segment.n_points),
        )

    def feature_phrases(self, request: VLMRequest, task_label: str) -> tuple[str, str]:
        """Phase 2: phrases for the segments at the influence point and the interaction start."""
        if request.depth is None:
            raise ValueError("the offline VLM needs the depth image (describe(..., depth=...))")
        image = RGBD.from_images(request.rgb, request.depth, request.camera)
        n = len(request.trajectory)
        if not -n <= self.interaction_index < n:
            raise ValueError(
                f"interaction_index {self.interaction_index} is outside the {n}-sample trajectory"
            )
        start = request.trajectory[self.interaction_index]
        feature = self.nearest_segment(image, request.influence_point, "influence point")
        interaction = self.nearest_segment(image, start, "interaction start point")
        return phrase(feature), phrase(interaction)
