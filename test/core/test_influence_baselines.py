"""The published baselines, run the published way, give the published numbers."""

import numpy as np
import pytest

from tref6_ros.influence import infer_influence_point
from tref6_ros.influence.adam import adam_ascent, top_k_start
from tref6_ros.influence.scores import absolute_cosine, directional_consistency, quadratic_residual
from tref6_ros.sim.pointmass import simulate


def _mede(method, sigma, seeds=range(50), dim=3):
    errors = []
    for seed in seeds:
        run = simulate(seed, sigma, dim=dim)
        est = infer_influence_point(run.positions, run.times, method=method, seed=run.rng)
        errors.append(np.linalg.norm(est.point - run.point))
    return float(np.mean(errors)), float(np.std(errors))


def test_quadratic_and_cosine_rows_at_zero_noise():
    # influence-protocol.md: quadratic 0.3311 and cosine 1.8483 at 0 % (the paper's cells)
    assert round(_mede("quadratic", 0.0)[0], 4) == 0.3311
    assert round(_mede("cosine", 0.0)[0], 4) == 1.8483


def test_paper_method_at_zero_noise_matches_the_protocol_figure():
    # influence-protocol.md: run this way it gives about 0.041 at 0 %
    assert round(_mede("paper", 0.0, range(50))[0], 3) == 0.041


def _literal_algorithm_1(score, x, a, rng):
    """Algorithm 1 with the protocol's constants, one score evaluation at a time."""
    norms = np.linalg.norm(a, axis=1)
    p = np.mean(x[np.argsort(norms)[-5:]], axis=0) + rng.normal(0, 0.1, size=x.shape[1])
    m = np.zeros_like(p)
    v = np.zeros_like(p)
    best, stall = -np.inf, 0
    for t in range(1, 201):
        grad = np.zeros_like(p)
        for i in range(len(p)):
            hi, lo = p.copy(), p.copy()
            hi[i] += 1e-4
            lo[i] -= 1e-4
            grad[i] = (score(hi[None], x, a)[0] - score(lo[None], x, a)[0]) / (2 * 1e-4)
        m = 0.9 * m + (1 - 0.9) * grad
        v = 0.999 * v + (1 - 0.999) * grad**2
        p += 0.05 * (m / (1 - 0.9**t)) / (np.sqrt(v / (1 - 0.999**t)) + 1e-8)
        if t % 40 == 0:
            p += rng.normal(0, 0.05, size=p.shape)
        s = score(p[None], x, a)[0]
        if s > best + 1e-5:
            best, stall = s, 0
        else:
            stall += 1
        if stall >= 30:
            break
    return p


@pytest.mark.parametrize("score", [directional_consistency, absolute_cosine, quadratic_residual])
def test_batched_adam_is_bit_identical_to_the_literal_loop(score):
    for seed, sigma in [(2, 0.3), (11, 0.8)]:
        run = simulate(seed, sigma)
        a = run.protocol_accelerations()
        literal = _literal_algorithm_1(score, run.positions, a, simulate(seed, sigma).rng)
        rng = run.rng
        fast = adam_ascent(score, run.positions, a, top_k_start(run.positions, a, rng), rng)
        np.testing.assert_array_equal(fast.point, literal)


def test_scores_follow_their_definitions():
    x = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    a = np.array([[2.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    p = np.array([[0.0, 3.0, 0.0]])
    unit = (p - x) / (np.linalg.norm(p - x, axis=1, keepdims=True) + 1e-6)
    expect = -np.mean(np.linalg.norm(unit - a, axis=1))
    assert directional_consistency(p, x, a)[0] == pytest.approx(expect)
    # |cos| of (x - p) with a: 0 for the first sample, 3/sqrt(10) for the second
    assert absolute_cosine(p, x, a)[0] == pytest.approx(0.5 * 3 / np.sqrt(10), rel=1e-7)
    assert quadratic_residual(p, x, a)[0] == pytest.approx(-0.5 * (13 + 5))


def test_seed_semantics():
    run = simulate(4, 0.3)
    x, t = run.positions, run.times
    first = infer_influence_point(x, t, method="paper", seed=3).point
    np.testing.assert_array_equal(first, infer_influence_point(x, t, method="paper", seed=3).point)
    assert not np.array_equal(first, infer_influence_point(x, t, method="paper", seed=4).point)
    # a RandomState is drawn from as it stands: the same as an int seed at its start
    np.testing.assert_array_equal(
        first, infer_influence_point(x, t, method="paper", seed=np.random.RandomState(3)).point
    )
    # None: numpy's legacy global generator, as the reference code
    np.random.seed(3)  # noqa: NPY002 - the reference uses the legacy global generator
    np.testing.assert_array_equal(
        first, infer_influence_point(x, t, method="paper", seed=None).point
    )
    # deterministic methods ignore the seed
    np.testing.assert_array_equal(
        infer_influence_point(x, t, seed=1).point, infer_influence_point(x, t, seed=2).point
    )
    with pytest.raises(ValueError, match="seed"):
        infer_influence_point(x, t, method="paper", seed="zero")


def test_random_init_starts_from_a_uniform_draw_in_the_box():
    run = simulate(0, 0.3)
    est = infer_influence_point(run.positions, run.times, method="random_init", seed=5)
    np.testing.assert_array_equal(est.path[0], np.random.RandomState(5).uniform(-5, 5, size=3))
    assert est.iterations == est.path.shape[0] - 1
    wide = infer_influence_point(
        run.positions, run.times, method="random_init", seed=5, init_box=(-50.0, 50.0)
    )
    np.testing.assert_array_equal(wide.path[0], np.random.RandomState(5).uniform(-50, 50, size=3))


def test_paper_method_reproduces_the_published_2d_row():
    # In 2D, Algorithm 1 run the protocol's way gives the paper's Directional Consistency
    # row to four decimals (in 3D the published row came from an unpublished variant).
    published = [
        (0.0391, 0.0289),
        (0.0584, 0.0344),
        (0.1473, 0.1903),
        (0.2174, 0.1725),
        (0.4965, 1.0663),
    ]
    for sigma, (mean, std) in zip((0.0, 0.1, 0.3, 0.5, 0.8), published, strict=True):
        got = _mede("paper", sigma, dim=2)
        assert (round(got[0], 4), round(got[1], 4)) == (mean, std), sigma
