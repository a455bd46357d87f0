"""``infer_influence_point``: the one entry point for every method."""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from tref6_ros.influence.defaults import DERIVATIVE_OPTIONS, METHOD, PARAMETERIZATION
from tref6_ros.influence.derivatives import DIFFERENTIATIONS, accelerations, resample_arc_length
from tref6_ros.influence.estimate import InfluenceEstimate
from tref6_ros.influence.methods import METHODS
from tref6_ros.influence.validation import (
    check_accelerations,
    check_has_acceleration,
    check_min_samples,
    check_positions,
    check_times,
)

PARAMETERIZATIONS = ("time", "arc_length")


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


def prepare_path(positions, times, parameterization: str) -> tuple[np.ndarray, np.ndarray]:
    """Validated positions and times, resampled to equal arc length if asked."""
    if parameterization not in PARAMETERIZATIONS:
        raise ValueError(
            f"unknown parameterization {parameterization!r}; choose 'time' or 'arc_length'"
        )
    x = check_positions(positions)
    t = check_times(times, x.shape[0])
    if parameterization == "arc_length":
        x, t = resample_arc_length(x)
    return x, t


def path_accelerations(
    x: np.ndarray, t: np.ndarray, deriv: dict, parameterization: str
) -> tuple[np.ndarray, np.ndarray]:
    """Sample indices and accelerations: the caller's, or differentiated from the path."""
    if deriv["accelerations"] is not None:
        if parameterization != "time":
            raise ValueError("accelerations cannot be given with parameterization='arc_length'")
        return np.arange(x.shape[0]), check_accelerations(deriv["accelerations"], x)
    # "auto"'s window: seconds of time, or metres of path once resampled to arc length
    window = deriv["window_length"] if parameterization == "arc_length" else deriv["window_time"]
    return accelerations(
        x,
        t,
        deriv["differentiation"],
        smoothing=float(deriv["smoothing"]),
        savgol_window=deriv["savgol_window"],
        savgol_order=deriv["savgol_order"],
        window_time=float(window),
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
        accelerations become curvature vectors and timing no longer matters.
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
        all accelerations parallel), bad times, or an unknown method/option.
    """
    deriv, params = split_options(method, options, parameterization)
    x, t = prepare_path(positions, times, parameterization)
    indices, accel = path_accelerations(x, t, deriv, parameterization)
    rng = make_rng(seed) if METHODS[method].uses_rng else None
    return fit_samples(method, x, t, indices, accel, rng, params)
