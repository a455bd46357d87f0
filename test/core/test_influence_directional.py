"""The tref6 likelihood: closed-form projected normal, exact derivatives, the MLE itself."""

import numpy as np
import pytest
from scipy.integrate import quad

from tref6_ros.influence.crb import fisher_information, rmse_bound
from tref6_ros.influence.directional import _Likelihood, fit_directional
from tref6_ros.influence.magnitude import MagnitudeTerm
from tref6_ros.influence.projected_normal import direction_information, log_density, log_moment
from tref6_ros.sim.pointmass import simulate


@pytest.mark.parametrize("sigma", [0.1, 0.5, 1.5])
def test_projected_normal_density_integrates_to_one(sigma):
    kappa = 1 / sigma
    sphere = quad(
        lambda c: 2 * np.pi * np.exp(log_density(np.array([c]), 1.0, kappa, 3)[0]), -1, 1
    )[0]
    circle = quad(
        lambda th: np.exp(log_density(np.array([np.cos(th)]), 1.0, kappa, 2)[0]), -np.pi, np.pi
    )[0]
    assert sphere == pytest.approx(1.0, abs=1e-8)
    assert circle == pytest.approx(1.0, abs=1e-8)


def test_projected_normal_matches_monte_carlo_directions():
    # P(angle to the mean < 30 deg) for PN(e_z, 0.6^2 I), by sampling and by the density
    rng = np.random.default_rng(0)
    z = np.array([0.0, 0.0, 1.0]) + 0.6 * rng.standard_normal((200_000, 3))
    c = z[:, 2] / np.linalg.norm(z, axis=1)
    sampled = np.mean(c > np.cos(np.pi / 6))
    exact = quad(
        lambda c: 2 * np.pi * np.exp(log_density(np.array([c]), 1.0, 1 / 0.6, 3)[0]),
        np.cos(np.pi / 6),
        1,
    )[0]
    assert sampled == pytest.approx(exact, abs=3e-3)


def test_log_moment_derivatives_and_branches():
    t = np.array([-30.0, -8.2, -7.9, -2.0, 0.0, 1.5, 12.0, 40.0])
    for n in (1, 2):
        log_i, r1, r2 = log_moment(t, n)
        h = 1e-4
        up, r1_up, _ = log_moment(t + h, n)
        down, r1_down, _ = log_moment(t - h, n)
        np.testing.assert_allclose((up - down) / (2 * h), r1, rtol=1e-6)
        np.testing.assert_allclose((r1_up - r1_down) / (2 * h), r2 - r1**2, rtol=1e-5)
        scaled = log_moment(t, n, derivatives=False, scaled=True)
        np.testing.assert_allclose(scaled, log_i - 0.5 * t * t, rtol=1e-12, atol=1e-9)
    # I_1(0) = 1 and I_2(0) = sqrt(pi/2)
    assert np.exp(log_moment(np.array([0.0]), 1, derivatives=False)[0]) == pytest.approx(1.0)
    assert np.exp(log_moment(np.array([0.0]), 2, derivatives=False)[0]) == pytest.approx(
        np.sqrt(np.pi / 2)
    )


def test_direction_information_limits():
    for dim in (2, 3):
        assert direction_information(0.01, dim) * 0.01**2 == pytest.approx(1.0, abs=1e-3)
        assert 0.8 < direction_information(0.8, dim) * 0.8**2 < 0.9


def _samples(seed, sigma, dim=3):
    run = simulate(seed, sigma, dim=dim)
    x = run.positions
    a = (x[2:] - 2 * x[1:-1] + x[:-2]) / 0.01
    return run, x[1:-1], a


def _check_against_finite_differences(lik, theta, dim, grad, hess, h=1e-5):
    """Central differences of the value (gradient) and of the gradient (Hessian)."""
    eye = np.eye(dim + 1)

    def value_at(th):
        return lik.value(th[:dim], float(th[dim]))

    num_grad = [(value_at(theta + h * e) - value_at(theta - h * e)) / (2 * h) for e in eye]
    np.testing.assert_allclose(grad, num_grad, rtol=1e-6, atol=1e-6)
    num_hess = np.array(
        [
            (
                lik.derivatives((theta + h * e)[:dim], (theta + h * e)[dim])[1]
                - lik.derivatives((theta - h * e)[:dim], (theta - h * e)[dim])[1]
            )
            / (2 * h)
            for e in eye
        ]
    )
    np.testing.assert_allclose(hess, num_hess, rtol=1e-5, atol=1e-5 * np.abs(hess).max())


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("with_magnitude", [False, True])
def test_analytic_gradient_and_hessian(dim, with_magnitude):
    run, xs, a = _samples(1, 0.3, dim)
    norms = np.linalg.norm(a, axis=1)
    mag = MagnitudeTerm(np.log(norms)) if with_magnitude else None
    lik = _Likelihood(xs, a / norms[:, None], 0.05, mag)
    lik.set_prior(20.0)
    theta = np.append(run.point + 0.3, np.log(2.5))
    value, grad, hess, _ = lik.derivatives(theta[:dim], theta[dim])
    assert value == pytest.approx(lik.value(theta[:dim], theta[dim]), rel=1e-12)
    assert lik.values(theta[None, :dim], theta[dim])[0] == pytest.approx(value, rel=1e-12)
    _check_against_finite_differences(lik, theta, dim, grad, hess)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("with_magnitude", [False, True])
def test_analytic_derivatives_with_per_sample_concentration(dim, with_magnitude):
    run, xs, a = _samples(2, 0.5, dim)
    norms = np.linalg.norm(a, axis=1)
    mag = MagnitudeTerm(np.log(norms)) if with_magnitude else None
    w = np.exp(np.log(norms) - np.log(norms).mean())  # kappa_t = kappa |a_t| / geometric mean
    lik = _Likelihood(xs, a / norms[:, None], 0.05, mag, concentration=w)
    lik.set_prior(20.0)
    theta = np.append(run.point - 0.2, np.log(1.5))
    value, grad, hess, _ = lik.derivatives(theta[:dim], theta[dim])
    assert value == pytest.approx(lik.value(theta[:dim], theta[dim]), rel=1e-12)
    _check_against_finite_differences(lik, theta, dim, grad, hess)
    assert np.allclose(hess, hess.T, rtol=1e-12, atol=1e-12 * np.abs(hess).max())


def test_noise_free_samples_give_the_exact_point_and_kappa_max():
    run, xs, a = _samples(3, 0.0)
    fit = fit_directional(xs, a / np.linalg.norm(a, axis=1, keepdims=True), core_radius=1e-3)
    assert np.linalg.norm(fit.point - run.point) < 1e-8
    assert fit.kappa == pytest.approx(1e6) and fit.converged


def test_noise_scale_and_covariance_are_calibrated():
    # sigma is recovered, and the reported covariance predicts the error size
    sigmas, z2 = [], []
    for seed in range(20):
        run, xs, a = _samples(seed, 0.3)
        fit = fit_directional(xs, a / np.linalg.norm(a, axis=1, keepdims=True), core_radius=1e-3)
        err = fit.point - run.point
        sigmas.append(1 / fit.kappa)
        z2.append(err @ np.linalg.solve(fit.covariance, err))
        assert fit.converged and np.all(np.linalg.eigvalsh(fit.covariance) > 0)
    assert np.mean(sigmas) == pytest.approx(0.3, rel=0.05)
    assert 1.5 < np.mean(z2) < 5.0  # chi-square with 3 degrees of freedom: mean 3


def test_scan_never_lowers_the_likelihood():
    for seed in range(8):
        run, xs, a = _samples(seed, 0.8, dim=2)
        y = a / np.linalg.norm(a, axis=1, keepdims=True)
        plain = fit_directional(xs, y, core_radius=1e-3, scan=False)
        scanned = fit_directional(xs, y, core_radius=1e-3, scan=True)
        assert scanned.mean_log_likelihood >= plain.mean_log_likelihood - 1e-9


def test_crb_matches_its_formula_and_the_protocol_figure():
    run, xs, _ = _samples(0, 0.3)
    d = run.point - xs
    r2 = np.sum(d * d, axis=1)
    info = sum((np.eye(3) - np.outer(di, di) / ri) / ri for di, ri in zip(d, r2, strict=True))
    np.testing.assert_allclose(
        fisher_information(xs, run.point, 0.3, exact=False), info / 0.09, rtol=1e-10
    )
    # influence-protocol.md: about 0.132 at 30 % (small-noise bound, mean over seeds 0-49)
    bounds = [
        rmse_bound(*_samples(s, 0.3)[1:2], simulate(s, 0.3).point, 0.3, exact=False)
        for s in range(50)
    ]
    assert np.mean(bounds) == pytest.approx(0.132, abs=0.001)
    assert rmse_bound(xs, run.point, 0.3) > rmse_bound(xs, run.point, 0.3, exact=False)
