"""Grounded-SAM segmentation backend: GroundingDINO boxes from text, then SAM masks in them.

As in the paper, the VLM's description is the text query of GroundingDINO; the chosen box
(the one holding the hint pixel, else the best-scoring one) prompts SAM, whose best mask is the
feature's mask. Both models come from the ``transformers`` library (an optional extra: ``pip
install torch transformers``), imported only when this backend is built, with weights read from
local directories (``save_pretrained`` layout) given as parameters: nothing is downloaded.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from tref6_ros.perception.grounding.rgbd import RGBD


@dataclass(frozen=True)
class Detection:
    """One GroundingDINO box: ``box`` (x0, y0, x1, y1) in image pixels, its score and label."""

    box: np.ndarray
    score: float
    label: str


def _local_dir(path: str | Path, what: str) -> str:
    if not path or not Path(path).is_dir():
        raise ValueError(f"grounded_sam: {what} must be a local model directory, got {path!r}")
    return str(path)


def detection_text(description: str) -> str:
    """GroundingDINO's query form of a description: lower case, ending in a full stop."""
    text = " ".join(description.lower().split()).rstrip(".")
    if not text:
        raise ValueError("grounded_sam: empty description")
    return text + "."


class GroundedSAMSegmenter:
    """Text-prompted segmentation with GroundingDINO + SAM (``transformers``).

    Parameters
    ----------
    dino_path, sam_path : local directories of the two checkpoints (model + processor).
    box_threshold, text_threshold : GroundingDINO's box and text-token score thresholds.
    device : torch device string, ``"cpu"`` by default.

    Use :meth:`from_models` to wrap models already in memory.
    """

    name = "grounded_sam"

    def __init__(
        self,
        dino_path: str | Path = "",
        sam_path: str | Path = "",
        box_threshold: float = 0.3,
        text_threshold: float = 0.25,
        device: str = "cpu",
    ) -> None:
        from transformers import (
            AutoProcessor,
            GroundingDinoForObjectDetection,
            SamModel,
            SamProcessor,
        )

        dino_dir, sam_dir = _local_dir(dino_path, "dino_path"), _local_dir(sam_path, "sam_path")
        self._setup(
            GroundingDinoForObjectDetection.from_pretrained(dino_dir, local_files_only=True),
            AutoProcessor.from_pretrained(dino_dir, local_files_only=True),
            SamModel.from_pretrained(sam_dir, local_files_only=True),
            SamProcessor.from_pretrained(sam_dir, local_files_only=True),
            box_threshold,
            text_threshold,
            device,
        )

    @classmethod
    def from_models(
        cls,
        dino_model: Any,
        dino_processor: Any,
        sam_model: Any,
        sam_processor: Any,
        box_threshold: float = 0.3,
        text_threshold: float = 0.25,
        device: str = "cpu",
    ) -> GroundedSAMSegmenter:
        """Wrap in-memory models and processors (no files read)."""
        self = cls.__new__(cls)
        self._setup(
            dino_model,
            dino_processor,
            sam_model,
            sam_processor,
            box_threshold,
            text_threshold,
            device,
        )
        return self

    def _setup(
        self,
        dino_model: Any,
        dino_processor: Any,
        sam_model: Any,
        sam_processor: Any,
        box_threshold: float,
        text_threshold: float,
        device: str,
    ) -> None:
        import torch

        self._torch = torch
        self.device = device
        self.dino_model = dino_model.to(device).eval()
        self.dino_processor = dino_processor
        self.sam_model = sam_model.to(device).eval()
        self.sam_processor = sam_processor
        self.box_threshold, self.text_threshold = float(box_threshold), float(text_threshold)

    def detect(self, rgb: np.ndarray, description: str) -> list[Detection]:
        """GroundingDINO boxes for ``description`` in pixel coordinates, best score first."""
        rgb = _check_rgb(rgb)
        height, width = rgb.shape[:2]
        inputs = self.dino_processor(
            images=rgb, text=detection_text(description), return_tensors="pt"
        ).to(self.device)
        with self._torch.no_grad():
            outputs = self.dino_model(**inputs)
        result = self.dino_processor.post_process_grounded_object_detection(
            outputs,
            inputs["input_ids"],
            threshold=self.box_threshold,
            text_threshold=self.text_threshold,
            target_sizes=[(height, width)],
        )[0]
        boxes = result["boxes"].detach().cpu().numpy().astype(float).reshape(-1, 4)
        boxes[:, [0, 2]] = boxes[:, [0, 2]].clip(0, width - 1)
        boxes[:, [1, 3]] = boxes[:, [1, 3]].clip(0, height - 1)
        scores = result["scores"].detach().cpu().numpy().astype(float)
        labels = list(result.get("text_labels", [""] * len(scores)))
        order = np.argsort(-scores, kind="stable")
        return [Detection(boxes[i], float(scores[i]), str(labels[i])) for i in order]

    def mask_in_box(self, rgb: np.ndarray, box: np.ndarray) -> np.ndarray:
        """SAM's best mask (H, W bool) for one pixel box (x0, y0, x1, y1)."""
        rgb = _check_rgb(rgb)
        box = [[[float(v) for v in np.asarray(box, dtype=float).reshape(4)]]]
        inputs = self.sam_processor(images=rgb, input_boxes=box, return_tensors="pt").to(
            self.device
        )
        with self._torch.no_grad():
            outputs = self.sam_model(**inputs, multimask_output=True)
        masks = self.sam_processor.image_processor.post_process_masks(
            outputs.pred_masks.cpu(),
            inputs["original_sizes"].cpu(),
            inputs["reshaped_input_sizes"].cpu(),
        )[0]
        best = int(outputs.iou_scores[0, 0].argmax())
        return masks[0, best].numpy().astype(bool)

    def segment(self, image: RGBD, description: str, hint: np.ndarray | None = None) -> np.ndarray:
        """Mask (H, W bool) of ``description``; ``hint`` (3,) base-frame point picks the box.

        With a hint, the box containing its pixel wins (nearest box centre if none contains
        it); without one, the best-scoring box. Only ``image.rgb`` and ``image.camera`` are
        used.

        Raises
        ------
        ValueError
            If GroundingDINO finds no box above the threshold or SAM's mask is empty.
        """
        rgb, camera = image.rgb, image.camera
        detections = self.detect(rgb, description)
        if not detections:
            raise ValueError(
                f"grounded_sam: no box for {description!r} above box_threshold={self.box_threshold}"
            )
        chosen = detections[0]
        if hint is not None:
            uv, z = camera.project(np.asarray(hint, dtype=float).reshape(1, 3))
            if z[0] > 0 and np.all(np.isfinite(uv)):
                chosen = min(detections, key=lambda d: _box_distance(d.box, uv[0]))
        mask = self.mask_in_box(rgb, chosen.box)
        if not mask.any():
            raise ValueError(f"grounded_sam: SAM returned an empty mask for {description!r}")
        return mask


def _box_distance(box: np.ndarray, uv: np.ndarray) -> float:
    """0 inside the box, else the distance from ``uv`` to the box centre (pixels)."""
    x0, y0, x1, y1 = box
    if x0 <= uv[0] <= x1 and y0 <= uv[1] <= y1:
        return 0.0
    return float(np.hypot(uv[0] - (x0 + x1) / 2, uv[1] - (y0 + y1) / 2))


def _check_rgb(rgb: np.ndarray) -> np.ndarray:
    rgb = np.asarray(rgb)
    if rgb.dtype != np.uint8 or rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ValueError(f"expected an (H, W, 3) uint8 RGB image, got {rgb.dtype} {rgb.shape}")
    return rgb
