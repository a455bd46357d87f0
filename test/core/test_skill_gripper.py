"""Gripper events: read from the demonstration, kept by the skill (format 3; format 2 still
loads), carried by the generalised motion onto the time-parameterised plan's time axis; and
the cheap reachability check that refuses far frames before the path IK."""

from pathlib import Path

import numpy as np
import pytest
import yaml

from tref6_ros.pipeline.motion import MotionRefused, plan_motion, retime_from
from tref6_ros.robot import Gen3
from tref6_ros.robot.workspace import reach_sphere, reachability_refusal
from tref6_ros.skill import Demonstration, Skill
from tref6_ros.skill.gripper import (
    KNUCKLE_CLOSED,
    GripperEvent,
    demonstration_events,
    on_trajectory,
    retime,
)
from tref6_ros.skill.synthetic import DoorScene, door_demonstration

# Written by Skill.save of the code before format 3 (main at 446274a) from the demonstration
# of the `demo` fixture below (the door, grasped at 0.7 and released for the last 60 samples).
V2_FIXTURE = Path(__file__).parent / "data" / "skill_v2.yaml"
DEMO_SCENE = DoorScene(hinge=(0.55, 0.25, 0.30), radius=0.30, hinge_point_height=-0.10)
NEW_SCENE = DoorScene(
    hinge=(0.60, 0.15, 0.35), yaw=np.radians(25.0), radius=0.30, hinge_point_height=-0.10
)
RELEASE_SAMPLES = 60  # the gripper opens again for the demonstration's last samples
GRASP = 0.7  # closure the demonstrated grasp held (0 open .. 1 closed)


@pytest.fixture(scope="module")
def model():
    return Gen3()


@pytest.fixture(scope="module")
def demo():
    door = door_demonstration(DEMO_SCENE)
    gripper = np.asarray(door.gripper) * GRASP
    gripper[-RELEASE_SAMPLES:] = 0.0
    return Demonstration(door.times, door.positions, door.quaternions, gripper)


@pytest.fixture(scope="module")
def skill(demo):
    return Skill.learn(demo, DEMO_SCENE.frame())


def plan(skill, model, scene, **kwargs):
    return plan_motion(skill, model, scene.frame(), model.named_pose("home"), mode="tref6",
                       goal_scaling="anchored", task_start=scene.handle(), dt=0.01,
                       velocity_fraction=0.8, max_duration=120.0, **kwargs)


def test_the_skill_keeps_the_grasp_and_the_release(demo, skill):
    close = int(np.flatnonzero(demo.gripper >= 0.5)[0])
    release = len(demo) - RELEASE_SAMPLES
    grasp, let_go = skill.gripper_events
    assert grasp == GripperEvent(0.0, pytest.approx(GRASP * KNUCKLE_CLOSED))
    assert let_go.time == pytest.approx(demo.times[release] - demo.times[close])
    assert let_go.position == 0.0
    assert demonstration_events(demo.times, None, 0.5, close) == ()
    assert demonstration_events(demo.times, np.zeros(len(demo)), 0.5, close) == ()


def test_the_motion_carries_the_events_on_the_plan_time_axis(skill, model, demo):
    motion = plan(skill, model, NEW_SCENE)
    trajectory, times = motion.trajectory, motion.plan.times
    grasp, let_go = motion.gripper_events
    k = trajectory.task_start_index
    # The grasp is where the task phase starts, at the plan's time of that waypoint ...
    assert grasp.time == pytest.approx(times[k])
    # ... the release after the same share of the demonstrated task time, re-timed.
    at = trajectory.times[k] + skill.gripper_events[1].time
    i = int(np.searchsorted(trajectory.times, at))
    assert times[i - 1] <= let_go.time <= times[i]
    assert let_go.time > grasp.time and let_go.time < motion.plan.duration
    # The demonstrated release happened RELEASE_SAMPLES before the end: so here too.
    assert times[-1] - let_go.time == pytest.approx(demo.times[-1] - demo.times[-RELEASE_SAMPLES],
                                                    abs=0.05)


def test_retime_and_on_trajectory_map_times_sample_by_sample():
    events = (GripperEvent(0.5, 0.8), GripperEvent(2.0, 0.0))
    path = np.array([0.0, 1.0, 2.0, 3.0])
    placed = on_trajectory(events, path, task_start_index=1)
    assert [e.time for e in placed] == [1.5, 3.0]  # the second clipped to the path's end
    moved = retime(placed, path, np.array([0.1, 2.0, 3.0, 5.0]))
    assert [e.time for e in moved] == [2.5, 5.0]
    with pytest.raises(ValueError, match="same waypoints"):
        retime(events, path, path[:2])


def test_skill_files_store_the_events_in_format_3(skill, tmp_path):
    path = tmp_path / "door.yaml"
    skill.save(path)
    data = yaml.safe_load(path.read_text())
    assert data["format_version"] == 3
    assert data["gripper_events"] == [e.to_dict() for e in skill.gripper_events]
    assert Skill.load(path).gripper_events == skill.gripper_events
    data["gripper_events"] = [{"time": 0.0, "position": 2.0}]
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ValueError, match=r"position in \[0, 0.8\] rad"):
        Skill.load(path)
    del data["gripper_events"]
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ValueError, match="incomplete skill description"):
        Skill.load(path)


def test_a_format_2_file_still_loads_without_events(skill, model):
    old = Skill.load(V2_FIXTURE)  # written by the code before format 3
    assert yaml.safe_load(V2_FIXTURE.read_text())["format_version"] == 2
    assert old.gripper_events == ()
    new = Skill.from_dict(skill.to_dict())
    a = old.generalize(NEW_SCENE.frame(), model.fk(model.named_pose("home"), "tool_frame"))
    b = new.generalize(NEW_SCENE.frame(), model.fk(model.named_pose("home"), "tool_frame"))
    np.testing.assert_allclose(a.positions, b.positions, atol=1e-9)  # the same demonstration
    assert plan(old, model, NEW_SCENE).gripper_events == ()


def test_the_reach_bound_is_the_sum_of_the_link_lengths(model):
    centre, radius = reach_sphere(model)
    np.testing.assert_allclose(centre, [0.0, 0.0, 0.15643])
    # Stretched straight up (q = 0) the tool is at the bound: end_effector_link z = 1.18738.
    assert radius == pytest.approx(1.18738 - 0.15643, abs=2e-3)
    rng = np.random.default_rng(0)
    q = np.array([model.random_configuration(rng) for _ in range(200)])
    tool = model.fk(q, "tool_frame")[:, :3, 3]
    assert np.linalg.norm(tool - centre, axis=1).max() <= radius


@pytest.mark.parametrize(("distance", "why"), [(3.0, "beyond the arm's reach"),
                                               (5.0, "beyond the arm's reach"),
                                               (0.85, "has no IK solution")])
def test_far_frames_are_refused_by_the_reachability_stage(skill, model, distance, why):
    scene = DoorScene(hinge=(distance, 0.10, 0.30), yaw=np.radians(10.0), radius=0.30,
                      hinge_point_height=-0.10)
    with pytest.raises(MotionRefused) as info:
        plan(skill, model, scene, stop=lambda: False)
    assert info.value.stage == "reachability" and why in str(info.value)


def test_a_reachable_path_passes_the_check_and_a_replacement_is_retimed(skill, model):
    motion = plan(skill, model, NEW_SCENE)
    traj = motion.trajectory
    q0 = model.named_pose("home")
    assert reachability_refusal(model, traj.positions, traj.quaternions,
                                traj.task_start_index, q0) == ""
    moved = q0 + 0.05
    again = retime_from(motion, model, moved, velocity_fraction=0.8, max_duration=120.0)
    np.testing.assert_array_equal(again.plan.plan.start_positions, moved)
    np.testing.assert_allclose(again.plan.positions, motion.plan.positions)
    assert len(again.gripper_events) == 2
    # From farther away the first segment takes longer (the path itself is kept).
    far = retime_from(motion, model, q0 + np.r_[0.6, 0, 0, 0, 0, 0, 0], velocity_fraction=0.8,
                      max_duration=120.0)
    assert far.plan.times[0] > again.plan.times[0] >= motion.plan.times[0]
    with pytest.raises(MotionRefused, match="time parameterisation"):
        retime_from(motion, model, moved, velocity_fraction=0.8, max_duration=1.0)
