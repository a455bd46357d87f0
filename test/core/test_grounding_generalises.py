"""Grounding on scenes built apart from the project's task scenes (issue 16).

The scenes (test/grounding_scenes.py) use the scene primitives and the open3d raycaster with
the default depth noise: a door whose blue seam stands 3-5 mm proud of its face, a board
tilted 75 deg and seen from above (its stain foreshortened into a thin ellipse), bar handles
and a knob, same-coloured distractors, and cues that disagree.
"""

from __future__ import annotations

import numpy as np
import pytest
from grounding_scenes import cabinet_door, door, tilted_board

from tref6_ros.perception.grounding import GroundingAmbiguous, extract_task_frame
from tref6_ros.perception.grounding.rgbd import RGBD
from tref6_ros.perception.grounding.segmentation import OfflineSegmenter
from tref6_ros.perception.grounding.vocabulary import colour_mask

#: Where a demonstration's inferred influence point lies off the true one (m).
POINT_ERROR = np.array([0.004, -0.003, 0.005])


def _angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.degrees(np.arccos(np.clip(abs(a @ b), 0.0, 1.0))))


def _iou(a: np.ndarray, b: np.ndarray) -> float:
    return float((a & b).sum() / max(1, (a | b).sum()))


@pytest.mark.parametrize("build", [
    lambda: door(-25.0, 0.003, "horizontal"),
    lambda: door(0.0, 0.005, "horizontal"),
    lambda: door(30.0, 0.004, "horizontal"),
    # a seam 3 mm from the door's edge, the cabinet's rim 2 cm behind (issue 16): a local
    # fit about the seam took the rim in, 1.3-3.5 deg off on these images
    lambda: cabinet_door("horizontal", 0.0005, distance=1.0),
    lambda: cabinet_door("horizontal", 0.004, distance=1.3),
    lambda: cabinet_door("horizontal", 0.0005, distance=1.3, yaw_deg=-25.0),
])
def test_a_proud_seam_does_not_tilt_the_door_normal(build):
    scene = build()
    result = extract_task_frame(scene.rgb, scene.depth, scene.camera,
                                scene.influence_point + POINT_ERROR, "thin blue seam",
                                "horizontal metal door handle")
    assert _angle_deg(result.normal, scene.normal) < 1.0
    assert np.linalg.norm(result.frame.origin - scene.influence_point) < 0.01
    # The fit reports its own uncertainty: a few tenths of a degree from hundreds of points.
    assert 0.0 < result.normal_std_deg < 1.0
    assert result.normal_inliers >= 100
    assert _iou(result.feature_mask, scene.mask("seam")) > 0.85


@pytest.mark.parametrize("hint", [True, False])
def test_a_foreshortened_stain_on_a_steep_board_is_found(hint):
    scene = tilted_board(75.0, "blue", distractor="orange")
    point = scene.influence_point + POINT_ERROR if hint else None
    result = extract_task_frame(scene.rgb, scene.depth, scene.camera, point,
                                "blue marker stain", "red cube")
    assert _iou(result.feature_mask, scene.mask("stain")) > 0.8
    assert np.linalg.norm(result.frame.origin - scene.influence_point) < 0.01
    assert _angle_deg(result.normal, scene.normal) < 1.0
    assert result.confidence > 0.9  # one blue segment, and it is a stain


@pytest.mark.parametrize("handle", ["vertical", "horizontal", "plain", "knob"])
def test_bar_handles_and_knobs_are_the_interaction(handle):
    scene = door(0.0, 0.004, handle)
    result = extract_task_frame(scene.rgb, scene.depth, scene.camera, None, "thin blue seam",
                                "little metal door handle")
    on_handle = result.interaction_mask & scene.mask("handle")
    assert on_handle.sum() > 0.9 * result.interaction_mask.sum()  # not the door, not the wall
    assert on_handle.sum() > 0.9 * scene.mask("handle").sum()
    assert np.linalg.norm(result.interaction_point - scene.interaction_point) < 0.015


def test_the_same_colour_nearer_the_guess_wins():
    scene = tilted_board(45.0, "blue", distractor=None, far_same=True)
    image = RGBD.from_images(scene.rgb, scene.depth, scene.camera)
    segmenter = OfflineSegmenter()
    for part in ("stain", "same"):
        guess = image.points_of(scene.mask(part))[0].mean(axis=0) + POINT_ERROR
        found = segmenter.find(image, "blue marker stain", hint=guess)
        assert _iou(found.segment.mask, scene.mask(part)) > 0.8, part
        assert found.confidence > 0.9, part
    result = extract_task_frame(scene.rgb, scene.depth, scene.camera,
                                scene.influence_point + POINT_ERROR, "blue marker stain",
                                "red cube")
    assert np.linalg.norm(result.frame.origin - scene.influence_point) < 0.01


def test_a_guess_on_another_colour_is_refused():
    # The blue stain is 16 cm from the guess, which lies on the orange one.
    scene = tilted_board(45.0, "blue", distractor="orange")
    image = RGBD.from_images(scene.rgb, scene.depth, scene.camera)
    guess = image.points_of(scene.mask("distractor"))[0].mean(axis=0)
    with pytest.raises(GroundingAmbiguous, match=r"no blue segment within 0.06 m"):
        extract_task_frame(scene.rgb, scene.depth, scene.camera, guess, "blue marker stain",
                           "red cube")


def test_two_equal_stains_without_a_guess_are_refused():
    scene = tilted_board(45.0, "blue", distractor=None, far_same=True)
    with pytest.raises(GroundingAmbiguous, match="two blue segments answer"):
        extract_task_frame(scene.rgb, scene.depth, scene.camera, None, "blue marker stain",
                           "red cube")
    # The refusal is a ValueError, which every caller already reports with its reason.
    assert issubclass(GroundingAmbiguous, ValueError)


def test_dim_warm_light_keeps_the_named_colour_near_the_guess():
    # A third of the light, yellowed: no pixel is left in the HSV range of blue, but the
    # stain's Lab hue (cast removed, lightness left out) is still blue's.
    scene = tilted_board(45.0, "blue", distractor="orange")
    rgb = np.clip(scene.rgb * np.array([0.3, 0.25, 0.15]), 0, 255).astype(np.uint8)
    image = RGBD.from_images(rgb, scene.depth, scene.camera)
    assert not colour_mask(image.hsv, "blue").any()
    result = extract_task_frame(rgb, scene.depth, scene.camera,
                                scene.influence_point + POINT_ERROR, "blue marker stain",
                                "red cube")
    assert _iou(result.feature_mask, scene.mask("stain")) > 0.8
    assert np.linalg.norm(result.frame.origin - scene.influence_point) < 0.01
