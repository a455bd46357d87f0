"""PhysicsWorld: the arm under the JTC's semantics, the gripper, contacts, cameras, bad files."""

import numpy as np
import pytest

from tref6_ros.perception.camera import PinholeCamera
from tref6_ros.perception.mounting import look_at
from tref6_ros.robot.model import ARM_JOINTS, NAMED_POSES
from tref6_ros.robot.trajectory import JointTrajectoryPlan
from tref6_ros.sim.physics.fragment import MjcfFragment, TaskState
from tref6_ros.sim.physics.gen3 import STROKE, closure_to_knuckle
from tref6_ros.sim.physics.world import FIXED_CAMERA, PhysicsWorld, load_fragment

HOME = np.array(NAMED_POSES["home"])


def _box(name, pos, half=0.02, mass=0.1):
    return MjcfFragment(name, worldbody=(
        f'<body name="{name}" pos="{pos[0]} {pos[1]} {pos[2]}"><freejoint name="{name}_free"/>'
        f'<geom name="{name}_geom" type="box" size="{half} {half} {half}" mass="{mass}" '
        'rgba="0.9 0.1 0.1 1"/></body>'))


class BoxTask:
    """A tiny task: one free box reporting its pose."""

    def __init__(self, pos):
        self.fragment = _box("box", pos)

    def state(self, model, data):
        body = data.body("box")
        q = body.xquat
        return TaskState(float(data.time), poses={"box": (body.xpos.copy(),
                                                         np.array([q[1], q[2], q[3], q[0]]))})


def min_jerk(q0, q1, duration, dt=0.01):
    t = np.arange(dt, duration + 1e-9, dt)
    u = t / duration
    s = u**3 * (10 - 15 * u + 6 * u**2)
    sd = 30 * u**2 * (1 - u) ** 2 / duration
    return JointTrajectoryPlan(ARM_JOINTS, q0 + s[:, None] * (q1 - q0), sd[:, None] * (q1 - q0), t)


def test_arm_tracks_a_min_jerk_move_and_holds_its_end():
    world = PhysicsWorld()
    q1 = HOME + np.array([0.5, 0.3, -0.4, 0.4, 0.6, -0.5, 0.7])
    assert world.send_trajectory(min_jerk(HOME, q1, 2.0)).accepted
    errors = []
    for _ in range(250):
        world.step(0.01)
        errors.append(np.abs(world.measured()[0] - world.command_target()[0]).max())
    assert max(errors) < 5e-3  # the servo lags its command by milliradians, not more
    assert max(errors) > 1e-6  # and it is a physical arm: it does lag
    assert np.abs(world.measured()[0] - q1).max() < 1e-3
    assert len(world.finished) == 1 and world.finished[0].error < 1e-3


def test_rejected_trajectory_leaves_the_arm_holding():
    world = PhysicsWorld()
    too_fast = JointTrajectoryPlan(ARM_JOINTS, [HOME + 1.0], None, [0.1])
    verdict = world.send_trajectory(too_fast)
    assert not verdict.accepted and verdict.rule is not None
    wrong = JointTrajectoryPlan(["joint_1", "joint_x"], [[0.0, 0.0]], None, [1.0])
    assert world.send_trajectory(wrong).rule is not None
    world.step(0.5)
    assert np.abs(world.measured()[0] - HOME).max() < 1e-4


def test_new_trajectory_starts_from_the_measured_state():
    world = PhysicsWorld()
    pushed = HOME + np.array([0.0, 0.05, 0.0, 0.0, 0.0, 0.0, 0.0])
    world.data.qpos[world._qadr] = pushed  # the arm is somewhere its command is not
    world.data.qvel[:] = 0.0
    assert world.send_trajectory(min_jerk(pushed, HOME, 1.0)).accepted  # a jump would be refused
    world.step()
    assert np.abs(world.command_target()[0] - pushed).max() < 1e-3


def test_gripper_grasps_a_box_and_refuses_out_of_range():
    world = PhysicsWorld()
    assert "outside" in world.command_gripper(0.9)
    world.model.opt.gravity[:] = 0.0  # place the box between the open fingers first
    pads = [world.data.geom(f"gripper_{s}_pad").xpos for s in ("left", "right")]
    centre = (pads[0] + pads[1]) / 2
    task = BoxTask(centre)
    world = PhysicsWorld([task])
    world.model.opt.gravity[:] = 0.0
    world.step(0.2)
    assert world.command_gripper(0.8) == ""
    world.step(1.5)
    width = 0.04
    assert world.knuckle() == pytest.approx(closure_to_knuckle((STROKE - width) / 2), abs=0.01)
    world.model.opt.gravity[:] = (0.0, 0.0, -9.81)
    start = world.task_states()["box"].poses["box"][0]
    world.step(1.0)
    held = world.task_states()["box"].poses["box"][0]
    assert np.linalg.norm(held - start) < 5e-3  # friction holds it against gravity
    touching = {c.geom1 for c in world.contacts()} | {c.geom2 for c in world.contacts()}
    assert {"gripper_left_pad", "gripper_right_pad", "box_geom"} <= touching


def test_box_on_the_table_reports_its_weight_in_contacts():
    world = PhysicsWorld(fragments=[_box("crate", (0.5, -0.3, 0.1), mass=0.5)])
    world.step(1.0)
    force = sum(c.force for c in world.contacts() if "crate_geom" in (c.geom1, c.geom2))
    assert force == pytest.approx(0.5 * 9.81, rel=0.02)
    assert world.data.body("crate").xpos[2] == pytest.approx(0.02, abs=1e-3)  # table top z = 0


def test_fixed_camera_sees_the_table_at_its_distance():
    camera = PinholeCamera([[300, 0, 159.5], [0, 310, 119.5], [0, 0, 1]], 320, 240,
                           look_at([0.9, 0.4, 0.8], [0.9, 0.4, 0.0], up=(1, 0, 0)))
    with PhysicsWorld(fixed_camera=camera) as world:
        frame = world.render(FIXED_CAMERA)
        wrist = world.render("wrist_camera")
    assert frame.rgb.shape == (240, 320, 3) and frame.depth.dtype == np.float32
    assert np.nanmedian(frame.depth) == pytest.approx(0.8, abs=2e-3)
    assert np.allclose(frame.camera.K, camera.K) and np.allclose(frame.camera.T_base_camera,
                                                                 camera.T_base_camera, atol=1e-6)
    assert wrist.rgb.shape == (480, 640, 3) and np.isfinite(wrist.depth).mean() > 0.5


def test_scene_file_that_does_not_load_names_the_file_and_mujocos_message(tmp_path):
    bad = tmp_path / "door.xml"
    bad.write_text('<mujoco><worldbody><geom type="box" size="0.1"/></worldbody></mujoco>')
    with pytest.raises(ValueError, match=r"door\.xml.*MuJoCo says.*size"):
        load_fragment(bad)
    broken = tmp_path / "peg.xml"
    broken.write_text("<mujoco><worldbody>")
    with pytest.raises(ValueError, match=r"peg\.xml"):
        load_fragment(broken)
    good = tmp_path / "crate.xml"
    good.write_text('<mujoco><worldbody><geom name="crate" type="box" size="0.1 0.1 0.1" '
                    'pos="1 1 0.1"/></worldbody></mujoco>')
    assert "crate" in PhysicsWorld(fragments=[load_fragment(good)]).xml


def test_stand_in_arm_follows_the_clock_and_drops_what_it_cannot_catch_up():
    from tref6_ros.sim.physics.stand_in import PhysicsArm, PhysicsGripper

    world = PhysicsWorld()
    arm, gripper = PhysicsArm(world, start=100.0, max_lag=0.25), PhysicsGripper(world)
    assert world.time == pytest.approx(100.0)
    q1 = HOME + np.array([0.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    assert arm.receive(min_jerk(HOME, q1, 0.5), 100.0).accepted
    assert arm.step(100.2).executing and world.time == pytest.approx(100.2)
    done = [arm.step(100.2 + 0.01 * k).finished for k in range(1, 60)]
    assert sum(f is not None for f in done) == 1  # reported once, with the measured error
    assert arm.dropped == 0.0
    behind = 102.0 - world.time
    arm.step(102.0)  # over a second behind: 0.25 s simulated, the rest dropped
    assert arm.dropped == pytest.approx(behind - 0.25, abs=1e-6)
    assert world.time == pytest.approx(102.0)
    assert gripper.command(0.5, world.time) == "" and not gripper.reached
    arm.step(103.5)
    arm.step(104.0)
    assert gripper.reached and gripper.step(104.0) == pytest.approx(0.5, abs=1e-3)
