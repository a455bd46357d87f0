"""What a recording is like, measured from the recording itself: noise, sampling, rests, scale.

A real demonstration carries white measurement noise, dense (up to 1 kHz) jittered samples,
rests before and after the task and pauses in it. Before its path is resampled to equal arc
length (``parameterization="arc_length"``), :func:`measure_recording`

* merges samples with the same stamp (the odd duplicate of a driver) into their mean;
* estimates the white position noise from the 4th differences (:func:`noise_level`): a
  smooth motion's 4th difference vanishes with the sampling step, white noise's does not,
  and a median absolute deviation ignores the few samples where the motion is not smooth;
* drops rests and pauses: samples whose speed, from a short Savitzky-Golay fit, is within
  REST_SIGMAS standard deviations of what the measured noise alone gives;
* chooses the differentiation scale: the window ``L`` of path, in metres, over which a
  curvature vector is fitted. A Savitzky-Golay second derivative over L from rho samples
  per metre with noise sigma has a standard deviation of about
  sqrt(720) sigma / (L^2 sqrt(rho L)); L is the smallest window (and at least the default
  ``window_length``) at which that is DIRECTION_NOISE of the path's curvature, so that each
  curvature direction is known to about DIRECTION_NOISE rad. Noise-free input (simulator
  output) keeps the default window, so the estimate is today's;
* smooths the positions in time over the duration the motion takes to cover L / 2, so
  that the arc length of the resampled path is not inflated by the noise.

Every constant was chosen on the tuning seeds of ``tref6-bench influence --robustness``.
"""

from __future__ import annotations

from math import comb
from typing import NamedTuple

import numpy as np
from scipy.signal import savgol_coeffs, savgol_filter

# 4th differences: signal ~ snap * dt^4 is negligible at 30-1000 Hz for a hand's motion
NOISE_ORDER = 4
_NOISE_GAIN = float(np.sqrt(comb(2 * NOISE_ORDER, NOISE_ORDER)))
_MAD = 1.4826
# rests: speed below this many noise-only standard deviations (chi with D dof, mean ~ sqrt(D))
REST_SIGMAS = 4.0
# seconds of the short fit that measures speed for the rests, and its longest
REST_WINDOW = 0.1
MAX_REST_WINDOW = 0.8
# the rest threshold is at most this fraction of the 90th-percentile speed (else a longer fit)
REST_FRACTION = 0.2
# curvature directions fitted to about this many radians
DIRECTION_NOISE = 0.0025
# sqrt(720): the second-derivative gain of a least-squares quadratic over a window
_CURVATURE_GAIN = float(np.sqrt(720.0))
# the window never exceeds this fraction of the path
MAX_WINDOW_FRACTION = 0.5
# seconds of the cubic fit whose residual measures tremor-like roughness (>= 4 Hz)
ROUGHNESS_WINDOW = 0.25
# below this (m) a wiggle is the motion's own shape (a fast arc against a cubic), not tremor
ROUGHNESS_FLOOR = 1e-4
# a recording denser than this many samples, and noisier than DENSE_NOISE (m), is averaged
# in blocks of consecutive samples first (the scale chosen is far longer than a block)
MAX_DENSE = 2000
DENSE_NOISE = 1e-6
# fewest moving samples, and the shortest moving path in units of the noise
MIN_MOVING_SAMPLES = 10
MIN_PATH_NOISE = 10.0


class RecordingMeasure(NamedTuple):
    """The recording as measured, and what will be fitted.

    ``positions`` / ``times`` the moving samples, smoothed in time if the noise asks;
    ``noise`` the white position noise (m, per axis); ``window`` the differentiation scale
    (m of path); ``samples_total`` / ``samples_kept`` before and after the rests are
    dropped; ``path_length`` of the kept, smoothed path (m); ``rest_speed`` the speed
    threshold used (m/s); ``raw`` the moving samples as recorded (duplicates merged; block
    means of a dense noisy recording); ``roughness`` the larger of their noise and the
    tremor-like roughness (m); ``samples`` every sample ``raw`` was taken from (rests
    included) and ``moving`` (bool, per sample) which of them it kept.
    """

    positions: np.ndarray
    times: np.ndarray
    noise: float
    window: float
    samples_total: int
    samples_kept: int
    path_length: float
    rest_speed: float
    raw: np.ndarray
    roughness: float
    samples: np.ndarray
    moving: np.ndarray


def block_means(values: np.ndarray, block: int) -> np.ndarray:
    """Means of consecutive blocks of ``block`` samples (a last partial block included)."""
    n = values.shape[0]
    full = n // block * block
    head = values[:full].reshape(n // block, block, *values.shape[1:]).mean(axis=1)
    if full == n:
        return head
    return np.concatenate([head, values[full:].mean(axis=0, keepdims=True)])


def merge_duplicates(positions: np.ndarray, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Samples sharing a stamp replaced by their mean (stamps must not decrease).

    Raises
    ------
    ValueError
        If a stamp is earlier than the one before it.
    """
    steps = np.diff(times)
    if steps.size and steps.min() < 0:
        bad = int(np.argmax(steps < 0))
        raise ValueError(
            f"times must not decrease (times[{bad + 1}] = {times[bad + 1]!r} "
            f"< times[{bad}] = {times[bad]!r})"
        )
    if not steps.size or steps.min() > 0:
        return positions, times
    start = np.concatenate([[True], steps > 0])
    group = np.cumsum(start) - 1
    counts = np.bincount(group)
    merged = np.stack(
        [np.bincount(group, weights=positions[:, k]) / counts for k in range(positions.shape[1])],
        axis=1,
    )
    return merged, times[start]


def noise_level(positions: np.ndarray) -> float:
    """Std (per axis) of white noise on ``positions``: robust scale of their 4th differences.

    The 4th difference of white noise of std s has std s sqrt(70); that of a smooth motion
    is its 4th derivative times dt^4, negligible at hand speeds and 30 Hz or more. The
    median absolute deviation over all axes ignores the few samples where it is not.
    """
    if positions.shape[0] <= NOISE_ORDER:
        return 0.0
    d = np.diff(positions, n=NOISE_ORDER, axis=0)
    d -= np.median(d, axis=0)
    return float(_MAD * np.median(np.abs(d)) / _NOISE_GAIN)


def roughness(positions: np.ndarray, step: float) -> float:
    """Std (per axis) of the positions about a cubic fit over ROUGHNESS_WINDOW seconds.

    White noise shows in it as in :func:`noise_level`; hand tremor of a few hertz, which
    is smooth sample to sample and invisible to the 4th differences, shows here too. The
    differentiation scale is chosen from the larger of the two (roughness counted only
    above ROUGHNESS_FLOOR).
    """
    n = positions.shape[0]
    window = min(_odd(ROUGHNESS_WINDOW / step, 5), n if n % 2 else n - 1)
    if window < 5:
        return 0.0
    residual = positions - savgol_filter(positions, window, 3, axis=0, mode="interp")
    return float(_MAD * np.median(np.abs(residual - np.median(residual, axis=0))))


def _odd(n: float, lowest: int = 3) -> int:
    return max(lowest, int(round(n)) // 2 * 2 + 1)


def moving_samples(
    positions: np.ndarray, step: float, noise: float
) -> tuple[np.ndarray, float, np.ndarray]:
    """Which samples move, the speed threshold (m/s) that says so, and the speeds.

    Speed from a quadratic Savitzky-Golay fit over REST_WINDOW s (doubled, up to
    MAX_REST_WINDOW, while the noise's speed threshold exceeds REST_FRACTION of the
    recording's 90th-percentile speed); a sample rests when its speed is below REST_SIGMAS
    times the speed noise alone gives (the fit's first-derivative gain times the measured
    noise, times sqrt(D)); moving runs shorter than half the fit are dropped too. Noise-free
    input keeps every sample that moves at all.
    """
    n, dim = positions.shape
    seconds = REST_WINDOW
    while True:
        window = min(_odd(seconds / step, 5), n if n % 2 else n - 1)
        if window < 5:
            return np.ones(n, dtype=bool), 0.0, np.zeros(n)
        velocity = savgol_filter(positions, window, 2, deriv=1, delta=step, axis=0, mode="interp")
        speed = np.linalg.norm(velocity, axis=1)
        gain = float(np.linalg.norm(savgol_coeffs(window, 2, deriv=1, delta=step)))
        threshold = REST_SIGMAS * gain * noise * np.sqrt(dim)
        if threshold <= REST_FRACTION * np.percentile(speed, 90) or seconds >= MAX_REST_WINDOW:
            return _drop_blips(speed > threshold, window // 2 + 1), threshold, speed
        seconds *= 2.0


def _drop_blips(moving: np.ndarray, shortest: int) -> np.ndarray:
    """``moving`` without runs shorter than ``shortest`` samples (noise, not motion).

    The speed fit's ends extrapolate and are noisier than its interior: a rest at either
    end of the recording shows a few "moving" samples there.
    """
    edges = np.flatnonzero(np.diff(np.concatenate([[0], moving.astype(np.int8), [0]])))
    out = moving.copy()
    for start, stop in zip(edges[::2], edges[1::2], strict=True):
        if stop - start < shortest:
            out[start:stop] = False
    return out


def path_length(positions: np.ndarray) -> float:
    """Length (m) of the polyline through ``positions``."""
    return float(np.linalg.norm(np.diff(positions, axis=0), axis=1).sum())


def curvature_window(noise: float, density: float, curvature: float, default: float) -> float:
    """The path window (m) at which a curvature direction is known to DIRECTION_NOISE rad.

    Solves sqrt(720) noise / (L^2 sqrt(density L)) = DIRECTION_NOISE curvature for L;
    never below ``default``.
    """
    if noise <= 0 or curvature <= 0 or density <= 0:
        return default
    scale = _CURVATURE_GAIN * noise / (DIRECTION_NOISE * curvature * np.sqrt(density))
    return max(default, float(scale**0.4))


def _mean_curvature(positions: np.ndarray, window: float) -> float:
    """Median curvature (1/m) of the path differentiated over ``window`` metres."""
    from tref6_ros.influence.derivatives import accelerations, resample_arc_length

    x, arc = resample_arc_length(positions, max(positions.shape[0], 64))
    _, acc = accelerations(x, arc, "auto", window_time=window)
    if acc.shape[0] == 0:
        return 0.0
    return float(np.median(np.linalg.norm(acc, axis=1)))


def measure_recording(
    positions: np.ndarray, times: np.ndarray, default_window: float,
    max_window: float | None = None,
) -> RecordingMeasure:
    """Measure a recording and return its moving, smoothed samples with the scale chosen.

    Raises
    ------
    ValueError
        If stamps decrease, or the recording is mostly rest: too few moving samples or too
        short a moving path (the message names the samples kept and the path length).
    """
    x, t = merge_duplicates(positions, times)
    total = x.shape[0]
    noise = noise_level(x)
    block = -(-total // MAX_DENSE) if noise > DENSE_NOISE and total > MAX_DENSE else 1
    if block > 1:  # dense and noisy: block means carry the samples' information
        x, t = block_means(x, block), block_means(t, block)
    step = float(np.median(np.diff(t))) if t.size > 1 else 1.0
    moving, threshold, speed = moving_samples(x, step, noise / np.sqrt(block))
    samples = x
    x, t = x[moving], t[moving]
    raw = x
    kept = x.shape[0] * block
    # the path's length from the fitted speed: the polyline through noisy samples is longer
    length = float(speed[moving].sum() * step) if noise > 0 else path_length(x)
    if length == 0.0 and noise == 0.0:
        raise ValueError("the path has no length (it stands still): nothing to resample")
    if kept < MIN_MOVING_SAMPLES or length <= MIN_PATH_NOISE * noise:
        raise ValueError(
            f"the recording is mostly rest: {kept} of {total} samples move faster than "
            f"{threshold:.3g} m/s (the measured noise is {noise:.3g} m), path length "
            f"{length:.3g} m once the rests are dropped; need at least {MIN_MOVING_SAMPLES} "
            f"moving samples and a path longer than {MIN_PATH_NOISE:g} times the noise"
        )
    window = default_window
    rough = roughness(x, step)
    rough = max(noise / np.sqrt(block), rough if rough > ROUGHNESS_FLOOR else 0.0)
    if rough > 0:
        coarse = min(MAX_WINDOW_FRACTION * length, max(default_window, 0.02))
        xs = _smooth_in_time(x, t, coarse, length)
        curvature = _mean_curvature(xs, coarse)
        window = curvature_window(rough, x.shape[0] / length, curvature, default_window)
        window = min(window, MAX_WINDOW_FRACTION * length, max_window or np.inf)
        if window > default_window:
            x = _smooth_in_time(x, t, window, length)
    return RecordingMeasure(x, t, noise, window, total, kept, length, threshold, raw, rough,
                            samples, moving)


def _smooth_in_time(x: np.ndarray, t: np.ndarray, window: float, length: float) -> np.ndarray:
    """Cubic Savitzky-Golay over the samples the motion takes to cover ``window / 2`` of path."""
    per_sample = length / max(x.shape[0] - 1, 1)
    samples = _odd(0.5 * window / per_sample, 1)
    samples = min(samples, x.shape[0] if x.shape[0] % 2 else x.shape[0] - 1)
    if samples < 5:
        return x
    return savgol_filter(x, samples, 3, axis=0, mode="interp")
