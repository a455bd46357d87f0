"""MuJoCo's offscreen renderer against the open3d raycaster on the same solids and camera."""

import numpy as np
import pytest

from tref6_ros.perception.camera import PinholeCamera
from tref6_ros.perception.mounting import look_at
from tref6_ros.sim.scenes import make_scene
from tref6_ros.sim.scenes.mujoco_render import MujocoRenderer, gl_backend, render_mujoco, scene_mjcf
from tref6_ros.sim.scenes.primitives import frame_from_axes, translation
from tref6_ros.sim.scenes.render import Lighting, render
from tref6_ros.sim.scenes.solids import Solid, to_parts

SOLIDS = [
    Solid("table", "box", (2.0, 2.0, 0.03), translation((0.6, 0.0, -0.015)), (0.7, 0.6, 0.45)),
    Solid("box", "box", (0.1, 0.05, 0.08), translation((0.6, 0.1, 0.04)), (0.8, 0.1, 0.1)),
    Solid("rod", "cylinder", (0.01, 0.2), translation((0.5, -0.1, 0.1)), (0.1, 0.2, 0.8)),
    Solid("bar", "capsule", (0.02, 0.1),
          frame_from_axes((0.7, -0.05, 0.03), (0, 0, 1), z=(1, 0, 0)), (0.1, 0.8, 0.2)),
    Solid("stain", "ellipsoid", (0.05, 0.03, 0.001), translation((0.45, 0.1, 0.001)),
          (0.9, 0.9, 0.1)),
]
# fx != fy and a principal point off the centre: the renderer must honour both.
CAMERA = PinholeCamera([[520, 0, 300], [0, 500, 260], [0, 0, 1]], 640, 480,
                       look_at([0.0, 0.1, 0.7], [0.6, 0.0, 0.05])).resized(320, 240)
LIGHT = Lighting(direction=(-0.3, 0.2, 1.0), ambient=0.4, diffuse=0.6, colour=(1.0, 0.9, 0.8))


@pytest.fixture(scope="module")
def both():
    with MujocoRenderer(SOLIDS, CAMERA, LIGHT) as renderer:
        mj = renderer.render()
    return render(to_parts(SOLIDS), CAMERA, LIGHT), mj


def test_depth_matches_the_raycaster_within_a_few_millimetres(both):
    ref, mj = both
    assert np.isfinite(mj.depth).mean() > 0.8
    same = np.isfinite(ref.depth) & np.isfinite(mj.depth)
    assert same.mean() > 0.8
    diff = np.abs(ref.depth - mj.depth)[same]
    assert np.percentile(diff, 99) < 0.003  # edges aside, the same surfaces at the same pixels
    assert np.mean(diff < 0.003) > 0.98
    assert np.mean(ref.ids == mj.ids) > 0.98  # and the same parts


def test_rgb_is_lit_and_shows_the_parts_colours(both):
    ref, mj = both
    assert mj.rgb.std() > 10
    box = mj.ids == 2
    mean = mj.rgb[box].mean(axis=0)
    assert mean[0] > 2 * mean[1] and mean[0] > 2 * mean[2]  # the red box looks red
    # the lit table has the raycaster's Lambert shade (shadows aside) within a few levels
    table = (mj.ids == 1) & (ref.ids == 1)
    assert abs(np.median(mj.rgb[table][:, 0]) - np.median(ref.rgb[table][:, 0])) < 8


def test_mjcf_and_refusals():
    gl_backend()
    xml = scene_mjcf(SOLIDS, CAMERA, LIGHT)
    assert xml.count("<geom name=") == len(SOLIDS) and 'focalpixel="260 250"' in xml
    assert "principalpixel" in xml and "castshadow" in xml
    distorted = PinholeCamera(CAMERA.K, 320, 240, CAMERA.T_base_camera, D=[0.1, 0, 0, 0])
    with pytest.raises(ValueError, match="distortion"):
        scene_mjcf(SOLIDS, distorted)
    with pytest.raises(ValueError, match="at least one"):
        scene_mjcf([])
    renderer = MujocoRenderer(SOLIDS[:1], CAMERA)
    renderer.close()
    renderer.close()
    with pytest.raises(ValueError, match="closed"):
        renderer.render()


def test_the_projects_own_scene_renders_as_meshes_with_the_same_depth():
    scene = make_scene("door", "demo", noise=False, resolution=(320, 240))
    result = render_mujoco(scene.parts, scene.camera, Lighting())
    both = np.isfinite(scene.exact_depth) & np.isfinite(result.depth)
    assert both.mean() > 0.9
    assert np.percentile(np.abs(scene.exact_depth - result.depth)[both], 99) < 0.003
    seam = scene.truth.mask("seam")
    assert np.mean(result.ids[seam] == scene.truth.ids[seam]) > 0.95
