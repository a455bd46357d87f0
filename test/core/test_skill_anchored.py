"""goal_scaling="anchored": the goal and the part worked near p* stay where they were in the frame.

A peg-like demonstration (grasp, lift, carry to beside the rod top, swing over it on a circle,
lower onto it) and a wiping-like one (lift the brush, carry it over the board, press, zig-zag)
are built here with known geometry; the new scenes move the rod/board and place the grasped
object elsewhere relative to it, where the paper's rule carries the whole motion with the grasp.
"""

import numpy as np
import pytest
import yaml
from scipy.spatial.transform import Rotation

from tref6_ros.dmp.params import SkillParams, skill_params
from tref6_ros.frames import TaskFrame
from tref6_ros.skill import Demonstration, Skill
from tref6_ros.skill.phases import anchor_start_index
from tref6_ros.skill.reach import minimum_jerk
from tref6_ros.skill.synthetic import DoorScene, door_demonstration

UP = np.array([0.0, 0.0, 1.0])
DOWN = Rotation.from_euler("xyz", [np.pi, 0.0, 0.3])
DT = 0.01
RELEASE_HEIGHT = 0.015
START = np.eye(4)
START[:3, 3] = [0.30, 0.0, 0.45]
START[:3, :3] = DOWN.as_matrix()


def build(segments):
    """Uniform 100 Hz demonstration from (duration, path(u) -> (n, 3), gripper(u)) segments.

    Each segment runs its path on a minimum-jerk clock, so it starts and ends at rest.
    """
    times, positions, gripper, t0 = [], [], [], 0.0
    for duration, path, grip in segments:
        n = int(round(duration / DT))
        t = np.arange(n) * DT
        u = minimum_jerk(t / duration)
        times.append(t0 + t)
        positions.append(path(u))
        gripper.append(grip(t / duration))
        t0 += duration
    positions = np.vstack(positions)
    quaternions = np.tile(DOWN.as_quat(), (len(positions), 1))
    return Demonstration(np.concatenate(times), positions, quaternions, np.concatenate(gripper))


def line(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return lambda u: a + u[:, None] * (b - a)


def still(p):
    return lambda u: np.tile(np.asarray(p, float), (len(u), 1))


def opened(u):
    return np.zeros_like(u)


def closed(u):
    return np.ones_like(u)


def closing(u):
    return np.clip(u, 0.0, 1.0)


def peg_demo(top, grasp, radius=0.12, swing_start_deg=120.0):
    """Reach, grasp, lift, carry beside ``top``, swing over it, lower onto it, hold."""
    top, grasp = np.asarray(top, float), np.asarray(grasp, float)
    towards = (top - grasp) * [1.0, 1.0, 0.0]
    towards /= np.linalg.norm(towards)
    begin = np.radians(swing_start_deg)
    side = top + radius * (-np.sin(begin) * towards + np.cos(begin) * UP)
    lifted, apex = grasp + 0.03 * UP, top + radius * UP
    release = top + RELEASE_HEIGHT * UP

    def swing(u):
        phi = begin * (1.0 - u)[:, None]
        return top + radius * (-np.sin(phi) * towards + np.cos(phi) * UP)

    demo = build([
        (2.0, line(grasp + [-0.05, 0.0, 0.25], grasp), opened),
        (0.5, still(grasp), closing),
        (0.5, line(grasp, lifted), closed),
        (2.0, line(lifted, side), closed),
        (2.0, swing, closed),
        (1.5, line(apex, release), closed),
        (0.3, still(release), closed),
    ])
    return demo, {"side": side, "release": release}


def peg_frame(top, grasp):
    return TaskFrame.from_normal_and_interaction(top, UP, grasp)


DEMO_TOP, DEMO_GRASP = np.array([0.55, 0.10, 0.20]), np.array([0.40, -0.15, 0.05])
# New scene: rod moved and raised, the object on the other side of it, nearer and lower.
NEW_TOP, NEW_GRASP = np.array([0.50, -0.05, 0.25]), np.array([0.52, 0.17, 0.03])


@pytest.fixture(scope="module")
def peg():
    demo, geometry = peg_demo(DEMO_TOP, DEMO_GRASP)
    return demo, geometry, Skill.learn(demo, peg_frame(DEMO_TOP, DEMO_GRASP))


def task_part(trajectory):
    k = trajectory.task_start_index
    return trajectory.times[k:] - trajectory.times[k], trajectory.positions[k:]


def test_the_anchored_part_starts_where_the_carry_stops_beside_the_rod(peg):
    demo, geometry, skill = peg
    split = skill.demo_info["anchor_index"]
    carry_end = int(np.argmin(np.linalg.norm(demo.positions - geometry["side"], axis=1)))
    assert abs(split - carry_end) <= 2  # within 20 ms of the rest between carry and swing
    assert skill.transfer is not None and skill.anchored is not None
    assert skill.params.goal_scaling == "anchored"  # the default of config/dmp.yaml


def test_peg_lands_on_the_new_rod_with_anchored_and_misses_with_paper(peg):
    _, _, skill = peg
    frame = peg_frame(NEW_TOP, NEW_GRASP)
    target = NEW_TOP + RELEASE_HEIGHT * UP
    ends = {}
    for rule in ("anchored", "paper", "none"):
        trajectory = skill.generalize(frame, START, task_start=NEW_GRASP, goal_scaling=rule,
                                      dt=DT)
        _, positions = task_part(trajectory)
        ends[rule] = positions
        if rule == "anchored":
            np.testing.assert_allclose(positions[0], NEW_GRASP, atol=1e-9)
    anchored = ends["anchored"]
    # Anchored: released within 1 mm of the point above the new rod top (measured 3 um) ...
    assert np.linalg.norm(anchored[-1] - target) < 1e-3
    # ... after a descent straight down: the last 3 cm within 1 mm of the rod axis.
    last = anchored[np.flatnonzero(anchored[:, 2] > anchored[-1, 2] + 0.03)[-1]:]
    assert np.linalg.norm((last - NEW_TOP)[:, :2], axis=1).max() < 1e-3
    # The paper's rule and the plain relative DMP carry the motion with the grasp: ~10 cm off.
    assert np.linalg.norm(ends["paper"][-1] - target) > 0.05
    assert np.linalg.norm(ends["none"][-1] - target) > 0.05


def test_peg_in_its_own_scene_reproduces_the_demonstration(peg):
    demo, _, skill = peg
    k = skill.demo_info["task_start_index"]
    trajectory = skill.generalize(peg_frame(DEMO_TOP, DEMO_GRASP), START, dt=DT)
    times, positions = task_part(trajectory)
    expected = np.column_stack([np.interp(times, demo.times[k:] - demo.times[k],
                                          demo.positions[k:, i]) for i in range(3)])
    assert np.abs(positions - expected).max() < 1e-3


def test_transfer_is_smooth_and_keeps_the_demonstrated_timing(peg):
    _, _, skill = peg
    trajectory = skill.generalize(peg_frame(NEW_TOP, NEW_GRASP), START, task_start=NEW_GRASP,
                                  dt=DT)
    times, positions = task_part(trajectory)
    assert times[-1] == pytest.approx(skill.task.duration, abs=1e-9)
    speed = np.linalg.norm(np.diff(positions, axis=0), axis=1) / DT
    # The object is carried 24 cm further than demonstrated in the same time: peak speed stays
    # below 0.5 m/s, no jump between samples, and the tool is (nearly) still at the junction.
    assert speed.max() < 0.5
    junction = skill.transfer.rollout(dt=DT)[0].size - 1
    assert speed[junction - 1: junction + 1].max() < 0.02
    fast = skill.generalize(peg_frame(NEW_TOP, NEW_GRASP), START, task_start=NEW_GRASP, dt=DT,
                            task_duration=0.5 * skill.task.duration)
    times, positions = task_part(fast)
    assert times[-1] == pytest.approx(0.5 * skill.task.duration, abs=1e-9)
    assert np.linalg.norm(positions[-1] - (NEW_TOP + RELEASE_HEIGHT * UP)) < 1e-3


# --------------------------------------------------------------------------------- wiping


BRUSH_HEIGHT = 0.06  # tool point above the board while the felt is on it


def wiping_demo(stain, brush):
    """Lift the brush, carry it over the board, press it on, zig-zag across the stain."""
    stain, brush = np.asarray(stain, float), np.asarray(brush, float)
    centre = stain + BRUSH_HEIGHT * UP
    width, advance = 0.10, 0.06
    contact = centre + [-0.5 * advance, 0.0, 0.0]

    def zigzag(u):
        side = 0.5 * width * np.sin(np.pi * 4 * u)
        return contact + np.column_stack((advance * u, side, np.zeros_like(u)))

    return build([
        (2.0, line(brush + [-0.05, 0.0, 0.25], brush), opened),
        (0.5, still(brush), closing),
        (0.7, line(brush, brush + 0.08 * UP), closed),
        (2.5, line(brush + 0.08 * UP, contact + 0.05 * UP), closed),
        (1.0, line(contact + 0.05 * UP, contact), closed),
        (4.0, zigzag, closed),
        (0.3, still(contact + [advance, 0.0, 0.0]), closed),
    ])


def test_wiping_stays_on_a_moved_tilted_board_with_anchored_not_with_paper():
    stain, brush = np.array([0.55, 0.05, 0.10]), np.array([0.40, -0.25, 0.03])
    demo = wiping_demo(stain, brush)
    skill = Skill.learn(demo, TaskFrame.from_normal_and_interaction(stain, UP, brush))
    # Split at the rest above the board, before the brush is pressed on (5.7 s).
    assert demo.times[skill.demo_info["anchor_index"]] == pytest.approx(5.7, abs=0.02)
    # New board: tilted 30 degrees, moved and raised; the brush on the table elsewhere.
    normal = Rotation.from_euler("x", np.radians(30.0)).apply(UP)
    new_stain, new_brush = np.array([0.50, 0.15, 0.25]), np.array([0.35, -0.10, 0.03])
    frame = TaskFrame.from_normal_and_interaction(new_stain, normal, new_brush)
    k = skill.demo_info["task_start_index"]
    wipe = demo.times[k:] >= 2.0 + 0.5 + 0.7 + 2.5 + 1.0  # the zig-zag's samples
    wipe_times = demo.times[k:][wipe] - demo.times[k]
    demo_height = (demo.positions[k:][wipe] - stain) @ UP
    off = {}
    for rule in ("anchored", "paper"):
        times, positions = task_part(skill.generalize(frame, START, task_start=new_brush,
                                                      goal_scaling=rule, dt=DT))
        height = np.interp(wipe_times, times, (positions - new_stain) @ normal)
        off[rule] = np.abs(height - demo_height).max()
    assert off["anchored"] < 5e-4  # the felt follows the demonstrated height (0.03 mm)
    assert off["paper"] > 0.01  # 1.3 cm off (or into) the tilted board


# ----------------------------------------------------------------------------------- door


def test_door_pull_is_all_transfer_and_follows_the_new_arc():
    demo_scene = DoorScene(hinge=(0.70, 0.25, 0.35), hinge_point_height=-0.10)
    new_scene = DoorScene(hinge=(0.80, 0.05, 0.42), yaw=np.radians(35.0),
                          hinge_point_height=-0.10)
    skill = Skill.learn(door_demonstration(demo_scene), demo_scene.frame())
    assert skill.demo_info["anchor_index"] is None and skill.anchored is None
    deviation = {}
    for rule in ("anchored", "paper"):
        trajectory = skill.generalize(new_scene.frame(), START, task_start=new_scene.handle(),
                                      goal_scaling=rule)
        _, positions = task_part(trajectory)
        np.testing.assert_allclose(positions[0], new_scene.handle(), atol=1e-9)
        deviation[rule] = new_scene.arc_deviation(positions).max()
    assert deviation["anchored"] < 1e-4  # as good as the paper's rule (both ~3 um)
    assert deviation["paper"] < 1e-4


# ----------------------------------------------------------------------- split and files


def test_anchor_start_index_cases():
    t = np.linspace(0.0, 2.0, 201)
    u = minimum_jerk(t / 2.0)[:, None]
    circle = 0.3 * np.column_stack((np.cos(u[:, 0]), np.sin(u[:, 0]), np.zeros_like(t)))
    assert anchor_start_index(t, circle, 0.5, 0.05) is None  # never closes in
    at_origin = u * [0.1, 0.0, 0.0]
    assert anchor_start_index(t, at_origin, 0.5, 0.05) == 0  # starts at p*
    # In, stop at 0.1 m, then on: the rest at 0.1 m begins the anchored part.
    t2 = np.concatenate((t, 2.0 + t[1:]))
    path = np.vstack(([0.4, 0.0, 0.0] - u * [0.3, 0.0, 0.0],
                      [0.1, 0.0, 0.0] + u[1:] * [0.0, 0.1, 0.0]))
    assert anchor_start_index(t2, path, 0.5, 0.05) == 200


def test_version_1_files_load_and_name_their_version_for_anchored(peg, tmp_path):
    _, _, skill = peg
    data = skill.to_dict()
    data["format_version"] = 1
    del data["transfer"], data["anchored"]
    for key in ("anchor_fraction", "rest_speed_fraction"):
        del data["skill_params"][key]
    data["skill_params"]["goal_scaling"] = "paper"
    path = tmp_path / "v1.yaml"
    path.write_text(yaml.safe_dump(data))
    old = Skill.load(path)
    frame = peg_frame(NEW_TOP, NEW_GRASP)
    a = old.generalize(frame, START, task_start=NEW_GRASP)
    b = skill.generalize(frame, START, task_start=NEW_GRASP, goal_scaling="paper")
    np.testing.assert_array_equal(a.positions, b.positions)
    with pytest.raises(ValueError, match="format_version 1"):
        old.generalize(frame, START, task_start=NEW_GRASP, goal_scaling="anchored")
    data["format_version"] = 2
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ValueError, match="needs a transfer or anchored part"):
        Skill.load(path)


def test_anchored_round_trip_and_bad_parameters(peg, tmp_path):
    _, _, skill = peg
    path = tmp_path / "peg.yaml"
    skill.save(path)
    loaded = Skill.load(path)
    frame = peg_frame(NEW_TOP, NEW_GRASP)
    a = skill.generalize(frame, START, task_start=NEW_GRASP)
    b = loaded.generalize(frame, START, task_start=NEW_GRASP)
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.quaternions, b.quaternions)
    for name, value in (("anchor_fraction", 0.0), ("rest_speed_fraction", 1.5)):
        with pytest.raises(ValueError, match=f"{name} must be in"):
            SkillParams(**{**skill_params().to_dict(), name: value})
