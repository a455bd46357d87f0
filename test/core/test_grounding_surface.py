"""The carrier plane of a flush feature, what stands on it, and a rod's axis (issue 16).

Scenes from test/grounding_scenes.py (scene primitives, open3d raycaster, default depth
noise): a cabinet door whose hinge seam runs 3 mm from its edge with the cabinet's rim 2 cm
behind it (a few centimetres around the seam hold as much rim as door face), a bar handle of
the door's own colour, and rods 4-15 mm in radius standing on a tilted board.
"""

from __future__ import annotations

import numpy as np
import pytest
from grounding_scenes import cabinet_door, rod_on_board

from tref6_ros.perception.grounding import GroundingAmbiguous, extract_task_frame
from tref6_ros.perception.grounding.rgbd import RGBD
from tref6_ros.perception.grounding.shapes import pca
from tref6_ros.perception.grounding.surface import height_map, tighten

POINT_ERROR = np.array([0.004, -0.003, 0.005])


def _angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.degrees(np.arccos(np.clip(abs(a @ b), 0.0, 1.0))))


@pytest.mark.parametrize("handle", ["vertical", "horizontal"])
@pytest.mark.parametrize("hint", [True, False])
def test_a_bar_handle_on_a_door_of_its_own_colour(handle, hint):
    scene = cabinet_door(handle, 0.004)  # grey handle, grey door
    point = scene.influence_point + POINT_ERROR if hint else None
    result = extract_task_frame(scene.rgb, scene.depth, scene.camera, point, "thin blue seam",
                                "little metal door handle")
    assert np.linalg.norm(result.frame.origin - scene.influence_point) < 0.01
    assert _angle_deg(result.normal, scene.normal) < 3.0
    on_handle = result.interaction_mask & scene.mask("handle")
    assert on_handle.sum() > 0.9 * result.interaction_mask.sum()  # not the door, the cabinet
    assert np.linalg.norm(result.interaction_point - scene.interaction_point) < 0.015


def test_a_handle_of_a_colour_not_on_the_door_is_refused():
    scene = cabinet_door("horizontal", 0.004)  # the handle is grey: nothing red on the door
    with pytest.raises(GroundingAmbiguous, match="red"):
        extract_task_frame(scene.rgb, scene.depth, scene.camera,
                           scene.influence_point + POINT_ERROR, "thin blue seam",
                           "red door handle")


@pytest.mark.parametrize("radius", [0.015, 0.004])
@pytest.mark.parametrize("base", [True, False])
def test_a_rods_origin_lies_on_its_axis(radius, base):
    scene = rod_on_board(radius, 0.12, base)
    result = extract_task_frame(scene.rgb, scene.depth, scene.camera,
                                scene.influence_point + POINT_ERROR, "red rod", "blue cube")
    offset = result.frame.origin - scene.influence_point
    off_axis = np.linalg.norm(offset - (offset @ scene.normal) * scene.normal)
    assert off_axis < 0.002  # the PCA centroid shifted by pi/4 r: 5.5 mm off for r = 15 mm
    assert abs(offset @ scene.normal) < 0.005
    assert _angle_deg(result.normal, scene.normal) < 1.0  # the board's normal, not PCA's
    assert result.normal_inliers > 300


def test_tighten_settles_on_the_larger_of_two_parallel_surfaces():
    """A band wide enough for both a door face and the rim 2 cm behind it holds a plane
    tilted across them; the MAD-tightened band keeps the face alone."""
    rng = np.random.default_rng(0)
    face = np.column_stack([rng.uniform(-0.1, 0.1, (850, 2)), rng.normal(0, 0.002, 850)])
    rim = np.column_stack([rng.uniform(0.1, 0.115, 150), rng.uniform(-0.1, 0.1, 150),
                           rng.normal(-0.02, 0.002, 150)])
    points = np.vstack([face, rim])
    up = np.array([0.0, 0.0, 1.0])
    assert _angle_deg(pca(points)[1][:, 0], up) > 3.0  # the plane through both
    kept = tighten(points, np.ones(len(points), dtype=bool), 0.03, 20)
    assert kept[:850].mean() > 0.95 and kept[850:].mean() == 0.0
    assert _angle_deg(pca(points[kept])[1][:, 0], up) < 0.5


def test_height_map_matches_the_back_projected_points():
    scene = cabinet_door("vertical", 0.004)
    image = RGBD.from_images(scene.rgb, scene.depth, scene.camera)
    point, normal = scene.influence_point, scene.normal
    h = height_map(image, point, normal)
    points, index = image.points_of(image.valid)
    np.testing.assert_allclose(h.ravel()[index], (points - point) @ normal, atol=1e-9)
    assert np.all(np.isnan(h[~image.valid]))
