"""Each method on known cases, and the ordering of their errors on the protocol."""

import numpy as np
import pytest

from tref6_ros.influence import METHODS, infer_influence_point
from tref6_ros.influence.scores import absolute_cosine
from tref6_ros.sim.pointmass import simulate


def _rays(dim, magnitude, seed=0):
    """Samples scattered around a known point, each acceleration aimed exactly at it."""
    rng = np.random.default_rng(seed)
    point = rng.uniform(-1, 1, dim)
    x = point + rng.uniform(-3, 3, (40, dim))
    to_p = point - x
    dist = np.linalg.norm(to_p, axis=1, keepdims=True)
    a = {"unit": to_p / dist, "distance": to_p, "random": to_p * rng.uniform(0.1, 2, (40, 1))}
    return x, a[magnitude], point


@pytest.mark.parametrize("dim", [2, 3])
def test_closed_form_and_likelihood_methods_are_exact_on_exact_rays(dim):
    x, a, point = _rays(dim, "random")
    for method in ("triangulation", "tref6"):
        est = infer_influence_point(x, accelerations=a, method=method)
        np.testing.assert_allclose(est.point, point, atol=1e-8, err_msg=method)
        assert est.converged and est.n_samples == 40
        np.testing.assert_allclose(est.residuals, 0.0, atol=1e-6)
    tref6 = infer_influence_point(x, accelerations=a)
    assert tref6.noise_scale == pytest.approx(1e-6)  # kappa_max: nothing left to explain


@pytest.mark.parametrize("dim", [2, 3])
def test_adam_methods_find_their_optimum_on_cases_built_for_them(dim):
    # the directional score peaks at p for unit accelerations, the quadratic one for a = p - x
    x, unit, point = _rays(dim, "unit")
    est = infer_influence_point(x, accelerations=unit, method="paper", seed=0)
    assert np.linalg.norm(est.point - point) < 0.05
    assert est.score == pytest.approx(0.0, abs=0.02)  # S(p) = 0 at the true point
    x, dist, point = _rays(dim, "distance")
    est = infer_influence_point(x, accelerations=dist, method="quadratic", seed=0)
    assert np.linalg.norm(est.point - point) < 0.05
    # the cosine score is 1 at the point; its flat landscape (paper, Appendix) may stall
    # Adam short of it, but never below where it started
    x, a, point = _rays(dim, "random")
    est = infer_influence_point(x, accelerations=a, method="cosine", seed=0)
    assert absolute_cosine(point[None], x, a)[0] == pytest.approx(1.0)
    assert est.score >= absolute_cosine(est.path[:1], x, a)[0]


def test_estimates_carry_per_sample_vectors():
    run = simulate(6, 0.3)
    for name in METHODS:
        est = infer_influence_point(run.positions, run.times, method=name, seed=run.rng)
        n = est.n_samples
        assert est.method == name and est.point.shape == (3,)
        assert est.sample_indices.shape == est.residuals.shape == est.weights.shape == (n,)
        assert est.sample_positions.shape == (n, 3)
        assert np.all((est.weights >= 0) & (est.weights <= 1)) and est.weights.max() == 1.0
        assert np.all((est.residuals >= 0) & (est.residuals <= np.pi))
    tref6 = infer_influence_point(run.positions, run.times)
    np.testing.assert_array_equal(tref6.sample_indices, np.arange(1, 99))  # second differences
    assert tref6.noise_scale == pytest.approx(0.3, rel=0.25)
    # samples whose direction disagrees with the point weigh less
    far = tref6.residuals > np.percentile(tref6.residuals, 90)
    near = tref6.residuals < np.percentile(tref6.residuals, 10)
    assert tref6.weights[far].mean() < tref6.weights[near].mean()


def _mean_errors(sigma, seeds, methods):
    errors = {m: [] for m in methods}
    for seed in seeds:
        for method in methods:
            run = simulate(seed, sigma)
            est = infer_influence_point(run.positions, run.times, method=method, seed=run.rng)
            errors[method].append(np.linalg.norm(est.point - run.point))
    return {m: float(np.mean(v)) for m, v in errors.items()}


def test_error_ordering_on_the_protocol():
    for sigma in (0.1, 0.3, 0.5):
        err = _mean_errors(sigma, range(10), ("tref6", "paper", "triangulation"))
        assert err["tref6"] < err["paper"] < err["triangulation"], (sigma, err)
        if sigma == 0.1:
            assert err["tref6"] < 0.7 * err["paper"], err
    exact = _mean_errors(0.0, range(10), ("tref6", "triangulation", "paper"))
    assert exact["tref6"] < 1e-9 < exact["triangulation"] < exact["paper"]


def test_directional_only_variant_and_differentiation_options_run():
    run = simulate(9, 0.3)
    base = infer_influence_point(run.positions, run.times)
    for options in (
        {"magnitude": "none"},
        {"differentiation": "gradient"},
        {"differentiation": "savgol", "savgol_window": 5},
        {"smoothing": 1.0},
        {"scan": True},
        {"prior_scale": None},
    ):
        est = infer_influence_point(run.positions, run.times, **options)
        assert np.linalg.norm(est.point - base.point) < 0.5, options
        assert np.linalg.norm(est.point - run.point) < 0.6, options
