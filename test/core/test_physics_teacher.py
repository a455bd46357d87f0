"""The scripted teacher in the physical world, and the demonstration bag it made."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from msg_adapters.joint_state import joint_states_to_arrays
from tref6_ros.bags import BagReader
from tref6_ros.pipeline.chain import demo_influence
from tref6_ros.robot import TOOL_FRAME, Gen3
from tref6_ros.sim.physics.tasks import make_task
from tref6_ros.sim.physics.teacher import physical_demo
from tref6_ros.skill import Demonstration
from tref6_ros.tools import make_bags as mb
from tref6_ros.tools.physics_bags import SHIPPED, bag_name

BAGS = Path(__file__).resolve().parents[2] / "bags"


def _topics(path: Path) -> dict[str, str]:
    with BagReader(path) as reader:
        return {t: s.msgtype for t, s in reader.topics.items()}


def _distance_to_axis(point: np.ndarray, axis_point: np.ndarray, axis: np.ndarray) -> float:
    r = point - axis_point
    return float(np.linalg.norm(r - np.dot(r, axis) * axis))


def test_the_teacher_opens_the_physical_door_holding_its_handle_and_lets_go():
    demo = physical_demo("door", camera=False)
    hinge = np.degrees(demo.joint("door_hinge"))
    assert hinge[demo.plan.task_start_index] < 2.0  # closed until the pull
    assert hinge[-1] >= 60.0
    knuckle = demo.positions[:, -1]
    held = knuckle[demo.phases["pull"]]
    assert np.all((held > 0.4) & (held < 0.78))  # the fingers stop on the 12 mm bar
    assert knuckle[-1] < 0.1  # let go
    assert demo.phases["let_go"].stop == demo.times.size
    assert np.all(np.abs(demo.positions[:, :7][:, Gen3().continuous]) <= np.pi)


@pytest.mark.parametrize("task", SHIPPED)
def test_a_physical_bag_has_the_recorded_form_and_the_physics_judge_passed_it(task):
    path = BAGS / bag_name(task)
    assert _topics(path) == _topics(BAGS / f"{task}_demo_fixed")
    doc = json.loads((path / mb.TRUTH_FILE).read_text())
    assert doc["bag"]["world"] == "mujoco" and doc["bag"]["task"] == task
    assert doc["demonstration"]["judge"]["success"], doc["demonstration"]["judge"]
    assert (path / "metadata.yaml").is_file() and doc["truth"]["influence_point"]


def test_the_physical_door_bag_opened_the_door_and_its_influence_point_is_the_hinge():
    path = BAGS / bag_name("door")
    doc = json.loads((path / mb.TRUTH_FILE).read_text())
    assert doc["demonstration"]["task_joint"]["final_deg"] >= 60.0
    with BagReader(path) as reader:
        msgs = [m.msg for m in reader.messages() if m.topic == mb.JOINT_STATES]
    js = joint_states_to_arrays(msgs)
    model = Gen3()
    T = model.fk(js.positions, TOOL_FRAME)
    demo = Demonstration(js.times - js.times[0], T[:, :3, 3],
                         Rotation.from_matrix(T[:, :3, :3]).as_quat(), js.gripper / 0.8)
    estimate, _ = demo_influence(demo)
    truth = make_task("door", "demo", doc["bag"]["seed"]).truth
    assert _distance_to_axis(estimate.point, truth.axis_point, truth.axis_dir) < 0.01
