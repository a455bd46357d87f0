"""Single-point experiments of the influence benchmark: one task per worker call.

The simulation tables (every method and the Cramer-Rao bounds), partial trajectories,
sensor-like recordings and the force laws. Every ``paper`` / ``random_init`` / ``cosine``
/ ``quadratic`` fit draws from the simulation's own generator right after its draws, as
the reference code does.
"""

from __future__ import annotations

import numpy as np

from tref6_ros.influence import infer_influence_point
from tref6_ros.influence.crb import rmse_bound
from tref6_ros.sim.pointmass import observe, simulate

NOISE = (0.0, 0.1, 0.3, 0.5, 0.8)

# Rows of the simulation tables: label -> infer_influence_point keyword arguments.
TABLE_METHODS = {
    "paper": {"method": "paper"},
    "random_init": {"method": "random_init"},
    "triangulation": {"method": "triangulation"},
    "cosine": {"method": "cosine"},
    "quadratic": {"method": "quadratic"},
    "tref6": {"method": "tref6"},
    "tref6, directional only": {"method": "tref6", "magnitude": "none"},
}
DIFF_VARIANTS = {
    "auto (default)": {},
    "second_difference": {"differentiation": "second_difference"},
    "gradient (np.gradient x2)": {"differentiation": "gradient"},
    "savgol, 5 samples": {"differentiation": "savgol", "savgol_window": 5},
}
RECORDING_RATES = (40.0, 200.0, 1000.0)
RECORDING_NOISE = (0.0, 1e-4, 1e-3)
RECORDING_VARIANTS = {
    "tref6 (auto: 0.3 s Savitzky-Golay)": {},
    "tref6, second_difference": {"differentiation": "second_difference"},
    "tref6, arc_length + Gaussian 2": {"parameterization": "arc_length", "smoothing": 2.0},
    "paper (np.gradient x2)": {"method": "paper"},
}
FORCE_LAWS = ("distance", "constant", "inverse")
MAGNITUDE_VARIANTS = {"power_law (default)": "power_law", "none (directional)": "none"}


def _error(run, point) -> float:
    return float(np.linalg.norm(point - run.point))


def table_task(task: tuple[int, float, int]) -> dict:
    """All table methods and the bounds on one (dim, noise, seed) run."""
    dim, sigma, seed = task
    run = simulate(seed, sigma, dim=dim)
    out = {"dim": dim, "sigma": sigma, "seed": seed, "errors": {}, "diff": {}}
    for label, kwargs in TABLE_METHODS.items():
        if dim == 2 and label == "random_init":
            continue
        est = infer_influence_point(run.positions, run.times, seed=run.generator(), **kwargs)
        out["errors"][label] = _error(run, est.point)
    if dim == 3:
        for label, kwargs in DIFF_VARIANTS.items():
            out["diff"][label] = _error(
                run, infer_influence_point(run.positions, run.times, **kwargs).point
            )
    samples = run.positions[1:-1]
    out["crb_small"] = rmse_bound(samples, run.point, sigma, exact=False) if sigma else 0.0
    out["crb_exact"] = rmse_bound(samples, run.point, sigma) if sigma else 0.0
    return out


def partial_task(task: tuple[float, int, tuple[int, ...]]) -> dict:
    """Paper and tref6 on the first T samples, accelerations from the whole path."""
    sigma, seed, lengths = task
    run = simulate(seed, sigma)
    grad = run.protocol_accelerations()
    x = run.positions
    second = (x[2:] - 2 * x[1:-1] + x[:-2]) / run.dt**2  # sample k = 1 ... T-2
    rng = run.generator()  # one stream through all T, as the reference loop
    paper, tref6 = [], []
    for length in lengths:
        est = infer_influence_point(
            x[:length], accelerations=grad[:length], method="paper", seed=rng
        )
        paper.append(_error(run, est.point))
        k = min(length, x.shape[0] - 1)  # samples 1 ... k-1 lie inside the first T
        try:
            est = infer_influence_point(x[1:k], accelerations=second[: k - 1])
            tref6.append(_error(run, est.point))
        except ValueError:
            tref6.append(np.nan)  # fewer than two samples: no point is defined yet
    return {"sigma": sigma, "seed": seed, "paper": paper, "tref6": tref6}


def recording_task(task: tuple[float, float, int]) -> dict:
    """Differentiation choices on a sensor-like recording of a 100 Hz protocol run."""
    rate, noise, seed = task
    run = simulate(seed, 0.1, steps=1000, dt=0.01)
    x, t = observe(run, rate, jitter=0.3, position_noise=noise, rng=np.random.default_rng(seed))
    out = {"rate": rate, "noise": noise, "seed": seed, "n": len(t)}
    for label, kwargs in RECORDING_VARIANTS.items():
        est = infer_influence_point(x, t, seed=seed, **kwargs)
        out[label] = _error(run, est.point)
    return out


def force_law_task(task: tuple[str, float, int]) -> dict:
    """The magnitude term when the force law is, and is not, the protocol's."""
    law, sigma, seed = task
    run = simulate(seed, sigma, force_law=law)
    out = {"law": law, "sigma": sigma, "seed": seed}
    for label, magnitude in MAGNITUDE_VARIANTS.items():
        est = infer_influence_point(run.positions, run.times, magnitude=magnitude)
        out[label] = _error(run, est.point)
    return out

