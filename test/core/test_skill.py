"""Skills: learning in the task frame, door generalisation vs baseline, reach, save/load."""

import numpy as np
import pytest
import yaml
from scipy.spatial.transform import Rotation

import tref6_ros.influence
from tref6_ros.frames import TaskFrame
from tref6_ros.skill import Demonstration, PoseTrajectory, Skill, synthetic
from tref6_ros.skill.synthetic import DoorScene, door_demonstration

DEMO_SCENE = DoorScene(hinge=(0.70, 0.25, 0.35), yaw=0.0, hinge_point_height=-0.10)
# New cabinet: hinge moved 22 cm and 7 cm up, cabinet turned 35 degrees about the vertical.
NEW_SCENE = DoorScene(hinge=(0.80, 0.05, 0.42), yaw=np.radians(35.0), hinge_point_height=-0.10)
OPENING = np.radians(-70.0)


def pose(position, rotation=None):
    matrix = np.eye(4)
    matrix[:3, 3] = position
    if rotation is not None:
        matrix[:3, :3] = rotation.as_matrix()
    return matrix


START = pose([0.30, 0.10, 0.50], Rotation.from_euler("xyz", [np.pi, 0.4, 0.2]))


@pytest.fixture(scope="module")
def door_demo():
    return door_demonstration(DEMO_SCENE)


@pytest.fixture(scope="module")
def door_skill(door_demo):
    return Skill.learn(door_demo, DEMO_SCENE.frame(),
                       features={"task": "open the cabinet door",
                                 "influence": "door hinge", "interaction": "door handle"})


def task_part(trajectory):
    k = trajectory.task_start_index
    return trajectory.positions[k:], trajectory.quaternions[k:]


def orientation_error_deg(scene, positions, quaternions):
    """Angle between the tool and the grasp that turns with the door, per sample."""
    expected = scene.grasp(scene.opening_angle(positions))
    return np.degrees((Rotation.from_quat(quaternions) * expected.inv()).magnitude())


# ----------------------------------------------------------------------------- learning


def test_task_phase_starts_where_the_gripper_closes(door_skill, door_demo):
    k = door_skill.demo_info["task_start_index"]
    assert k == int(np.flatnonzero(door_demo.gripper >= 0.5)[0])
    assert door_skill.reach is not None
    # Stored task start, in the task frame, is the handle seen from the hinge point.
    np.testing.assert_allclose(DEMO_SCENE.frame().to_base_positions(door_skill.task_start[0]),
                               DEMO_SCENE.handle(), atol=1e-12)


def test_same_scene_reproduces_the_demonstration(door_skill):
    trajectory = door_skill.generalize(DEMO_SCENE.frame(), START)
    positions, quaternions = task_part(trajectory)
    assert DEMO_SCENE.arc_deviation(positions).max() < 1e-4
    final_angle = DEMO_SCENE.opening_angle(positions[-1:])[0]
    assert np.degrees(abs(final_angle - OPENING)) < 0.01
    assert orientation_error_deg(DEMO_SCENE, positions, quaternions).max() < 0.01


# ------------------------------------------------------------------- door generalisation


def test_door_generalises_to_new_hinge_and_orientation_baseline_does_not(door_skill):
    new_frame = TaskFrame.from_normal_and_interaction(
        NEW_SCENE.hinge_point(), NEW_SCENE.normal(), NEW_SCENE.handle())
    ours = door_skill.generalize(new_frame, START)
    positions, quaternions = task_part(ours)
    deviation = NEW_SCENE.arc_deviation(positions)
    # Tolerance met: the handle stays within 0.1 mm of the new arc (measured: ~3 um).
    assert deviation.max() < 1e-4
    np.testing.assert_allclose(positions[0], NEW_SCENE.handle(), atol=1e-9)
    final_angle = NEW_SCENE.opening_angle(positions[-1:])[0]
    assert np.degrees(abs(final_angle - OPENING)) < 0.01
    # The tool turns with the new door: within 0.01 degrees of the grasp at every sample.
    assert orientation_error_deg(NEW_SCENE, positions, quaternions).max() < 0.01

    # Baseline: same DMPs in the base frame, shifted to start at the (given) new handle.
    baseline = door_skill.baseline(START, task_start=NEW_SCENE.handle())
    b_positions, _ = task_part(baseline)
    np.testing.assert_allclose(b_positions[0], NEW_SCENE.handle(), atol=1e-9)
    b_deviation = NEW_SCENE.arc_deviation(b_positions)
    assert b_deviation.max() > 0.10  # leaves the arc by more than 10 cm
    assert b_deviation.max() > 1000 * deviation.max()


def test_baseline_is_the_dmp_fitted_in_the_base_frame_and_shifted(door_skill, door_demo):
    from tref6_ros.dmp import PoseDMP
    from tref6_ros.dmp import quaternion as quat

    k = door_skill.demo_info["task_start_index"]
    t, p, q = door_demo.times[k:], door_demo.positions[k:], door_demo.quaternions[k:]
    base_dmp = PoseDMP().fit(t, p - p[0], quat.multiply(q, quat.conjugate(q[0])))
    _, dx, dq = base_dmp.rollout(dt=0.01)
    baseline = door_skill.baseline(START, task_start=NEW_SCENE.handle())
    b_positions, b_quaternions = task_part(baseline)
    np.testing.assert_allclose(b_positions, NEW_SCENE.handle() + dx, atol=1e-9)
    np.testing.assert_allclose(b_quaternions, quat.multiply(dq, q[0]), atol=1e-9)


def test_paper_goal_scaling_follows_a_wider_door_plain_does_not():
    demo_scene = DoorScene(hinge=(0.70, 0.25, 0.35))
    skill = Skill.learn(door_demonstration(demo_scene), demo_scene.frame())
    wide = DoorScene(hinge=(0.75, 0.30, 0.35), yaw=np.radians(-20.0), radius=0.50)
    assert skill.goal_scale(wide.frame(), wide.handle()) == pytest.approx(0.50 / 0.40)
    paper = skill.generalize(wide.frame(), START, task_start=wide.handle(), goal_scaling="paper")
    plain = skill.generalize(wide.frame(), START, task_start=wide.handle(), goal_scaling="none")
    dev_paper = wide.arc_deviation(task_part(paper)[0]).max()
    dev_plain = wide.arc_deviation(task_part(plain)[0]).max()
    assert dev_paper < 1e-4
    assert dev_plain > 0.02  # 10 cm wider door: the unscaled arc is 2+ cm off at its end


def test_paper_scaling_undefined_at_the_influence_point(door_demo):
    frame = TaskFrame.from_pose(DEMO_SCENE.handle(), [0, 0, 0, 1])
    skill = Skill.learn(door_demo, frame)
    with pytest.raises(ValueError, match="goal_scaling='none'"):
        skill.generalize(frame, START, goal_scaling="paper")
    assert isinstance(skill.generalize(frame, START, goal_scaling="none"), PoseTrajectory)


def test_wiping_follows_a_tilted_board_baseline_does_not():
    times, positions, quaternions = synthetic.zigzag_demo(center=(0.55, 0.0, 0.10))
    board = TaskFrame.from_normal_and_interaction([0.55, 0.0, 0.10], [0.0, 0.0, 1.0],
                                                  positions[0] * [1, 1, 0] + [0, 0, 0.10])
    skill = Skill.learn(Demonstration(times, positions, quaternions), board,
                        task_start_index=0)
    height = positions[:, 2] - 0.10  # brush height above the board in the demonstration
    # New board: 30 degrees tilt about its x axis, moved; frame from its normal as perceived.
    tilt = Rotation.from_euler("x", np.radians(30.0))
    centre = np.array([0.50, 0.10, 0.25])
    normal = tilt.apply([0.0, 0.0, 1.0])
    start_on_board = centre + tilt.apply(board.to_local_positions(positions[0]))
    new_board = TaskFrame.from_normal_and_interaction(centre, normal, start_on_board)
    ours = skill.generalize(new_board, START, dt=3.0 / 999)
    wiped = task_part(ours)[0]
    np.testing.assert_allclose((wiped - centre) @ normal, height, atol=1e-5)
    baseline = skill.baseline(START, task_start=start_on_board, dt=3.0 / 999)
    off_board = (task_part(baseline)[0] - centre) @ normal - height
    assert np.abs(off_board).max() > 0.02  # leaves (or digs into) the tilted board by 2+ cm


# --------------------------------------------------------------------------------- reach


def test_reach_goes_from_start_to_task_start_smoothly(door_skill, door_demo):
    trajectory = door_skill.generalize(NEW_SCENE.frame(), START)
    k = trajectory.task_start_index
    np.testing.assert_allclose(trajectory.as_matrices()[0], START, atol=1e-12)
    np.testing.assert_allclose(trajectory.positions[k], NEW_SCENE.handle(), atol=1e-9)
    assert np.all(np.diff(trajectory.times) > 0)
    np.testing.assert_array_equal(trajectory.gripper[:k], 0.0)
    np.testing.assert_array_equal(trajectory.gripper[k:], 1.0)
    # The new reach is about twice as long as the demonstrated one: it is slowed down so its
    # peak speed stays at the demonstration's, and it starts and ends at rest.
    demo_k = door_skill.demo_info["task_start_index"]
    demo_speed = np.linalg.norm(np.gradient(door_demo.positions, door_demo.times, axis=0), axis=1)
    speed = np.linalg.norm(np.gradient(trajectory.positions, trajectory.times, axis=0), axis=1)
    assert trajectory.times[k] > 1.9 * door_skill.demo_info["task_start_time"]
    assert speed[:k].max() < 1.05 * demo_speed[:demo_k].max()
    assert speed[0] < 1e-3 and speed[k] < 1e-2
    # No jump at the phase switch (10 ms samples).
    assert np.linalg.norm(np.diff(trajectory.positions, axis=0), axis=1).max() < 0.005


def test_reach_from_the_demonstrated_start_reproduces_the_demonstrated_reach(door_skill,
                                                                             door_demo):
    start = pose(door_demo.positions[0], Rotation.from_quat(door_demo.quaternions[0]))
    trajectory = door_skill.generalize(DEMO_SCENE.frame(), start)
    k = trajectory.task_start_index
    assert trajectory.times[k] == pytest.approx(door_skill.demo_info["task_start_time"],
                                                abs=1e-9)
    assert trajectory.duration == pytest.approx(door_skill.demo_info["duration"], abs=1e-9)
    expected = np.column_stack([np.interp(trajectory.times[:k], door_demo.times,
                                          door_demo.positions[:, i]) for i in range(3)])
    assert np.abs(trajectory.positions[:k] - expected).max() < 1e-4


def test_without_a_demonstrated_reach_a_minimum_jerk_reach_is_used(door_demo):
    k = int(np.flatnonzero(door_demo.gripper >= 0.5)[0])
    task_only = Demonstration(door_demo.times[k:], door_demo.positions[k:],
                              door_demo.quaternions[k:])
    skill = Skill.learn(task_only, DEMO_SCENE.frame(), task_start_index=0)
    assert skill.reach is None
    trajectory = skill.generalize(NEW_SCENE.frame(), START)
    i = trajectory.task_start_index
    distance = np.linalg.norm(NEW_SCENE.handle() - START[:3, 3])
    assert trajectory.times[i] == pytest.approx(max(1.0, distance / 0.1), abs=0.01)
    np.testing.assert_allclose(trajectory.positions[i], NEW_SCENE.handle(), atol=1e-9)
    assert trajectory.gripper is None
    assert NEW_SCENE.arc_deviation(task_part(trajectory)[0]).max() < 1e-4


def test_temporal_scaling_of_a_skill(door_skill):
    fast = door_skill.generalize(NEW_SCENE.frame(), START, task_duration=1.5, reach_duration=1.0)
    k = fast.task_start_index
    assert fast.times[k] == pytest.approx(1.0)
    assert fast.duration == pytest.approx(2.5)
    assert NEW_SCENE.arc_deviation(task_part(fast)[0]).max() < 1e-4


# ------------------------------------------------------------------------------ switches


def test_without_gripper_the_first_detected_switch_starts_the_task(door_demo, monkeypatch):
    calls = []

    def fake_detect(positions, times):
        calls.append(len(positions))
        return [300, 700]

    monkeypatch.setattr(tref6_ros.influence, "detect_switches", fake_detect)
    no_gripper = Demonstration(door_demo.times, door_demo.positions, door_demo.quaternions)
    skill = Skill.learn(no_gripper, DEMO_SCENE.frame())
    assert calls == [len(door_demo)]
    assert skill.demo_info["task_start_index"] == 300
    assert not skill.demo_info["has_gripper"]


def test_real_detect_switches_finds_the_start_of_the_pull():
    demo = door_demonstration(DEMO_SCENE, rate=30.0)  # 164 samples: a fast search
    arc_start = int(np.flatnonzero(demo.times >= 2.5)[0])
    no_gripper = Demonstration(demo.times, demo.positions, demo.quaternions)
    skill = Skill.learn(no_gripper, DEMO_SCENE.frame())
    # The pull starts from rest, so its first samples barely curve: within 0.2 s (6 samples).
    found = skill.demo_info["task_start_index"]
    assert abs(demo.times[found] - demo.times[arc_start]) <= 0.2
    positions, _ = task_part(skill.generalize(NEW_SCENE.frame(), START))
    assert NEW_SCENE.arc_deviation(positions).max() < 1e-3


# ----------------------------------------------------------------------------- save/load


def test_save_load_round_trip_rolls_out_identically(door_skill, tmp_path):
    path = tmp_path / "door.yaml"
    door_skill.save(path)
    text = path.read_text()
    data = yaml.safe_load(text)
    assert data["format"] == "tref6_ros/skill" and data["format_version"] == 3
    assert set(data["versions"]) == {"tref6_ros", "numpy", "scipy"}
    assert data["features"]["interaction"] == "door handle"
    assert len(data["task"]["dmp"]["weights"]) == 50
    # The door handle never closes in on the hinge: the whole pull is the transfer.
    assert data["anchored"] is None and len(data["transfer"]["dmp"]["weights"]) == 50
    loaded = Skill.load(path)
    new = (NEW_SCENE.frame(), START)
    for method, args, kwargs in (("generalize", new, {"goal_scaling": "anchored"}),
                                 ("generalize", new, {"goal_scaling": "paper"}),
                                 ("baseline", (START,), {})):
        a = getattr(door_skill, method)(*args, **kwargs)
        b = getattr(loaded, method)(*args, **kwargs)
        for name in ("times", "positions", "quaternions", "gripper"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
        assert a.task_start_index == b.task_start_index


def test_load_rejects_other_files(tmp_path):
    path = tmp_path / "x.yaml"
    path.write_text("format: something-else\n")
    with pytest.raises(ValueError, match="not a skill description"):
        Skill.load(path)
    path.write_text("format: tref6_ros/skill\nformat_version: 99\n")
    with pytest.raises(ValueError, match="format_version 99"):
        Skill.load(path)
    path.write_text("format: tref6_ros/skill\nformat_version: 1\n")
    with pytest.raises(ValueError, match="incomplete skill description"):
        Skill.load(path)


# ------------------------------------------------------------------------------ bad input


def test_demonstration_bad_input(door_demo):
    t, p, q = door_demo.times, door_demo.positions, door_demo.quaternions
    with pytest.raises(ValueError, match="positions contains NaN"):
        Demonstration(t, np.where(np.arange(len(t))[:, None] == 5, np.nan, p), q)
    with pytest.raises(ValueError, match="strictly increasing"):
        Demonstration(t[::-1], p, q)
    with pytest.raises(ValueError, match="at least 5 samples"):
        Demonstration(t[:3], p[:3], q[:3])
    zero = q.copy()
    zero[2] = 0.0
    with pytest.raises(ValueError, match="zero-norm quaternion"):
        Demonstration(t, p, zero)
    with pytest.raises(ValueError, match="gripper must have shape"):
        Demonstration(t, p, q, gripper=np.zeros(3))
    fixed = Demonstration(t, p, q * 2.0)
    np.testing.assert_allclose(np.linalg.norm(fixed.quaternions, axis=1), 1.0)


def test_learn_and_generalize_bad_input(door_demo, door_skill):
    with pytest.raises(ValueError, match="gripper never closes"):
        Skill.learn(Demonstration(door_demo.times, door_demo.positions, door_demo.quaternions,
                                  np.zeros(len(door_demo))), DEMO_SCENE.frame())
    with pytest.raises(ValueError, match="task phase must start"):
        Skill.learn(door_demo, DEMO_SCENE.frame(), task_start_index=len(door_demo) - 2)
    with pytest.raises(ValueError, match="frame must be a TaskFrame"):
        Skill.learn(door_demo, np.eye(4))
    with pytest.raises(ValueError, match="start_pose"):
        door_skill.generalize(NEW_SCENE.frame(), np.eye(3))
    bad = START.copy()
    bad[0, 3] = np.nan
    with pytest.raises(ValueError, match="start_pose.*NaN"):
        door_skill.generalize(NEW_SCENE.frame(), bad)
    with pytest.raises(ValueError, match="goal_scaling must be one of"):
        door_skill.generalize(NEW_SCENE.frame(), START, goal_scaling="twice")
    with pytest.raises(ValueError, match="task_start must be"):
        door_skill.generalize(NEW_SCENE.frame(), START, task_start=[1.0, 2.0])
    with pytest.raises(ValueError, match="features"):
        Skill.learn(door_demo, DEMO_SCENE.frame(), features={"x": object()})
