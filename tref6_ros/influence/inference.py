"""``infer_influence_point``: the one entry point for every method."""

from __future__ import annotations

import dataclasses
import math
from functools import lru_cache
from typing import NamedTuple

import numpy as np

from tref6_ros.influence.defaults import (
    DERIVATIVE_OPTIONS,
    MAX_UNCERTAINTY,
    METHOD,
    PARAMETERIZATION,
)
from tref6_ros.influence.derivatives import DIFFERENTIATIONS, accelerations, resample_arc_length
from tref6_ros.influence.estimate import InfluenceEstimate, direction_residuals
from tref6_ros.influence.measurement import RecordingMeasure, measure_recording, noise_level
from tref6_ros.influence.methods import METHODS
from tref6_ros.influence.orbit import (
    AGREEMENT_CHI2,
    Orbit,
    fit_orbit,
    orbit_distance,
    orbit_explains,
    orbit_within_noise,
    with_rests,
)
from tref6_ros.influence.validation import (
    check_accelerations,
    check_has_acceleration,
    check_min_samples,
    check_positions,
    check_times,
)

PARAMETERIZATIONS = ("time", "arc_length")
# resampled points per differentiation window along the path (arc length)
POINTS_PER_WINDOW = 10
# a gap of more than this many median steps between kept samples is a dropped pause
PAUSE_GAP = 5.0


def make_rng(seed):
    """The random source of the Adam-based methods, from the ``seed`` argument.

    An int seeds a fresh ``np.random.RandomState`` (the legacy generator's stream); a
    ``RandomState`` or ``Generator`` is drawn from as it is, continuing its stream (the
    protocol benchmark passes the simulator's generator so the fit draws right after the
    simulation, as the reference code does); None draws from numpy's legacy global
    generator itself (``np.random.normal`` ...), exactly as the reference code.
    """
    if seed is None:
        return np.random
    if isinstance(seed, np.random.RandomState | np.random.Generator):
        return seed
    if isinstance(seed, int | np.integer):
        return np.random.RandomState(int(seed))
    raise ValueError(f"seed must be an int, a numpy RandomState/Generator or None, got {seed!r}")


@lru_cache(maxsize=16)
def _defaults(method: str) -> tuple[dict, dict]:
    """The derivative and method options of ``method`` when the caller sets none."""
    spec = METHODS[method]
    deriv = {**DERIVATIVE_OPTIONS, "differentiation": spec.differentiation}
    return deriv, dict(spec.options)


def split_options(
    method: str, options: dict, parameterization: str = PARAMETERIZATION
) -> tuple[dict, dict]:
    """Derivative options and method options, defaults filled in; unknown names rejected.

    ``"auto"`` method options are resolved for the parameterization
    (:func:`resolve_auto`).
    """
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}")
    spec = METHODS[method]
    if not options:
        deriv, params = _defaults(method)
        return dict(deriv), resolve_auto(dict(params), parameterization)
    unknown = options.keys() - DERIVATIVE_OPTIONS.keys() - spec.options.keys()
    if unknown:
        valid = ", ".join(sorted(set(DERIVATIVE_OPTIONS) | set(spec.options)))
        raise ValueError(
            f"unknown option(s) {sorted(unknown)} for method {method!r}; valid: {valid}"
        )
    deriv = {k: options.get(k, v) for k, v in DERIVATIVE_OPTIONS.items()}
    if deriv["differentiation"] is None:
        deriv["differentiation"] = spec.differentiation
    if deriv["differentiation"] not in DIFFERENTIATIONS:
        raise ValueError(
            f"unknown differentiation {deriv['differentiation']!r}; "
            f"choose one of {', '.join(DIFFERENTIATIONS)}"
        )
    params = {k: options.get(k, v) for k, v in spec.options.items()}
    return deriv, resolve_auto(params, parameterization)


def resolve_auto(params: dict, parameterization: str) -> dict:
    """``tref6``'s "auto" magnitude and noise models for the parameterization, in place.

    Under ``"time"`` the acceleration is a force: its magnitude may follow a power law of
    the distance (``magnitude="power_law"``) and its noise is taken as proportional to it
    unless the residuals say otherwise (``noise="auto"``, see ``methods``). Under
    ``"arc_length"`` it is the path's curvature vector, which says nothing of the
    distance (``magnitude="none"``) and carries sensor tremor of roughly fixed size, so a
    direction of small curvature is the noisier (``noise="curvature"``). Both chosen by
    measurement on the demonstrations (bench/results/influence/demonstrations.md).
    """
    arc = parameterization == "arc_length"
    if params.get("magnitude") == "auto":
        params["magnitude"] = "none" if arc else "power_law"
    if params.get("noise") == "auto" and arc:
        params["noise"] = "curvature"
    return params


class PreparedPath(NamedTuple):
    """A path ready to differentiate.

    ``x`` / ``t`` the positions and their axis (seconds, or metres of arc length);
    ``source`` (len(x),) the input sample each prepared one sits at (nearest in arc length
    when resampled); ``pauses`` (k, 2) the arc position (on ``t``'s axis)
    of each dropped pause and the input sample where the motion resumes after it;
    ``window`` the differentiation scale (s or m); ``measure`` what
    :func:`~tref6_ros.influence.measurement.measure_recording` found (arc length), or None;
    ``noise`` the white position noise measured on the input (m).
    """

    x: np.ndarray
    t: np.ndarray
    source: np.ndarray
    pauses: np.ndarray
    window: float
    measure: RecordingMeasure | None
    noise: float


def prepare_path(
    positions, times, parameterization: str, deriv: dict | None = None,
    max_window: float | None = None,
) -> PreparedPath:
    """Validated positions and times; measured and resampled to equal arc length if asked.

    With ``"arc_length"`` the recording is measured first (noise, rests, duplicates, the
    differentiation scale: :func:`~tref6_ros.influence.measurement.measure_recording`),
    its moving samples are resampled to POINTS_PER_WINDOW points per window (never more
    than it has), and the window (at most ``max_window`` m) replaces ``window_length``.
    Stamps may repeat there (only rests need them); with ``"time"`` they must strictly
    increase.
    """
    if parameterization not in PARAMETERIZATIONS:
        raise ValueError(
            f"unknown parameterization {parameterization!r}; choose 'time' or 'arc_length'"
        )
    deriv = DERIVATIVE_OPTIONS if deriv is None else deriv
    x = check_positions(positions)
    if parameterization == "time":
        t = check_times(times, x.shape[0])
        index = np.arange(x.shape[0])
        return PreparedPath(x, t, index, np.zeros((0, 2)), float(deriv["window_time"]), None,
                            noise_level(x))
    t = check_times(times, x.shape[0], strict=False)
    measure = measure_recording(x, t, float(deriv["window_length"]), max_window)
    # as many points as the recording has (as before the measuring: noise-free input is
    # resampled exactly as it always was); a noisy one gets POINTS_PER_WINDOW per window
    count = measure.samples_total
    if measure.window > float(deriv["window_length"]):
        per_window = math.ceil(POINTS_PER_WINDOW * measure.path_length / measure.window)
        count = min(measure.positions.shape[0], max(64, per_window))
    resampled, arc = resample_arc_length(measure.positions, count)
    source, pauses = _input_samples(measure, t, arc)
    return PreparedPath(resampled, arc, source, pauses, measure.window, measure, measure.noise)


def _input_samples(
    measure: RecordingMeasure, times_in: np.ndarray, arc: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Per resampled point, the input sample at its arc length; the dropped pauses (arc
    position, input sample where the motion resumes).

    A pause is a gap in the kept samples' stamps of more than PAUSE_GAP median steps.
    """
    step = np.linalg.norm(np.diff(measure.positions, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(step)])
    s *= arc[-1] / s[-1] if s[-1] > 0 else 1.0
    kept = np.clip(np.searchsorted(s, arc), 0, s.size - 1)
    source = np.clip(np.searchsorted(times_in, measure.times[kept]), 0, times_in.size - 1)
    gaps = np.diff(measure.times)
    before = np.flatnonzero(gaps > PAUSE_GAP * np.median(gaps)) if gaps.size else gaps
    resume = np.clip(np.searchsorted(times_in, measure.times[before + 1]), 0, times_in.size - 1)
    return source, np.stack([s[before], resume], axis=1)


def path_accelerations(
    path: PreparedPath, deriv: dict, parameterization: str
) -> tuple[np.ndarray, np.ndarray]:
    """Sample indices and accelerations: the caller's, or differentiated from the path."""
    x, t = path.x, path.t
    if deriv["accelerations"] is not None:
        if parameterization != "time":
            raise ValueError("accelerations cannot be given with parameterization='arc_length'")
        return np.arange(x.shape[0]), check_accelerations(deriv["accelerations"], x)
    # "auto"'s window: seconds of time, or metres of path once resampled to arc length
    return accelerations(
        x,
        t,
        deriv["differentiation"],
        smoothing=float(deriv["smoothing"]),
        savgol_window=deriv["savgol_window"],
        savgol_order=deriv["savgol_order"],
        window_time=float(path.window),
    )


def fit_samples(
    method: str, x: np.ndarray, t: np.ndarray, indices: np.ndarray, accel: np.ndarray, rng, params
) -> InfluenceEstimate:
    """Run ``method`` on prepared samples after the shared checks."""
    spec = METHODS[method]
    check_min_samples(indices.size, spec.min_samples, method, "acceleration samples")
    check_has_acceleration(accel, x, t)
    if indices[-1] - indices[0] == indices.size - 1:  # increasing, so a contiguous run
        positions = x[indices[0] : indices[-1] + 1].copy()
    else:
        positions = x[indices]
    return spec.run(positions, accel, indices, rng, params)


def infer_influence_point(
    positions,
    times=None,
    *,
    method: str = METHOD,
    parameterization: str = PARAMETERIZATION,
    seed=0,
    max_uncertainty: float | None = MAX_UNCERTAINTY,
    **options,
) -> InfluenceEstimate:
    """Infer the influence point of one trajectory.

    Parameters
    ----------
    positions : array_like, shape (T, D)
        The path, D = 2 or 3.
    times : array_like, shape (T,), optional
        Sample times in seconds, strictly increasing; None means unit spacing (the
        protocol uses dt = 0.1: pass ``times``). Irregular sampling is supported.
    method : str
        ``"tref6"`` (default: the maximum-likelihood estimator of ``directional``), ``"paper"``
        (Algorithm 1 as published), ``"random_init"``, ``"triangulation"``, ``"cosine"``
        or ``"quadratic"``.
    parameterization : {"time", "arc_length"}
        ``"arc_length"`` resamples the path to equal arc length before differentiating
        (the authors' treatment of real demonstrations, whose timing is unreliable): the
        accelerations become curvature vectors and timing no longer matters. The
        recording is measured first (:mod:`~tref6_ros.influence.measurement`): its white
        noise, its rests and pauses (dropped), duplicate stamps (merged); the
        differentiation window grows from ``window_length`` with the measured noise, and a
        noisy recording that one orbit about a point explains gets that orbit's centre
        (:mod:`~tref6_ros.influence.orbit`; fitted to the moving samples and the rests
        that sit on it). Noise-free input is differentiated as before.
    max_uncertainty : float or None
        The estimate is returned ``flagged`` when its uncertainty (m, sqrt of the trace of
        its covariance) exceeds this (default: config/influence.yaml, 2 cm; None: never).
    seed : int, np.random.RandomState, np.random.Generator or None
        Random source of ``paper``, ``random_init``, ``cosine`` and ``quadratic`` (their
        start jitter and kicks; see :func:`make_rng`). ``triangulation`` and ``tref6`` are
        deterministic and ignore it.
    **options
        ``accelerations`` -- (T, D) accelerations to use instead of differentiating (all
        samples are used; e.g. accelerations of a longer path, cut to its first T);
        ``differentiation`` -- "auto" (tref6 default: Savitzky-Golay over ``window_time``
        = 0.3 s, which is the exact second difference on 10 Hz paths such as the
        protocol's; with ``parameterization="arc_length"`` over ``window_length`` =
        5 mm of path instead), "second_difference", "gradient" (the baselines' default,
        as published) or "savgol" (``savgol_window`` samples, ``savgol_order``);
        ``smoothing`` -- Gaussian std in samples applied to positions first.
        ``tref6`` (defaults in config/influence.yaml): ``magnitude`` -- "power_law"
        (also use how |a| scales with distance), "none" (purely directional
        projected-normal MLE) or "auto" (default: power_law in time, none in arc
        length); ``noise`` -- "proportional" (direction noise of one size: noise
        proportional to the force), "additive" (noise added to the force: the
        concentration of each direction grows with |a|), "curvature" (tremor on a
        curvature vector: it saturates above the median |a|) or "auto" (default: in
        time, proportional, refitted as additive when the residual angles shrink with
        |a| and that fits better; in arc length, curvature); ``scan`` -- a second Newton
        start from a likelihood scan, True, False or "auto" (when the fitted noise scale
        exceeds 0.6); ``prior_scale``
        -- std of a Gaussian prior on the point in units of the path's spread (10; None
        for none); ``core_radius`` (absolute; default ``core_radius_ratio`` = 1e-3 times
        the spread); ``kappa_min``, ``kappa_max``, ``max_iter``, ``tol``;
        ``min_accel_ratio`` -- samples with |a| at most this times the largest |a| carry
        no direction and are dropped. ``random_init``: ``init_box``.

    Returns
    -------
    InfluenceEstimate

    Raises
    ------
    ValueError
        For a bad path (shape, D not 2 or 3, NaN/inf, too few samples, no acceleration,
        all accelerations parallel), bad times, or an unknown method/option; with
        ``"arc_length"``, a recording that is mostly rest (the message names the samples
        kept and the path length).
    """
    deriv, params = split_options(method, options, parameterization)
    path = prepare_path(positions, times, parameterization, deriv)
    indices, accel = path_accelerations(path, deriv, parameterization)
    rng = make_rng(seed) if METHODS[method].uses_rng else None
    est = fit_samples(method, path.x, path.t, indices, accel, rng, params)
    est = describe(est, path, max_uncertainty)
    if method == "tref6" and path.measure is not None:
        est = refine_orbit(est, path, accel[np.searchsorted(indices, est.sample_indices)],
                           max_uncertainty, path.window > deriv["window_length"])
    return est


def refine_orbit(est: InfluenceEstimate, path: PreparedPath, accel: np.ndarray,
                 max_uncertainty: float | None, refine: bool = True) -> InfluenceEstimate:
    """The point from the positions where one orbit explains them; flagged where it disagrees.

    :func:`~tref6_ros.influence.orbit.fit_orbit` on the moving samples as recorded,
    started at the directional estimate. When the orbit explains them
    (:func:`~tref6_ros.influence.orbit.orbit_explains`) and agrees with ``est`` (squared
    Mahalanobis distance under both covariances within AGREEMENT_CHI2), a noisy
    recording's point (``refine``) becomes the orbit's centre. When it explains them but
    disagrees, one of the two models fails: on a noisy recording the orbit's centre is
    kept when the orbit explains the positions to within their measured noise
    (:func:`~tref6_ros.influence.orbit.orbit_within_noise`) and its own uncertainty is
    smaller than both the gap between the two and the directional uncertainty (the orbit
    is well conditioned, the directions are not: twice differentiated millimetres of
    noise); otherwise, and always on a recording with no
    measured noise, ``est`` is returned, its point unchanged, with the disagreement in its
    uncertainty (:func:`flag_disagreement`): this is what sees the smooth low-frequency
    tremor whose own curvature the directions fit.
    """
    measure = path.measure
    # no measured noise (the scale at its default) gives the robust loss no scale
    orbit = fit_orbit(measure.raw, est.point, measure.roughness, robust=refine)
    if orbit is None or est.covariance is None or not orbit_explains(orbit, measure.roughness):
        return est
    if refine:
        orbit = _orbit_with_rests(orbit, measure)
    uncertainty = float(np.sqrt(max(np.trace(orbit.covariance), 0.0)))
    if orbit_distance(orbit, est.point, est.covariance) > AGREEMENT_CHI2[est.point.shape[0]]:
        gap = float(np.linalg.norm(orbit.point - est.point))
        better = (refine and orbit_within_noise(orbit, measure.roughness)
                  and uncertainty < min(gap, est.uncertainty or np.inf))
        if not better:
            return flag_disagreement(est, orbit, max_uncertainty)
    elif not refine:
        return est
    return dataclasses.replace(
        est,
        point=orbit.point,
        covariance=orbit.covariance,
        residuals=direction_residuals(orbit.point, est.sample_positions, accel),
        uncertainty=uncertainty,
        flagged=_exceeds(uncertainty, max_uncertainty),
        flag_reason=_limit_reason(uncertainty, max_uncertainty),
        orbit=True,
    )


def _orbit_with_rests(orbit: Orbit, measure: RecordingMeasure) -> Orbit:
    """The orbit refitted with the rests that sit on it (the hand holding the handle).

    The rests carry no curvature but are positions on the orbit all the same: at the arc's
    ends, where they pin its radius and centre best. ``orbit`` itself when no rest is on
    it, or the refit fails or no longer explains the samples.
    """
    samples = with_rests(measure.samples, measure.moving, orbit, measure.roughness)
    if samples.shape[0] == measure.raw.shape[0]:
        return orbit
    refit = fit_orbit(samples, orbit.point, measure.roughness)
    if refit is None or not orbit_explains(refit, measure.roughness):
        return orbit
    return refit


def flag_disagreement(est: InfluenceEstimate, orbit: Orbit, max_uncertainty: float | None
                      ) -> InfluenceEstimate:
    """``est`` (point unchanged) whose uncertainty includes the orbit fit's disagreement.

    Two estimates of one point from the same recording, one from its curvature directions
    and one from its positions, that differ by more than their combined uncertainty say
    that the model does not hold for at least one of them: the distance between them is
    then a lower bound on the point's error scale, added in quadrature to the directional
    uncertainty; flagged above ``max_uncertainty``, the reason naming both.
    """
    gap = float(np.linalg.norm(orbit.point - est.point))
    combined = float(np.sqrt(max(np.trace(orbit.covariance + est.covariance), 0.0)))
    uncertainty = float(np.hypot(est.uncertainty or 0.0, gap))
    flagged = _exceeds(uncertainty, max_uncertainty)
    reason = ""
    if flagged:
        reason = (f"the orbit fitted to the positions puts the point {gap * 1e3:.1f} mm from "
                  f"the directional estimate (combined uncertainty {combined * 1e3:.1f} mm); "
                  f"point uncertainty {uncertainty * 1e3:.1f} mm")
    return dataclasses.replace(est, uncertainty=uncertainty, flagged=flagged, flag_reason=reason)


def _limit_reason(uncertainty: float | None, limit: float | None) -> str:
    """The reason of a flag from the uncertainty alone ("" when not flagged)."""
    if not _exceeds(uncertainty, limit):
        return ""
    return (f"too noisy, too short or too little curved to locate the point (uncertainty "
            f"{uncertainty * 1e3:.1f} mm > {limit * 1e3:.1f} mm)")


def _exceeds(uncertainty: float | None, limit: float | None) -> bool:
    """Whether ``uncertainty`` exceeds ``limit`` (never when either is None or limit <= 0)."""
    return bool(uncertainty is not None and limit is not None and limit > 0
                and not uncertainty <= limit)


def describe(est: InfluenceEstimate, path: PreparedPath, max_uncertainty: float | None
             ) -> InfluenceEstimate:
    """``est`` with what the recording measured, the scale used and the point's uncertainty.

    The uncertainty is the root of the trace of the point's covariance (the inverse
    observed information of the likelihood, ``tref6`` only). In arc length neighbouring
    curvature samples share one differentiation window, so the covariance of independent
    samples is scaled by the resampled points per window (the likelihood counts each
    window that many times). Flagged when above ``max_uncertainty`` (m; None or <= 0: never).
    """
    covariance = est.covariance
    if covariance is not None and path.measure is not None and path.x.shape[0] > 1:
        spacing = float(path.t[-1] - path.t[0]) / (path.x.shape[0] - 1)
        covariance = covariance * max(1.0, path.window / spacing)
    uncertainty = None if covariance is None else float(np.sqrt(max(np.trace(covariance), 0.0)))
    flagged = _exceeds(uncertainty, max_uncertainty)
    kept = path.x.shape[0] if path.measure is None else path.measure.samples_kept
    return dataclasses.replace(
        est,
        covariance=covariance,
        noise_level=path.noise,
        scale=path.window,
        samples_kept=int(kept),
        uncertainty=uncertainty,
        flagged=flagged,
        flag_reason=_limit_reason(uncertainty, max_uncertainty),
    )
