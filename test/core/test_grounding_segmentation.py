"""Offline segmentation: description parsing, colour + shape segmentation on synthetic scenes."""

from __future__ import annotations

import numpy as np
import pytest

from tref6_ros.perception.grounding.rgbd import RGBD
from tref6_ros.perception.grounding.segmentation import OfflineSegmenter, make_segmenter
from tref6_ros.perception.grounding.vocabulary import (
    HANDLE,
    OBJECT,
    PLANE,
    ROD,
    STAIN,
    STRIP,
    parse_description,
)
from tref6_ros.sim.scenes import make_scene


def _iou(a: np.ndarray, b: np.ndarray) -> float:
    return float((a & b).sum() / max(1, (a | b).sum()))


@pytest.fixture(scope="module")
def scenes():
    return {task: make_scene(task, "demo", seed=1) for task in ("peg", "door", "wiping")}


def _frame(scene) -> RGBD:
    return RGBD.from_images(scene.rgb, scene.depth, scene.camera)


@pytest.mark.parametrize(
    "text, colour, shape",
    [
        ("thin blue seam", "blue", STRIP),
        ("vertical thin red pin", "red", ROD),
        ("red cube", "red", OBJECT),
        ("little metal door handle", "grey", HANDLE),
        ("white whiteboard brush", "white", OBJECT),
        ("blue marker stain", "blue", STAIN),
        (
            "The projected point corresponds to the vertical seam between the cabinet door and the "
            "frame",
            None,
            STRIP,
        ),
        ("the tilted white board", "white", PLANE),
    ],
)
def test_parse_description_reads_colour_and_head_noun(text, colour, shape):
    query = parse_description(text)
    assert (query.colour, query.shape) == (colour, shape)


def test_parse_description_rejects_empty():
    with pytest.raises(ValueError, match="non-empty"):
        parse_description("  ")


@pytest.mark.parametrize("task", ["peg", "door", "wiping"])
def test_authors_descriptions_segment_the_true_parts(scenes, task):
    scene = scenes[task]
    frame = _frame(scene)
    seg = make_segmenter("offline")
    for description, truth in (
        (scene.truth.feature, scene.truth.feature_mask),
        (scene.truth.interaction, scene.truth.interaction_mask),
    ):
        mask = seg.segment(frame, description)
        assert mask.shape == truth.shape and mask.dtype == np.bool_
        # The brush's shaded sides are grey, not white: its top alone is ~70 % of the part.
        assert _iou(mask, truth) > (0.6 if "brush" in description else 0.85), description


def test_shape_classes_of_the_found_parts(scenes):
    seg = OfflineSegmenter()
    expected = {
        ("peg", "feature"): ROD,
        ("peg", "interaction"): OBJECT,
        ("door", "feature"): STRIP,
        ("door", "interaction"): HANDLE,
        ("wiping", "feature"): STAIN,
        ("wiping", "interaction"): OBJECT,
    }
    for (task, which), shape in expected.items():
        scene = scenes[task]
        found = seg.find(_frame(scene), getattr(scene.truth, which))
        assert found.shape == shape, (task, which)


def test_hint_picks_between_same_coloured_parts():
    scene = make_scene("peg", "red_cube-red_rod", seed=0)
    frame, seg = _frame(scene), OfflineSegmenter()
    near_rod = seg.segment(frame, "red thing", hint=scene.truth.influence_point)
    near_cube = seg.segment(frame, "red thing", hint=scene.truth.interaction_point)
    assert _iou(near_rod, scene.truth.feature_mask) > 0.85
    assert _iou(near_cube, scene.truth.interaction_mask) > 0.85


def test_handle_is_split_off_a_same_coloured_cabinet():
    # Here the grey handle touches the grey cabinet frame in the image.
    scene = make_scene("door", "hinge_left-left_angled", seed=0)
    seg = OfflineSegmenter()
    mask = seg.segment(_frame(scene), "little metal door handle")
    assert _iou(mask, scene.truth.interaction_mask) > 0.8


def test_colour_absent_is_mask_empty_without_a_shape_noun(scenes):
    # With no shape noun the colour is all there is; with one, see test_grounding_transfer.
    with pytest.raises(ValueError, match="mask empty: no purple segment"):
        OfflineSegmenter().segment(_frame(scenes["peg"]), "purple thing")


def test_description_without_colour_needs_a_hint(scenes):
    scene = scenes["door"]
    frame = _frame(scene)
    with pytest.raises(ValueError, match="names no colour"):
        OfflineSegmenter().segment(frame, "vertical seam between the door and the frame")
    # With a hint on the seam, the colour is read there.
    mask = OfflineSegmenter().segment(frame, "vertical seam", hint=scene.truth.influence_point)
    assert _iou(mask, scene.truth.feature_mask) > 0.85


def test_unknown_backend_is_rejected():
    with pytest.raises(ValueError, match="unknown segmenter 'sam3'"):
        make_segmenter("sam3")


def test_a_part_stands_out_even_when_its_silhouette_reads_the_background():
    from tref6_ros.perception.grounding.shapes import ShapeParams, stand_out_fractions

    depth = np.full((60, 60), 1.0, np.float32)  # a wall 1 m away
    mask = np.zeros(depth.shape, dtype=bool)
    mask[20:40, 25:35] = True
    depth[mask] = 0.95  # a handle 5 cm in front of it
    params = ShapeParams()
    assert stand_out_fractions(mask, depth, params)[0] > 0.9
    # flying pixels: the handle's outline reads the wall's depth (mixed returns)
    outline = mask & ~np.pad(mask[1:-1, 1:-1] & mask[:-2, 1:-1] & mask[2:, 1:-1]
                             & mask[1:-1, :-2] & mask[1:-1, 2:], 1)
    depth[outline] = 0.999
    assert stand_out_fractions(mask, depth, params)[0] > 0.9
    # a part too thin to have an interior is judged by all its pixels
    thin = np.zeros(depth.shape, dtype=bool)
    thin[10:50, 5] = True
    depth[thin] = 0.95
    assert stand_out_fractions(thin, depth, params)[0] > 0.9
