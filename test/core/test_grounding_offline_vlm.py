"""The offline VLM stand-in: phrases for the segments at the influence and interaction points."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from tref6_ros.perception.grounding import describe, extract_task_frame, make_vlm
from tref6_ros.perception.grounding.config import section
from tref6_ros.sim.scenes import make_scene

EXPECTED = {
    "peg": ("vertical thin red pin", "red cube"),
    "door": ("thin blue seam", "little metal handle"),
    "wiping": ("blue marker stain", "white block"),
}


@pytest.fixture(scope="module")
def scenes():
    return {task: make_scene(task, "demo", seed=3) for task in EXPECTED}


def _trajectory(truth) -> np.ndarray:
    """A stand-in demonstration: from just above the grasp towards the influence point."""
    return np.linspace(
        truth.interaction_point + [0.0, 0.0, 0.01], truth.influence_point + [0.0, 0.0, 0.06], 25
    )


@pytest.mark.parametrize("task", list(EXPECTED))
def test_offline_phrases_and_the_frame_they_give(scenes, task):
    scene = scenes[task]
    truth = scene.truth
    inferred = truth.influence_point + np.array([0.006, -0.004, 0.008])  # an inference error
    result = describe(scene.rgb, scene.camera, _trajectory(truth), inferred, depth=scene.depth)
    assert result.backend == "offline"
    assert result.task_label == section("vlm")["offline"]["task_label"]
    assert (result.feature, result.interaction) == EXPECTED[task]
    # The stand-in's phrases ground to the same frame as the authors' descriptions.
    ours = extract_task_frame(
        scene.rgb, scene.depth, scene.camera, inferred, result.feature, result.interaction
    )
    authors = extract_task_frame(
        scene.rgb, scene.depth, scene.camera, inferred, truth.feature, truth.interaction
    )
    np.testing.assert_allclose(ours.frame.origin, authors.frame.origin, atol=2e-3)
    assert np.linalg.norm(ours.frame.origin - truth.influence_point) < 0.01


def test_offline_vlm_takes_label_and_interaction_sample_from_parameters(scenes):
    scene = scenes["peg"]
    truth = scene.truth
    trajectory = _trajectory(truth)[::-1]  # now the grasp is the last sample
    result = describe(
        scene.rgb,
        scene.camera,
        trajectory,
        truth.influence_point,
        depth=scene.depth,
        task_label="drop the cube over the pin",
        interaction_index=-1,
    )
    assert result.task_label == "drop the cube over the pin"
    assert result.interaction == "red cube"


def test_ring_is_named_a_ring():
    scene = make_scene("peg", "green_ring-blue_rod", seed=0)
    truth = scene.truth
    result = describe(
        scene.rgb, scene.camera, _trajectory(truth), truth.influence_point, depth=scene.depth
    )
    assert result.interaction == "green ring"
    assert result.feature == "vertical thin blue pin"


def test_vlm_images_saved_as_png(scenes, tmp_path):
    scene = scenes["door"]
    truth = scene.truth
    result = describe(
        scene.rgb,
        scene.camera,
        _trajectory(truth),
        truth.influence_point,
        depth=scene.depth,
        save_dir=tmp_path,
    )
    for name, image in (
        ("vlm_trajectory.png", result.trajectory_image),
        ("vlm_influence_point.png", result.point_image),
    ):
        back = cv2.cvtColor(cv2.imread(str(tmp_path / name)), cv2.COLOR_BGR2RGB)
        np.testing.assert_array_equal(back, image)


def test_offline_vlm_errors(scenes):
    scene = scenes["wiping"]
    truth = scene.truth
    with pytest.raises(ValueError, match="needs the depth image"):
        describe(scene.rgb, scene.camera, _trajectory(truth), truth.influence_point)
    far = scene.camera.position + 0.3 * scene.camera.optical_axis  # in front, in mid-air
    with pytest.raises(ValueError, match="no segment within 0.06 m of the influence point"):
        describe(scene.rgb, scene.camera, _trajectory(truth), far, depth=scene.depth)
    with pytest.raises(ValueError, match="trajectory contains NaN"):
        describe(
            scene.rgb,
            scene.camera,
            np.full((3, 3), np.nan),
            truth.influence_point,
            depth=scene.depth,
        )
    with pytest.raises(ValueError, match="influence point must be a finite 3-vector"):
        describe(scene.rgb, scene.camera, _trajectory(truth), [0.1, 0.2], depth=scene.depth)
    with pytest.raises(ValueError, match="non-empty task_label"):
        make_vlm("offline", task_label=" ")
    with pytest.raises(ValueError, match=r"unknown offline VLM parameters \['model'\]"):
        make_vlm("offline", model="gpt-4o")
    with pytest.raises(ValueError, match="unknown VLM backend 'llava'"):
        make_vlm("llava")
