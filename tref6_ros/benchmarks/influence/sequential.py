"""The sequential experiment: two influence points, known and detected switches.

On the authors' public 2-D sequential script and on the project's 3-D variant of the
protocol, with the directional Cramer-Rao bound and the exact-law MLE as yardsticks.
"""

from __future__ import annotations

import numpy as np

from tref6_ros.influence import adam, detect_switches, infer_segments
from tref6_ros.influence.crb import rmse_bound
from tref6_ros.influence.derivatives import second_difference
from tref6_ros.influence.scores import SCORES
from tref6_ros.sim import likelihood
from tref6_ros.sim.pointmass import simulate, simulate_sequential_2d

SEQ_NOISE = (0.0, 0.1, 0.3)
SEQ_FRACTIONS = (0.3, 0.5, 0.7)
AUTHORS_SEQ_STEPS = 2000  # the authors' sequential fitter: steps=2000


def authors_sequential_fit(run, fraction: float, rng) -> tuple[np.ndarray, np.ndarray]:
    """The authors' sequential fitter, as their public script runs it.

    ``np.gradient`` accelerations of the whole path, split at int(fraction T); both
    starts (top-5 |a| mean + N(0, 0.1^2)) drawn first, then Algorithm 1's Adam on the first
    segment and on the second, up to 2000 steps each (their ``steps`` default), all from
    ``rng`` continuing the simulation's stream.
    """
    x, a = run.positions, run.protocol_accelerations()
    split = int(x.shape[0] * fraction)
    segments = ((x[:split], a[:split]), (x[split:], a[split:]))
    starts = [adam.top_k_start(xs, acc, rng) for xs, acc in segments]
    return tuple(
        adam.adam_ascent(SCORES["directional"], xs, acc, start, rng, steps=AUTHORS_SEQ_STEPS).point
        for (xs, acc), start in zip(segments, starts, strict=True)
    )


def _segment_samples(run) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """(sample indices, positions, exact-difference forces) of the samples each point drives."""
    idx, acc = second_difference(run.positions, run.times)
    segment = np.searchsorted(np.asarray(run.switches), idx, side="right")
    return [
        (idx[segment == j], run.positions[idx[segment == j]], acc[segment == j]) for j in range(2)
    ]


def _segment_bounds(run, simulator: str) -> list[float]:
    """Directional Cramer-Rao bound of each point on the samples it drives.

    Noise added to the force (the authors' script) makes a sample's direction noise
    sigma / m_t, so the drawn magnitudes enter; noise proportional to the force (the
    protocol) leaves it sigma whatever the magnitude.
    """
    if run.noise == 0:
        return [0.0, 0.0]
    additive = simulator == "authors_2d"
    return [
        rmse_bound(x, point, run.noise, magnitudes=run.magnitudes[idx] if additive else None)
        for (idx, x, _), point in zip(_segment_samples(run), run.points, strict=True)
    ]


def _exact_law_points(run, starts: list[np.ndarray]) -> list[np.ndarray]:
    """Each segment's maximum of the protocol's exact likelihood, from tref6's points."""
    return [
        likelihood.maximum_likelihood(x, a, run.noise, start)
        for (_, x, a), start in zip(_segment_samples(run), starts, strict=True)
    ]


def sequential_task(task: tuple[str, float, float, int]) -> dict:
    """Two points: tref6 and paper with the switch known, tref6 with detected switches.

    ``simulator`` "authors_2d" is the authors' public sequential script
    (:func:`simulate_sequential_2d`), with their fitter for ``paper``; "protocol_3d" the
    project's 3-D variant of the protocol, ``paper`` through ``infer_segments``.
    """
    simulator, sigma, fraction, seed = task
    if simulator == "authors_2d":
        run = simulate_sequential_2d(seed, sigma, fraction)
        paper = authors_sequential_fit(run, fraction, run.generator())
    else:
        run = simulate(seed, sigma, switch_fractions=(fraction,))
        paper = [
            est.point
            for est in infer_segments(
                run.positions, run.times, run.switches, method="paper", seed=run.generator()
            )
        ]
    out = {"simulator": simulator, "sigma": sigma, "fraction": fraction, "seed": seed}

    def errors(points) -> tuple[float, float]:
        return tuple(float(np.linalg.norm(p - q)) for p, q in zip(points, run.points, strict=True))

    known = infer_segments(run.positions, run.times, run.switches)
    out["tref6"] = errors([est.point for est in known])
    out["paper"] = errors(paper)
    found = detect_switches(run.positions, run.times)
    segments = infer_segments(run.positions, run.times, found)
    out["detected"] = errors([segments[0].point, segments[-1].point])
    out["n_found"] = len(found)
    out["offset"] = abs(found[0] - run.switches[0]) if len(found) == 1 else None
    out["crb"] = _segment_bounds(run, simulator)
    exact = simulator == "protocol_3d" and sigma > 0
    out["exact"] = errors(_exact_law_points(run, [e.point for e in known])) if exact else None
    return out

