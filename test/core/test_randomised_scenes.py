"""The randomised scene generator: deterministic per seed, covering its ranges, well formed."""

import numpy as np
import pytest

from tref6_ros.sim.scenes.randomised import (
    HANDLES,
    SPLITS,
    TASKS,
    generate,
    kelvin_rgb,
    render_randomised,
)


def _signature(spec):
    return (
        [(s.name, s.kind, s.size, s.T.round(12).tobytes(), s.albedo) for s in spec.solids],
        spec.camera.K.tobytes(),
        spec.camera.T_base_camera.tobytes(),
        spec.guess.tobytes(),
        spec.truth.feature,
        spec.truth.interaction,
        spec.lighting,
    )


def test_a_seed_draws_the_same_scene_every_time_and_other_seeds_differ():
    for task in TASKS:
        assert _signature(generate(7, "tuning", task)) == _signature(generate(7, "tuning", task))
    a, b = generate(3, "tuning"), generate(3, "held-out")
    assert _signature(a) != _signature(b)
    assert _signature(generate(4, "tuning")) != _signature(generate(5, "tuning"))


@pytest.fixture(scope="module")
def drawn():
    return [generate(seed, "tuning") for seed in range(90)]


def test_the_draws_cover_the_issue_ranges(drawn):
    p = [s.params for s in drawn]
    tilt = [x["tilt_deg"] for x in p]
    assert 0.0 <= min(tilt) < 10.0 and 65.0 < max(tilt) <= 80.0 + 1e-6
    widths = {x["width"] for x in p}
    assert min(widths) <= 480 and max(widths) == 1280 and 640 in widths
    fx = [x["fx"] for x in p]
    assert 300.0 <= min(fx) and max(fx) <= 900.0 and max(fx) - min(fx) > 300.0
    dist = [x["distance_m"] for x in p]
    assert 0.4 <= min(dist) < 0.6 and 1.3 < max(dist) <= 1.5
    oblique = [x["oblique_deg"] for x in p]
    assert max(oblique) <= 70.0 and max(oblique) > 50.0
    assert any(not np.isclose(s.camera.fx, s.camera.fy) for s in drawn)
    intensity = [x["intensity"] for x in p]
    assert 0.4 <= min(intensity) < 0.6 and 1.0 < max(intensity) <= 1.2
    assert {x["surface"] for x in p} == {"board", "panel", "wall"}
    assert any(x["occluded"] > 0 for x in p) and max(x["occluded"] for x in p) <= 0.5
    assert any(x["same_colour"] > 0 for x in p)
    doors = [x for x in p if "handle" in x]
    assert {x["seam"] for x in doors} == {"flush", "proud"}
    assert len({x["handle"] for x in doors}) >= 4 and {x["handle"] for x in doors} <= set(HANDLES)
    rods = [x for x in p if "rod_radius_m" in x]
    assert all(0.003 <= x["rod_radius_m"] <= 0.015 for x in rods)
    assert all(0.05 <= x["rod_height_m"] <= 0.25 for x in rods)
    stains = {x["stain_shape"] for x in p if "stain_shape" in x}
    assert stains == {"ellipse", "streak", "blob"}


def test_the_wide_split_draws_beyond_the_tuning_ranges():
    wide = SPLITS["held-out-wide"][1]
    tuning = SPLITS["tuning"][1]
    assert wide.distance_m[1] > tuning.distance_m[1] and wide.intensity[0] < tuning.intensity[0]
    spec = generate(0, "held-out-wide")
    assert spec.split == "held-out-wide" and spec.truth.feature


def test_truth_guess_and_phrases_are_consistent(drawn):
    for spec in drawn[:30]:
        t = spec.truth
        err = np.linalg.norm(spec.guess - t.influence_point)
        assert 0.0 < err < 0.06
        uv, ok = spec.camera.project(t.influence_point[None])
        assert ok[0] and spec.camera.in_image(uv)[0]
        assert np.isclose(np.linalg.norm(t.surface_normal), 1.0)
        # the normal faces the camera
        assert (spec.camera.position - t.influence_point) @ t.surface_normal > 0
        assert t.feature != t.interaction and len(t.feature.split()) >= 2


def test_rendered_scene_shows_the_feature_and_keeps_the_truth():
    spec = generate(2, "tuning", "peg")
    scene = render_randomised(spec, "open3d")
    assert scene.rgb.shape == (spec.camera.height, spec.camera.width, 3)
    assert scene.truth.feature_mask.sum() > 20 and scene.truth.interaction_mask.sum() > 20
    assert np.isfinite(scene.depth).mean() > 0.5
    with pytest.raises(ValueError, match="renderer"):
        render_randomised(spec, "blender")


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="split"):
        generate(0, "test")
    with pytest.raises(ValueError, match="seed"):
        generate(-1)
    with pytest.raises(ValueError, match="task"):
        generate(0, "tuning", "juggling")


def test_colour_temperature_is_warm_to_cool():
    warm, cool = kelvin_rgb(2700), kelvin_rgb(6500)
    assert warm[0] == 1.0 and warm[2] < 0.6 and cool.min() > 0.9
