"""Synthetic RGB-D scenes: every variation, its ground truth, the noise model, determinism."""

from __future__ import annotations

import numpy as np
import pytest

from tref6_ros.perception.camera import REALSENSE_D435, PinholeCamera
from tref6_ros.perception.mounting import look_at, wrist_camera_pose
from tref6_ros.sim.scenes import list_variations, make_scene, noise_model, wrist_observation_pose
from tref6_ros.sim.scenes.noise import DepthNoise, apply_depth_noise, depth_edges

TASKS = ("peg", "door", "wiping")
ALL = [(t, v) for t in TASKS for v in list_variations(t, include_demo=True)]

_cache: dict = {}


def _exact(task: str, variation: str, camera: str = "fixed"):
    """Noise-free scene at full resolution, rendered once per test session."""
    key = (task, variation, camera)
    if key not in _cache:
        _cache[key] = make_scene(task, variation, noise=False, camera=camera)
    return _cache[key]


def _inverse_depth_at(depth: np.ndarray, uv: np.ndarray) -> float:
    """Depth at sub-pixel ``uv`` by bilinear interpolation of 1/z (exact on a plane)."""
    u0, v0 = int(np.floor(uv[0])), int(np.floor(uv[1]))
    a, b = uv[0] - u0, uv[1] - v0
    inv = 1.0 / depth[v0 : v0 + 2, u0 : u0 + 2].astype(np.float64)
    w = np.array([[(1 - a) * (1 - b), a * (1 - b)], [(1 - a) * b, a * b]])
    return float(1.0 / np.sum(w * inv))


def test_variations_match_the_papers_tables():
    peg, door, wiping = (list_variations(t) for t in TASKS)
    assert len(peg) == 15 and len(door) == 12 and len(wiping) == 9
    objects = {v.split("-")[0] for v in peg}
    rods = {v.split("-")[1] for v in peg}
    assert objects == {"red_cube", "blue_cap", "green_ring"}
    assert rods == {f"{c}_rod" for c in ("red", "blue", "yellow", "purple", "green")}
    assert {v.split("-")[0] for v in door} == {
        f"hinge_{h}" for h in ("right", "left", "bottom", "top")
    }
    assert {v.split("-")[1] for v in door} == {"frontal", "left_angled", "right_angled"}
    assert {v.split("-")[1] for v in wiping} == {"tilt_30", "tilt_45", "tilt_90"}
    assert {v.split("-")[0] for v in wiping} == {"blue_stain", "black_stain", "red_stain"}
    assert list_variations("door", include_demo=True)[0] == "demo"


@pytest.mark.parametrize("camera", ["fixed", "wrist"])
@pytest.mark.parametrize(("task", "variation"), ALL)
def test_truth_points_are_visible_and_match_rendered_depth(task, variation, camera):
    s = _exact(task, variation, camera)
    t = s.truth
    assert s.rgb.shape == (s.camera.height, s.camera.width, 3) and s.rgb.dtype == np.uint8
    assert s.depth.dtype == np.float32 and np.array_equal(s.depth, s.exact_depth, equal_nan=True)
    uv, z = s.camera.project(np.vstack([t.influence_point, t.interaction_point]))
    assert s.camera.in_image(uv, margin=2).all()
    u, v = np.rint(uv[0]).astype(int)
    # The influence feature is what the camera sees there (not occluded) ...
    assert t.labels[int(t.ids[v, u])] == t.feature_part
    # ... at the truth point's depth: at the nearest pixel within 2 mm, and exactly (0.1 mm)
    # when interpolated on the feature's plane.
    assert abs(s.depth[v, u] - z[0]) < 0.002
    u0, v0 = np.floor(uv[0]).astype(int)
    if np.all(t.ids[v0 : v0 + 2, u0 : u0 + 2] == t.ids[v, u]):
        assert abs(_inverse_depth_at(s.depth, uv[0]) - z[0]) < 1e-4
    # The interaction point lies on its part (within a pixel: the ring's rim is thin).
    ui, vi = np.rint(uv[1]).astype(int)
    near = t.ids[vi - 1 : vi + 2, ui - 1 : ui + 2]
    assert any(t.labels.get(int(i)) == t.interaction_part for i in near.ravel())
    assert t.feature_mask.sum() > 30 and t.interaction_mask.sum() > 30
    assert np.linalg.norm(t.surface_normal) == pytest.approx(1.0)
    # On the rod or hinge axis; on the board plane up to the stain's 0.5 mm of ink.
    assert t.constraint.distance(t.influence_point)[0] < 0.0006


@pytest.mark.parametrize("variation", list_variations("peg"))
def test_peg_truth(variation):
    s = _exact("peg", variation)
    t = s.truth
    np.testing.assert_allclose(t.surface_normal, [0, 0, 1])
    assert t.influence_point[2] == pytest.approx(t.params["rod_height"])
    assert t.feature == f"vertical thin {t.params['rod']} pin"
    assert t.interaction == t.params["object"].replace("_", " ")
    # The rendered rod surface is a cylinder of the rod's radius around the truth axis.
    rod = s.camera.depth_to_points(s.depth, t.feature_mask)
    side = rod[rod[:, 2] < t.influence_point[2] - 0.003]
    r = t.constraint.distance(side)
    assert np.median(r) == pytest.approx(t.params["rod_radius"], abs=0.0005)
    # Every place is within the Gen3's reach.
    assert 0.3 < np.linalg.norm(t.influence_point[:2]) < 0.8
    assert 0.3 < np.linalg.norm(t.interaction_point[:2]) < 0.8


def test_peg_heights_and_places_differ():
    tops = {
        make_scene("peg", f"red_cube-{c}_rod", noise=False, resolution=(64, 48))
        .truth.influence_point.round(3)
        .tobytes()
        for c in ("red", "blue", "yellow", "purple", "green")
    }
    assert len(tops) == 5


def _front_normal(points: np.ndarray, truth) -> np.ndarray:
    """Plane fit on the points of a part's front face (within 2 mm of the truth plane:
    a box part also shows its edges); asserts that the front face is most of the part."""
    d = (points - truth.influence_point) @ truth.surface_normal
    front = points[np.abs(d - np.median(d)) < 0.002]
    assert len(front) > 0.9 * len(points)
    centred = front - front.mean(axis=0)
    return np.linalg.svd(centred, full_matrices=False)[2][-1]


@pytest.mark.parametrize("variation", list_variations("door"))
def test_door_truth(variation):
    s = _exact("door", variation)
    t = s.truth
    hinge = t.params["hinge"]
    axis = t.constraint.vector
    # Vertical axis for a hinge at the side, horizontal for bottom and top.
    assert abs(axis[2]) == pytest.approx(1.0 if hinge in ("right", "left") else 0.0, abs=1e-9)
    assert abs(t.surface_normal @ axis) < 1e-9
    # The door's rendered front has the truth normal (plane fit on its pixels).
    door = s.camera.depth_to_points(s.depth, t.mask("door"))
    n = _front_normal(door, t)
    assert abs(n @ t.surface_normal) > np.cos(np.deg2rad(0.1))
    # The handle sits on the free edge, 'handle_radius' from the axis.
    r = t.constraint.distance(t.interaction_point)[0]
    assert r == pytest.approx(t.params["handle_radius"], abs=1e-9)
    assert 0.2 < r < 0.35
    assert t.feature == "thin blue seam" and t.interaction == "little metal door handle"


def test_door_opens_about_its_axis_by_the_given_angle():
    closed = make_scene("door", "hinge_left-right_angled", noise=False, resolution=(320, 240))
    opened = make_scene(
        "door", "hinge_left-right_angled", noise=False, resolution=(320, 240), door_angle=np.pi / 3
    )
    c, o = closed.truth, opened.truth
    np.testing.assert_allclose(o.influence_point, c.influence_point)
    np.testing.assert_allclose(o.constraint.vector, c.constraint.vector)
    angle = np.degrees(np.arccos(np.clip(c.surface_normal @ o.surface_normal, -1, 1)))
    assert angle == pytest.approx(60.0, abs=1e-6)
    # The handle moved on its circle around the axis, outwards (towards the old normal).
    r_c = c.constraint.distance(c.interaction_point)[0]
    assert o.constraint.distance(o.interaction_point)[0] == pytest.approx(r_c)
    assert (o.interaction_point - c.interaction_point) @ c.surface_normal > 0.1
    # Positive rotation about the axis is opening: the cross product agrees.
    lever = c.interaction_point - c.influence_point
    assert np.cross(c.constraint.vector, lever) @ c.surface_normal > 0
    assert not np.array_equal(closed.truth.mask("handle"), opened.truth.mask("handle"))
    with pytest.raises(ValueError, match="door_angle"):
        make_scene("door", "demo", door_angle=-0.1)


@pytest.mark.parametrize("variation", list_variations("wiping"))
def test_wiping_truth(variation):
    s = _exact("wiping", variation)
    t = s.truth
    tilt = t.params["tilt_deg"]
    # The board's normal makes the tilt angle with the vertical.
    assert np.degrees(np.arccos(t.surface_normal[2])) == pytest.approx(tilt)
    board = s.camera.depth_to_points(s.depth, t.mask("board"))
    assert abs(_front_normal(board, t) @ t.surface_normal) > np.cos(np.deg2rad(0.1))
    assert t.constraint.kind == "plane"
    assert np.median(t.constraint.distance(board)) < 1e-4
    assert t.feature == f"{t.params['stain']} marker stain"
    assert t.interaction == "white whiteboard brush"


def test_layout_demo_moves_objects_to_the_demonstrations_places():
    demo = _exact("peg", "demo")
    priv = make_scene("peg", "blue_cap-yellow_rod", noise=False, resolution=(64, 48), layout="demo")
    np.testing.assert_allclose(priv.truth.params["rod_xy"], demo.truth.params["rod_xy"])
    assert priv.truth.params["rod_height"] == 0.15  # the yellow rod keeps its height
    with pytest.raises(ValueError, match="layout"):
        make_scene("peg", "demo", layout="random")


def test_distractor_rods():
    s = make_scene("peg", "green_ring-purple_rod", noise=False, distractors=True)
    names = set(s.truth.labels.values())
    assert {"rod", "rod_red", "rod_blue", "rod_yellow", "rod_green"} <= names
    assert "rod_purple" not in names
    t = s.truth
    uv, _ = s.camera.project(t.influence_point)
    u, v = np.rint(uv[0]).astype(int)
    assert t.labels[int(t.ids[v, u])] == "rod"
    assert t.feature == "vertical thin purple pin"


def test_wrist_scene_camera_follows_the_arm_pose():
    s = _exact("door", "demo", "wrist")
    np.testing.assert_allclose(s.T_base_ee, wrist_observation_pose("door"))
    np.testing.assert_allclose(s.camera.T_base_camera, wrist_camera_pose(s.T_base_ee), atol=1e-12)
    assert s.camera.fx == 653.68 and s.camera.frame_id == "camera_color_frame"
    assert _exact("door", "demo").T_base_ee is None
    # Another arm pose: the camera moves with it.
    T = s.T_base_ee.copy()
    T[:3, 3] += [0.05, -0.03, 0.02]
    moved = make_scene("door", "demo", camera="wrist", T_base_ee=T, resolution=(64, 48))
    np.testing.assert_allclose(moved.camera.position - s.camera.position, [0.05, -0.03, 0.02])


def test_wrist_observation_poses_are_reachable():
    robot = pytest.importorskip("tref6_ros.robot")
    gen3 = robot.Gen3()
    for task in TASKS:
        T = wrist_observation_pose(task)
        q = gen3.ik(T, gen3.named_pose("home"))
        np.testing.assert_allclose(gen3.fk(q), T, atol=1e-5)


def test_distorted_camera_renders_consistently_with_its_projection():
    T = look_at([0.05, 0.1, 0.7], [0.55, 0.1, 0.2])
    cam = PinholeCamera(REALSENSE_D435.K, 640, 480, T, D=[0.15, -0.3, 0.001, 0.0, 0.1])
    s = make_scene("peg", "demo", noise=False, camera=cam)
    uv, z = cam.project(s.truth.influence_point)
    u, v = np.rint(uv[0]).astype(int)
    assert s.truth.labels[int(s.truth.ids[v, u])] == "rod"
    assert abs(s.depth[v, u] - z[0]) < 0.002
    # Back-projecting the rendered depth lands on the rendered surface: the rod top.
    p = cam.backproject(uv, [s.depth[v, u]])[0]
    assert np.linalg.norm(p - s.truth.influence_point) < 0.004


def test_scenes_are_deterministic_by_seed():
    a = make_scene("wiping", "red_stain-tilt_30", seed=7, resolution=(160, 120), jitter=0.02)
    b = make_scene("wiping", "red_stain-tilt_30", seed=7, resolution=(160, 120), jitter=0.02)
    c = make_scene("wiping", "red_stain-tilt_30", seed=8, resolution=(160, 120), jitter=0.02)
    assert np.array_equal(a.depth, b.depth, equal_nan=True) and np.array_equal(a.rgb, b.rgb)
    np.testing.assert_array_equal(a.truth.influence_point, b.truth.influence_point)
    assert not np.array_equal(a.depth, c.depth, equal_nan=True)
    assert np.linalg.norm(a.truth.influence_point - c.truth.influence_point) > 1e-4
    # Noise does not move anything: the same seed without noise has the same layout.
    exact = make_scene(
        "wiping", "red_stain-tilt_30", seed=7, noise=False, resolution=(160, 120), jitter=0.02
    )
    np.testing.assert_array_equal(exact.truth.influence_point, a.truth.influence_point)
    np.testing.assert_array_equal(exact.depth, a.exact_depth)
    # Without jitter the layout is the table's, whatever the seed.
    d0 = make_scene("wiping", "demo", seed=1, noise=False, resolution=(32, 24))
    d1 = make_scene("wiping", "demo", seed=2, noise=False, resolution=(32, 24))
    np.testing.assert_array_equal(d0.truth.influence_point, d1.truth.influence_point)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"task": "pour"}, "unknown task"),
        ({"task": "peg", "variation": "red_cube-pink_rod"}, "unknown peg variation"),
        ({"task": "door", "variation": "hinge_middle-frontal"}, "unknown door variation"),
        ({"task": "wiping", "variation": "blue_stain-tilt_60"}, "unknown wiping variation"),
        ({"task": "wiping", "door_angle": 0.3}, "do not apply"),
        ({"task": "peg", "camera": "ceiling"}, "camera must be"),
        ({"task": "peg", "seed": -1}, "seed"),
        ({"task": "peg", "T_base_ee": np.eye(4)}, "camera='wrist'"),
        ({"task": "peg", "noise_params": {"sigma": 1}}, "unknown depth-noise"),
    ],
)
def test_bad_requests_are_clear_errors(kwargs, match):
    with pytest.raises(ValueError, match=match):
        make_scene(**{"variation": "demo", "resolution": (32, 24), **kwargs})


# ---------------------------------------------------------------------- noise model


def test_noise_grows_with_the_square_of_range():
    model = DepthNoise(sigma0=0.0, quantisation=0.0, speckle_dropout=0.0)
    rng = np.random.default_rng(0)
    stds = {}
    for z in (0.5, 1.0, 2.0):
        depth = np.full((200, 200), z, np.float32)
        noisy = apply_depth_noise(depth, np.ones_like(depth), rng, model)
        stds[z] = np.nanstd(noisy - z)
        assert abs(np.nanmean(noisy - z)) < 3 * stds[z] / 200  # unbiased
    assert stds[1.0] == pytest.approx(model.k_range2, rel=0.03)
    assert stds[2.0] / stds[1.0] == pytest.approx(4.0, rel=0.05)
    assert stds[0.5] / stds[1.0] == pytest.approx(0.25, rel=0.05)
    # Oblique surfaces are noisier.
    depth = np.full((200, 200), 1.0, np.float32)
    oblique = apply_depth_noise(depth, np.full_like(depth, np.cos(np.deg2rad(70))), rng, model)
    assert np.nanstd(oblique - 1.0) > 1.2 * stds[1.0]


def test_noise_quantises_to_millimetres():
    depth = np.random.default_rng(1).uniform(0.4, 1.5, (100, 100)).astype(np.float32)
    noisy = apply_depth_noise(depth, np.ones_like(depth), np.random.default_rng(2), noise_model())
    mm = noisy[np.isfinite(noisy)].astype(np.float64) * 1000.0
    np.testing.assert_allclose(mm, np.rint(mm), atol=1e-3)
    assert np.unique(np.rint(mm)).size > 500


def test_flying_pixels_read_between_the_surfaces_of_an_edge():
    depth = np.full((100, 100), 1.0, np.float32)
    depth[:, :50] = 0.6  # a near object on the left: columns 49 (near) and 50 (far) are the edge
    cos = np.ones_like(depth)
    plain = DepthNoise(speckle_dropout=0.0, edge_dropout=0.0, quantisation=0.0)
    flying = DepthNoise(**{**plain.__dict__, "flying_pixels": 1.0})
    base = apply_depth_noise(depth, cos, np.random.default_rng(4), plain)
    mixed = apply_depth_noise(depth, cos, np.random.default_rng(4), flying)
    edge = mixed[:, 49:51]
    assert np.all((edge >= 0.6) & (edge <= 1.0))
    assert np.mean(edge) == pytest.approx(0.8, abs=0.04)  # uniform over the 0.4 m gap
    assert np.std(edge) == pytest.approx(0.4 / np.sqrt(12), rel=0.2)
    # away from the edge nothing changes: the feature draws after the axial noise
    np.testing.assert_array_equal(mixed[:, :48], base[:, :48])
    np.testing.assert_array_equal(mixed[:, 52:], base[:, 52:])
    assert np.all(np.abs(base[:, 49:51] - depth[:, 49:51]) < 0.02)
    with pytest.raises(ValueError, match="flying_pixels"):
        DepthNoise.from_dict({"flying_pixels": 1.5})


def test_dropouts_at_depth_edges_and_grazing_angles():
    model = DepthNoise(speckle_dropout=0.0)
    depth = np.full((100, 100), 1.0, np.float32)
    depth[:, :50] = 0.6  # a near object on the left
    edges = depth_edges(depth, model.edge_jump, model.edge_width)
    assert edges[:, 50].all() and not edges[:, 49].any() and not edges[:, 52:].any()
    noisy = apply_depth_noise(depth, np.ones_like(depth), np.random.default_rng(3), model)
    lost = np.isnan(noisy)
    assert lost[:, 50].mean() == pytest.approx(model.edge_dropout, abs=0.15)
    assert lost[:, :49].mean() == 0.0 and lost[:, 52:].mean() == 0.0
    cos = np.full_like(depth, np.cos(np.deg2rad(30.0)))
    cos[:20] = np.cos(np.deg2rad(89.0))
    graze = apply_depth_noise(np.full_like(depth, 0.8), cos, np.random.default_rng(4), model)
    assert np.isnan(graze[:20]).all() and np.isfinite(graze[20:]).all()


def test_noisy_scene_loses_depth_where_a_sensor_would():
    s = make_scene("peg", "red_cube-yellow_rod", seed=3)
    exact = s.exact_depth
    edges = depth_edges(exact, 0.02, 1)
    lost = np.isnan(s.depth) & np.isfinite(exact)
    assert lost[edges].mean() > 0.3  # occlusion shadows behind the rod and the cube
    assert lost[~edges & np.isfinite(exact)].mean() < 0.01
    ok = np.isfinite(s.depth) & (exact > 0.8) & (exact < 1.0) & ~edges
    err = s.depth[ok] - exact[ok]
    assert 0.0015 < np.std(err) < 0.003  # 2.5 mm at 1 m, 1.8 mm at 0.8 m, more when oblique
    assert not np.array_equal(
        s.rgb, make_scene("peg", "red_cube-yellow_rod", seed=3, noise=False).rgb
    )
