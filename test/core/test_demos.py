"""Synthetic demonstrations: feasible on the Gen3, phased like the paper's, shaped by the truth."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tref6_ros.robot import TOOL_FRAME, Gen3
from tref6_ros.sim.demos import load_demo_config, make_demo, start_joint_state, wrap_joints
from tref6_ros.sim.demos.motion import cruise, tremor
from tref6_ros.sim.demos.truth_io import truth_from_dict, truth_to_dict
from tref6_ros.sim.scenes import make_scene, wrist_observation_pose

TASKS = ("peg", "door", "wiping")
MODEL = Gen3()
CFG = load_demo_config()
_cache: dict = {}


def demo(task: str, camera: str = "fixed", seed: int = 0, still: bool = False):
    """The demonstration of a task's demo scene, made once per session (``still``: no tremor)."""
    key = (task, camera, seed, still)
    if key not in _cache:
        cfg = load_demo_config()
        if still:
            cfg["tremor"]["position_rms"] = cfg["tremor"]["rotation_rms_deg"] = 0.0
        _cache[key] = make_demo(task, "demo", seed, camera=camera, config=cfg)
    return _cache[key]


@pytest.mark.parametrize("camera", ["fixed", "wrist"])
@pytest.mark.parametrize("task", TASKS)
def test_joint_states_reproduce_the_cartesian_path(task, camera):
    r = demo(task, camera)
    assert r.report.ok and r.report.jumps.size == 0
    poses = MODEL.fk(r.joint_positions, TOOL_FRAME)
    assert np.max(np.linalg.norm(poses[:, :3, 3] - r.demonstration.positions, axis=1)) < 1e-3
    turn = Rotation.from_matrix(poses[:, :3, :3]) * Rotation.from_quat(
        r.demonstration.quaternions).inv()
    assert np.degrees(turn.magnitude().max()) < 0.1
    # What /joint_states carries: wrapped continuous joints, the same poses.
    published = r.joint_state_positions()
    assert published.shape == (len(r.times), 8)
    cont = published[:, :7][:, MODEL.continuous]
    assert cont.min() >= -np.pi and cont.max() < np.pi
    assert np.allclose(MODEL.fk(published[:, :7], TOOL_FRAME), poses, atol=1e-9)
    # Sampled at the arm rate, inside the velocity limits, from the bag's start state.
    assert np.allclose(np.diff(r.times), 1.0 / CFG["rates"]["joint_states_hz"])
    assert np.all(np.abs(r.joint_velocities) < MODEL.limits.velocity)
    assert np.allclose(r.start_joints, start_joint_state(task, "demo", camera), atol=1e-9)


@pytest.mark.parametrize("task", TASKS)
def test_gripper_closes_at_the_phase_switch_with_the_arm_still(task):
    r = demo(task)
    g, knuckle, k = r.demonstration.gripper, r.gripper_positions, r.task_start_index
    close = r.phases["close"]
    assert close.start < k < close.stop  # the skill's threshold falls inside the closing
    assert np.all(g[: close.start] == 0.0) and np.all(knuckle[: close.start] == 0.0)
    assert knuckle[close.stop] == pytest.approx(CFG["gripper"]["closed"])
    still = r.demonstration.positions[close.start : r.phases["hold"].stop]
    assert np.ptp(still, axis=0).max() < 1e-4
    end = r.phases["release"].start if task == "peg" else len(g)
    assert np.all(g[k:end] >= 0.5)
    assert CFG["gripper"]["joint"] == r.gripper_joint == "robotiq_85_left_knuckle_joint"


def test_door_pull_follows_the_true_hinge_arc():
    r = demo("door")
    t = r.truth
    pull = r.demonstration.positions[r.phases["pull"]]
    axis = t.constraint.vector
    assert np.allclose(t.constraint.distance(pull), t.params["handle_radius"], atol=1e-3)
    assert np.ptp((pull - t.influence_point) @ axis) < 1e-3  # at the handle's height
    radial = pull - t.influence_point
    radial -= np.outer(radial @ axis, axis)
    cos = radial[0] @ radial[-1] / np.linalg.norm(radial[0]) / np.linalg.norm(radial[-1])
    opening = np.degrees(np.arccos(cos))
    assert opening >= 60.0 and opening == pytest.approx(CFG["door"]["opening_deg"], abs=0.5)
    # The handle comes out of the cabinet (positive rotation opens the door) ...
    assert np.cross(radial[0], radial[-1]) @ axis > 0
    # ... and the tool turns with it by the same angle.
    q = r.demonstration.quaternions[r.phases["pull"]]
    turn = (Rotation.from_quat(q[-1]) * Rotation.from_quat(q[0]).inv()).magnitude()
    assert np.degrees(turn) == pytest.approx(opening, abs=1.0)


def test_wiping_strokes_stay_on_the_board_over_the_stain():
    r = demo("wiping")
    t, geo = r.truth, r.geometry
    wipe = r.phases["wipe"]
    tool = r.demonstration.positions[wipe]
    z = Rotation.from_quat(r.demonstration.quaternions[wipe]).apply([0.0, 0.0, 1.0])
    felt = tool + geo["brush_height"] * z  # the brush's felt, below the grasp
    assert np.max(t.constraint.distance(felt)) < 1e-3
    assert np.degrees(np.arccos(np.clip(z @ -t.surface_normal, -1, 1))).max() < 1.0
    # The loops cross the stain: the felt's centre comes within the stain's radius of it.
    assert np.min(np.linalg.norm(felt - t.influence_point, axis=1)) < t.params["stain_radius"]
    assert np.ptp(felt @ np.cross(t.surface_normal, t.params["board_up"])) > 0.1  # strokes


def test_peg_release_above_the_rod_approached_from_above():
    r = demo("peg")
    t = r.truth
    top = t.influence_point
    release = r.demonstration.positions[r.phases["release"]]
    assert np.max(t.constraint.distance(release)) < 1e-3
    height = release[:, 2] - top[2]
    assert np.allclose(height, CFG["peg"]["release_height"], atol=1e-3)
    assert 0.0 < height.min() and height.max() < 0.03
    lower = r.demonstration.positions[r.phases["lower"]]
    assert np.max(t.constraint.distance(lower)) < 2e-3 and np.all(np.diff(lower[:, 2]) < 1e-4)
    swing = r.demonstration.positions[r.phases["swing"]]
    assert np.allclose(np.linalg.norm(swing - top, axis=1), CFG["peg"]["swing_radius"], atol=2e-3)
    g = r.demonstration.gripper
    assert np.all(g[r.phases["hold"].start : r.phases["release"].start] == 1.0) and g[-1] == 0.0


@pytest.mark.parametrize("task", TASKS)
def test_tremor_is_small_seeded_and_stops_with_the_arm(task):
    shaky, still = demo(task), demo(task, still=True)
    assert np.array_equal(shaky.times, still.times)
    dev = np.linalg.norm(shaky.demonstration.positions - still.demonstration.positions, axis=1)
    assert 5e-5 < np.sqrt(np.mean(dev**2)) < 1e-3 and dev.max() < 2.5e-3
    assert np.all(dev[shaky.phases["rest"]] < 1e-12)
    again = make_demo(task, "demo", 0)
    assert np.array_equal(again.joint_positions, shaky.joint_positions)
    other = demo(task, seed=1).demonstration.positions  # (may be retimed: other length)
    n = min(len(other), len(shaky.times))
    assert not np.allclose(other[:n], shaky.demonstration.positions[:n])


@pytest.mark.parametrize("task", TASKS)
def test_task_phase_geometry_carries_the_influence_point(task):
    influence = pytest.importorskip("tref6_ros.influence")
    r, ideal = demo(task), demo(task, still=True)
    # The brush's grasp loops ``brush_height`` off the board: its point is the loop centre.
    target = r.geometry.get("loop_centre", r.truth.influence_point)
    # The authors' treatment (arc length), each sample's own curvature (no smoothing window).
    options = {"method": "tref6", "parameterization": "arc_length",
               "differentiation": "second_difference"}
    t, p = ideal.task_phase()
    exact = influence.infer_influence_point(p, t, **options)
    assert np.linalg.norm(exact.point - target) < 2e-3
    t, p = r.task_phase()
    est = influence.infer_influence_point(p, t, **options)
    # Tremor on the peg's straight carry and descent costs the estimator centimetres.
    assert np.linalg.norm(est.point - target) < {"peg": 0.1, "door": 0.01, "wiping": 0.01}[task]


def test_start_joint_states():
    home = start_joint_state("door", "hinge_top-frontal", "fixed")
    assert np.array_equal(home, MODEL.named_pose("home"))
    for task in TASKS:
        q = start_joint_state(task, camera="wrist")
        assert np.allclose(MODEL.fk(q), wrist_observation_pose(task), atol=1e-4)
        assert not MODEL.limits.outside(q[None]).any()


def test_bad_requests_are_refused_clearly():
    with pytest.raises(ValueError, match="unknown task"):
        make_demo("juggling")
    with pytest.raises(ValueError, match="camera"):
        make_demo("door", camera="ceiling")
    with pytest.raises(ValueError, match="seed"):
        make_demo("door", seed=-1)
    with pytest.raises(ValueError, match="variation"):
        start_joint_state("door", "hinge_middle")
    scene = make_scene("peg", "demo", noise=False, resolution=(80, 60))
    with pytest.raises(ValueError, match="not door/demo"):
        make_demo("door", scene=scene)
    # A door pulled open 170 degrees under a top hinge: no arm branch holds it through the pull.
    cfg = load_demo_config()
    cfg["door"]["opening_deg"] = 170.0
    with pytest.raises(ValueError, match="infeasible on the Gen3"):
        make_demo("door", "hinge_top-frontal", config=cfg)
    cfg = load_demo_config()
    cfg["peg"]["swing_radius"] = 0.5
    with pytest.raises(ValueError, match="swing"):
        make_demo("peg", config=cfg)


def test_profiles_and_tremor():
    u = np.linspace(0.0, 1.0, 1001)
    s = cruise(u, 0.2)
    assert s[0] == 0.0 and s[-1] == pytest.approx(1.0) and np.all(np.diff(s) >= 0)
    speed = np.gradient(s, u)
    assert np.ptp(speed[300:700]) < 1e-9 and speed[0] == pytest.approx(0.0, abs=1e-3)
    with pytest.raises(ValueError, match="ramp"):
        cruise(u, 0.7)
    n = tremor(2000, 100.0, 3e-4, 2.5, np.random.default_rng(0))
    assert np.allclose(np.sqrt(np.mean(n**2, axis=0)), 3e-4)
    spectrum = np.abs(np.fft.rfft(n[:, 0])) ** 2
    freqs = np.fft.rfftfreq(2000, 0.01)
    assert spectrum[freqs > 5.0].sum() < 1e-3 * spectrum.sum()  # low-pass


def test_wrap_and_truth_round_trip():
    q = np.array([3.5, 0.1, -4.0, 0.2, 7.0, 0.3, np.pi])
    w = wrap_joints(q, MODEL.continuous)
    assert np.allclose(MODEL.fk(w), MODEL.fk(q)) and np.all(np.abs(w) <= np.pi)
    assert w[1] == q[1] and w[6] == -np.pi
    truth = make_scene("door", "hinge_top-left_angled", noise=False, resolution=(80, 60)).truth
    back = truth_from_dict(truth_to_dict(truth))
    for name in ("influence_point", "surface_normal", "interaction_point"):
        assert np.array_equal(getattr(back, name), getattr(truth, name))
    assert np.array_equal(back.constraint.vector, truth.constraint.vector)
    assert back.params == truth.params and back.feature == truth.feature
    with pytest.raises(ValueError, match="lacks"):
        truth_from_dict({"influence_point": [0, 0, 0]})
