"""Differentiation and the arc-length re-parameterisation."""

import numpy as np
import pytest

from tref6_ros.influence import infer_influence_point
from tref6_ros.influence.derivatives import (
    accelerations,
    double_gradient,
    resample_arc_length,
    savitzky_golay,
    second_difference,
    uniform_step,
)
from tref6_ros.sim.pointmass import observe, simulate


def test_second_difference_recovers_the_protocol_forces():
    run = simulate(8, 0.5)
    idx, acc = second_difference(run.positions, run.times)
    np.testing.assert_array_equal(idx, np.arange(1, 99))
    np.testing.assert_allclose(acc, run.forces[1:], rtol=1e-8, atol=1e-8)


def test_gradient_is_the_published_double_np_gradient():
    run = simulate(8, 0.5)
    idx, acc = double_gradient(run.positions, run.times)
    np.testing.assert_array_equal(acc, run.protocol_accelerations())
    assert idx.size == 100


def test_non_uniform_formulas_are_exact_on_a_quadratic_path():
    rng = np.random.default_rng(1)
    t = np.cumsum(rng.uniform(0.001, 0.025, 80))
    assert uniform_step(t) is None
    accel = np.array([0.4, -1.3, 2.0])
    x = 0.5 * np.outer(t**2, accel) + np.outer(t, [1.0, 0.5, -0.2])
    _, sd = second_difference(x, t)
    np.testing.assert_allclose(sd, np.broadcast_to(accel, sd.shape), rtol=1e-7)
    _, sg = savitzky_golay(x, t, window=7, order=3)
    np.testing.assert_allclose(sg, np.broadcast_to(accel, sg.shape), rtol=1e-6)


def test_savgol_uniform_matches_scipy_and_smooths_noise():
    t = np.arange(400) * 0.005
    x = np.stack([np.cos(t), np.sin(t), 0.1 * t], axis=1)
    true = np.stack([-np.cos(t), -np.sin(t), 0 * t], axis=1)
    noisy = x + 1e-5 * np.random.default_rng(0).standard_normal(x.shape)
    _, sd = accelerations(noisy, t, "second_difference")
    idx, sg = accelerations(noisy, t, "savgol", savgol_window=41, savgol_order=3)
    np.testing.assert_array_equal(idx, np.arange(20, 380))  # full windows only
    err_sd = np.median(np.linalg.norm(sd - true[1:-1], axis=1))
    err_sg = np.median(np.linalg.norm(sg - true[idx], axis=1))
    assert err_sg < 0.05 < err_sd  # position noise / dt^2 swamps plain second differences
    # "auto" spans 0.3 s: 61 samples at 200 Hz, and is as robust
    idx, auto = accelerations(noisy, t, "auto")
    assert idx[0] == 30 and np.median(np.linalg.norm(auto - true[idx], axis=1)) < 0.05
    # ... and is the exact second difference on a 10 Hz path
    coarse = np.arange(40) * 0.1
    path = np.stack([np.cos(coarse), np.sin(coarse), coarse], axis=1)
    np.testing.assert_array_equal(
        accelerations(path, coarse, "auto")[1], accelerations(path, coarse, "second_difference")[1]
    )
    _, smoothed = accelerations(noisy, t, "second_difference", smoothing=8)
    assert np.median(np.linalg.norm(smoothed - true[1:-1], axis=1)) < err_sd


def test_arc_length_resampling_is_uniform_and_keeps_the_shape():
    theta = np.linspace(0, np.pi, 50) ** 2 / np.pi  # non-uniform speed along a half circle
    x = np.stack([np.cos(theta), np.sin(theta)], axis=1)
    x = np.vstack([x[:10], x[9:10], x[10:]])  # a repeated (standing-still) sample
    resampled, arc = resample_arc_length(x)
    steps = np.linalg.norm(np.diff(resampled, axis=0), axis=1)
    assert steps.std() / steps.mean() < 1e-3
    assert arc[-1] == pytest.approx(np.pi, rel=1e-3)
    np.testing.assert_allclose(np.linalg.norm(resampled, axis=1), 1.0, atol=2e-4)


def test_arc_length_makes_inference_independent_of_timing():
    # A path around a hinge at (1, 2), traversed with a speed that varies 5x: the time
    # parameterisation sees tangential accelerations, arc length only the curvature.
    u = np.linspace(0.0, 1.0, 120)
    for warp in (u, u**2, 0.5 * (1 - np.cos(np.pi * u))):
        theta = 0.2 + 2.2 * warp
        x = np.stack([1 + 0.5 * np.cos(theta), 2 + 0.5 * np.sin(theta)], axis=1)
        est = infer_influence_point(x, u, parameterization="arc_length")
        np.testing.assert_allclose(est.point, [1.0, 2.0], atol=2e-3)
    timed = infer_influence_point(x, u, parameterization="time")
    assert np.linalg.norm(timed.point - [1.0, 2.0]) > 0.05


def test_tref6_default_is_robust_to_sensor_noise_and_jitter():
    run = simulate(2, 0.1, steps=1000, dt=0.01)
    x, t = observe(run, 200.0, jitter=0.3, position_noise=1e-4, rng=np.random.default_rng(2))
    robust = infer_influence_point(x, t)
    raw = infer_influence_point(x, t, differentiation="second_difference")
    assert np.linalg.norm(robust.point - run.point) < 0.05
    assert np.linalg.norm(raw.point - run.point) > 0.2


def test_arc_length_resampling_drops_near_duplicate_steps():
    # a 1e-18 m step (a pose repeated with rounding noise) used to break the spline's
    # strictly increasing arc-length axis
    theta = np.linspace(0.0, 1.0, 50)
    x = np.stack([np.cos(theta), np.sin(theta), 0 * theta], axis=1)
    x = np.vstack([x[:10], x[9] + [0.0, 0.0, 1e-18], x[10:]])
    resampled, arc = resample_arc_length(x)
    assert resampled.shape == (51, 3) and np.all(np.diff(arc) > 0)
    np.testing.assert_allclose(np.linalg.norm(resampled[:, :2], axis=1), 1.0, atol=1e-4)


def test_auto_window_is_metres_of_path_under_arc_length():
    # 2 m of unit circle, 1 mm apart: window_length (m) sets the Savitzky-Golay span of a
    # noise-free path, window_time (s) does not apply to an arc-length axis
    theta = np.linspace(0.0, 2.0, 2001)
    clean = np.stack([np.cos(theta), np.sin(theta)], axis=1)
    base = infer_influence_point(clean, parameterization="arc_length")
    same = infer_influence_point(clean, parameterization="arc_length", window_time=5.0)
    np.testing.assert_array_equal(base.point, same.point)
    assert base.scale == 0.005
    wide = infer_influence_point(clean, parameterization="arc_length", window_length=0.05)
    assert wide.n_samples < base.n_samples  # a 5 cm window loses 2.5 cm at each end
    assert np.linalg.norm(wide.point) < 1e-3 and np.linalg.norm(base.point) < 1e-3


def test_arc_length_window_grows_with_the_measured_noise():
    # 20 um white position noise: the bare second difference (3 mm) used to let it
    # through (centre > 1 cm off); the window is now chosen from the measured noise, so
    # even window_length=0.003 (the least window) holds the centre to a few mm
    theta = np.linspace(0.0, 2.0, 2001)
    x = np.stack([np.cos(theta), np.sin(theta)], axis=1) + 2e-5 * np.random.default_rng(0).normal(
        size=(2001, 2)
    )
    narrow = infer_influence_point(x, parameterization="arc_length", window_length=0.003)
    assert narrow.scale > 0.05
    assert abs(narrow.noise_level - 2e-5) < 3e-6
    assert np.linalg.norm(narrow.point) < 3e-3
