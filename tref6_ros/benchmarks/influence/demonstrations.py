"""The demonstrations experiment: estimators on the task phase of the shipped demonstrations."""

from __future__ import annotations

import numpy as np

from tref6_ros.influence import infer_influence_point
from tref6_ros.skill.reading import read

DEMO_TASKS = ("door", "peg", "wiping")
DEMO_VARIANTS = {
    "tref6, arc_length (default for demonstrations)": {"parameterization": "arc_length"},
    "tref6, time": {},
    "paper, arc_length": {"method": "paper", "parameterization": "arc_length"},
    "paper, time": {"method": "paper"},
}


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
    phase = read(recording.demonstration).task_phase
    x = recording.demonstration.positions[phase]
    t = recording.demonstration.times[phase]
    truth = demo_truth(recording)
    out = {"task": name, "seed": seed, "samples": int(x.shape[0])}
    for label, kwargs in DEMO_VARIANTS.items():
        est = infer_influence_point(x, t, seed=seed, **kwargs)
        out[label] = float(np.linalg.norm(est.point - truth))
    return out

