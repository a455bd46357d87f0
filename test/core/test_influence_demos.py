"""tref6 on the shipped demonstrations (task phase, arc length): the point within tolerance."""

import numpy as np
import pytest

from tref6_ros.benchmarks.influence.demonstrations import demo_truth
from tref6_ros.influence import infer_influence_point
from tref6_ros.sim.demos import make_demo
from tref6_ros.skill.reading import read

# Over seeds 0-9 (bench/results/influence/demonstrations.md) the largest errors are about
# 2 mm (door), 3 mm (wiping) and 31 mm (peg: a bias of about 2 cm above the rod top).
TOLERANCE = {"door": 0.01, "wiping": 0.01, "peg": 0.035}


@pytest.mark.parametrize("task", sorted(TOLERANCE))
def test_tref6_finds_the_influence_point_of_a_demonstration(task):
    for seed in (0, 1):
        recording = make_demo(task, "demo", seed, camera="fixed")
        phase = read(recording.demonstration).task_phase
        demo = recording.demonstration
        est = infer_influence_point(
            demo.positions[phase], demo.times[phase], parameterization="arc_length"
        )
        error = np.linalg.norm(est.point - demo_truth(recording))
        assert error < TOLERANCE[task], (task, seed, error)
