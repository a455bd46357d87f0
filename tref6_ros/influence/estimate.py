"""The result of one influence-point inference: :class:`InfluenceEstimate`."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class InfluenceEstimate:
    """An inferred influence point and what the fit used to get it.

    Attributes
    ----------
    point : ndarray, shape (D,)
        The inferred influence point, in the units and frame of the input positions.
    score : float
        The method's own objective at ``point`` (higher is better): the directional
        consistency score S(p) for ``paper``/``random_init``, the absolute cosine score,
        minus the quadratic residual, minus the mean squared ray distance for
        ``triangulation``, and the mean log-likelihood per sample for ``tref6``.
    method : str
        Name of the method that produced the estimate.
    n_samples : int
        Number of acceleration samples the fit used.
    converged : bool
        Whether the solver met its stopping rule (closed-form methods always do).
    sample_indices : ndarray of int, shape (n_samples,)
        Index, into the positions the caller passed (into the resampled path with
        ``parameterization="arc_length"``), of the position each used sample sits at.
    sample_positions : ndarray, shape (n_samples, D)
        Those positions themselves (the resampled ones with arc-length).
    residuals : ndarray, shape (n_samples,)
        Angle in radians between each observed acceleration and the direction from its
        position to ``point``: what later tools plot to show which samples agree.
    weights : ndarray, shape (n_samples,)
        Relative influence of each sample on the estimate, scaled to a maximum of 1
        (uniform for the score-based baselines; the likelihood weight for ``tref6``).
    noise_scale : float or None
        ``tref6`` only: the maximum-likelihood direction-noise scale sigma (the protocol's
        "noise fraction"); None for the other methods.
    covariance : ndarray, shape (D, D) or None
        ``tref6`` only: the inverse observed information of the point (its approximate
        error covariance; large along directions the path does not pin down).
    iterations : int
        Solver iterations run (0 for closed-form methods).
    path : ndarray, shape (iterations + 1, D) or None
        The optimiser's iterates for the Adam-based methods, None otherwise.
    noise_level : float or None
        White position noise measured on the recording (m, std per axis; 4th differences,
        :func:`tref6_ros.influence.measurement.noise_level`).
    scale : float or None
        The differentiation scale used: the window in seconds (``"time"``) or in metres of
        path (``"arc_length"``, chosen from the measured noise).
    samples_kept : int or None
        Input samples fitted once rests, pauses and duplicate stamps are dropped.
    uncertainty : float or None
        ``tref6`` only: sqrt(trace) of ``covariance`` (m), the point's approximate RMS error;
        where the orbit fit of the positions disagrees with the directional estimate, the
        distance between the two added in quadrature.
    flagged : bool
        The uncertainty exceeds ``max_uncertainty``: the point is not to be trusted.
    flag_reason : str
        Why it is flagged, with the numbers ("" when not flagged): the uncertainty alone, or
        the orbit fit of the positions disagreeing with the directional estimate
        (:func:`tref6_ros.influence.inference.flag_disagreement`).
    orbit : bool
        The point is the centre of the orbit fitted to a noisy recording's positions
        (:mod:`tref6_ros.influence.orbit`: its moving samples and the rests on the orbit),
        not the directional estimate.
    """

    point: np.ndarray
    score: float
    method: str
    n_samples: int
    converged: bool
    sample_indices: np.ndarray
    sample_positions: np.ndarray
    residuals: np.ndarray
    weights: np.ndarray
    noise_scale: float | None = None
    covariance: np.ndarray | None = None
    iterations: int = 0
    path: np.ndarray | None = field(default=None, repr=False)
    noise_level: float | None = None
    scale: float | None = None
    samples_kept: int | None = None
    uncertainty: float | None = None
    flagged: bool = False
    orbit: bool = False
    flag_reason: str = ""


def direction_residuals(point: np.ndarray, positions: np.ndarray, accel: np.ndarray) -> np.ndarray:
    """Angle (rad) between each acceleration and the direction from its position to ``point``."""
    to_point = point - positions
    norms = np.linalg.norm(to_point, axis=1) * np.linalg.norm(accel, axis=1)
    cos = np.einsum("ij,ij->i", to_point, accel) / np.where(norms > 0, norms, 1.0)
    return np.arccos(np.clip(np.where(norms > 0, cos, 1.0), -1.0, 1.0))
