"""Bad input gets a ValueError that names the problem, never a traceback or a NaN."""

import numpy as np
import pytest

from tref6_ros.influence import METHODS, detect_switches, infer_influence_point, infer_segments
from tref6_ros.sim.pointmass import simulate

RUN = simulate(2, 0.1)
X, T = RUN.positions, RUN.times


@pytest.mark.parametrize("method", list(METHODS))
def test_every_method_rejects_nan_inf_and_bad_shapes(method):
    bad = X.copy()
    bad[10, 1] = np.nan
    with pytest.raises(ValueError, match="NaN or inf .*sample 10"):
        infer_influence_point(bad, T, method=method)
    bad[10, 1] = np.inf
    with pytest.raises(ValueError, match="NaN or inf"):
        infer_influence_point(bad, T, method=method)
    with pytest.raises(ValueError, match="D = 4"):
        infer_influence_point(np.zeros((20, 4)), method=method)
    with pytest.raises(ValueError, match=r"shape \(T, D\)"):
        infer_influence_point(X[:, 0], method=method)
    with pytest.raises(ValueError, match="empty"):
        infer_influence_point(np.zeros((0, 3)), method=method)
    with pytest.raises(ValueError, match="numeric"):
        infer_influence_point([["a", "b", "c"]], method=method)


@pytest.mark.parametrize("method", list(METHODS))
def test_every_method_rejects_bad_times(method):
    with pytest.raises(ValueError, match="shape \\(100,\\)"):
        infer_influence_point(X, T[:-1], method=method)
    t = T.copy()
    t[40] = t[39]
    with pytest.raises(ValueError, match=r"strictly increasing \(times\[40\]"):
        infer_influence_point(X, t, method=method)
    t = T.copy()
    t[5] = np.nan
    with pytest.raises(ValueError, match="times contain NaN"):
        infer_influence_point(X, t, method=method)


@pytest.mark.parametrize("method", list(METHODS))
def test_every_method_rejects_a_path_without_acceleration(method):
    t = np.linspace(0.0, 2.0, 30)
    line = np.outer(t, [0.3, -0.2, 0.1]) + [1.0, 2.0, 3.0]
    with pytest.raises(ValueError, match="no acceleration"):
        infer_influence_point(line, t, method=method)
    with pytest.raises(ValueError, match="stands still"):
        infer_influence_point(np.ones((30, 2)), t, method=method)


@pytest.mark.parametrize("method", ["tref6", "triangulation"])
def test_parallel_accelerations_do_not_single_out_a_point(method):
    t = np.linspace(0.0, 2.0, 30)
    line = np.outer(t**2, [0.3, -0.2, 0.1])  # straight line, speeding up
    with pytest.raises(ValueError, match="parallel"):
        infer_influence_point(line, t, method=method)


def test_too_few_samples():
    with pytest.raises(ValueError, match="'tref6' needs at least 2"):
        infer_influence_point(X[:3], T[:3])
    with pytest.raises(ValueError, match="'paper' needs at least 1"):
        infer_influence_point(X[:1], T[:1], method="paper")
    with pytest.raises(ValueError, match="'triangulation' needs at least 2"):
        infer_influence_point(X[:1], method="triangulation")


def test_unknown_names_and_options():
    with pytest.raises(ValueError, match="unknown method 'magic'"):
        infer_influence_point(X, T, method="magic")
    with pytest.raises(ValueError, match=r"unknown option\(s\) \['kappa_max'\] for method 'paper'"):
        infer_influence_point(X, T, method="paper", kappa_max=3.0)
    with pytest.raises(ValueError, match="unknown differentiation 'spline'"):
        infer_influence_point(X, T, differentiation="spline")
    with pytest.raises(ValueError, match="unknown parameterization"):
        infer_influence_point(X, T, parameterization="speed")
    with pytest.raises(ValueError, match="unknown magnitude model"):
        infer_influence_point(X, T, magnitude="cubic")
    with pytest.raises(ValueError, match="smoothing"):
        infer_influence_point(X, T, smoothing=-1)
    with pytest.raises(ValueError, match="savgol_window"):
        infer_influence_point(X, T, differentiation="savgol", savgol_window=8)


def test_given_accelerations_are_checked():
    with pytest.raises(ValueError, match="shape of positions"):
        infer_influence_point(X, T, accelerations=np.zeros((5, 3)))
    acc = np.ones_like(X)
    acc[3, 0] = np.nan
    with pytest.raises(ValueError, match="accelerations contain NaN"):
        infer_influence_point(X, T, accelerations=acc)
    with pytest.raises(ValueError, match="arc_length"):
        infer_influence_point(X, T, accelerations=np.ones_like(X), parameterization="arc_length")


def test_segment_and_switch_arguments():
    with pytest.raises(ValueError, match="strictly increasing sample indices"):
        infer_segments(X, T, [50, 30])
    with pytest.raises(ValueError, match="strictly increasing sample indices"):
        infer_segments(X, T, [0])
    with pytest.raises(ValueError, match="max_switches"):
        detect_switches(X, T, max_switches=-1)
    with pytest.raises(ValueError, match="no length"):
        infer_influence_point(np.ones((10, 3)), parameterization="arc_length")


def test_no_nan_in_any_output():
    for method in METHODS:
        est = infer_influence_point(X, T, method=method)
        for value in (est.point, est.residuals, est.weights, np.array([est.score])):
            assert np.all(np.isfinite(value)), method
