"""The success criteria of the task benchmark, on constructed good and bad motions (no ROS).

A benchmark is only as honest as its judge: each criterion must pass the motion that does
the task and refuse each way of missing it.
"""

from types import SimpleNamespace

import numpy as np
import pytest

from tref6_ros.pipeline.success import (
    door_report,
    load_criteria,
    peg_report,
    phase_window,
    report_line,
    wiping_report,
)

CRITERIA = load_criteria()


def _door_truth(hinge=(0.6, -0.1, 0.2), handle=(0.6, 0.18, 0.2)):
    return SimpleNamespace(constraint=SimpleNamespace(point=np.array(hinge),
                                                      vector=np.array([0.0, 0.0, 1.0])),
                           interaction_point=np.array(handle))


def _arc(hinge, handle, degrees, n=200):
    a = np.radians(np.linspace(0.0, degrees, n))[:, None]
    v0 = np.asarray(handle) - hinge
    w = np.cross([0.0, 0.0, 1.0], v0)
    return hinge + np.cos(a) * v0 + np.sin(a) * w


def test_door_criteria_on_constructed_motions():
    truth = _door_truth()
    hinge, handle = truth.constraint.point, truth.interaction_point
    good = door_report(_arc(hinge, handle, 75.0), truth, CRITERIA)
    assert good["ok"] and good["max_deviation_m"] < 1e-9
    assert good["opening_deg"] == pytest.approx(75.0)
    short = door_report(_arc(hinge, handle, 45.0), truth, CRITERIA)
    assert not short["ok"] and short["opening_deg"] == pytest.approx(45.0)
    shifted = door_report(_arc(hinge + [0.03, 0.0, 0.0], handle + [0.03, 0, 0], 75.0), truth,
                          CRITERIA)
    assert not shifted["ok"] and shifted["max_deviation_m"] > 0.02
    backwards = door_report(_arc(hinge, handle, -75.0), truth, CRITERIA)
    assert not backwards["ok"] and backwards["opening_deg"] == pytest.approx(-75.0)


def test_peg_criteria_on_constructed_motions():
    truth = SimpleNamespace(influence_point=np.array([0.6, 0.1, 0.2]),
                            constraint=SimpleNamespace(vector=np.array([0.0, 0.0, 1.0])))
    down = np.linspace(0.15, 0.015, 50)[:, None] * [0.0, 0.0, 1.0] + truth.influence_point
    assert peg_report(down, truth, CRITERIA)["ok"]
    off_axis = peg_report(down + [0.015, 0.0, 0.0], truth, CRITERIA)
    assert not off_axis["ok"] and off_axis["axis_distance_m"] == pytest.approx(0.015)
    below = peg_report(down - [0.0, 0.0, 0.02], truth, CRITERIA)
    assert not below["ok"] and below["height_above_top_m"] == pytest.approx(-0.005)
    sideways = np.linspace([-0.1, 0.0, 0.015], [0.0, 0.0, 0.015], 50) + truth.influence_point
    side = peg_report(sideways, truth, CRITERIA)
    assert not side["ok"] and side["approach_from_vertical_deg"] == pytest.approx(90.0)


def test_wiping_criteria_on_constructed_motions():
    normal = np.array([-np.sqrt(0.5), 0.0, np.sqrt(0.5)])
    stain = np.array([0.6, 0.04, 0.1])
    truth = SimpleNamespace(constraint=SimpleNamespace(point=stain, vector=normal),
                            influence_point=stain, params={"stain_radius": 0.028})
    across = np.array([0.0, 1.0, 0.0])
    along = np.cross(normal, across)
    a = np.linspace(0, 4 * np.pi, 400)[:, None]
    felt = stain + 0.055 * np.cos(a) * across + 0.02 * np.sin(a) * along
    height = 0.038
    poses = np.tile(np.eye(4), (len(felt), 1, 1))
    poses[:, :3, 2] = -normal  # the tool's z points into the board
    poses[:, :3, 0] = across
    poses[:, :3, 1] = np.cross(-normal, across)
    poses[:, :3, 3] = felt + height * normal  # the tool point: brush_height off the felt
    good = wiping_report(poses, truth, height, CRITERIA)
    assert good["ok"] and good["fraction_within"] == 1.0
    assert good["closest_to_stain_m"] == pytest.approx(0.02, abs=1e-3)
    lifted = poses.copy()
    lifted[:, :3, 3] += 0.01 * normal
    assert not wiping_report(lifted, truth, height, CRITERIA)["ok"]
    beside = poses.copy()
    beside[:, :3, 3] += 0.06 * along
    assert not wiping_report(beside, truth, height, CRITERIA)["ok"]


def test_phase_window_maps_a_demo_phase_onto_the_rollout():
    # Task phase: demo samples 100..1100, rollout samples 300..2300 (twice as dense): the
    # demo's samples 600..800 are the rollout's 1300..1700.
    assert phase_window((600, 800), 100, 1101, 300, 2301) == (1300, 1700)
    assert phase_window((100, 1100), 100, 1101, 300, 2301) == (300, 2300)


def test_report_line_states_the_numbers():
    truth = _door_truth()
    line = report_line("door", door_report(_arc(truth.constraint.point,
                                                truth.interaction_point, 45.0), truth, CRITERIA))
    assert "0.0 cm" in line and "opened 45 deg" in line
