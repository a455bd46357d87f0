"""One reading of a demonstration (tref6_ros.skill.reading): the tool path, the gripper events,
the task phase, and the one gripper rule every stage uses."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tref6_ros.dmp.params import skill_params
from tref6_ros.influence import infer_influence_point
from tref6_ros.pipeline.chain import demo_influence
from tref6_ros.sim.demos import make_demo
from tref6_ros.skill.phases import gripper_close_index, gripper_events
from tref6_ros.skill.reading import (
    gripper_threshold,
    read,
    read_demonstration,
    task_phase,
    tool_poses,
)
from tref6_ros.skill.trajectory import pose_matrices

GRIPPER = np.array([0.0, 0.2, 0.5, 0.9, 1.0, 0.4, 0.0])


def path(n: int = 7) -> tuple[np.ndarray, np.ndarray]:
    positions = np.column_stack([np.linspace(0.3, 0.5, n), np.zeros(n), np.full(n, 0.2)])
    quaternions = Rotation.from_euler("x", np.linspace(0.0, 0.6, n)[:, None]).as_quat()
    return positions, quaternions


def test_the_gripper_events_are_its_close_and_its_reopening():
    assert gripper_events(GRIPPER, 0.5) == (2, 5)
    assert gripper_events(GRIPPER, 0.95) == (4, 5)
    assert gripper_events(np.array([0.0, 1.0, 1.0]), 0.5) == (1, None)
    assert gripper_events(np.zeros(4), 0.5) == (None, None)
    assert gripper_close_index(GRIPPER, 0.5) == 2
    with pytest.raises(ValueError, match="never closes"):
        gripper_close_index(np.zeros(4), 0.5)


def test_the_threshold_is_config_dmp_yaml_s():
    assert gripper_threshold() == skill_params().gripper_closed_threshold == 0.5
    assert task_phase(GRIPPER) == slice(2, 5)
    assert task_phase(GRIPPER, threshold=0.95) == slice(4, 5)
    assert task_phase(np.array([0.0, 1.0, 1.0])) == slice(1, 3)
    assert task_phase(np.zeros(4)) == slice(None)


def test_a_tool_path_is_read_as_it_is_with_its_task_phase():
    positions, quaternions = path()
    reading = read_demonstration(positions, quaternions, GRIPPER)
    np.testing.assert_array_equal(reading.positions, positions)
    np.testing.assert_array_equal(reading.quaternions, quaternions)
    assert (reading.close, reading.reopen, reading.note) == (2, 5, "")
    assert reading.task_phase == slice(2, 5)
    assert reading.phase_note() == "task phase, poses 2..4"


def test_a_gripper_signal_that_does_not_fit_is_not_used():
    positions, quaternions = path()
    reading = read_demonstration(positions, quaternions, GRIPPER[:-1])
    assert reading.gripper is None and reading.close is None
    assert reading.note == "gripper signal has 6 values for 7 path poses"
    assert reading.task_phase == slice(None)
    assert reading.phase_note() == "whole path, gripper signal of another length"
    assert read_demonstration(positions, quaternions).phase_note() == (
        "whole path, no gripper signal")
    never = read_demonstration(positions, quaternions, np.zeros(7))
    assert never.task_phase == slice(None)
    assert never.phase_note() == "whole path, the gripper never closes"


def test_a_path_of_another_frame_is_read_as_the_tool_s():
    positions, quaternions = path()
    offset = np.eye(4)
    offset[:3, :3] = Rotation.from_euler("z", 0.3).as_matrix()
    offset[:3, 3] = [0.01, -0.02, 0.15]
    reading = read_demonstration(positions, quaternions, GRIPPER, tool_offset=offset)
    rotations = Rotation.from_quat(quaternions)
    np.testing.assert_allclose(reading.positions, positions + rotations.apply(offset[:3, 3]),
                               atol=1e-12)
    expected = (rotations * Rotation.from_matrix(offset[:3, :3])).as_matrix()
    np.testing.assert_allclose(Rotation.from_quat(reading.quaternions).as_matrix(), expected,
                               atol=1e-12)
    np.testing.assert_allclose(tool_poses(pose_matrices(positions, quaternions), offset)[:, :3, 3],
                               reading.positions, atol=1e-15)
    assert reading.task_phase == slice(2, 5)


def test_the_chain_fits_the_reading_s_task_phase():
    recording = make_demo("peg", "demo", seed=0)
    demo, truth = recording.demonstration, recording.truth.influence_point
    reading = read(demo)
    close, reopen = gripper_events(demo.gripper, 0.5)
    assert (reading.close, reading.reopen) == (close, reopen) and close > 0
    estimate, used = demo_influence(demo)
    assert used.task_phase == reading.task_phase
    # The task phase lands 2 cm from the rod's tip; the whole path (reach included) 7 cm off.
    assert np.linalg.norm(estimate.point - truth) < 0.025
    whole = infer_influence_point(demo.positions, demo.times, method="tref6",
                                  parameterization="arc_length", seed=0)
    assert np.linalg.norm(whole.point - truth) > 0.05
