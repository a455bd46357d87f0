"""Running the experiments: tasks on worker processes, and the timing of single calls."""

from __future__ import annotations

import multiprocessing
import time
from collections.abc import Callable

import numpy as np

from tref6_ros.influence import infer_influence_point
from tref6_ros.sim.pointmass import simulate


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



def time_recording(count: int = 10) -> dict:
    """Median wall time of the documented call on a 10 s, 1 kHz real-like recording.

    A door arc (:mod:`tref6_ros.sim.recordings`) with 0.5 mm white noise, rests, jitter and
    duplicate stamps, 10,000 samples; ``infer_influence_point(x, t,
    parameterization="arc_length")`` end to end (measuring, dropping rests, resampling,
    fitting).
    """
    from tref6_ros.sim.recordings import door_arc, record

    paths = []
    for seed in range(count):
        rng = np.random.default_rng(seed)
        motion = door_arc(rng, "tilted")
        rest = 10.0 - float(motion.times[-1])
        rec = record(motion, rng, rate=1000.0, noise=5e-4, rest_before=0.5 * rest,
                     rest_after=0.5 * rest)
        paths.append((rec.positions[:10000], rec.times[:10000]))
    infer_influence_point(*paths[0], parameterization="arc_length")
    seconds = []
    for x, t in paths:
        for _ in range(3):
            start = time.perf_counter()
            infer_influence_point(x, t, parameterization="arc_length")
            seconds.append(time.perf_counter() - start)
    return {"median": float(np.median(seconds)), "max": float(np.max(seconds)),
            "calls": len(seconds), "samples": int(paths[0][0].shape[0])}
