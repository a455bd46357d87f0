"""The robustness benchmark's Cramer-Rao bound on a hinge point and its efficient worst."""

import numpy as np
import pytest

from tref6_ros.benchmarks.influence.robustness import circle_bound, efficient_worst


def test_circle_bound_of_a_full_circle():
    # n samples evenly round a full circle, noise s per axis: the centre's in-plane
    # variance is 2 s^2 / n per axis, its axial one s^2 / n (radius and tilts decouple)
    n, s = 400, 1e-3
    angle = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    centre = np.array([0.5, -0.1, 0.3])
    x = centre + 0.4 * np.stack([np.cos(angle), np.sin(angle), 0 * angle], axis=1)
    assert circle_bound(x, centre, s) == pytest.approx(np.sqrt(5 * s**2 / n), rel=1e-6)
    # a 60 deg arc of the same samples pins the centre far less well
    short = centre + 0.4 * np.stack([np.cos(angle / 6), np.sin(angle / 6), 0 * angle], axis=1)
    assert circle_bound(short, centre, s) > 10 * circle_bound(x, centre, s)


def test_efficient_worst_of_one_isotropic_draw_is_the_chi_median():
    # one draw, covariance s^2 I: the median of |N(0, s^2 I_3)| is s sqrt(2.366)
    s = 2e-3
    assert efficient_worst([s**2 * np.eye(3)]) == pytest.approx(1.538 * s, rel=0.05)
    # more draws: the worst of them grows
    assert efficient_worst([s**2 * np.eye(3)] * 50) > 2.5 * s
