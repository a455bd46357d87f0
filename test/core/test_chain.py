"""The in-process chain (tref6_ros.pipeline.chain): one door demonstration, judged variations.

No ROS graph: the same core calls as the nodes, on the synthetic scenes. The numbers are the
geometry of the planned motion against each scene's ground truth.
"""

import copy

import numpy as np
import pytest

from tref6_ros.pipeline.chain import REASONS, learn_demo, run_variation
from tref6_ros.robot import Gen3
from tref6_ros.robot.collision import CollisionModel


@pytest.fixture(scope="module")
def model():
    return Gen3()


@pytest.fixture(scope="module")
def door():
    return learn_demo("door")


def test_the_demonstration_is_learnt_from_its_own_geometry(door):
    truth = door.recording.truth
    # Inference on the task phase lands on the hinge seam, grounding refines onto it.
    assert np.linalg.norm(door.influence_point - truth.influence_point) < 0.01
    assert np.linalg.norm(door.grounding.frame.origin - truth.influence_point) < 0.01
    assert door.skill.features["feature"] == door.descriptions.feature
    assert door.skill.demo_info["has_gripper"]


def test_a_new_door_is_opened_along_its_own_arc(door, model):
    out = run_variation(door, "hinge_right-left_angled", model=model)
    assert out.ok, out.detail
    assert out.reason == ""
    assert out.frame["origin_m"] < 0.01 and out.frame["z_angle_deg"] < 3.0
    assert out.report["max_deviation_m"] < 0.02
    assert out.report["opening_deg"] >= 60.0
    assert out.motion is not None and out.tool_poses.shape[1:] == (4, 4)


def test_the_baseline_does_not_turn_with_the_cabinet(door, model):
    out = run_variation(door, "hinge_right-left_angled", mode="baseline", model=model)
    assert not out.ok
    # The unturned motion either leaves the arm's reach or leaves the arc.
    assert out.reason in ("task missed", "reachability"), out.detail
    if out.reason == "task missed":
        assert out.report["max_deviation_m"] > 0.02
    assert out.frame == {}


def test_a_description_that_matches_nothing_is_a_perception_failure(door, model):
    blind = copy.copy(door)
    blind.skill = copy.copy(door.skill)
    blind.skill.features = {**door.skill.features, "feature": "purple striped triangle"}
    out = run_variation(blind, "hinge_right-frontal", model=model)
    assert not out.ok
    assert out.reason in REASONS and out.reason.startswith("perception")
    assert out.motion is None


def test_true_frames_skip_grounding(door, model):
    out = run_variation(door, "hinge_right-frontal", perception="truth", model=model)
    assert out.ok, out.detail
    assert "ground" not in out.seconds
    with pytest.raises(ValueError, match="perception must be one of"):
        run_variation(door, "hinge_right-frontal", perception="oracle", model=model)




def test_an_interaction_point_on_the_wrong_object_is_a_wrong_segment(model):
    # The wrist camera sees the red rod from above: the peg skill's "red cube" is grounded on
    # it (not the green ring), so the grasp is planned 36 cm from the object. The release over
    # the rod meets the peg criterion, which judges the motion as if the ring were held: a
    # perception failure all the same, with or without the collision check.
    peg = learn_demo("peg", camera="wrist")
    for collision in (None, CollisionModel(model)):
        out = run_variation(peg, "green_ring-red_rod", model=model, collision=collision)
        assert out.frame["origin_m"] < 0.01 and out.frame["interaction_m"] > 0.3
        assert not out.ok
        assert out.reason == "perception: wrong segment", out.detail
        assert "grounded 36 cm from the true one" in out.detail or "[collision]" in out.detail


def test_a_bottom_hinged_door_brings_the_wrist_to_the_table_in_every_posture(door, model):
    # Opening it 75 deg with the handle held turns the gripper up under the door: the wrist
    # centre, which the tool's pose alone places, ends at the table top's height.
    out = run_variation(door, "hinge_bottom-frontal", model=model,
                        collision=CollisionModel(model))
    assert not out.ok and out.reason == "collision"
    assert "is placed by the tool's pose alone, in the task phase: no other posture helps" \
        in out.detail
    assert "spherical_wrist_2_link" in out.detail
