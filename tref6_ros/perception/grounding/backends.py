"""The VLM and the segmenter of a grounding, from plain settings, and the demonstration's grounding.

The settings are a mapping with ground_node's parameter names (``vlm_backend``, ``vlm_base_url``,
``vlm_model``, ``vlm_timeout``, ``vlm_max_retries``, ``vlm_api_key_env``, ``task_label``,
``segmenter``, ``grounded_sam_dino_path``, ``grounded_sam_sam_path``); a live mapping (the
node's parameters) is read at each call, so a changed setting takes effect on the next
grounding. The segmenter is built once while its settings stay the same: Grounded-SAM's model
weights take seconds to load.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from tref6_ros.perception.camera import PinholeCamera
from tref6_ros.perception.grounding.segmentation import Segmenter, make_segmenter
from tref6_ros.perception.grounding.task_frame import TaskFrameResult, extract_task_frame
from tref6_ros.perception.grounding.vlm import (
    VLM,
    Descriptions,
    VLMRequestError,
    describe,
    key_env_names,
    make_vlm,
)
from tref6_ros.secrets import scrub


class GroundingBackends:
    """The VLM and segmenter ``settings`` name (see the module docstring for the keys)."""

    def __init__(self, settings: Mapping[str, Any]) -> None:
        self.settings = settings
        self._segmenter: tuple[tuple, Segmenter] | None = None

    def vlm(self, interaction_index: int | None = None) -> VLM:
        """The VLM backend; the offline stand-in starts the interaction at ``interaction_index``.

        Raises
        ------
        ValueError
            On a ``vlm_api_key_env`` that is not a list of variable names.
        """
        s = self.settings
        if s["vlm_backend"] == "offline":
            params: dict[str, Any] = {"task_label": s["task_label"]} if s["task_label"] else {}
            if interaction_index is not None:
                params["interaction_index"] = interaction_index
            return make_vlm("offline", **params)
        return make_vlm(
            "openai",
            base_url=s["vlm_base_url"],
            model=s["vlm_model"],
            timeout_s=float(s["vlm_timeout"]),
            max_retries=int(s["vlm_max_retries"]),
            api_key_env=key_env_names(s["vlm_api_key_env"]),
        )

    def segmenter(self) -> Segmenter:
        """The segmenter backend (built again only when its settings changed).

        Raises
        ------
        ValueError
            When the backend's optional extra is not installed.
        """
        s = self.settings
        if s["segmenter"] == "offline":
            key, params = ("offline",), {}
        else:
            key = ("grounded_sam", s["grounded_sam_dino_path"], s["grounded_sam_sam_path"])
            params = {"dino_path": key[1], "sam_path": key[2]}
        if self._segmenter is None or self._segmenter[0] != key:
            try:
                segmenter = make_segmenter(key[0], **params)
            except ImportError as exc:
                raise ValueError(f"segmenter {key[0]} needs the optional extra "
                                 f"(pip install -r requirements-grounded-sam.txt): {exc}") from None
            self._segmenter = (key, segmenter)
        return self._segmenter[1]


def ground_demonstration(
    backends: GroundingBackends,
    rgb: np.ndarray,
    depth: np.ndarray,
    camera: PinholeCamera,
    positions: np.ndarray,
    point: np.ndarray,
    *,
    interaction_index: int | None = None,
    save_dir: str | Path | None = None,
) -> tuple[Descriptions, TaskFrameResult]:
    """Describe the demonstration (two-phase VLM query) and extract its task frame.

    ``positions`` (N, 3) are the demonstrated tool path and ``point`` the influence point, both
    in base_link; ``rgb``, ``depth`` and ``camera`` the start-state image.

    Raises
    ------
    ValueError
        When either step fails; the message names the step (and the VLM backend).
    """
    backend = backends.settings["vlm_backend"]
    try:
        descriptions = describe(rgb, camera, positions, point, depth=depth,
                                vlm=backends.vlm(interaction_index), save_dir=save_dir)
    except ValueError as exc:
        raise ValueError(f"describing the demonstration ({backend} VLM backend): {exc}") from None
    except VLMRequestError as exc:  # HTTP errors, timeouts of the endpoint (key scrubbed)
        raise ValueError(f"VLM ({backend}) request failed: {exc}") from None
    except Exception as exc:  # noqa: BLE001 - any other fault of the backend
        raise ValueError(f"VLM ({backend}) request failed: {type(exc).__name__}: "
                         f"{scrub(exc)}") from None
    try:
        result = extract_task_frame(rgb, depth, camera, point, descriptions.feature,
                                    descriptions.interaction, segmenter=backends.segmenter())
    except ValueError as exc:
        raise ValueError(f"task frame of {descriptions.feature!r} / "
                         f"{descriptions.interaction!r}: {exc}") from None
    return descriptions, result


__all__ = ["GroundingBackends", "ground_demonstration"]
