"""extract_task_frame: accuracy on synthetic scenes, both depth encodings, every quality gate."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from tref6_ros.frames import TaskFrame
from tref6_ros.perception.depth import depth_to_16uc1, noise_at_one_metre
from tref6_ros.perception.grounding import extract_task_frame, overlays
from tref6_ros.perception.grounding.rgbd import RGBD, tolerance_scale
from tref6_ros.sim.scenes import make_scene


class FixedMasks:
    """A segmenter that returns given masks (to drive the geometric gates directly)."""

    name = "fixed"

    def __init__(self, feature: np.ndarray, interaction: np.ndarray) -> None:
        self.masks = [feature, interaction]

    def segment(self, image: RGBD, description: str, hint=None) -> np.ndarray:
        return self.masks.pop(0)


@pytest.fixture(scope="module")
def scenes():
    return {task: make_scene(task, "demo", seed=2) for task in ("peg", "door", "wiping")}


def _errors(result, truth) -> tuple[float, float]:
    origin = float(np.linalg.norm(result.frame.origin - truth.influence_point))
    z = result.frame.rotation[:, 2]
    return origin, float(np.degrees(np.arccos(np.clip(z @ truth.surface_normal, -1.0, 1.0))))


@pytest.mark.parametrize("task", ["peg", "door", "wiping"])
@pytest.mark.parametrize("offset", [None, (0.012, -0.008, 0.01)])
def test_frame_matches_truth_with_noisy_depth(scenes, task, offset):
    scene = scenes[task]
    truth = scene.truth
    point = None if offset is None else truth.influence_point + np.asarray(offset)
    result = extract_task_frame(
        scene.rgb, scene.depth, scene.camera, point, truth.feature, truth.interaction
    )
    origin_err, z_err = _errors(result, truth)
    assert origin_err <= 0.01 and z_err <= 3.0, (origin_err, z_err)
    assert isinstance(result.frame, TaskFrame)
    np.testing.assert_allclose(result.frame.origin, result.refined_point)
    np.testing.assert_allclose(result.frame.rotation[:, 2], result.normal, atol=1e-12)
    # The interaction point lies in the frame's yz-plane, on the +y side.
    local = result.frame.to_local_positions(result.interaction_point)
    assert abs(local[0]) < 1e-9 and local[1] > 0
    assert np.linalg.norm(result.interaction_point - truth.interaction_point) < 0.03
    assert result.feature_mask.shape == scene.depth.shape
    assert result.interaction_mask.any()
    assert set(result.timings_s) == {"segment_feature", "segment_interaction", "geometry", "total"}


def test_the_influence_point_error_does_not_move_the_refined_point(scenes):
    scene = scenes["peg"]
    truth = scene.truth
    a, b = (
        extract_task_frame(
            scene.rgb, scene.depth, scene.camera, p, truth.feature, truth.interaction
        ).refined_point
        for p in (truth.influence_point + [0.02, 0, 0.015], None)
    )
    np.testing.assert_allclose(a, b, atol=1e-9)


@pytest.mark.parametrize("task", ["peg", "door", "wiping"])
def test_16uc1_millimetres_and_float_metres_agree(scenes, task):
    scene = scenes[task]
    truth = scene.truth
    mm = depth_to_16uc1(scene.depth)
    assert mm.dtype == np.uint16 and np.all(mm[~np.isfinite(scene.depth)] == 0)
    metres = extract_task_frame(
        scene.rgb, scene.depth, scene.camera, None, truth.feature, truth.interaction
    )
    millis = extract_task_frame(scene.rgb, mm, scene.camera, None, truth.feature, truth.interaction)
    # The noisy depth is already on a 1 mm grid: both encodings carry the same readings.
    np.testing.assert_allclose(millis.frame.origin, metres.frame.origin, atol=1e-6)
    np.testing.assert_allclose(millis.frame.rotation, metres.frame.rotation, atol=1e-6)
    assert _errors(millis, truth)[0] <= 0.01


def test_params_reach_refinement_and_segmenter(scenes):
    scene = scenes["wiping"]
    truth = scene.truth
    plain = extract_task_frame(
        scene.rgb,
        scene.depth,
        scene.camera,
        truth.influence_point,
        truth.feature,
        truth.interaction,
        anchor="nearest",
    )
    # "nearest": the stain's 3D point closest to the given point, not its centre.
    d = np.linalg.norm(plain.refined_point - truth.influence_point)
    assert d < 0.005
    with pytest.raises(ValueError, match="anchor must be"):
        extract_task_frame(
            scene.rgb,
            scene.depth,
            scene.camera,
            None,
            truth.feature,
            truth.interaction,
            anchor="middle",
        )
    with pytest.raises(ValueError, match=r"unknown offline segmenter parameters \['no_such'\]"):
        extract_task_frame(
            scene.rgb, scene.depth, scene.camera, None, truth.feature, truth.interaction, no_such=1
        )


# ----------------------------------------------------------------------------- quality gates


def test_gate_too_few_valid_depth_points(scenes):
    scene = scenes["wiping"]
    truth = scene.truth
    depth = scene.depth.copy()
    stain = truth.feature_mask
    keep = np.flatnonzero(stain)[:5]
    depth[stain] = np.nan
    depth.ravel()[keep] = scene.depth.ravel()[keep]
    with pytest.raises(ValueError, match=r"too few valid depth points \(\d of \d+ mask pixels"):
        extract_task_frame(
            scene.rgb,
            depth,
            scene.camera,
            None,
            truth.feature,
            truth.interaction,
            segmenter=FixedMasks(stain, truth.interaction_mask),
        )


def test_gate_mask_empty(scenes):
    scene = scenes["peg"]
    truth = scene.truth
    with pytest.raises(ValueError, match="mask empty"):
        extract_task_frame(
            scene.rgb, scene.depth, scene.camera, None, "purple thing", truth.interaction
        )
    empty = np.zeros(scene.depth.shape, dtype=bool)
    with pytest.raises(ValueError, match="feature 'red pin': mask empty"):
        extract_task_frame(
            scene.rgb,
            scene.depth,
            scene.camera,
            None,
            "red pin",
            truth.interaction,
            segmenter=FixedMasks(empty, truth.interaction_mask),
        )


def test_gate_normal_undefined_collinear_points(scenes):
    scene = scenes["wiping"]
    truth = scene.truth
    line = np.zeros(scene.depth.shape, dtype=bool)
    v, u = np.argwhere(truth.feature_mask).mean(axis=0).round().astype(int)
    line[v, u - 30 : u + 30] = True  # one image row across the board: collinear points
    with pytest.raises(ValueError, match="normal undefined: .*collinear"):
        extract_task_frame(
            scene.rgb,
            scene.depth,
            scene.camera,
            None,
            "blue marker stain",
            truth.interaction,
            normal_support="mask",
            segmenter=FixedMasks(line, truth.interaction_mask),
        )


def test_gate_normal_undefined_rod_without_axis(scenes):
    scene = scenes["wiping"]
    truth = scene.truth
    # The round stain called a pin: its points show no axis to take as the normal.
    with pytest.raises(ValueError, match="normal undefined: the rod's points show no clear axis"):
        extract_task_frame(
            scene.rgb,
            scene.depth,
            scene.camera,
            None,
            "vertical thin blue pin",
            truth.interaction,
            segmenter=FixedMasks(truth.feature_mask, truth.interaction_mask),
        )


def test_gate_normal_undefined_not_a_surface(scenes):
    scene = scenes["peg"]
    truth = scene.truth
    # Cube and rod together called one stain: around the rod's top there is no surface.
    both = truth.feature_mask | truth.interaction_mask
    with pytest.raises(ValueError, match="normal undefined"):
        extract_task_frame(
            scene.rgb,
            scene.depth,
            scene.camera,
            truth.influence_point,
            "red stain",
            truth.interaction,
            normal_support="mask",
            anchor="nearest",
            segmenter=FixedMasks(both & truth.feature_mask, truth.interaction_mask),
        )


def test_gate_point_behind_camera_or_outside_image(scenes):
    scene = scenes["door"]
    truth = scene.truth
    behind = scene.camera.position - 0.5 * scene.camera.optical_axis
    with pytest.raises(ValueError, match="influence point is behind the camera"):
        extract_task_frame(
            scene.rgb, scene.depth, scene.camera, behind, truth.feature, truth.interaction
        )
    aside = scene.camera.backproject(np.array([[-200.0, 240.0]]), 1.0)[0]
    with pytest.raises(ValueError, match="influence point projects outside the 640x480 image"):
        extract_task_frame(
            scene.rgb, scene.depth, scene.camera, aside, truth.feature, truth.interaction
        )
    with pytest.raises(ValueError, match="influence point must be a finite 3-vector"):
        extract_task_frame(
            scene.rgb, scene.depth, scene.camera, [np.nan, 0, 0], truth.feature, truth.interaction
        )


def test_gate_bad_images(scenes):
    scene = scenes["door"]
    truth = scene.truth
    with pytest.raises(ValueError, match="not aligned"):
        extract_task_frame(
            scene.rgb, scene.depth[:-1], scene.camera, None, truth.feature, truth.interaction
        )
    with pytest.raises(ValueError, match="uint16 millimetres .* or float metres"):
        extract_task_frame(
            scene.rgb,
            np.nan_to_num(scene.depth).astype(np.int32),
            scene.camera,
            None,
            truth.feature,
            truth.interaction,
        )
    with pytest.raises(ValueError, match="camera is 320x240"):
        extract_task_frame(
            scene.rgb,
            scene.depth,
            scene.camera.resized(320, 240),
            None,
            truth.feature,
            truth.interaction,
        )


# ----------------------------------------------------------------------------- overlays


def test_debug_image_and_png(scenes, tmp_path):
    scene = scenes["door"]
    truth = scene.truth
    result = extract_task_frame(
        scene.rgb,
        scene.depth,
        scene.camera,
        truth.influence_point,
        truth.feature,
        truth.interaction,
    )
    trajectory = np.linspace(truth.interaction_point, truth.interaction_point + [0, 0.2, 0], 20)
    image = result.debug_image(scene.rgb, scene.camera, trajectory)
    assert image.shape == scene.rgb.shape and image.dtype == np.uint8
    assert not np.shares_memory(image, scene.rgb)
    # Masks tinted, and the frame's z axis drawn blue from the refined point.
    assert np.count_nonzero(np.any(image != scene.rgb, axis=2)) > result.feature_mask.sum()
    (u0, v0), (u1, v1) = scene.camera.project(
        np.vstack([result.refined_point, result.refined_point + 0.05 * result.normal])
    )[0]
    mid = np.round([(u0 + u1) / 2, (v0 + v1) / 2]).astype(int)
    patch = image[mid[1] - 1 : mid[1] + 2, mid[0] - 1 : mid[0] + 2].reshape(-1, 3)
    assert np.any((patch[:, 2] > 200) & (patch[:, 0] < 80))
    path = overlays.save_png(tmp_path / "sub" / "debug.png", image)
    back = cv2.cvtColor(cv2.imread(str(path)), cv2.COLOR_BGR2RGB)
    np.testing.assert_array_equal(back, image)


def test_vlm_overlays_draw_on_the_projected_points(scenes):
    scene = scenes["peg"]
    truth = scene.truth
    trajectory = np.linspace(truth.interaction_point, truth.influence_point + [0, 0, 0.05], 30)
    drawn = overlays.draw_trajectory(scene.rgb, scene.camera, trajectory)
    uv, _ = scene.camera.project(trajectory[15:16])
    u, v = np.round(uv[0]).astype(int)
    assert np.any(drawn[v - 2 : v + 3, u - 2 : u + 3] != scene.rgb[v - 2 : v + 3, u - 2 : u + 3])
    point = overlays.draw_influence_point(scene.rgb, scene.camera, truth.influence_point)
    rows, cols = np.nonzero(np.any(point != scene.rgb, axis=2))
    pu, pv = scene.camera.project(truth.influence_point)[0][0]
    assert abs(cols.mean() - pu) < 2 and abs(rows.mean() - pv) < 2  # marker centred on it
    with pytest.raises(ValueError, match="outside"):
        overlays.draw_influence_point(scene.rgb, scene.camera, [5.0, 5.0, 0.0])


# ---------------------------------------------------------------- noisier sensors
NOISIER = {"k_range2": 0.006, "sigma0": 0.0015}  # three times the reference sensor's noise


def test_noise_estimate_of_a_noisy_slanted_plane():
    rng = np.random.default_rng(7)
    v, u = np.mgrid[0:240, 0:320]
    plane = (0.9 + 0.001 * u + 0.0005 * v).astype(np.float64)  # 0.9-1.34 m, slanted
    for sigma in (0.001, 0.004, 0.01):
        noisy = plane + rng.normal(0.0, sigma, plane.shape) * np.maximum(1.0, plane**2)
        noisy[:, 150:160] += 0.2  # a step: edges are a minority and do not move the median
        noisy[rng.random(plane.shape) < 0.05] = np.nan
        assert noise_at_one_metre(noisy) == pytest.approx(sigma, rel=0.08)
    assert np.isnan(noise_at_one_metre(np.full((5, 5), np.nan)))


def test_tolerances_scale_with_the_measured_noise():
    nominal = make_scene("door", "demo", seed=1)
    noisier = make_scene("door", "demo", seed=1, noise_params=NOISIER)
    assert tolerance_scale(nominal.depth) == 1.0  # the reference sensor: tolerances as set
    assert 2.0 < tolerance_scale(noisier.depth) < 3.2
    assert tolerance_scale(noisier.depth, adapt_to_noise=False) == 1.0
    with pytest.raises(ValueError, match="reference_noise_m must be > 0"):
        tolerance_scale(noisier.depth, reference_noise_m=0.0)
    image = RGBD.from_images(noisier.rgb, noisier.depth, noisier.camera)
    assert image.tolerance_scale == tolerance_scale(noisier.depth)


def test_a_noisier_sensor_is_grounded_because_tolerances_adapt():
    # peg, blue rod, seed 1 with three times the noise: fixed tolerances cut the rod into
    # depth-step fragments and its top lands 35 mm off; scaled ones find it.
    scene = make_scene("peg", "red_cube-blue_rod", seed=1, noise_params=NOISIER)
    truth = scene.truth
    args = (scene.rgb, scene.depth, scene.camera, None, truth.feature, truth.interaction)
    origin_err, z_err = _errors(extract_task_frame(*args), truth)
    assert origin_err <= 0.01 and z_err <= 3.0, (origin_err, z_err)
    origin_fixed, _ = _errors(extract_task_frame(*args, adapt_to_noise=False), truth)
    assert origin_fixed > 0.02
