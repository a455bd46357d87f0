"""Accelerations from sampled positions, and the arc-length re-parameterisation.

How positions are differentiated is part of each estimator:

* ``"second_difference"`` -- the three-point second difference, with the non-uniform
  formula when the sampling is irregular. Under the protocol's semi-implicit Euler
  integrator, x[k+1] - 2 x[k] + x[k-1] = a_k dt^2 exactly, where a_k is the force applied
  at x[k]: the estimator sees the true forces at the right positions.
* ``"gradient"`` -- ``np.gradient`` applied twice, as the published tables were computed;
  each sample then mixes the forces at k-1, k and k+1 with weights 1/4, 1/2, 1/4.
* ``"savgol"`` -- Savitzky-Golay second derivative (``scipy.signal.savgol_filter``) over
  ``savgol_window`` samples; irregular sampling is first interpolated (cubic spline) to a
  uniform grid at the median step and the result interpolated back to the sample times.
  Only samples with a full window on both sides are kept.
* ``"auto"`` (``tref6``'s default) -- Savitzky-Golay over a window of ``window_time``
  seconds (0.3 s by default: robust to position-sensor noise at 40-1000 Hz), which
  becomes the exact second difference when the window spans only 3 samples, as on the
  protocol's 10 Hz paths. Chosen by measurement (bench/results/influence).

Every function returns ``(indices, accelerations)``: which input samples carry an
acceleration, and its value there.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.ndimage import gaussian_filter1d
from scipy.signal import savgol_filter

DIFFERENTIATIONS = ("auto", "second_difference", "gradient", "savgol")

_UNIFORM_RTOL = 1e-9
# Relative to the path's size, steps below this are rounding, not motion (arc length).
_STILL_RTOL = 1e-12


def uniform_step(times: np.ndarray) -> float | None:
    """The sample step if ``times`` are uniformly spaced (to 1e-9 relative), else None."""
    steps = times[1:] - times[:-1]
    if steps.size == 0:
        return None
    step = float(steps[0])
    tol = _UNIFORM_RTOL * step
    steps -= step
    # the root-sum-square of the deviations bounds the largest: one product decides
    # the common (uniform) case
    if math.sqrt(float(steps.dot(steps))) <= tol or (
        steps.max() <= tol and -steps.min() <= tol
    ):
        return step
    return None


_UNKNOWN = object()


def second_difference(
    positions: np.ndarray, times: np.ndarray, step: float | None | object = _UNKNOWN
) -> tuple[np.ndarray, np.ndarray]:
    """Three-point second differences at samples 1 ... T-2 (non-uniform formula if needed).

    ``step`` is :func:`uniform_step` of ``times`` if the caller already has it.
    """
    x = positions
    if x.shape[0] < 3:
        return np.zeros(0, dtype=int), np.zeros((0, x.shape[1]))
    dt = uniform_step(times) if step is _UNKNOWN else step
    if dt is not None:
        acc = x[2:] - x[1:-1]
        acc -= x[1:-1]
        acc += x[:-2]
        acc *= 1.0 / (dt * dt)
    else:
        h = np.diff(times)[:, None]
        vel = np.diff(x, axis=0) / h
        acc = 2.0 * (vel[1:] - vel[:-1]) / (h[1:] + h[:-1])
    return np.arange(1, x.shape[0] - 1), acc


def double_gradient(positions: np.ndarray, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``np.gradient`` twice, at every sample (the published tables' accelerations)."""
    x = positions
    if x.shape[0] < 2:
        return np.zeros(0, dtype=int), np.zeros((0, x.shape[1]))
    dt = uniform_step(times)
    spacing = dt if dt is not None else times
    acc = np.gradient(np.gradient(x, spacing, axis=0), spacing, axis=0)
    return np.arange(x.shape[0]), acc


def savitzky_golay(
    positions: np.ndarray, times: np.ndarray, window: int = 9, order: int = 3
) -> tuple[np.ndarray, np.ndarray]:
    """Savitzky-Golay second derivative at the samples with a full window around them.

    Parameters
    ----------
    positions, times
        The path and its sample times.
    window : int
        Odd number of samples in each local fit.
    order : int
        Polynomial order of the local fit (>= 2; clipped to window - 1).
    """
    x = positions
    n = x.shape[0]
    if order < 2:
        raise ValueError(f"savgol_order must be >= 2 for a second derivative, got {order}")
    if window % 2 == 0 or window < 3:
        raise ValueError(f"savgol_window must be an odd integer >= 3, got {window}")
    half = window // 2
    if n < window:
        return np.zeros(0, dtype=int), np.zeros((0, x.shape[1]))
    order = min(order, window - 1)
    dt = uniform_step(times)
    if dt is not None:
        acc = savgol_filter(x, window, order, deriv=2, delta=dt, axis=0, mode="interp")
        return np.arange(half, n - half), acc[half : n - half]
    # Irregular sampling: uniform grid at the median step, filter, interpolate back.
    step = float(np.median(np.diff(times)))
    grid = times[0] + step * np.arange(int(np.floor((times[-1] - times[0]) / step)) + 1)
    if grid.size < window + 1:
        return np.zeros(0, dtype=int), np.zeros((0, x.shape[1]))
    on_grid = CubicSpline(times, x, axis=0)(grid)
    acc = savgol_filter(on_grid, window, order, deriv=2, delta=step, axis=0, mode="interp")
    inner = slice(half, grid.size - half)
    keep = np.flatnonzero((times >= grid[inner][0]) & (times <= grid[inner][-1]))
    back = CubicSpline(grid[inner], acc[inner], axis=0)(times[keep])
    return keep, back


def auto_window(
    times: np.ndarray, window_time: float, step: float | None | object = _UNKNOWN
) -> int:
    """Odd number of samples spanning ``window_time`` seconds at the median step (>= 3)."""
    if window_time <= 0:
        raise ValueError(f"window_time must be > 0 seconds, got {window_time}")
    if times.size < 2:
        return 3
    if step is _UNKNOWN:
        step = uniform_step(times)
    if step is None:
        step = float(np.median(np.diff(times)))
    samples = int(round(window_time / step))
    return max(3, samples // 2 * 2 + 1)


def accelerations(
    positions: np.ndarray,
    times: np.ndarray,
    differentiation: str,
    smoothing: float = 0.0,
    savgol_window: int = 9,
    savgol_order: int = 3,
    window_time: float = 0.3,
) -> tuple[np.ndarray, np.ndarray]:
    """Accelerations by the named differentiation, after optional Gaussian smoothing.

    Parameters
    ----------
    positions : ndarray, shape (T, D)
    times : ndarray, shape (T,)
    differentiation : {"auto", "second_difference", "gradient", "savgol"}
    smoothing : float
        Standard deviation, in samples, of a Gaussian applied to the positions first
        (0 = none; the authors use 2 on real demonstrations).
    savgol_window, savgol_order
        Window (odd, samples) and order of the Savitzky-Golay fit.
    window_time : float
        Window of ``"auto"``, in units of ``times``: seconds, or metres of path once
        resampled to arc length (the caller passes its ``window_length`` then).

    Returns
    -------
    indices : ndarray of int
        The samples that carry an acceleration.
    accel : ndarray, shape (len(indices), D)
    """
    if smoothing < 0:
        raise ValueError(f"smoothing must be >= 0 samples, got {smoothing}")
    x = gaussian_filter1d(positions, smoothing, axis=0, mode="nearest") if smoothing else positions
    if differentiation == "auto":
        step = uniform_step(times)
        window = auto_window(times, window_time, step)
        if window == 3:
            return second_difference(x, times, step)
        return savitzky_golay(x, times, window, int(savgol_order))
    if differentiation == "second_difference":
        return second_difference(x, times)
    if differentiation == "gradient":
        return double_gradient(x, times)
    if differentiation == "savgol":
        return savitzky_golay(x, times, int(savgol_window), int(savgol_order))
    raise ValueError(
        f"unknown differentiation {differentiation!r}; choose one of {', '.join(DIFFERENTIATIONS)}"
    )


def resample_arc_length(
    positions: np.ndarray, n: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Resample a path to ``n`` points equally spaced in arc length.

    The path is interpolated by a cubic spline in cumulative chord length (repeated
    points, where the path stands still -- steps below 1e-12 of the path's size -- are
    dropped first), so the resampled path keeps its curvature. Timing is discarded: only
    the shape remains, as the authors do for real demonstrations, whose timing is not
    reliable.

    Returns
    -------
    resampled : ndarray, shape (n, D)
    arc : ndarray, shape (n,)
        Arc length at each resampled point (use it as the "time" axis).
    """
    x = positions
    n = x.shape[0] if n is None else int(n)
    step = np.linalg.norm(np.diff(x, axis=0), axis=1)
    # steps shorter than rounding of the path's own scale are standing still: drop them
    # (a 1e-18 m step would make the arc-length axis not strictly increasing)
    tol = _STILL_RTOL * max(float(np.abs(x).max()), float(step.sum()), 1e-300)
    moving = step > tol
    keep = np.concatenate([[True], moving])
    x, step = x[keep], step[moving]
    if x.shape[0] < 2:
        raise ValueError("the path has no length (it stands still): nothing to resample")
    s = np.concatenate([[0.0], np.cumsum(step)])
    spline = CubicSpline(s, x, axis=0)  # not-a-knot: no artificial zero curvature at the ends
    arc = np.linspace(0.0, s[-1], n)
    return spline(arc), arc
