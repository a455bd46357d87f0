"""The MuJoCo Gen3: the URDF's kinematics, Kinova's inertials, the gripper, the wrist camera."""

import mujoco
import numpy as np
import pytest

from tref6_ros.perception.mounting import wrist_camera_pose
from tref6_ros.robot import Gen3
from tref6_ros.sim.physics.fragment import compose
from tref6_ros.sim.physics.gen3 import (
    FINGER_JOINTS,
    KINOVA_INERTIALS,
    STROKE,
    WRIST_CAMERA,
    ArmServo,
    closure_to_knuckle,
    gen3_fragment,
    knuckle_to_closure,
)
from tref6_ros.sim.scenes.mujoco_render import OPTICAL_TO_MJ


@pytest.fixture(scope="module")
def model():
    return mujoco.MjModel.from_xml_string(compose([gen3_fragment()]))


def _pose_at(model, data, q):
    for j, name in enumerate(Gen3().joint_names):
        data.qpos[model.joint(name).qposadr[0]] = q[j]
    mujoco.mj_kinematics(model, data)


def test_end_effector_pose_matches_the_ik_model_at_random_joints(model):
    robot, data = Gen3(), mujoco.MjData(model)
    rng = np.random.default_rng(7)
    ee = model.body("end_effector_link").id
    for _ in range(25):
        q = robot.random_configuration(rng)
        _pose_at(model, data, q)
        T = robot.fk(q)
        assert np.abs(data.xpos[ee] - T[:3, 3]).max() < 1e-6
        assert np.abs(data.xmat[ee].reshape(3, 3) - T[:3, :3]).max() < 1e-6


def test_wrist_camera_sits_where_the_perception_mounting_puts_it(model):
    robot, data = Gen3(), mujoco.MjData(model)
    q = robot.random_configuration(np.random.default_rng(3))
    _pose_at(model, data, q)
    mujoco.mj_camlight(model, data)
    cam = model.camera(WRIST_CAMERA).id
    expected = wrist_camera_pose(robot.fk(q), "color")
    assert np.abs(data.cam_xpos[cam] - expected[:3, 3]).max() < 1e-6
    R = data.cam_xmat[cam].reshape(3, 3) @ OPTICAL_TO_MJ
    assert np.abs(R - expected[:3, :3]).max() < 1e-6


def test_link_masses_and_centres_are_kinovas(model):
    for name, (mass, com, _) in KINOVA_INERTIALS.items():
        body = model.body(name)
        assert body.mass[0] == pytest.approx(mass)
        assert np.allclose(body.ipos, com, atol=1e-9)
    assert model.body_gravcomp[model.body("bracelet_link").id] == 1.0


def test_fingers_open_by_the_stroke_and_map_the_knuckle(model):
    data = mujoco.MjData(model)
    left, right = (model.joint(j).qposadr[0] for j in FINGER_JOINTS)
    pads = [model.geom(f"gripper_{s}_pad").id for s in ("left", "right")]

    def gap(knuckle):
        data.qpos[[left, right]] = knuckle_to_closure(knuckle)
        mujoco.mj_kinematics(model, data)
        inner = [data.geom_xpos[g] - data.geom_xmat[g].reshape(3, 3)[:, 0] * sign *
                 model.geom_size[g][0] for g, sign in zip(pads, (1.0, -1.0), strict=True)]
        return np.linalg.norm(inner[0] - inner[1])

    assert gap(0.0) == pytest.approx(STROKE, abs=1e-9)
    assert gap(0.4) == pytest.approx(STROKE / 2, abs=1e-9)
    assert gap(0.8) == pytest.approx(0.0, abs=1e-9)
    assert closure_to_knuckle(knuckle_to_closure(0.37)) == pytest.approx(0.37)
    assert model.actuator(f"{FINGER_JOINTS[0]}_position").forcerange[1] > 0


def test_servo_refuses_bad_gains():
    with pytest.raises(ValueError, match="kp"):
        ArmServo(kp=(1.0,) * 6)


def test_the_grasp_centre_is_the_planners_tool_point_and_the_fingers_close_along_its_y(model):
    data = mujoco.MjData(model)
    data.qpos[:] = 0.0
    mujoco.mj_kinematics(model, data)
    ee = data.body("end_effector_link")
    pads = [data.geom(f"gripper_{s}_pad").xpos for s in ("left", "right")]
    centre = (pads[0] + pads[1]) / 2
    assert np.linalg.norm(centre - ee.xpos) < 1e-6  # config/robot.yaml's tool_offset is zero
    across = ee.xmat.reshape(3, 3).T @ (pads[0] - pads[1])
    assert abs(across[1]) == pytest.approx(np.linalg.norm(across), abs=1e-9)
    bracelet = model.geom("bracelet_link_collision")
    end = data.geom("bracelet_link_collision").xpos + data.geom(
        "bracelet_link_collision").xmat.reshape(3, 3)[:, 2] * -bracelet.size[1]
    assert np.linalg.norm(end - ee.xpos) == pytest.approx(0.025 - 0.000475, abs=1e-4)
