"""Grounding a new scene with the demonstration's words: the shape noun decides, colour ranks.

The descriptions are the ones the offline VLM gives the demonstration scenes (what
``learn_demo(task).skill.features`` holds); the variations change the rod's colour, the
grasped object and the stain's colour.
"""

from __future__ import annotations

import logging

import cv2
import numpy as np
import pytest

from tref6_ros.perception.grounding import extract_task_frame
from tref6_ros.perception.grounding.rgbd import RGBD
from tref6_ros.perception.grounding.segmentation import GroundingAmbiguous, OfflineSegmenter
from tref6_ros.pipeline.success import frame_errors
from tref6_ros.sim.scenes import make_scene

#: The demonstration scenes' descriptions (offline VLM), per task.
DEMO_WORDS = {
    "peg": ("vertical thin red pin", "red cube"),
    "wiping": ("blue marker stain", "white block"),
}
SEGMENTATION_LOG = "tref6_ros.perception.grounding.segmentation"


def _iou(a: np.ndarray, b: np.ndarray) -> float:
    return float((a & b).sum() / max(1, (a | b).sum()))


def _frame(scene) -> RGBD:
    return RGBD.from_images(scene.rgb, scene.depth, scene.camera)


@pytest.mark.parametrize(
    "task, variation, seed, used",
    [
        ("peg", "red_cube-yellow_rod", 0, {"yellow"}),  # the rod changes colour
        ("peg", "blue_cap-purple_rod", 1, {"blue", "purple"}),  # so do the rod and the object
        ("wiping", "red_stain-tilt_45", 0, {"red"}),  # the stain changes colour
        ("wiping", "black_stain-tilt_30", 2, {"black"}),  # ... to black, beside grey shading
    ],
)
def test_demo_words_ground_a_recoloured_scene(task, variation, seed, used, caplog):
    scene = make_scene(task, variation, seed=seed)
    truth = scene.truth
    feature, interaction = DEMO_WORDS[task]
    with caplog.at_level(logging.WARNING, logger=SEGMENTATION_LOG):
        result = extract_task_frame(
            scene.rgb, scene.depth, scene.camera, None, feature, interaction
        )
    errors = frame_errors(result.frame.origin, result.frame.rotation, truth)
    assert errors["origin_m"] < 0.01
    assert errors["z_angle_deg"] < 3.0
    assert np.linalg.norm(result.interaction_point - truth.interaction_point) < 0.02
    assert _iou(result.feature_mask, truth.feature_mask) > 0.85
    # The brush's shaded sides are grey, not white: its top alone is ~70 % of the part.
    assert _iou(result.interaction_mask, truth.interaction_mask) > (
        0.6 if task == "wiping" else 0.85
    )
    # Each substitution is logged with the colour it used.
    warned = {c for c in used if any(f"took the {c} " in m for m in caplog.messages)}
    assert warned == used


def test_red_cube_finds_the_green_ring_not_the_grey_rod_base():
    # The ring reads as a flat mark (score 0.4 for an object), as does the rod's grey base:
    # a colour word still prefers a colour to a neutral tone.
    scene = make_scene("peg", "green_ring-blue_rod", seed=0)
    found = OfflineSegmenter().find(_frame(scene), "red cube")
    assert found.segment.colour == "green"
    assert _iou(found.segment.mask, scene.truth.interaction_mask) > 0.9


def test_named_colour_wins_over_distractor_rods(caplog):
    scene = make_scene("peg", "blue_cap-yellow_rod", seed=0, distractors=True)
    truth = scene.truth
    frame, seg = _frame(scene), OfflineSegmenter()
    assert {"red", "blue"} <= set(truth.params["distractors"])
    with caplog.at_level(logging.WARNING, logger=SEGMENTATION_LOG):
        red = seg.find(frame, "vertical thin red pin")
        yellow = seg.find(frame, "vertical thin yellow pin")
    assert not caplog.messages  # the named colour had its rod: no substitution
    assert _iou(red.segment.mask, truth.mask("rod_red")) > 0.85
    assert _iou(yellow.segment.mask, truth.feature_mask) > 0.85
    # The object keeps the noun rule among the rods: the blue cap, not the blue rod.
    cap = seg.find(frame, "red cube")
    assert _iou(cap.segment.mask, truth.interaction_mask) > 0.85


def test_door_words_keep_their_parts():
    scene = make_scene("door", "hinge_left-right_angled", seed=1)
    frame, seg = _frame(scene), OfflineSegmenter()
    seam = seg.find(frame, "thin blue seam")
    handle = seg.find(frame, "little metal handle")
    assert (seam.segment.colour, handle.segment.colour) == ("blue", "grey")
    assert _iou(seam.segment.mask, scene.truth.feature_mask) > 0.85
    assert _iou(handle.segment.mask, scene.truth.interaction_mask) > 0.8


def test_a_hint_on_a_part_of_another_colour_is_refused():
    # Two rods, neither cyan: the point and the colour word disagree, and the segmenter says
    # so instead of taking the rod under the point (issue 16: a wrong frame is worse than none).
    scene = make_scene("peg", "blue_cap-yellow_rod", seed=0, distractors=True)
    truth = scene.truth
    frame, seg = _frame(scene), OfflineSegmenter()
    for part in ("rod", "rod_green"):
        hint = frame.points_of(truth.mask(part))[0].mean(axis=0)
        with pytest.raises(GroundingAmbiguous, match="no cyan segment within 0.06 m"):
            seg.find(frame, "vertical thin cyan pin", hint=hint)


def test_a_jpeg_fringe_is_not_taken_for_the_stain():
    # The shipped bags carry JPEG colour (quality 90): ringing at the black stain's edge leaves
    # a few "brown" pixels, a stain-shaped segment of a chromatic colour like the word "blue".
    scene = make_scene("wiping", "black_stain-tilt_90", seed=0)
    ok, jpeg = cv2.imencode(".jpg", cv2.cvtColor(scene.rgb, cv2.COLOR_RGB2BGR),
                            [cv2.IMWRITE_JPEG_QUALITY, 90])
    assert ok
    rgb = cv2.cvtColor(cv2.imdecode(jpeg, cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)
    found = OfflineSegmenter().find(RGBD.from_images(rgb, scene.depth, scene.camera),
                                    "blue marker stain")
    assert found.segment.colour == "black"
    assert _iou(found.segment.mask, scene.truth.feature_mask) > 0.8
