"""``tref6-bench influence``: the paper's simulation tables, recomputed, beside ``tref6``.

Writes under ``bench/results/influence/`` (``.../quick/`` with ``--quick``), each file
opening with the command that made it:

* ``table_3d.md``, ``table_2d.md`` -- MEDE +- std over seeds 0-49 at 0/10/30/50/80 % noise
  for every method, the paper's published cell beside each measured one, the directional
  Cramer-Rao bound, and ``noise_curves.png``;
* ``partial.md`` / ``partial.png`` -- MEDE +- 1 std against the first T = 1 ... 100 samples;
* ``sequential.md`` -- two points, switch at 30/70, 50/50, 70/30, with known switches and
  with ``detect_switches``: on the authors' public 2-D sequential script, then on the
  project's 3-D variant;
* ``timing.md`` -- median wall time per call of ``tref6`` and ``paper`` on the same paths
  in the same run, T = 100, 1000, 10000;
* ``differentiation.md`` -- how positions are differentiated, on the protocol and on
  sensor-like recordings (40-1000 Hz, jitter, position noise), and the magnitude law;
* ``demonstrations.md`` -- tref6 and paper on the task phase of the shipped
  demonstrations (``tref6_ros.sim.demos``), both parameterisations;
* ``summary.md`` -- the headline numbers against the targets.

Every ``paper`` / ``random_init`` / ``cosine`` / ``quadratic`` fit draws from the
simulation's own generator right after its draws, as the reference code does.
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tref6_ros.influence import adam, detect_switches, infer_influence_point, infer_segments
from tref6_ros.influence.crb import rmse_bound
from tref6_ros.influence.derivatives import second_difference
from tref6_ros.influence.scores import SCORES
from tref6_ros.sim import likelihood
from tref6_ros.sim.pointmass import observe, simulate, simulate_sequential_2d

NOISE = (0.0, 0.1, 0.3, 0.5, 0.8)
SEQ_NOISE = (0.0, 0.1, 0.3)
SEQ_FRACTIONS = (0.3, 0.5, 0.7)
AUTHORS_SEQ_STEPS = 2000  # the authors' sequential fitter: steps=2000
RESULTS = Path("bench/results/influence")

# The paper's tables (Appendix "Simulation Experiment Details"): (mean, std) per noise level.
PUBLISHED_3D = {
    "paper": [
        (0.0263, 0.0392),
        (0.0560, 0.0276),
        (0.1688, 0.0831),
        (0.3044, 0.1808),
        (0.5814, 0.3722),
    ],
    "random_init": [
        (0.1884, 0.8217),
        (0.2794, 1.0735),
        (0.3076, 0.6416),
        (0.4828, 1.1278),
        (0.7945, 1.2573),
    ],
    "triangulation": [
        (0.0127, 0.0157),
        (0.1111, 0.0818),
        (0.4009, 0.2589),
        (0.6540, 0.4020),
        (0.9474, 0.5689),
    ],
    "cosine": [
        (1.8483, 2.2455),
        (1.8892, 2.3067),
        (1.4667, 2.0082),
        (1.1981, 1.7585),
        (1.7815, 2.0691),
    ],
    "quadratic": [
        (0.3311, 0.2217),
        (0.3397, 0.2225),
        (0.4147, 0.2441),
        (0.5191, 0.2868),
        (0.7482, 0.4037),
    ],
}
PUBLISHED_2D = {
    "paper": [
        (0.0391, 0.0289),
        (0.0584, 0.0344),
        (0.1473, 0.1903),
        (0.2174, 0.1725),
        (0.4965, 1.0663),
    ],
    "triangulation": [
        (0.0128, 0.0169),
        (0.0739, 0.0642),
        (0.2817, 0.2396),
        (0.4356, 0.3194),
        (0.6179, 0.4023),
    ],
    "cosine": [
        (1.7646, 2.0060),
        (1.5219, 2.0972),
        (1.4158, 2.2923),
        (1.6448, 2.2317),
        (1.5106, 1.8028),
    ],
    "quadratic": [
        (0.2275, 0.1601),
        (0.2432, 0.1475),
        (0.2753, 0.1612),
        (0.3218, 0.1919),
        (0.4468, 0.2454),
    ],
}
# (noise, fraction) -> (p1, p2, overall), each (mean, std)
PUBLISHED_SEQ = {
    (0.0, 0.3): ((0.0551, 0.0404), (0.0541, 0.0696), (0.0546, 0.0359)),
    (0.0, 0.5): ((0.0622, 0.0886), (0.0800, 0.1255), (0.0711, 0.0760)),
    (0.0, 0.7): ((0.0720, 0.0654), (0.4450, 0.5543), (0.2585, 0.2733)),
    (0.1, 0.3): ((0.0936, 0.0424), (0.0949, 0.0574), (0.0943, 0.0362)),
    (0.1, 0.5): ((0.1131, 0.1572), (0.1337, 0.1504), (0.1234, 0.1041)),
    (0.1, 0.7): ((0.0888, 0.0484), (0.4822, 0.4958), (0.2855, 0.2459)),
    (0.3, 0.3): ((0.2360, 0.1219), (0.2583, 0.1402), (0.2471, 0.1069)),
    (0.3, 0.5): ((0.2378, 0.1643), (0.2799, 0.2037), (0.2588, 0.1331)),
    (0.3, 0.7): ((0.1955, 0.1029), (0.6322, 0.4831), (0.4138, 0.2442)),
}
TARGET_3D = (0.001, 0.040, 0.135, 0.265, 0.55)
TABLE_NOTES = {
    3: [
        "`paper` is Algorithm 1 exactly as published (influence-protocol.md constants); the "
        "published Directional Consistency row came from an unpublished variant, which the "
        "protocol file says gives about 0.041 / 0.066 / 0.172 / 0.309 / 0.584 when run this "
        "way. `random_init` starts Algorithm 1 from uniform(-5, 5)^3; its published row (far "
        "worse, huge std) also came from a variant we cannot reproduce. Triangulation and "
        "quadratic reproduce the published rows to four decimals, cosine to ±0.0005.",
        "`tref6, directional only` is the projected-normal MLE with `magnitude='none'`.",
    ],
    2: [
        "In 2D the published rows are reproduced: `paper` (Directional Consistency), "
        "triangulation and quadratic to four decimals, cosine to ±0.0015. The paper has no "
        "2D random-initialisation row.",
        "`tref6, directional only` is the projected-normal MLE with `magnitude='none'`.",
    ],
}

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


@dataclass(frozen=True)
class Plan:
    """What one run computes."""

    seeds: int
    partial_seeds: int
    partial_lengths: tuple[int, ...]
    seq_seeds: int
    recording_seeds: int
    timing: dict[int, int]
    quick: bool
    demo_seeds: int = 10


def make_plan(args: argparse.Namespace) -> Plan:
    """The full protocol, or the quick subset used by ``make demo``."""
    if args.quick:
        seeds = args.seeds or 5
        return Plan(
            seeds,
            min(seeds, 3),
            (2, 3, 5, 10, 20, 40, 70, 100),
            min(seeds, 3),
            0,
            {100: 10, 1000: 3},
            True,
            1,
        )
    seeds = args.seeds or 50
    return Plan(
        seeds,
        seeds,
        tuple(range(1, 101)),
        seeds,
        min(seeds, 20),
        {100: 20, 1000: 10, 10000: 5},
        False,
        10,
    )


# ---------------------------------------------------------------- workers (one task each)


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


DEMO_TASKS = ("door", "peg", "wiping")
DEMO_VARIANTS = {
    "tref6, arc_length (default for demonstrations)": {"parameterization": "arc_length"},
    "tref6, time": {},
    "paper, arc_length": {"method": "paper", "parameterization": "arc_length"},
    "paper, time": {"method": "paper"},
}
GRIPPER_CLOSED = 0.5  # config/dmp.yaml gripper_closed_threshold: where the task phase starts


def demo_task_phase(recording) -> slice:
    """The samples while the gripper is closed: from its close to its reopening (if any)."""
    gripper = recording.demonstration.gripper
    start = recording.task_start_index
    reopened = np.flatnonzero(gripper[start:] < GRIPPER_CLOSED)
    return slice(start, start + int(reopened[0]) if reopened.size else gripper.size)


def demo_truth(recording) -> np.ndarray:
    """The true influence point of a demonstration.

    The hinge axis at handle height (door) and the rod top (peg) from the scene's truth;
    for wiping the loop centre on the brush's tool point (the stain centre 38 mm along the
    board normal), from the demonstration's geometry.
    """
    if recording.task == "wiping":
        return np.asarray(recording.geometry["loop_centre"], dtype=float)
    return np.asarray(recording.truth.influence_point, dtype=float)


def demo_task(task: tuple[str, int]) -> dict:
    """Every DEMO_VARIANTS estimator on the task phase of one shipped demonstration."""
    from tref6_ros.sim.demos import make_demo

    name, seed = task
    recording = make_demo(name, "demo", seed, camera="fixed")
    phase = demo_task_phase(recording)
    x = recording.demonstration.positions[phase]
    t = recording.demonstration.times[phase]
    truth = demo_truth(recording)
    out = {"task": name, "seed": seed, "samples": int(x.shape[0])}
    for label, kwargs in DEMO_VARIANTS.items():
        est = infer_influence_point(x, t, seed=seed, **kwargs)
        out[label] = float(np.linalg.norm(est.point - truth))
    return out


# ---------------------------------------------------------------- running


def run_tasks(worker: Callable, tasks: list, jobs: int, desc: str) -> list:
    """Run tasks on ``jobs`` processes with a progress bar; results in task order."""
    from tqdm import tqdm

    if jobs <= 1:
        return [worker(t) for t in tqdm(tasks, desc=desc, unit="run", leave=False)]
    ctx = multiprocessing.get_context("fork")
    with ctx.Pool(jobs) as pool:
        it = pool.imap(worker, tasks, chunksize=max(1, len(tasks) // (8 * jobs)))
        return list(tqdm(it, total=len(tasks), desc=desc, unit="run", leave=False))


def time_calls(lengths: dict[int, int]) -> dict[int, dict]:
    """Median wall time per call of tref6 and paper on the same paths, in this process.

    Per path, ``tref6`` is called 3 times in a row and then ``paper`` once (as since the
    first version of this benchmark). The first ``tref6`` call of a path follows the
    previous path's ``paper`` fit, which has pushed ``tref6``'s code and data out of the
    processor's caches: its median is reported too, as the cold-call time.
    """
    from tqdm import tqdm

    out = {}
    for length, count in lengths.items():
        runs = [simulate(seed, 0.3, steps=length, dt=10.0 / length) for seed in range(count)]
        infer_influence_point(runs[0].positions, runs[0].times)  # warm caches and imports
        tref6, first, paper = [], [], []
        for run in tqdm(runs, desc=f"timing T={length}", leave=False):
            for k in range(3):
                start = time.perf_counter()
                infer_influence_point(run.positions, run.times)
                tref6.append(time.perf_counter() - start)
                if k == 0:
                    first.append(tref6[-1])
            seed = run.generator()  # the fit continues the simulation's stream
            start = time.perf_counter()
            infer_influence_point(run.positions, run.times, method="paper", seed=seed)
            paper.append(time.perf_counter() - start)
        out[length] = {
            "tref6": float(np.median(tref6)),
            "tref6_cold": float(np.median(first[1:] or first)),
            "paper": float(np.median(paper)),
            "calls": (len(tref6), len(paper)),
        }
    return out


# ---------------------------------------------------------------- formatting


def cell(values: Iterable[float]) -> str:
    """Mean +- std of the finite values, 4 decimals (np.std, ddof = 0, as the paper)."""
    v = np.asarray(list(values), dtype=float)
    v = v[np.isfinite(v)]
    return f"{v.mean():.4f} ± {v.std():.4f}" if v.size else "n/a"


def stats(values: Iterable[float]) -> tuple[float, float]:
    """Mean and std, ignoring NaN."""
    v = np.asarray(list(values), dtype=float)
    return float(np.nanmean(v)), float(np.nanstd(v))


def header(command: str, title: str) -> list[str]:
    """Title and the command that produced the file."""
    return [f"# {title}", "", f"Command: `{command}`", ""]


def table_markdown(results: list[dict], dim: int, plan: Plan, command: str) -> str:
    """The 3D or 2D table: measured cells with the published ones beside them."""
    published = PUBLISHED_3D if dim == 3 else PUBLISHED_2D
    rows = [r for r in results if r["dim"] == dim]
    by = {(r["sigma"], label): [] for r in rows for label in r["errors"]}
    for r in rows:
        for label, err in r["errors"].items():
            by[(r["sigma"], label)].append(err)
    labels = list(rows[0]["errors"])
    lines = header(
        command, f"Influence inference in {dim}D: MEDE ± std over seeds 0-{plan.seeds - 1}"
    )
    lines += [
        "Protocol: influence-protocol.md (each seed seeds numpy's legacy generator; the "
        "Adam-based fits continue its stream right after the simulation). Baselines see "
        "`np.gradient` accelerations, as published; `tref6` differentiates with `auto` "
        "(exact second differences at 10 Hz). Published cells in parentheses.",
        "",
        "| method | " + " | ".join(f"{int(s * 100)} % noise" for s in NOISE) + " |",
        "|---" * (len(NOISE) + 1) + "|",
    ]
    for label in labels:
        cells = []
        for i, sigma in enumerate(NOISE):
            text = cell(by[(sigma, label)])
            if label in published:
                m, s = published[label][i]
                text += f" ({m:.4f} ± {s:.4f})"
            if dim == 3 and label == "tref6":
                mean, std = stats(by[(sigma, label)])
                ok = mean <= TARGET_3D[i] and std < PUBLISHED_3D["paper"][i][1]
                text += " ✓" if ok else " ✗"
            cells.append(text)
        name = (
            "paper (Algorithm 1) / published: Directional Consistency"
            if label == "paper"
            else label
        )
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    for key, name in (
        ("crb_small", "directional CRB, small-noise (protocol formula)"),
        ("crb_exact", "directional CRB, exact projected normal"),
    ):
        vals = [np.mean([r[key] for r in rows if r["sigma"] == s]) for s in NOISE]
        lines.append(f"| *{name}* | " + " | ".join(f"{v:.4f}" for v in vals) + " |")
    lines += [
        "",
        "CRB rows: mean over seeds of sqrt(trace F⁻¹) with F = J(σ) Σ_t (I - u_t u_tᵀ)/r_t² on "
        "the 98 exact-force samples, J = 1/σ² (protocol) or the exact projected-normal "
        "factor. They bound estimators that use directions only (`tref6, directional only`); "
        "`tref6` also uses the magnitudes (power law of |a| against distance, fitted) and "
        "can go below them.",
    ]
    lines += ["", *TABLE_NOTES[dim]]
    if dim == 3:
        lines += [
            "",
            f"✓/✗ on the `tref6` row: MEDE ≤ target {TARGET_3D} and std below the "
            "published Directional Consistency std.",
        ]
    return "\n".join(lines) + "\n"


def partial_markdown(results: list[dict], plan: Plan, command: str) -> str:
    """The partial-trajectory numbers at a few T (the full curves are in partial.png)."""
    lines = header(command, "Partial trajectories: MEDE ± std against the first T samples")
    lines += [
        f"Seeds 0-{plan.partial_seeds - 1}; accelerations computed on the whole path, then cut "
        "(protocol). `tref6` needs two acceleration samples inside the first T (T ≥ 3); "
        "`paper` runs from T = 1. Figure: partial.png.",
        "",
        "| noise | method | " + " | ".join(f"T={t}" for t in shown_lengths(plan)) + " |",
        "|---|---" + "|---" * len(shown_lengths(plan)) + "|",
    ]
    idx = [plan.partial_lengths.index(t) for t in shown_lengths(plan)]
    for sigma in NOISE:
        rows = [r for r in results if r["sigma"] == sigma]
        for method in ("paper", "tref6"):
            cells = [cell(r[method][i] for r in rows) for i in idx]
            lines.append(f"| {int(sigma * 100)} % | {method} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def shown_lengths(plan: Plan) -> list[int]:
    """The T columns of partial.md (those the plan computed)."""
    wanted = (3, 5, 10, 20, 30, 50, 100)
    return [t for t in wanted if t in plan.partial_lengths]


SEQ_SIMULATORS = {
    "authors_2d": (
        "The authors' sequential setup: their public script",
        "Simulator: `tref6_ros.sim.pointmass.simulate_sequential_2d`, draw for draw the "
        "authors' public `simulation/test_sequential.py` (github.com/iqr-lab/tref-6): 2-D, "
        "the script's fixed points p1 = (2, 3) and p2 = (7, -2), v0 = uniform(-0.5, 0.5, 2), "
        "each step a force of magnitude uniform(0, 1) along the unit direction to the point "
        "plus additive noise normal(0, σ, 2) (σ = 0.1 for 10 %, not scaled by the force), "
        "the velocity carried across the switch; the script switches at T // 2, here at "
        "step int(f T) for each split f. `paper` is the authors' fitter as the script runs "
        "it (np.gradient accelerations, split at int(f T), top-5 starts for both segments "
        "drawn first, Adam up to 2000 steps). `tref6` gets the true switch (the first sample "
        "pushed towards p2, one before the script's split).",
    ),
    "protocol_3d": (
        "Extra: the project's 3-D variant of the protocol",
        "Simulator: `tref6_ros.sim.pointmass.simulate(..., switch_fractions=(f,))`, not "
        "the authors': the 3-D protocol of influence-protocol.md with two points drawn "
        "first (p1, then p2, each three uniform(-5, 5)), the force (m = u r, noise "
        "proportional to it) aimed at p1 for samples k < switch and at p2 after. `paper` "
        "is Algorithm 1 per segment (`infer_segments(method='paper')`).",
    ),
}


def _cell(results: list[dict], simulator: str, sigma: float, fraction: float) -> list[dict]:
    """The sequential runs of one simulator, noise level and split."""
    return [r for r in results
            if r["simulator"] == simulator and r["sigma"] == sigma and r["fraction"] == fraction]


def _sequential_rows(results: list[dict], simulator: str) -> list[str]:
    """Rows of one simulator's sequential table."""
    lines = []
    for sigma in SEQ_NOISE:
        for fraction in SEQ_FRACTIONS:
            rows = _cell(results, simulator, sigma, fraction)
            pub = PUBLISHED_SEQ[(sigma, fraction)]
            split = f"{int(fraction * 100)} / {int(round((1 - fraction) * 100))}"
            methods = ["tref6", "paper", "detected"]
            if rows and rows[0]["exact"] is not None:
                methods.append("exact")
            for method in methods:
                e1 = [r[method][0] for r in rows]
                e2 = [r[method][1] for r in rows]
                overall = [(a + b) / 2 for a, b in zip(e1, e2, strict=True)]
                cells = [cell(e1), cell(e2), cell(overall)]
                if method in ("tref6", "exact"):
                    marks = [
                        " ✓" if stats(v)[0] <= p[0] else " ✗"
                        for v, p in zip((e1, e2, overall), pub, strict=True)
                    ]
                    cells = [
                        f"{c}{m} ({p[0]:.4f} ± {p[1]:.4f})"
                        for c, m, p in zip(cells, marks, pub, strict=True)
                    ]
                label = {
                    "tref6": "tref6, known switch",
                    "paper": "paper, known switch",
                    "detected": "tref6, detected switches",
                    "exact": "*exact-law MLE (knows the law and σ)*",
                }[method]
                lines.append(
                    f"| {int(sigma * 100)} % | {split} | {label} | " + " | ".join(cells) + " |"
                )
            if rows:
                b1 = np.mean([r["crb"][0] for r in rows])
                b2 = np.mean([r["crb"][1] for r in rows])
                m1 = np.median([r["crb"][0] for r in rows])
                m2 = np.median([r["crb"][1] for r in rows])
                lines.append(
                    f"| {int(sigma * 100)} % | {split} | *directional CRB, mean (median)* | "
                    f"{b1:.4f} ({m1:.4f}) | {b2:.4f} ({m2:.4f}) | |"
                )
    return lines


def _detection_rows(results: list[dict], simulator: str) -> list[str]:
    """Counts of detected switches and the offset of a single one."""
    lines = []
    for sigma in SEQ_NOISE:
        for fraction in SEQ_FRACTIONS:
            rows = _cell(results, simulator, sigma, fraction)
            counts = np.bincount([r["n_found"] for r in rows], minlength=4)
            offsets = [r["offset"] for r in rows if r["offset"] is not None]
            off = f"{np.median(offsets):.0f}" if offsets else "n/a"
            lines.append(
                f"| {int(sigma * 100)} % | {int(fraction * 100)} / "
                f"{int(round((1 - fraction) * 100))} | "
                + " / ".join(str(c) for c in counts[:4])
                + f" | {off} |"
            )
    return lines


def sequential_markdown(results: list[dict], plan: Plan, command: str) -> str:
    """The sequential tables (authors' setup, then the 3-D variant) and detection counts."""
    lines = header(command, "Sequential influence: two points, MEDE ± std per point")
    lines += [
        f"Seeds 0-{plan.seq_seeds - 1} per cell. Published cells in parentheses; ✓ when the "
        "cell is at or below the published one. `detected` uses "
        "`detect_switches` (0-3 switches, no knowledge of the switch) and takes the first "
        "and last segments' points.",
        "",
        "Yardsticks per cell: the *directional CRB* (below each simulator's table) and, on "
        "the 3-D variant, where the magnitudes also tell distance, the *exact-law MLE* "
        "(`tref6_ros.sim.likelihood`). That one is not an estimator a demonstration "
        "allows: it maximises the simulator's own likelihood, knowing how the force "
        "magnitude is drawn (u ~ U(0, 1)) and the noise σ, from tref6's point on the "
        "segment's exact-difference samples. It is asymptotically efficient (at 30-70 "
        "samples close to the best any estimator does), so where even it stays above a "
        "published cell (✗ on its row), no estimator can be expected to reach that cell on "
        "this simulator: the published table came from a different one.",
        "",
    ]
    for simulator, (title, text) in SEQ_SIMULATORS.items():
        lines += [
            f"## {title}",
            "",
            text,
            "",
            "| noise | split | method | MEDE p1 | MEDE p2 | overall |",
            "|---|---|---|---|---|---|",
            *_sequential_rows(results, simulator),
            "",
        ]
        if simulator == "authors_2d":
            lines += [
                "The CRB rows bound the RMSE of any unbiased estimator on each segment's "
                "samples (F = Σ m_t²/σ² (I - u_t u_tᵀ)/r_t², m_t the drawn force magnitude, "
                "since the noise is added to the force). Where the published cell lies far "
                "below the bound, it cannot have come from this setup: the authors' own "
                "fitter on it (the `paper` rows) lands near or above the bound, not at the "
                "published numbers, so the published table came from an unpublished variant "
                "of the script (the paper's text speaks of a 3-D initial velocity).",
                "",
            ]
        else:
            lines += [
                "The CRB rows: F = J(σ) Σ (I - u_t u_tᵀ)/r_t² on each segment's samples "
                "(the direction noise is σ whatever the magnitude). The magnitudes carry "
                "more (|a_t| grows with r_t), which `tref6` uses through its fitted power "
                "law and the exact-law MLE fully: both can go below the directional bound.",
                "",
            ]
        lines += [
            "Switch detection on this simulator (`detect_switches`, default penalty):",
            "",
            "| noise | split | found 0 / 1 / 2 / 3 switches | median offset of a single "
            "switch (samples) |",
            "|---|---|---|---|",
            *_detection_rows(results, simulator),
            "",
        ]
    return "\n".join(lines)


def demonstrations_markdown(results: list[dict], plan: Plan, command: str) -> str:
    """Errors (mm) on the task phase of the shipped demonstrations, per task and estimator."""
    lines = header(command, "Influence point of the shipped demonstrations (task phase)")
    lines += [
        f"`tref6_ros.sim.demos.make_demo(task, 'demo', seed, camera='fixed')`, seeds "
        f"0-{plan.demo_seeds - 1}: kinesthetic demonstrations on the Gen3 model, sampled at "
        "100 Hz with sub-mm tremor. Fitted on the task phase only (gripper closed: from its "
        "close, `task_start_index`, to its reopening), as the authors and infer_node do. "
        "Truth: the hinge axis point at handle height (door), the rod top (peg), the loop "
        "centre on the brush tool point (wiping: stain centre + 38 mm along the board "
        "normal). Error |p_hat - p| in mm: median / mean / max over the seeds.",
        "",
        "| task | samples | " + " | ".join(DEMO_VARIANTS) + " |",
        "|---|---" + "|---" * len(DEMO_VARIANTS) + "|",
    ]
    for task in DEMO_TASKS:
        rows = [r for r in results if r["task"] == task]
        if not rows:
            continue
        cells = []
        for label in DEMO_VARIANTS:
            mm = 1e3 * np.asarray([r[label] for r in rows])
            cells.append(f"{np.median(mm):.1f} / {mm.mean():.1f} / {mm.max():.1f}")
        n = int(np.median([r["samples"] for r in rows]))
        lines.append(f"| {task} | {n} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "With `parameterization='arc_length'` (the authors' choice for human "
        "demonstrations) the accelerations are curvature vectors of the path resampled to "
        "equal arc length; `tref6`'s defaults there (chosen on these demonstrations): "
        "`differentiation='auto'` over `window_length` = 5 mm of path (Savitzky-Golay over "
        "5 samples at the demonstrations' 1 mm spacing; 3 mm, the bare second difference, "
        "does as well here but lets white sensor noise through: "
        "test_influence_derivatives.py), `noise='curvature'` (each direction's concentration "
        "|a| / sqrt(|a|² + median²): a straight stretch, whose curvature is tremor, counts "
        "little; relative to the median, so that one spike cannot set the scale), and "
        "`magnitude='none'` (a curvature does not tell the distance).",
        "",
        "Peg: the rod-top estimate sits about 2 cm above the rod top on every seed. The "
        "swing around the rod alone gives 1-2 mm; the bias comes from the last samples of "
        "the straight descent onto the rod, 15-30 mm above it, where the tool slows to a "
        "stop and tremor gives large curvatures in random horizontal directions, with the "
        "leverage of samples that close to the point.",
    ]
    return "\n".join(lines) + "\n"


def timing_markdown(timing: dict[int, dict], command: str) -> str:
    """Median time per call of tref6 and paper, and their ratio."""
    lines = header(command, "Timing: median wall time per call, same paths, same run")
    lines += [
        "3D protocol paths at 30 % noise, 10 s long, T samples (dt = 10/T), timed in one "
        "process after the parallel sections finished; per path `tref6` is called 3 times "
        "in a row, then `paper` once. `tref6 cold` is the median of each path's first call, "
        "which follows the previous path's `paper` fit (caches filled by other work, as in "
        "a node that fits one demonstration now and then). Wall time on the shared 2-core "
        "machine (other jobs running), so absolute numbers are pessimistic; the ratio "
        "compares like with like.",
        "",
        "| T | tref6 median (ms) | paper median (ms) | paper / tref6 | tref6 cold (ms) "
        "| paper / tref6 cold | tref6 per 1000 samples (ms) |",
        "|---|---|---|---|---|---|---|",
    ]
    for length, row in timing.items():
        lines.append(
            f"| {length} | {row['tref6'] * 1e3:.3f} | {row['paper'] * 1e3:.2f} | "
            f"{row['paper'] / row['tref6']:.1f}x | {row['tref6_cold'] * 1e3:.3f} | "
            f"{row['paper'] / row['tref6_cold']:.1f}x | {row['tref6'] * 1e6 / length:.3f} |"
        )
    return "\n".join(lines) + "\n"


def differentiation_markdown(
    tables: list[dict], recordings: list[dict], laws: list[dict], plan: Plan, command: str
) -> str:
    """Differentiation on the protocol and on recordings, and the magnitude law."""
    lines = header(command, "Differentiation and magnitude choices of tref6, by measurement")
    rows3 = [r for r in tables if r["dim"] == 3]
    lines += [
        f"## On the protocol (3D, seeds 0-{plan.seeds - 1})",
        "",
        "| differentiation | " + " | ".join(f"{int(s * 100)} %" for s in NOISE) + " |",
        "|---" * (len(NOISE) + 1) + "|",
    ]
    for label in DIFF_VARIANTS:
        cells = [cell(r["diff"][label] for r in rows3 if r["sigma"] == s) for s in NOISE]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "Under the protocol's integrator the second difference is the exact force at "
        "the sample; `np.gradient` twice averages three forces (1/4, 1/2, 1/4) and "
        "smears directions.",
    ]
    if recordings:
        lines += [
            "",
            f"## Sensor-like recordings (seeds 0-{plan.recording_seeds - 1})",
            "",
            "A 10 s protocol run integrated at 100 Hz (σ = 0.1), recorded at the given rate "
            "with ±15 % timing jitter and Gaussian position noise (std in position "
            "units; paths span about 5 units).",
            "",
            "| rate (Hz) | position noise | samples | " + " | ".join(RECORDING_VARIANTS) + " |",
            "|---" * (3 + len(RECORDING_VARIANTS)) + "|",
        ]
        for rate in RECORDING_RATES:
            for noise in RECORDING_NOISE:
                rows = [r for r in recordings if r["rate"] == rate and r["noise"] == noise]
                n = int(np.median([r["n"] for r in rows]))
                cells = [cell(r[label] for r in rows) for label in RECORDING_VARIANTS]
                lines.append(f"| {rate:.0f} | {noise:g} | {n} | " + " | ".join(cells) + " |")
        lines += [
            "",
            "Arc length discards timing, so the tangential part of each force "
            "vanishes and only curvature is left: right for real demonstrations whose "
            "timing is meaningless, wrong for these force-driven paths.",
        ]
    if laws:
        lines += [
            "",
            f"## Magnitude law (3D, seeds 0-{plan.seeds - 1})",
            "",
            "Same draws, different force magnitude m: `distance` is the protocol (m = u r), "
            "`constant` m = 3u, `inverse` m = 9u / max(r, 0.5).",
            "",
            "| force law | tref6 magnitude | "
            + " | ".join(f"{int(s * 100)} %" for s in NOISE)
            + " |",
            "|---" * (len(NOISE) + 2) + "|",
        ]
        for law in FORCE_LAWS:
            for label in MAGNITUDE_VARIANTS:
                cells = [
                    cell(r[label] for r in laws if r["law"] == law and r["sigma"] == s)
                    for s in NOISE
                ]
                lines.append(f"| {law} | {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------- figures


def noise_figure(results: list[dict], path: Path) -> None:
    """MEDE against noise for every method, 3D and 2D, with the directional bound."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colours = dict(
        zip(TABLE_METHODS, plt.rcParams["axes.prop_cycle"].by_key()["color"], strict=False)
    )
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    pct = [100 * s for s in NOISE]
    for ax, dim in zip(axes, (3, 2), strict=True):
        rows = [r for r in results if r["dim"] == dim]
        for label in rows[0]["errors"]:
            means = [stats(r["errors"][label] for r in rows if r["sigma"] == s)[0] for s in NOISE]
            ax.plot(pct, means, marker="o", color=colours[label], label=label)
        crb = [np.mean([r["crb_small"] for r in rows if r["sigma"] == s]) for s in NOISE]
        ax.plot(pct, crb, "k--", label="directional CRB (small noise)")
        ax.set_yscale("symlog", linthresh=1e-2)
        ax.set_xlabel("noise σ [% of force magnitude]")
        ax.set_ylabel("MEDE [position units]")
        ax.set_title(f"{dim}D protocol: mean error over seeds")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def partial_figure(results: list[dict], plan: Plan, path: Path) -> None:
    """MEDE +- 1 std against T, one panel per noise level (linear axes, as the paper)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    lengths = np.asarray(plan.partial_lengths)
    fig, axes = plt.subplots(1, len(NOISE), figsize=(20, 4), sharey=True)
    for ax, sigma in zip(axes, NOISE, strict=True):
        rows = [r for r in results if r["sigma"] == sigma]
        for method, colour in (("paper", "#D36000"), ("tref6", "#1f77b4")):
            errors = np.array([r[method] for r in rows], dtype=float)
            valid = np.isfinite(errors).all(axis=0)
            mean, std = errors[:, valid].mean(axis=0), errors[:, valid].std(axis=0)
            ax.plot(lengths[valid], mean, color=colour, label=f"{method} (mean)")
            ax.fill_between(
                lengths[valid],
                np.maximum(mean - std, 0.0),
                mean + std,
                color=colour,
                alpha=0.2,
                label=f"{method} ±1 std",
            )
        ax.set_ylim(0.0, 6.0)
        ax.set_title(f"{int(sigma * 100)} % noise")
        ax.set_xlabel("T, samples observed")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("MEDE [position units]")
    axes[0].legend(fontsize=8)
    fig.suptitle(f"Inference from the first T samples, seeds 0-{plan.partial_seeds - 1}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# ---------------------------------------------------------------- main


def summary_lines(tables: list[dict], timing: dict[int, dict]) -> list[str]:
    """The headline table printed to the terminal and written to summary.md."""
    rows = [r for r in tables if r["dim"] == 3]
    lines = [
        "| 3D MEDE ± std | " + " | ".join(f"{int(s * 100)} %" for s in NOISE) + " |",
        "|---" * (len(NOISE) + 1) + "|",
    ]
    pub = PUBLISHED_3D["paper"]
    lines.append("| paper, published | " + " | ".join(f"{m:.4f} ± {s:.4f}" for m, s in pub) + " |")
    for label in ("paper", "triangulation", "tref6", "tref6, directional only"):
        lines.append(
            f"| {label} (measured) | "
            + " | ".join(cell(r["errors"][label] for r in rows if r["sigma"] == s) for s in NOISE)
            + " |"
        )
    lines.append("| tref6 target | " + " | ".join(f"≤ {t}" for t in TARGET_3D) + " |")
    crb = [np.mean([r["crb_small"] for r in rows if r["sigma"] == s]) for s in NOISE]
    lines.append("| directional CRB | " + " | ".join(f"{v:.4f}" for v in crb) + " |")
    if timing:
        lines += [""] + timing_lines(timing)
    return lines


def timing_lines(timing: dict[int, dict]) -> list[str]:
    """Median ms per call of tref6 and paper and their ratio, one row per T."""
    lines = ["| T | tref6 (ms) | paper (ms) | ratio |", "|---|---|---|---|"]
    for length, row in timing.items():
        lines.append(
            f"| {length} | {row['tref6'] * 1e3:.3f} | {row['paper'] * 1e3:.2f} | "
            f"{row['paper'] / row['tref6']:.1f}x |"
        )
    return lines


def demo_summary_lines(demos: list[dict]) -> list[str]:
    """Median error (mm) of tref6 (arc length) per shipped demonstration task."""
    label = next(iter(DEMO_VARIANTS))
    cells = []
    for task in DEMO_TASKS:
        mm = [1e3 * r[label] for r in demos if r["task"] == task]
        if mm:
            cells.append(f"{task} {np.median(mm):.1f} (max {np.max(mm):.1f})")
    if not cells:
        return []
    return ["", f"Demonstrations, {label}, median error in mm: " + ", ".join(cells)]


def parse_args(argv: list[str]) -> argparse.Namespace:
    """Command-line options."""
    parser = argparse.ArgumentParser(
        prog="tref6-bench influence",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help="a few seeds and a coarse T grid (make demo); writes to .../quick/",
    )
    parser.add_argument(
        "--seeds", type=int, default=None, help="number of seeds, 0 ... N-1 (default 50; quick 5)"
    )
    parser.add_argument(
        "--jobs",
        type=int,
        default=min(2, os.cpu_count() or 1),
        help="worker processes (default: 2)",
    )
    parser.add_argument("--out", type=Path, default=None, help="output folder")
    parser.add_argument(
        "--timing-only",
        action="store_true",
        help="run only the timing section and write only timing.md (the tables are kept)",
    )
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    """Run the influence benchmark; returns 0."""
    argv = [] if argv is None else list(argv)
    args = parse_args(argv)
    plan = make_plan(args)
    out = args.out or (RESULTS / "quick" if plan.quick else RESULTS)
    out.mkdir(parents=True, exist_ok=True)
    command = " ".join(["tref6-bench influence", *argv])
    started = time.perf_counter()
    if args.timing_only:
        timing = time_calls(plan.timing)
        (out / "timing.md").write_text(timing_markdown(timing, command))
        print("\n".join(timing_lines(timing)))
        print(f"\nwrote {out / 'timing.md'} in {time.perf_counter() - started:.0f} s")
        return 0

    table_tasks = [(dim, s, seed) for dim in (3, 2) for s in NOISE for seed in range(plan.seeds)]
    tables = run_tasks(table_task, table_tasks, args.jobs, "tables 3D/2D")
    partial = run_tasks(
        partial_task,
        [(s, seed, plan.partial_lengths) for s in NOISE for seed in range(plan.partial_seeds)],
        args.jobs,
        "partial trajectories",
    )
    sequential = run_tasks(
        sequential_task,
        [
            (sim, s, f, seed)
            for sim in SEQ_SIMULATORS
            for s in SEQ_NOISE
            for f in SEQ_FRACTIONS
            for seed in range(plan.seq_seeds)
        ],
        args.jobs,
        "sequential",
    )
    recordings, laws = [], []
    if not plan.quick:
        recordings = run_tasks(
            recording_task,
            [
                (rate, noise, seed)
                for rate in RECORDING_RATES
                for noise in RECORDING_NOISE
                for seed in range(plan.recording_seeds)
            ],
            args.jobs,
            "recordings",
        )
        laws = run_tasks(
            force_law_task,
            [(law, s, seed) for law in FORCE_LAWS for s in NOISE for seed in range(plan.seeds)],
            args.jobs,
            "force laws",
        )
    demos = run_tasks(
        demo_task,
        [(task, seed) for task in DEMO_TASKS for seed in range(plan.demo_seeds)],
        args.jobs,
        "demonstrations",
    )
    timing = time_calls(plan.timing)

    files = {
        "table_3d.md": table_markdown(tables, 3, plan, command),
        "table_2d.md": table_markdown(tables, 2, plan, command),
        "partial.md": partial_markdown(partial, plan, command),
        "sequential.md": sequential_markdown(sequential, plan, command),
        "timing.md": timing_markdown(timing, command),
        "differentiation.md": differentiation_markdown(tables, recordings, laws, plan, command),
        "demonstrations.md": demonstrations_markdown(demos, plan, command),
    }
    summary = summary_lines(tables, timing) + demo_summary_lines(demos)
    files["summary.md"] = (
        "\n".join(
            header(command, "Influence benchmark: summary")
            + summary
            + ["", "Details: " + ", ".join(sorted(files))]
        )
        + "\n"
    )
    for name, text in files.items():
        (out / name).write_text(text)
    noise_figure(tables, out / "noise_curves.png")
    partial_figure(partial, plan, out / "partial.png")

    print("\n".join(summary))
    print(
        f"\nwrote {len(files)} tables and 2 figures to {out} "
        f"in {time.perf_counter() - started:.0f} s"
    )
    return 0
