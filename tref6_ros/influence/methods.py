"""The inference methods, each a function of prepared acceleration samples.

Every method takes the sample positions ``x`` (n, D), their accelerations ``a`` (n, D),
their indices into the (possibly resampled) path, a random source and its options, and
returns an :class:`InfluenceEstimate`. Definitions: paper section "Influence Point
Inference", Algorithm 1, Appendix "Definition of Baselines", influence-protocol.md.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from tref6_ros.influence import adam, arrays
from tref6_ros.influence.defaults import BASELINE_DIFFERENTIATION, TREF6, TREF6_DIFFERENTIATION
from tref6_ros.influence.directional import fit_directional
from tref6_ros.influence.estimate import InfluenceEstimate, direction_residuals
from tref6_ros.influence.magnitude import MAGNITUDE_MODELS, MagnitudeTerm
from tref6_ros.influence.scores import SCORES
from tref6_ros.influence.triangulation import ray_distances_sq, triangulate, unit_directions
from tref6_ros.influence.validation import check_identifiable, check_min_samples

NOISE_MODELS = ("auto", "proportional", "additive", "curvature")
# noise="auto" refits with kappa_t ~ |a_t| when log(residual angle^2) falls with
# log|a_t| at a slope of at least -2 * ADDITIVE_EVIDENCE (0 for noise proportional to the
# force, -2 for noise added to it), and keeps the more likely fit.
ADDITIVE_EVIDENCE = 0.5


@dataclass(frozen=True)
class Method:
    """A registered method: its function, default differentiation, options, sample needs."""

    run: Callable[..., InfluenceEstimate]
    differentiation: str
    options: dict
    min_samples: int
    uses_rng: bool = True


def _uniform(n: int) -> np.ndarray:
    return np.ones(n)


def _adam_method(name: str, score_name: str, random_init: bool) -> Callable[..., InfluenceEstimate]:
    score = SCORES[score_name]

    def run(x, a, indices, rng, options) -> InfluenceEstimate:
        if random_init:
            start = adam.random_start(x.shape[1], rng, options["init_box"])
        else:
            start = adam.top_k_start(x, a, rng)
        result = adam.adam_ascent(score, x, a, start, rng)
        return InfluenceEstimate(
            point=result.point,
            score=result.score,
            method=name,
            n_samples=x.shape[0],
            converged=result.stopped_early,
            sample_indices=indices,
            sample_positions=x,
            residuals=direction_residuals(result.point, x, a),
            weights=_uniform(x.shape[0]),
            iterations=result.path.shape[0] - 1,
            path=result.path,
        )

    return run


def _triangulation(x, a, indices, rng, options) -> InfluenceEstimate:
    directions, keep = unit_directions(a)
    check_min_samples(int(keep.sum()), 2, "triangulation", "non-zero accelerations")
    check_identifiable(directions, "triangulation")
    point = triangulate(x[keep], directions)
    return InfluenceEstimate(
        point=point,
        score=-float(np.mean(ray_distances_sq(point, x[keep], directions))),
        method="triangulation",
        n_samples=int(keep.sum()),
        converged=True,
        sample_indices=indices[keep],
        sample_positions=x[keep],
        residuals=direction_residuals(point, x[keep], a[keep]),
        weights=_uniform(int(keep.sum())),
    )


def _additive_exponent(residuals: np.ndarray, log_norms_centred: np.ndarray, ss: float) -> float:
    """The exponent gamma of kappa_t ~ |a_t|^gamma: least squares of log angle^2 on log|a|.

    A direction's squared angular error has mean (D - 1) / kappa_t^2, so its log falls
    with log|a_t| at slope -2 gamma: gamma = 0 when the noise is proportional to the
    force (the protocol), 1 when it is added to it (the authors' sequential script, or
    sensor tremor on a real demonstration).
    """
    if ss <= 0:
        return 0.0
    log_sq = np.log(residuals * residuals + 1e-300)
    return -0.5 * float(log_norms_centred.dot(log_sq)) / ss


def _tref6(x, a, indices, rng, options) -> InfluenceEstimate:
    norms = np.sqrt((a * a).dot(arrays.ones(a.shape[1])))
    threshold = options["min_accel_ratio"] * float(norms.max())
    if float(norms.min()) > threshold:
        xs, accel, kept = x, a, indices
    else:
        keep = norms > threshold
        check_min_samples(int(keep.sum()), 2, "tref6", "samples with a non-zero acceleration")
        xs, accel, kept, norms = x[keep], a[keep], indices[keep], norms[keep]
    directions = accel / norms[:, None]
    if options["magnitude"] not in MAGNITUDE_MODELS:
        raise ValueError(
            f"unknown magnitude model {options['magnitude']!r}; choose one of "
            f"{', '.join(MAGNITUDE_MODELS)}"
        )
    if options["noise"] not in NOISE_MODELS:
        raise ValueError(
            f"unknown noise model {options['noise']!r}; choose one of {', '.join(NOISE_MODELS)}"
        )
    log_norms = np.log(norms)
    magnitude = MagnitudeTerm(log_norms) if options["magnitude"] == "power_law" else None
    if options["scan"] not in (True, False, "auto"):
        raise ValueError(f"scan must be True, False or 'auto', got {options['scan']!r}")
    settings = dict(
        core_radius=options["core_radius"],
        core_radius_ratio=float(options["core_radius_ratio"]),
        kappa_bounds=(options["kappa_min"], options["kappa_max"]),
        max_iter=int(options["max_iter"]),
        tol=float(options["tol"]),
        scan=options["scan"],
        extra_candidates=lambda: adam.top_k_mean(xs, accel)[None, :],
        magnitude=magnitude,
        prior_scale=options["prior_scale"],
        method="tref6",
    )
    if options["noise"] in ("additive", "curvature"):
        concentration = (
            _concentration(log_norms) if options["noise"] == "additive" else _saturating(norms)
        )
        fit = fit_directional(xs, directions, concentration=concentration, **settings)
    else:
        fit = fit_directional(xs, directions, **settings)
        if options["noise"] == "auto" and fit.kappa < options["kappa_max"] * (1 - 1e-9):
            centred = log_norms - log_norms.mean() if magnitude is None else magnitude.centred
            ss = float(centred.dot(centred)) if magnitude is None else magnitude.ss
            if _additive_exponent(fit.residuals, centred, ss) >= ADDITIVE_EVIDENCE:
                other = fit_directional(
                    xs,
                    directions,
                    concentration=_concentration(log_norms),
                    start=fit.point,
                    **settings,
                )
                if other.mean_log_likelihood > fit.mean_log_likelihood:
                    fit = other
    return InfluenceEstimate(
        point=fit.point,
        score=fit.mean_log_likelihood,
        method="tref6",
        n_samples=xs.shape[0],
        converged=fit.converged,
        sample_indices=kept,
        sample_positions=xs,
        residuals=fit.residuals,
        weights=fit.weights,
        noise_scale=1.0 / fit.kappa,
        covariance=fit.covariance,
        iterations=fit.iterations,
    )


def _concentration(log_norms: np.ndarray) -> np.ndarray:
    """|a_t| over their geometric mean: kappa_t / kappa under noise added to the force."""
    return np.exp(log_norms - log_norms.mean())


def _saturating(norms: np.ndarray) -> np.ndarray:
    """kappa_t / kappa for curvature vectors with tremor: |a| / sqrt(|a|^2 + median^2).

    A sample whose curvature is well above the path's median carries its direction as
    reliably as any other; one well below it (a straight stretch, where the curvature is
    tremor) carries little. Relative to the median, not the largest value, so that a
    single spike (tremor where the tool stands still) does not set the scale. Normalised
    to a geometric mean of 1 so that kappa stays comparable.
    """
    ref = float(np.median(norms))
    w = norms / np.sqrt(norms * norms + ref * ref)
    return w / np.exp(np.log(w).mean())


METHODS: dict[str, Method] = {
    "paper": Method(_adam_method("paper", "directional", False), BASELINE_DIFFERENTIATION, {}, 1),
    "random_init": Method(
        _adam_method("random_init", "directional", True),
        BASELINE_DIFFERENTIATION,
        {"init_box": adam.RANDOM_INIT_BOX},
        1,
    ),
    "triangulation": Method(_triangulation, BASELINE_DIFFERENTIATION, {}, 2, uses_rng=False),
    "cosine": Method(_adam_method("cosine", "cosine", False), BASELINE_DIFFERENTIATION, {}, 1),
    "quadratic": Method(
        _adam_method("quadratic", "quadratic", False), BASELINE_DIFFERENTIATION, {}, 1
    ),
    "tref6": Method(_tref6, TREF6_DIFFERENTIATION, TREF6, 2, uses_rng=False),
}
