"""Segmented inference with known switches, and switch detection (0, 1, 2 switches)."""

import numpy as np

from tref6_ros.influence import detect_switches, infer_influence_point, infer_segments
from tref6_ros.sim.pointmass import simulate


def test_known_switches_fit_each_point_exactly_without_noise():
    for fraction in (0.3, 0.5, 0.7):
        run = simulate(3, 0.0, switch_fractions=(fraction,))
        first, second = infer_segments(run.positions, run.times, run.switches)
        np.testing.assert_allclose(first.point, run.points[0], atol=1e-7)
        np.testing.assert_allclose(second.point, run.points[1], atol=1e-7)
        k = run.switches[0]
        assert first.sample_indices.max() == k - 1 and second.sample_indices.min() == k
        # one point for the whole path cannot explain both segments
        whole = infer_influence_point(run.positions, run.times)
        assert min(np.linalg.norm(whole.point - p) for p in run.points) > 0.05


def test_known_switches_with_noise_and_other_methods():
    run = simulate(4, 0.1, switch_fractions=(0.5,))
    for method in ("tref6", "paper", "triangulation"):
        estimates = infer_segments(run.positions, run.times, run.switches, method=method)
        assert len(estimates) == 2
        for est, point in zip(estimates, run.points, strict=True):
            assert np.linalg.norm(est.point - point) < 0.5, method


def test_arc_length_segments_are_resampled_phase_by_phase():
    run = simulate(4, 0.0, switch_fractions=(0.5,))
    estimates = infer_segments(
        run.positions, run.times, run.switches, parameterization="arc_length"
    )
    # each phase measured and resampled on its own: 50 samples kept each, equal fits
    assert [est.samples_kept for est in estimates] == [50, 50]
    assert estimates[0].n_samples == estimates[1].n_samples


def test_detect_no_switch_on_a_single_point():
    for seed, sigma in [(0, 0.0), (1, 0.1), (2, 0.3)]:
        run = simulate(seed, sigma)
        assert detect_switches(run.positions, run.times) == []


def test_detect_one_switch_where_the_point_changes():
    run = simulate(5, 0.0, switch_fractions=(0.3,))
    assert detect_switches(run.positions, run.times) == [30]
    run = simulate(6, 0.1, switch_fractions=(0.6,))
    (found,) = detect_switches(run.positions, run.times)
    assert abs(found - 60) <= 2


def test_detect_two_switches_with_three_points():
    run = simulate(7, 0.05, switch_fractions=(0.35, 0.7))
    found = detect_switches(run.positions, run.times)
    assert len(found) == 2
    assert abs(found[0] - 35) <= 2 and abs(found[1] - 70) <= 2
    estimates = infer_segments(run.positions, run.times, found)
    for est, point in zip(estimates, run.points, strict=True):
        assert np.linalg.norm(est.point - point) < 0.3
    assert detect_switches(run.positions, run.times, max_switches=1) != found


def test_a_suspect_fit_gets_a_second_start():
    # Seed 48, 30 % noise, 30/70: on the 29-sample first segment the first Newton run ends
    # in a local optimum with sigma ~ 1.1; scan="auto" finds the global one.
    run = simulate(48, 0.3, switch_fractions=(0.3,))
    first, _ = infer_segments(run.positions, run.times, run.switches)
    stuck, _ = infer_segments(run.positions, run.times, run.switches, scan=False)
    assert np.linalg.norm(first.point - run.points[0]) < 0.5
    assert np.linalg.norm(stuck.point - run.points[0]) > 2.0
    assert first.score > stuck.score
