"""The point-mass simulator is the paper's, draw for draw: triangulation reproduces the paper."""

import numpy as np
import pytest

from tref6_ros.influence import infer_influence_point
from tref6_ros.sim.pointmass import observe, simulate, simulate_sequential_2d, switch_indices

NOISE = (0.0, 0.1, 0.3, 0.5, 0.8)
# Paper, Appendix tables: inverse dynamics triangulation, MEDE mean and std over seeds 0-49.
PAPER_TRIANGULATION_3D = [
    (0.0127, 0.0157),
    (0.1111, 0.0818),
    (0.4009, 0.2589),
    (0.6540, 0.4020),
    (0.9474, 0.5689),
]
PAPER_TRIANGULATION_2D = [
    (0.0128, 0.0169),
    (0.0739, 0.0642),
    (0.2817, 0.2396),
    (0.4356, 0.3194),
    (0.6179, 0.4023),
]


def _reference_run(seed, sigma, dim=3, steps=100, dt=0.1):
    """The protocol written out with numpy's legacy global generator."""
    np.random.seed(seed)  # noqa: NPY002 - the reference uses the legacy global generator
    p = np.array([np.random.uniform(-5, 5) for _ in range(dim)])  # noqa: NPY002 - the reference uses the legacy global generator
    v = np.random.uniform(-0.5, 0.5, dim)  # noqa: NPY002 - the reference uses the legacy global generator
    x = np.zeros((steps, dim))
    for t in range(1, steps):
        d = p - x[t - 1]
        r = np.linalg.norm(d)
        u = np.random.uniform(0, 1)  # noqa: NPY002 - the reference uses the legacy global generator
        n = np.random.normal(0, sigma, dim)  # noqa: NPY002 - the reference uses the legacy global generator
        a = u * r * d / r + u * r * n
        v = v + a * dt
        x[t] = x[t - 1] + v * dt
    return x, p, np.random.uniform()  # noqa: NPY002 - the reference uses the legacy global generator


@pytest.mark.parametrize("dim", [2, 3])
def test_draw_for_draw_with_the_global_generator(dim):
    for seed, sigma in [(0, 0.0), (7, 0.3), (49, 0.8)]:
        run = simulate(seed, sigma, dim=dim)
        x, p, next_draw = _reference_run(seed, sigma, dim)
        np.testing.assert_array_equal(run.positions, x)
        np.testing.assert_array_equal(run.point, p)
        # the generator continues exactly where the reference's global one would
        assert run.rng.uniform() == next_draw


def test_run_geometry_and_forces():
    run = simulate(3, 0.3)
    assert run.positions.shape == (100, 3) and run.forces.shape == (99, 3)
    np.testing.assert_allclose(run.times, 0.1 * np.arange(100))
    np.testing.assert_array_equal(run.positions[0], np.zeros(3))
    # semi-implicit Euler: the exact second difference is the force at the middle sample
    second = (run.positions[2:] - 2 * run.positions[1:-1] + run.positions[:-2]) / 0.01
    np.testing.assert_allclose(second, run.forces[1:], rtol=1e-9, atol=1e-9)
    # the noise-free force points exactly at p
    clean = simulate(3, 0.0)
    to_p = clean.point - clean.positions[:-1]
    cos = np.einsum("ij,ij->i", to_p, clean.forces) / (
        np.linalg.norm(to_p, axis=1) * np.linalg.norm(clean.forces, axis=1)
    )
    np.testing.assert_allclose(cos, 1.0, atol=1e-12)


@pytest.mark.parametrize("dim, paper", [(3, PAPER_TRIANGULATION_3D), (2, PAPER_TRIANGULATION_2D)])
def test_triangulation_reproduces_the_paper_rows(dim, paper):
    for sigma, (mean, std) in zip(NOISE, paper, strict=True):
        errors = []
        for seed in range(50):
            run = simulate(seed, sigma, dim=dim)
            est = infer_influence_point(run.positions, run.times, method="triangulation")
            errors.append(np.linalg.norm(est.point - run.point))
        assert round(float(np.mean(errors)), 4) == mean, sigma
        assert round(float(np.std(errors)), 4) == std, sigma


def test_sequential_run_switches_point():
    run = simulate(5, 0.0, switch_fractions=(0.3,))
    assert run.switches == (30,) and run.points.shape == (2, 3)
    assert run.segment_of(29) == 0 and run.segment_of(30) == 1
    for k in (0, 29, 30, 98):
        to_p = run.points[run.segment_of(k)] - run.positions[k]
        cos = to_p @ run.forces[k] / np.linalg.norm(to_p) / np.linalg.norm(run.forces[k])
        assert cos == pytest.approx(1.0, abs=1e-12)
    # points are drawn first, then the same velocity/step draws as a single-point run
    single = simulate(5, 0.0)
    np.testing.assert_array_equal(run.points[0], single.point)


def test_switch_indices_and_bad_arguments():
    assert switch_indices((0.3, 0.7), 100) == (30, 70)
    with pytest.raises(ValueError, match="increasing"):
        switch_indices((0.7, 0.3), 100)
    with pytest.raises(ValueError, match="dim"):
        simulate(0, 0.1, dim=4)
    with pytest.raises(ValueError, match="noise"):
        simulate(0, -0.1)


def test_observe_resamples_with_jitter_and_noise():
    run = simulate(1, 0.1)
    x, t = observe(run, 200.0, jitter=0.3, position_noise=0.0)
    assert np.all(np.diff(t) > 0) and t[0] >= 0.0 and t[-1] <= run.times[-1]
    assert abs(len(t) - 200 * 9.9) <= 2
    steps = np.diff(t)
    assert steps.min() < 0.005 * 0.9 and steps.max() > 0.005 * 1.1  # really irregular
    # noise-free observation lies on the spline through the simulated samples
    x_on, t_on = observe(run, 10.0)
    np.testing.assert_allclose(x_on, run.positions[: len(t_on)], atol=1e-9)
    x_noisy, _ = observe(run, 200.0, jitter=0.3, position_noise=1e-3)
    assert 5e-4 < np.std(x_noisy - x) < 2e-3


def _authors_sequential(seed, sigma, fraction, steps=100, dt=0.1):
    """The authors' public sequential script, written out with the global generator."""
    a, b = np.array([2.0, 3.0]), np.array([7.0, -2.0])
    np.random.seed(seed)  # noqa: NPY002 - the reference uses the legacy global generator
    x = np.zeros((steps, 2))
    v = np.random.uniform(-0.5, 0.5, size=2)  # noqa: NPY002 - the reference uses the legacy global generator
    for t in range(1, steps):
        vec = (a if t < int(fraction * steps) else b) - x[t - 1]
        force = np.random.uniform(0, 1) * vec / (np.linalg.norm(vec) + 1e-8)  # noqa: NPY002 - the reference uses the legacy global generator
        force += np.random.normal(0, sigma, size=2)  # noqa: NPY002 - the reference uses the legacy global generator
        v = v + force * dt
        x[t] = x[t - 1] + v * dt
    return x


def test_authors_sequential_script_draw_for_draw():
    for seed, sigma, fraction in [(0, 0.0, 0.5), (7, 0.1, 0.3), (47, 0.3, 0.7)]:
        run = simulate_sequential_2d(seed, sigma, fraction)
        np.testing.assert_array_equal(run.positions, _authors_sequential(seed, sigma, fraction))
        k = run.switches[0]
        assert k == int(fraction * 100) - 1
        # noise-free part of each force aims at its point; the magnitudes are the u draws
        to_p = run.points[[run.segment_of(i) for i in range(99)]] - run.positions[:-1]
        unit = to_p / (np.linalg.norm(to_p, axis=1, keepdims=True) + 1e-8)
        clean = run.magnitudes[:, None] * unit
        assert np.all((run.magnitudes >= 0) & (run.magnitudes <= 1))
        if sigma == 0:
            np.testing.assert_allclose(run.forces, clean, atol=1e-15)
    with pytest.raises(ValueError, match="switch_fraction"):
        simulate_sequential_2d(0, 0.1, 0.005)
