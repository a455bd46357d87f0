"""The compiled likelihood loops (``kernels``) against a plain numpy evaluation of the sums."""

import numpy as np
import pytest

from tref6_ros.influence import kernels
from tref6_ros.influence.magnitude import MagnitudeTerm
from tref6_ros.influence.projected_normal import LOG_SQRT_2PI, log_moment


def _reference(x, y, p, eta, core_sq, w, mag, centre, prior):
    """Value, gradient and Hessian in (p, log kappa), written sample by sample in numpy.

    Directional term per sample: log I(t) - kappa^2 w^2 (1 - delta^2 / s^2) / 2 with
    t = kappa w c, c = q / s; magnitude term -(n/2) log V(p) with the formulas of the
    ``magnitude`` module's docstring; prior -prior |p - centre|^2 / 2.
    """
    n, dim = x.shape
    kappa = np.exp(eta)
    k2 = kappa * kappa
    d = p - x
    s2 = (d * d).sum(1) + core_sq
    s = np.sqrt(s2)
    q = (d * y).sum(1)
    c = q / s
    log_i, r1, r2 = log_moment(kappa * w * c, dim - 1)
    var = r2 - r1 * r1
    m = 1.0 - core_sq / s2
    value = -n * dim * LOG_SQRT_2PI + (log_i - 0.5 * k2 * w * w * m).sum()
    eye = np.eye(dim)
    grad_c = y / s[:, None] - (q / s**3)[:, None] * d
    hess_c = (
        -(np.einsum("ti,tj->tij", y, d) + np.einsum("ti,tj->tij", d, y)) / s[:, None, None] ** 3
        - (q / s**3)[:, None, None] * eye
        + (3 * q / s**5)[:, None, None] * np.einsum("ti,tj->tij", d, d)
    )
    core = k2 * w * w * core_sq
    g_p = ((kappa * w * r1)[:, None] * grad_c - (core / s2**2)[:, None] * d).sum(0)
    h_pp = (
        (k2 * w * w * var)[:, None, None] * np.einsum("ti,tj->tij", grad_c, grad_c)
        + (kappa * w * r1)[:, None, None] * hess_c
        - (core / s2**2)[:, None, None] * eye
        + (4 * core / s2**3)[:, None, None] * np.einsum("ti,tj->tij", d, d)
    ).sum(0)
    g_k = (kappa * w * c * r1 - k2 * w * w * m).sum()
    h_kk = (kappa * w * c * r1 + k2 * w * w * c * c * var - 2 * k2 * w * w * m).sum()
    h_pk = (
        (kappa * w * r1 + k2 * w * w * c * var)[:, None] * grad_c - (2 * core / s2**2)[:, None] * d
    ).sum(0)
    if mag is not None:
        h = d / s2[:, None]
        r = np.log(s) - np.log(s).mean()
        s_rr = r @ r
        beta = r @ mag.centred / s_rr
        e = mag.centred - beta * r
        v = e @ e / n
        value += mag.const - 0.5 * n * np.log(v)
        g = (e @ h - beta * (r @ h)) / s_rr
        dv = -2 / n * beta * (e @ h)
        dh = eye / s2[:, None, None] - 2 * np.einsum("ti,tj->tij", d, d) / s2[:, None, None] ** 2
        hbar = h.mean(0)
        ddv = (-2 / n) * (
            s_rr * np.outer(g, g)
            + beta * (np.einsum("t,tij->ij", e, dh) - beta * (h.T @ h - n * np.outer(hbar, hbar)))
        )
        g_p = g_p - 0.5 * n * dv / v
        h_pp = h_pp - 0.5 * n * (ddv / v - np.outer(dv, dv) / v**2)
    off = p - centre
    value -= 0.5 * prior * off @ off
    grad = np.append(g_p - prior * off, g_k)
    hess = np.zeros((dim + 1, dim + 1))
    hess[:dim, :dim] = h_pp - prior * eye
    hess[:dim, dim] = hess[dim, :dim] = h_pk
    hess[dim, dim] = h_kk
    return value, grad, hess, w * r1


def _inputs(rng, dim, n):
    x = rng.normal(size=(n, dim))
    y = rng.normal(size=(n, dim))
    y /= np.linalg.norm(y, axis=1)[:, None]
    return x, y, rng.normal(size=dim)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("weighted", [False, True])
@pytest.mark.parametrize("with_magnitude", [False, True])
def test_kernels_match_numpy_sums(dim, weighted, with_magnitude):
    rng = np.random.default_rng(10 * dim + 2 * weighted + with_magnitude)
    for _ in range(5):
        n = int(rng.integers(8, 80))
        x, y, p = _inputs(rng, dim, n)
        eta = rng.uniform(-1.0, 3.0)
        core_sq = 0.05**2
        w = np.exp(0.5 * rng.normal(size=n)) if weighted else np.ones(n)
        mag = MagnitudeTerm(rng.normal(size=n)) if with_magnitude else None
        centre = x.mean(0)
        args = (
            x,
            y,
            p,
            np.exp(eta),
            core_sq,
            w if weighted else np.empty(0),
            mag.centred if mag else np.empty(0),
            mag.const if mag else 0.0,
            1e6,
            centre,
            0.04,
        )
        value, grad, hess, r1 = kernels.log_likelihood_derivatives(*args)
        ref = _reference(x, y, p, eta, core_sq, w, mag, centre, 0.04)
        assert value == pytest.approx(ref[0], rel=1e-11, abs=1e-9)
        assert kernels.log_likelihood(*args) == pytest.approx(ref[0], rel=1e-11, abs=1e-9)
        np.testing.assert_allclose(grad, ref[1], rtol=1e-9, atol=1e-9 * np.abs(ref[1]).max())
        np.testing.assert_allclose(hess, ref[2], rtol=1e-9, atol=1e-9 * np.abs(ref[2]).max())
        np.testing.assert_allclose(r1, ref[3], rtol=1e-9)
        assert np.array_equal(hess, hess.T)


@pytest.mark.parametrize("dim", [2, 3])
def test_sharp_value_uses_the_perpendicular_form(dim):
    # kappa^2 above the threshold: both forms of the across-ray term agree, and with
    # kappa = 3000 the value is still the numpy one to rounding
    rng = np.random.default_rng(dim)
    x, y, p = _inputs(rng, dim, 40)
    eta = np.log(3000.0)
    w = np.ones(40)
    ref = _reference(x, y, p, eta, 1e-6, w, None, x.mean(0), 0.0)[0]
    base = (x, y, p, 3000.0, 1e-6, np.empty(0), np.empty(0), 0.0)
    sharp = kernels.log_likelihood(*base, 1e6, x.mean(0), 0.0)
    plain = kernels.log_likelihood(*base, 1e12, x.mean(0), 0.0)
    assert sharp == pytest.approx(ref, rel=1e-10)
    assert plain == pytest.approx(ref, rel=1e-8)
    assert kernels.log_likelihood_derivatives(*base, 1e6, x.mean(0), 0.0)[0] == pytest.approx(
        sharp, rel=1e-12
    )


def test_moment_matches_log_moment_on_every_branch():
    t = np.array([-30.0, -8.2, -7.9, -2.0, -1e-3, 0.0, 1.5, 12.0, 40.0, 1e4])
    for n in (1, 2):
        log_i, r1, r2 = log_moment(t, n)
        scaled = log_moment(t, n, derivatives=False, scaled=True)
        got = np.array([kernels.moment(float(v), n) for v in t])
        # log_moment's J_1 = t + phi / Phi loses ~1e-11 to cancellation near t = -8, and
        # its r2 - r1^2 cancels at large t, where (log I_n)'' = 1 - n / t^2 + O(t^-4)
        np.testing.assert_allclose(got[:, 0], scaled, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(got[:, 1], r1, rtol=1e-10)
        np.testing.assert_allclose(got[:-1, 2], (r2 - r1 * r1)[:-1], rtol=1e-8)
        assert got[-1, 2] == pytest.approx(1.0 - n / t[-1] ** 2, rel=1e-14)
    # I_1(0) = 1, I_2(0) = sqrt(pi / 2), I_1'(0) / I_1(0) = I_2(0), I_2'(0) / I_2(0) = 2 / I_2(0)
    assert kernels.moment(0.0, 1)[:2] == pytest.approx((0.0, np.sqrt(np.pi / 2)), abs=1e-15)
    log_i2, r1_2, _ = kernels.moment(0.0, 2)
    assert log_i2 == pytest.approx(0.5 * np.log(np.pi / 2), abs=1e-15)
    assert r1_2 == pytest.approx(2.0 / np.sqrt(np.pi / 2), rel=1e-15)


def test_geometry():
    rng = np.random.default_rng(5)
    x, y, p = _inputs(rng, 3, 30)
    q, s2 = kernels.geometry(x, y, p, 0.01)
    np.testing.assert_allclose(q, ((p - x) * y).sum(1), rtol=1e-14)
    np.testing.assert_allclose(s2, ((p - x) ** 2).sum(1) + 0.01, rtol=1e-14)
