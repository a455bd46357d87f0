"""Grounded-SAM backend: pre/post-processing end to end with tiny random GroundingDINO and SAM.

No real weights exist here: the models are built from transformers' config classes with tiny
sizes, saved to a temporary directory and loaded back through the backend's local-path code.
torch and transformers are required (installed by ``make test``); the test fails without them.
"""

from __future__ import annotations

import numpy as np
import pytest
import torch
from transformers import (
    BertConfig,
    BertTokenizerFast,
    GroundingDinoConfig,
    GroundingDinoForObjectDetection,
    GroundingDinoImageProcessorPil,
    GroundingDinoProcessor,
    SamConfig,
    SamImageProcessorPil,
    SamMaskDecoderConfig,
    SamModel,
    SamProcessor,
    SamPromptEncoderConfig,
    SamVisionConfig,
    SwinConfig,
)

from tref6_ros.perception.camera import REALSENSE_D435
from tref6_ros.perception.grounding.grounded_sam import GroundedSAMSegmenter, detection_text
from tref6_ros.perception.grounding.rgbd import RGBD
from tref6_ros.perception.grounding.segmentation import make_segmenter

VOCAB = [
    "[PAD]",
    "[UNK]",
    "[CLS]",
    "[SEP]",
    "[MASK]",
    ".",
    "red",
    "blue",
    "cube",
    "thin",
    "seam",
    "a",
    "metal",
    "handle",
]
H, W = 60, 100


@pytest.fixture(scope="module")
def model_dirs(tmp_path_factory):
    root = tmp_path_factory.mktemp("tiny_gsam")
    torch.manual_seed(0)
    vocab = root / "vocab.txt"
    vocab.write_text("\n".join(VOCAB))
    dino_cfg = GroundingDinoConfig(
        backbone_config=SwinConfig(
            image_size=64,
            patch_size=4,
            embed_dim=8,
            depths=[1, 1, 1, 1],
            num_heads=[1, 1, 1, 1],
            window_size=4,
            out_indices=[2, 3, 4],
        ),
        text_config=BertConfig(
            vocab_size=len(VOCAB),
            hidden_size=32,
            num_hidden_layers=1,
            num_attention_heads=2,
            intermediate_size=32,
            max_position_embeddings=64,
        ),
        d_model=32,
        encoder_layers=1,
        decoder_layers=2,
        encoder_ffn_dim=16,
        decoder_ffn_dim=16,
        encoder_attention_heads=2,
        decoder_attention_heads=2,
        num_queries=12,
        max_text_len=32,
        encoder_n_points=1,
        decoder_n_points=1,
    )
    dino = GroundingDinoForObjectDetection(dino_cfg)
    dino_proc = GroundingDinoProcessor(
        image_processor=GroundingDinoImageProcessorPil(
            size={"shortest_edge": 64, "longest_edge": 96}
        ),
        tokenizer=BertTokenizerFast(vocab_file=str(vocab)),
    )
    sam = SamModel(
        SamConfig(
            vision_config=SamVisionConfig(
                hidden_size=16,
                num_hidden_layers=1,
                num_attention_heads=2,
                image_size=64,
                patch_size=8,
                output_channels=8,
                mlp_dim=16,
                global_attn_indexes=[0],
                window_size=4,
                num_pos_feats=4,
            ),
            prompt_encoder_config=SamPromptEncoderConfig(
                hidden_size=8, image_size=64, patch_size=8, mask_input_channels=4
            ),
            mask_decoder_config=SamMaskDecoderConfig(
                hidden_size=8,
                num_hidden_layers=1,
                num_attention_heads=2,
                mlp_dim=16,
                iou_head_hidden_dim=8,
            ),
        )
    )
    sam_proc = SamProcessor(
        image_processor=SamImageProcessorPil(
            size={"longest_edge": 64}, pad_size={"height": 64, "width": 64}
        )
    )
    for model, proc, name in ((dino, dino_proc, "dino"), (sam, sam_proc, "sam")):
        model.save_pretrained(root / name)
        proc.save_pretrained(root / name)
    return root / "dino", root / "sam"


@pytest.fixture(scope="module")
def segmenter(model_dirs):
    dino_dir, sam_dir = model_dirs
    return GroundedSAMSegmenter(dino_dir, sam_dir, box_threshold=0.0, text_threshold=0.0)


@pytest.fixture(scope="module")
def image():
    return np.random.default_rng(1).integers(0, 255, (H, W, 3), dtype=np.uint8)


def test_detection_text_form():
    assert detection_text("  Thin Blue  Seam. ") == "thin blue seam."
    with pytest.raises(ValueError, match="empty"):
        detection_text(" . ")


def test_boxes_are_mapped_back_to_image_pixels(segmenter, image):
    detections = segmenter.detect(image, "red cube")
    assert len(detections) == 12  # threshold 0: every query survives
    scores = [d.score for d in detections]
    assert scores == sorted(scores, reverse=True)
    # Recompute the mapping by hand from the raw model output: (cx, cy, w, h) in [0, 1]
    # relative to the image -> corners in pixels of the original (not resized) image.
    inputs = segmenter.dino_processor(images=image, text="red cube.", return_tensors="pt")
    assert tuple(inputs["pixel_values"].shape[-2:]) != (H, W)  # the model saw a resized image
    with torch.no_grad():
        out = segmenter.dino_model(**inputs)
    cx, cy, bw, bh = out.pred_boxes[0].numpy().T
    manual = np.column_stack(
        [(cx - bw / 2) * W, (cy - bh / 2) * H, (cx + bw / 2) * W, (cy + bh / 2) * H]
    )
    manual[:, [0, 2]] = manual[:, [0, 2]].clip(0, W - 1)
    manual[:, [1, 3]] = manual[:, [1, 3]].clip(0, H - 1)
    best = int(torch.sigmoid(out.logits[0]).max(-1).values.argmax())
    np.testing.assert_allclose(detections[0].box, manual[best], atol=1e-3)
    for d in detections:
        x0, y0, x1, y1 = d.box
        assert 0 <= x0 <= x1 <= W - 1 and 0 <= y0 <= y1 <= H - 1


def test_sam_mask_has_image_shape_and_bool_type(segmenter, image):
    mask = segmenter.mask_in_box(image, np.array([10.0, 5.0, 60.0, 40.0]))
    assert mask.shape == (H, W) and mask.dtype == np.bool_
    # The same low-resolution logits, upsampled by hand, give the same mask.
    inputs = segmenter.sam_processor(
        images=image, input_boxes=[[[10.0, 5.0, 60.0, 40.0]]], return_tensors="pt"
    )
    with torch.no_grad():
        out = segmenter.sam_model(**inputs, multimask_output=True)
    assert out.pred_masks.shape[-2:] != (H, W)
    best = int(out.iou_scores[0, 0].argmax())
    full = segmenter.sam_processor.image_processor.post_process_masks(
        out.pred_masks, inputs["original_sizes"], inputs["reshaped_input_sizes"]
    )[0][0, best]
    np.testing.assert_array_equal(mask, full.numpy())


def _rgbd(image):
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])
    T[:3, 3] = [0.0, 0.0, 1.0]
    camera = REALSENSE_D435.at(T).resized(W, H)
    return RGBD.from_images(image, np.full((H, W), 0.8, np.float32), camera)


def test_segment_end_to_end_through_make_segmenter(model_dirs, image):
    dino_dir, sam_dir = model_dirs
    seg = make_segmenter(
        "grounded_sam",
        dino_path=str(dino_dir),
        sam_path=str(sam_dir),
        box_threshold=0.0,
        text_threshold=0.0,
    )
    frame = _rgbd(image)
    detections = seg.detect(image, "thin blue seam")
    # Hint at the centre of the worst box: the best-scoring box holding it prompts SAM.
    u, v = (detections[-1].box[:2] + detections[-1].box[2:]) / 2
    hint = frame.camera.backproject(np.array([[u, v]]), 0.8)[0]
    holding = [d for d in detections if d.box[0] <= u <= d.box[2] and d.box[1] <= v <= d.box[3]]
    expected = seg.mask_in_box(image, holding[0].box)
    mask = seg.segment(frame, "thin blue seam", hint=hint)
    assert mask.shape == (H, W) and mask.dtype == np.bool_ and mask.any()
    np.testing.assert_array_equal(mask, expected)
    # Without a hint the best-scoring box is used.
    np.testing.assert_array_equal(
        seg.segment(frame, "thin blue seam"), seg.mask_in_box(image, detections[0].box)
    )


def test_no_box_above_threshold_is_a_clear_error(model_dirs, image):
    dino_dir, sam_dir = model_dirs
    strict = GroundedSAMSegmenter(dino_dir, sam_dir, box_threshold=1.0)
    with pytest.raises(ValueError, match="no box for 'red cube'"):
        strict.segment(_rgbd(image), "red cube")


def test_missing_weights_directory_is_a_clear_error(tmp_path):
    with pytest.raises(ValueError, match="dino_path must be a local model directory"):
        GroundedSAMSegmenter(tmp_path / "nope", tmp_path)
