"""Noise models of tref6: noise proportional to the force, added to it, or on curvature."""

import numpy as np
import pytest

from tref6_ros.influence import infer_influence_point, infer_segments
from tref6_ros.influence.crb import fisher_information
from tref6_ros.sim.pointmass import simulate, simulate_sequential_2d


def _errors(runs, **options):
    """Mean error of each point, and mean log-likelihood per sample of each fit."""
    errors, scores = [], []
    for run in runs:
        fits = infer_segments(run.positions, run.times, run.switches, **options)
        errors.append([np.linalg.norm(f.point - p) for f, p in zip(fits, run.points, strict=True)])
        scores.append([f.score for f in fits])
    return np.mean(errors, axis=0), np.array(scores)


def test_auto_finds_noise_added_to_the_force():
    # The authors' sequential script adds its noise to a force of magnitude uniform(0, 1):
    # weak forces have noisy directions. "auto" sees it in the residuals and refits.
    runs = [simulate_sequential_2d(seed, 0.1, 0.5) for seed in range(8)]
    proportional, plain_scores = _errors(runs, noise="proportional")
    auto, auto_scores = _errors(runs)
    additive, _ = _errors(runs, noise="additive")
    # auto chose the additive model (its refit starts elsewhere: equal to the tolerance)
    np.testing.assert_allclose(auto, additive, rtol=1e-3)
    assert np.all(auto_scores > plain_scores)  # ... the more likely one on every segment
    assert auto[0] < 0.7 * proportional[0]  # p1, the well-posed half: 0.13 against 0.21


def test_auto_keeps_the_protocol_fit():
    # noise proportional to the force (the protocol): "auto" never refits there
    for seed in range(5):
        run = simulate(seed, 0.5)
        auto = infer_influence_point(run.positions, run.times)
        plain = infer_influence_point(run.positions, run.times, noise="proportional")
        np.testing.assert_array_equal(auto.point, plain.point)


def test_noise_model_is_checked():
    run = simulate(0, 0.1)
    with pytest.raises(ValueError, match="unknown noise model 'pink'"):
        infer_influence_point(run.positions, run.times, noise="pink")


def test_crb_with_noise_added_to_the_force():
    # a sample of force magnitude m under added noise sigma carries m^2 / sigma^2 the
    # information of the unit-direction formula
    run = simulate_sequential_2d(3, 0.1, 0.5)
    x, p, m = run.positions[1:40], run.points[0], run.magnitudes[1:40]
    d = p - x
    r2 = np.sum(d * d, axis=1)
    expect = sum(mi**2 / 0.01 * (np.eye(2) - np.outer(di, di) / ri) / ri
                 for di, ri, mi in zip(d, r2, m, strict=True))
    np.testing.assert_allclose(fisher_information(x, p, 0.1, magnitudes=m), expect, rtol=1e-10)
