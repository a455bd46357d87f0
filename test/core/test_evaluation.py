"""One reading of a motion's task phase (tref6_ros.pipeline.evaluation) and one jsonable."""

import json

import numpy as np
import pytest

from tref6_ros.jsonable import jsonable
from tref6_ros.pipeline.evaluation import judge_poses, task_window
from tref6_ros.pipeline.success import phase_window
from tref6_ros.sim.scenes import Constraint


def test_the_task_phase_runs_from_the_task_start_to_the_end():
    assert task_window("door", 120, 400) == (120, 400)
    assert task_window("peg", 0, 10) == (0, 10)


def test_wiping_is_judged_over_the_demonstrated_stroke():
    window = task_window("wiping", 123, 400, (1329, 1758), 796, 1838)
    assert window == phase_window((1329, 1758), 796, 1838, 123, 400) == (264, 378)
    with pytest.raises(ValueError, match="wipe"):
        task_window("wiping", 123, 400)


def test_judge_poses_reports_on_the_window_only():
    # A door handle swinging on a hinge along z through the origin: 0.3 m radius, 0..80 deg,
    # after 50 samples held far off the arc (before the task start).
    angles = np.radians(np.linspace(0.0, 80.0, 100))
    poses = np.tile(np.eye(4), (150, 1, 1))
    poses[:50, :3, 3] = [2.0, 2.0, 2.0]
    poses[50:, 0, 3], poses[50:, 1, 3] = 0.3 * np.cos(angles), 0.3 * np.sin(angles)
    truth = type("Truth", (), {})()
    truth.constraint = Constraint("axis", np.zeros(3), np.array([0.0, 0.0, 1.0]))
    truth.interaction_point = np.array([0.3, 0.0, 0.0])
    criteria = {"door_max_deviation_m": 0.02, "door_min_opening_deg": 45.0}
    report, judged = judge_poses("door", poses, truth, criteria, task_start=50)
    assert len(judged) == 100 and report["max_deviation_m"] < 1e-9
    assert report["max_opening_deg"] == pytest.approx(80.0)


def test_jsonable_turns_numpy_into_json_and_can_drop_non_finite_numbers():
    value = {1: np.array([1.0, np.nan]), "n": np.int64(3), "t": (np.float32(0.5), "a")}
    plain = jsonable(value)
    assert type(plain["1"][1]) is float and np.isnan(plain["1"][1])
    assert plain["n"] == 3 and type(plain["n"]) is int and plain["t"] == [0.5, "a"]
    assert jsonable(value, finite=True) == {"1": [1.0, None], "n": 3, "t": [0.5, "a"]}
    text = json.dumps({"a": np.arange(2), "p": np.bool_(True), "o": object}, default=jsonable)
    assert json.loads(text) == {"a": [0, 1], "p": True, "o": str(object)}
