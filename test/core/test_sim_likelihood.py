"""The protocol's exact likelihood (tref6_ros.sim.likelihood): the sequential yardstick."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from tref6_ros.benchmarks.influence.cli import parse_args
from tref6_ros.benchmarks.influence.plan import make_plan
from tref6_ros.benchmarks.influence.report import sequential_markdown
from tref6_ros.benchmarks.influence.sequential import sequential_task
from tref6_ros.influence import infer_influence_point
from tref6_ros.influence.derivatives import second_difference
from tref6_ros.sim.likelihood import log_likelihood, maximum_likelihood
from tref6_ros.sim.pointmass import simulate


def defining_integral(point, x, a, sigma) -> float:
    """log of int_0^1 N(a; u r e, (u r sigma)^2 I) du, by quadrature in log u."""
    d = point - x
    r = np.linalg.norm(d)
    e, dim = d / r, len(d)

    def density(v: float) -> float:
        u = math.exp(v)
        sd = u * r * sigma
        return u * (2 * math.pi * sd**2) ** (-dim / 2) * math.exp(
            -np.sum((a - u * r * e) ** 2) / (2 * sd**2)
        )

    # the integrand peaks near log(|a| / r) with a width of about sigma in log u
    peak = math.log(np.linalg.norm(a) / r)
    value = quad(density, peak - 60 * sigma - 5, 0, points=[min(peak, -1e-9)], limit=2000,
                 epsabs=0, epsrel=1e-11)[0]
    return math.log(value)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("sigma", [0.01, 0.1, 0.3, 0.8])
def test_closed_form_matches_the_defining_integral(dim, sigma):
    rng = np.random.default_rng(dim * 100 + int(sigma * 100))
    for _ in range(12):
        x, p = rng.normal(size=dim), 3 * rng.normal(size=dim)
        d = p - x
        r = np.linalg.norm(d)
        u = rng.uniform() ** 3  # small magnitudes too: the integrand is sharpest there
        a = u * r * (d / r + rng.normal(0, sigma, dim))
        expected = defining_integral(p, x, a, sigma)
        assert log_likelihood(p, x[None], a[None], sigma) == pytest.approx(expected, rel=1e-8,
                                                                             abs=1e-8)


def test_maximum_beats_tref6_on_the_protocol_at_30_percent():
    # The exact law knows u ~ U(0, 1) and sigma: on seeds 0-9 it lands closer than tref6,
    # which knows neither (seeds 0-9: 0.135; 0-49: 0.112 against tref6's 0.124).
    tref6, exact = [], []
    for seed in range(10):
        run = simulate(seed, 0.3)
        idx, acc = second_difference(run.positions, run.times)
        start = infer_influence_point(run.positions, run.times).point
        best = maximum_likelihood(run.positions[idx], acc, 0.3, start)
        value = log_likelihood(best, run.positions[idx], acc, 0.3)
        assert value >= log_likelihood(start, run.positions[idx], acc, 0.3)
        assert value >= log_likelihood(run.point, run.positions[idx], acc, 0.3)
        tref6.append(np.linalg.norm(start - run.point))
        exact.append(np.linalg.norm(best - run.point))
    assert np.mean(exact) < np.mean(tref6)
    assert np.mean(exact) < 0.14


def test_exact_forces_put_the_maximum_on_the_point():
    run = simulate(3, 0.1)
    idx, acc = second_difference(run.positions, run.times)
    start = run.point + np.array([0.3, -0.2, 0.1])
    assert np.linalg.norm(maximum_likelihood(run.positions[idx], acc, 0.1, start) - run.point) < 0.1


def test_bad_input_is_refused():
    x, a = np.zeros((1, 3)), np.ones((1, 3))
    with pytest.raises(ValueError, match="sigma must be > 0"):
        log_likelihood(np.ones(3), x, a, 0.0)
    with pytest.raises(ValueError, match="2-D or 3-D"):
        log_likelihood(np.ones(4), np.zeros((1, 4)), np.ones((1, 4)), 0.1)
    assert log_likelihood(np.zeros(3), x, a, 0.1) == -math.inf  # the point on a sample


def test_sequential_table_shows_the_exact_law_row_on_the_3d_variant():
    results = [sequential_task((sim, s, f, 0)) for sim in ("authors_2d", "protocol_3d")
               for s in (0.0, 0.1, 0.3) for f in (0.3, 0.5, 0.7)]
    variant = [r for r in results if r["simulator"] == "protocol_3d" and r["sigma"] > 0]
    assert all(r["exact"] is not None and max(r["exact"]) < 1.5 for r in variant)
    assert all(r["exact"] is None for r in results if r not in variant)
    text = sequential_markdown(results, make_plan(parse_args(["--quick"])), "test")
    assert text.count("| *exact-law MLE (knows the law and σ)* |") == 6  # 10 and 30 %, 3 splits
    assert text.count("directional CRB, mean (median)") == 18

