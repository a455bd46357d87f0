"""Influence inference on real-like recordings: noise measured, rests dropped, point flagged."""

import numpy as np
import pytest

from tref6_ros.influence import detect_switches, infer_influence_point
from tref6_ros.influence.measurement import measure_recording, merge_duplicates, noise_level
from tref6_ros.sim.recordings import door_arc, reach_then_arc, record
from tref6_ros.skill.reading import read_demonstration


@pytest.mark.parametrize("rate", [30.0, 100.0, 1000.0])
@pytest.mark.parametrize("sigma", [5e-5, 5e-4, 5e-3])
def test_noise_level_of_white_noise_on_a_smooth_motion(rate, sigma):
    t = np.arange(0.0, 4.0, 1.0 / rate)
    smooth = np.stack([0.3 * np.cos(1.5 * t), 0.3 * np.sin(1.5 * t), 0.05 * t], axis=1)
    noisy = smooth + np.random.default_rng(3).normal(scale=sigma, size=smooth.shape)
    assert noise_level(noisy) == pytest.approx(sigma, rel=0.12)
    # the smooth motion alone measures far below any of these noise levels
    assert noise_level(smooth) < 0.1 * 5e-5


def test_duplicate_stamps_are_merged_and_decreasing_ones_refused():
    x = np.arange(12.0).reshape(6, 2)
    t = np.array([0.0, 0.1, 0.1, 0.2, 0.3, 0.3])
    merged, stamps = merge_duplicates(x, t)
    np.testing.assert_allclose(stamps, [0.0, 0.1, 0.2, 0.3])
    np.testing.assert_allclose(merged[1], (x[1] + x[2]) / 2)
    with pytest.raises(ValueError, match="must not decrease"):
        merge_duplicates(x, np.array([0.0, 0.1, 0.05, 0.2, 0.3, 0.4]))


def test_rests_are_dropped():
    rng = np.random.default_rng(7)
    motion = door_arc(rng, "vertical")
    rec = record(motion, rng, rate=1000.0, noise=2e-4, rest_before=1.0, rest_after=1.0)
    measure = measure_recording(rec.positions, rec.times, 0.005)
    moving_time = motion.times[-1]
    total = rec.times.size
    # about the motion's samples are kept (its slow minimum-jerk ends rest too); none of the
    # two seconds of rest
    assert 0.7 * moving_time * 1000 < measure.samples_kept < moving_time * 1000 + 50
    assert measure.samples_total == total - np.sum(np.diff(rec.times) == 0)
    assert measure.times[0] > 0.9 and measure.times[-1] < rec.times[-1] - 0.9
    est = infer_influence_point(rec.positions, rec.times, parameterization="arc_length")
    assert est.samples_kept == measure.samples_kept


def test_a_mostly_resting_recording_is_refused_with_the_numbers():
    rng = np.random.default_rng(1)
    t = np.arange(0.0, 5.0, 0.001)
    x = np.array([0.5, 0.0, 0.3]) + rng.normal(scale=5e-4, size=(t.size, 3))
    x[2500:2510] += np.linspace(0.0, 2e-3, 10)[:, None]  # a 2 mm twitch
    with pytest.raises(ValueError, match=r"mostly rest: \d+ of 5000 samples .* path length"):
        infer_influence_point(x, t, parameterization="arc_length")


@pytest.mark.parametrize("axis", ["vertical", "horizontal", "tilted"])
def test_a_noisy_dense_arc_is_within_the_target(axis):
    # 0.5 mm white noise, 1 kHz, rests and jittered, duplicated stamps: the documented call
    errors = []
    for seed in range(4):
        rng = np.random.default_rng([seed, 12])
        rec = record(door_arc(rng, axis), rng, rate=1000.0, noise=5e-4,
                     rest_before=rng.uniform(0, 1), rest_after=rng.uniform(0, 1))
        est = infer_influence_point(rec.positions, rec.times, parameterization="arc_length")
        errors.append(np.linalg.norm(est.point - rec.point))
        assert est.noise_level == pytest.approx(5e-4, rel=0.15)
        assert est.scale > 0.005 and not est.flagged
    assert np.mean(errors) <= 3e-3 and np.max(errors) <= 10e-3


def test_noise_free_input_keeps_the_default_scale():
    rng = np.random.default_rng(4)
    rec = record(door_arc(rng, "tilted"), rng, rate=100.0, rest_before=0.5, rest_after=0.5)
    est = infer_influence_point(rec.positions, rec.times, parameterization="arc_length")
    assert est.scale == 0.005 and est.noise_level < 1e-6
    assert np.linalg.norm(est.point - rec.point) < 1e-3


def test_a_recording_too_noisy_to_locate_the_point_is_flagged():
    for seed in range(3):
        rng = np.random.default_rng(seed)
        # 1 cm of noise on 16 cm of arc, 30 Hz: a few dozen samples
        motion = door_arc(rng, "vertical", radius=(0.2, 0.2), opening_deg=(45, 45))
        rec = record(motion, rng, rate=30.0, noise=1e-2, rest_before=0.3, rest_after=0.3)
        est = infer_influence_point(rec.positions, rec.times, parameterization="arc_length")
        error = np.linalg.norm(est.point - rec.point)
        assert est.flagged and est.uncertainty > 0.02
        assert est.noise_level == pytest.approx(1e-2, rel=0.3)
        # the errors (1-15 cm: the rests at the arc's ends pin it somewhat) are of the
        # size the uncertainty says, or smaller
        assert error < 3 * est.uncertainty
        relaxed = infer_influence_point(rec.positions, rec.times, parameterization="arc_length",
                                        max_uncertainty=None)
        assert not relaxed.flagged
        np.testing.assert_array_equal(relaxed.point, est.point)


def test_the_gripper_rule_finds_the_arc_of_a_two_phase_recording():
    rng = np.random.default_rng(5)
    rec = record(reach_then_arc(rng, "tilted"), rng, rate=1000.0, noise=5e-4,
                 rest_before=0.5, rest_after=0.5)
    quats = np.tile([0.0, 0.0, 0.0, 1.0], (rec.times.size, 1))
    reading = read_demonstration(rec.positions, quats, rec.gripper)
    assert abs(reading.task_phase.start - rec.switch_index) <= 1
    phase = reading.task_phase
    est = infer_influence_point(rec.positions[phase], rec.times[phase],
                                parameterization="arc_length")
    assert np.linalg.norm(est.point - rec.point) < 10e-3


@pytest.mark.parametrize("rate", [100.0, 1000.0])
def test_detect_switches_finds_the_arc_of_a_noisy_two_phase_recording(rate):
    # a reach, a grasp pause, a door arc; 0.5 mm noise, rests: the switch within 5 % of
    # the duration
    for seed in range(3):
        rng = np.random.default_rng([seed, 21])
        rec = record(reach_then_arc(rng, "horizontal"), rng, rate=rate, noise=5e-4,
                     rest_before=rng.uniform(0, 1), rest_after=rng.uniform(0, 1))
        (found,) = detect_switches(rec.positions, rec.times, parameterization="arc_length",
                                   max_switches=1)
        duration = rec.times[-1] - rec.times[0]
        assert abs(rec.times[found] - rec.times[rec.switch_index]) <= 0.05 * duration


def _door_demo_arc(seed: int):
    """The task phase of a shipped door demonstration as a clean motion to re-record."""
    from tref6_ros.sim.demos import make_demo
    from tref6_ros.sim.recordings import demonstration_arc
    from tref6_ros.skill.reading import read

    recording = make_demo("door", "demo", seed, camera="fixed")
    demo = recording.demonstration
    phase = read(demo).task_phase
    return demonstration_arc(demo.positions[phase], demo.times[phase],
                             recording.truth.influence_point)


def test_smooth_tremor_that_bends_the_directions_is_flagged_by_the_orbit_fit():
    # 2.2 mm of 1-12 Hz tremor, no white noise: the scale stays at 5 mm, the curvature
    # directions follow the tremor and point ~29 cm away with a small uncertainty of their
    # own; the orbit fitted to the positions disagrees and flags it, the point unchanged
    motion = _door_demo_arc(4)
    rng = np.random.default_rng([34, 0, 100, 1])
    amplitude = rng.uniform(0.5e-3, 3e-3)
    rec = record(motion, rng, rate=100.0, tremor=amplitude,
                 rest_before=rng.uniform(0.0, 1.0), rest_after=rng.uniform(0.0, 1.0))
    est = infer_influence_point(rec.positions, rec.times, parameterization="arc_length")
    error = np.linalg.norm(est.point - rec.point)
    assert error > 0.1 and est.scale == 0.005
    assert est.flagged and est.uncertainty >= 0.9 * error
    assert "orbit fitted to the positions" in est.flag_reason
    relaxed = infer_influence_point(rec.positions, rec.times, parameterization="arc_length",
                                    max_uncertainty=None)
    np.testing.assert_array_equal(relaxed.point, est.point)
    assert not relaxed.flagged and relaxed.flag_reason == ""
    # the same arc clean, and with 0.2 mm of white noise: close and not flagged
    for noise in (0.0, 2e-4):
        rng = np.random.default_rng([34, 1])
        clean = record(motion, rng, rate=100.0, noise=noise, rest_before=0.5, rest_after=0.5)
        good = infer_influence_point(clean.positions, clean.times, parameterization="arc_length")
        assert np.linalg.norm(good.point - clean.point) < 5e-3
        assert not good.flagged and good.flag_reason == ""


@pytest.mark.parametrize("axis", ["vertical", "tilted"])
def test_clean_and_lightly_noisy_door_arcs_are_not_flagged(axis):
    for seed in range(3):
        for noise in (0.0, 2e-4):
            rng = np.random.default_rng([seed, 21])
            rec = record(door_arc(rng, axis), rng, rate=100.0, noise=noise,
                         rest_before=0.5, rest_after=0.5)
            est = infer_influence_point(rec.positions, rec.times, parameterization="arc_length")
            assert np.linalg.norm(est.point - rec.point) < 3e-3
            assert not est.flagged and est.uncertainty < 0.005


def test_a_5mm_door_arc_at_30hz_is_within_the_target():
    # 5 mm of white noise, 30 Hz, rests of 0.5 s at both ends: the orbit fitted to the
    # positions and to the rests that sit on it (the hand holding the handle) puts the
    # hinge within the 5 mm row (mean <= 25 mm, worst <= 60 mm)
    errors = []
    for seed in range(16):
        rng = np.random.default_rng([seed, 12])
        rec = record(door_arc(rng, "vertical"), rng, rate=30.0, noise=5e-3,
                     rest_before=0.5, rest_after=0.5)
        est = infer_influence_point(rec.positions, rec.times, parameterization="arc_length")
        assert est.orbit
        errors.append(np.linalg.norm(est.point - rec.point))
    assert np.mean(errors) < 0.025 and np.max(errors) < 0.06


def test_a_rest_on_the_orbit_joins_its_fit_and_a_rest_off_it_does_not():
    from tref6_ros.influence.orbit import fit_orbit, rest_on_orbit, with_rests

    rng = np.random.default_rng(4)
    angle = np.linspace(0.0, 1.2, 60)
    centre, radius, sigma = np.array([0.5, 0.1, 0.4]), 0.4, 2e-3
    arc = centre + radius * np.stack([np.cos(angle), np.sin(angle), 0 * angle], axis=1)
    moving = arc + rng.normal(scale=sigma, size=arc.shape)
    orbit = fit_orbit(moving, centre + 0.02, sigma)
    on = arc[-1] + rng.normal(scale=sigma, size=(30, 3))  # resting at the arc's end
    off = arc[0] + np.array([0.0, -0.05, 0.03]) + rng.normal(scale=sigma, size=(30, 3))
    assert rest_on_orbit(orbit, on, sigma)
    assert not rest_on_orbit(orbit, off, sigma)
    samples = np.vstack([off, moving, on])
    mask = np.r_[np.zeros(30, bool), np.ones(60, bool), np.zeros(30, bool)]
    kept = with_rests(samples, mask, orbit, sigma)
    np.testing.assert_array_equal(kept, np.vstack([moving, on]))
    refit = fit_orbit(kept, orbit.point, sigma)
    assert np.trace(refit.covariance) < np.trace(orbit.covariance)


def test_disagreeing_cues_keep_the_better_conditioned_orbit():
    # the held-out draw 33 of the robustness benchmark's 5 mm, 30 Hz vertical-hinge cell:
    # the curvature directions put the point ~20 cm off with an uncertainty of their own
    # far below that gap (chi-square beyond 99.9 %); the orbit, far better conditioned,
    # is kept: ~1 cm from the hinge, flagged only because its own uncertainty (~23 mm)
    # exceeds the 2 cm default
    rng = np.random.default_rng([1033, 5000, 30, 0])
    motion = door_arc(rng, "vertical")
    rec = record(motion, rng, rate=30.0, noise=5e-3, rest_before=rng.uniform(0.0, 1.0),
                 rest_after=rng.uniform(0.0, 1.0))
    est = infer_influence_point(rec.positions, rec.times, parameterization="arc_length")
    assert est.orbit and np.linalg.norm(est.point - rec.point) < 0.02
    assert est.flagged and "too noisy" in est.flag_reason
    loose = infer_influence_point(rec.positions, rec.times, parameterization="arc_length",
                                  max_uncertainty=0.03)
    np.testing.assert_array_equal(loose.point, est.point)
    assert not loose.flagged and loose.flag_reason == ""
