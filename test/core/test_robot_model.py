"""Gen3 model: URDF facts, forward kinematics, DH cross-check, tool offset and camera frames."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tref6_ros.robot import EE_FRAME, TOOL_FRAME, Gen3, load_robot_config
from tref6_ros.robot.dh import dh_fk


@pytest.fixture(scope="module")
def gen3():
    return Gen3()


def rotation_angle(a, b):
    """Angle (rad) between two rotation matrices."""
    return float(np.linalg.norm(Rotation.from_matrix(a.T @ b).as_rotvec()))


def test_joints_and_limits_come_from_the_urdf(gen3):
    lim = gen3.limits
    assert gen3.joint_names == tuple(f"joint_{i}" for i in range(1, 8))
    assert gen3.model.nq == 11 and gen3.model.nv == 7
    assert lim.continuous.tolist() == [True, False, True, False, True, False, True]
    np.testing.assert_allclose(lim.upper[[1, 3, 5]], [2.24, 2.57, 2.09])
    np.testing.assert_allclose(lim.lower[[1, 3, 5]], [-2.24, -2.57, -2.09])
    assert np.all(np.isinf(lim.upper[[0, 2, 4, 6]]))
    np.testing.assert_allclose(lim.velocity, [1.3963] * 4 + [1.2218] * 3)
    np.testing.assert_allclose(lim.effort, [39] * 4 + [9] * 3)
    for link in (
        "base_link",
        "shoulder_link",
        "half_arm_1_link",
        "half_arm_2_link",
        "forearm_link",
        "spherical_wrist_1_link",
        "spherical_wrist_2_link",
        "bracelet_link",
        "end_effector_link",
        "camera_link",
        "camera_color_frame",
        "camera_depth_frame",
        "camera_color_optical_frame",
    ):
        assert link in gen3.frame_names


def test_fk_at_zero(gen3):
    pose = gen3.fk(np.zeros(7))
    np.testing.assert_allclose(pose[:3, 3], [0.0, -0.02486, 1.18738], atol=2e-5)
    assert rotation_angle(pose[:3, :3], np.eye(3)) < 1e-9


def test_fk_at_reference_home(gen3):
    pose = gen3.fk([0.0, 0.26, 3.14, -2.27, 0.0, 0.96, 1.57])
    np.testing.assert_allclose(pose[:3, 3], [0.4561, 0.0020, 0.4342], atol=1e-4)


def test_named_home_points_the_tool_forward(gen3):
    pose = gen3.fk(gen3.named_pose("home"))
    np.testing.assert_allclose(pose[:3, 2], [1.0, 0.0, 0.0], atol=2e-3)


def test_fk_agrees_with_the_dh_table(gen3):
    rng = np.random.default_rng(7)
    for _ in range(100):
        q = gen3.random_configuration(rng)
        urdf, dh = gen3.fk(q), dh_fk(q)
        assert np.linalg.norm(urdf[:3, 3] - dh[:3, 3]) < 5e-4
        assert rotation_angle(urdf[:3, :3], dh[:3, :3]) < 1e-4


def test_fk_vectorised_matches_single(gen3):
    rng = np.random.default_rng(3)
    qs = np.array([gen3.random_configuration(rng) for _ in range(5)])
    many = gen3.fk(qs, "forearm_link")
    assert many.shape == (5, 4, 4)
    for q, pose in zip(qs, many, strict=True):
        np.testing.assert_allclose(gen3.fk(q, "forearm_link"), pose)


def test_pinocchio_conversion_round_trip(gen3):
    q = np.array([4.0, 1.0, -3.5, -2.0, 0.5, 1.5, 7.0])
    back = gen3.from_pinocchio(gen3.to_pinocchio(q))
    wrapped = np.where(gen3.continuous, np.angle(np.exp(1j * q)), q)
    np.testing.assert_allclose(back, wrapped, atol=1e-12)
    # continuous joints are 2 pi periodic, revolute ones are not
    np.testing.assert_allclose(gen3.fk(q), gen3.fk(q + 2 * np.pi * gen3.continuous), atol=1e-12)


def test_jacobian_matches_finite_differences(gen3):
    q = np.array([0.3, 0.5, -1.0, -1.2, 0.7, 0.9, -0.4])
    jac = gen3.jacobian(q, local=False)
    eps = 1e-6
    for j in range(7):
        dq = np.zeros(7)
        dq[j] = eps
        plus, minus = gen3.fk(q + dq), gen3.fk(q - dq)
        np.testing.assert_allclose(jac[:3, j], (plus[:3, 3] - minus[:3, 3]) / (2 * eps), atol=1e-6)
        omega = Rotation.from_matrix(plus[:3, :3] @ minus[:3, :3].T).as_rotvec() / (2 * eps)
        np.testing.assert_allclose(jac[3:, j], omega, atol=1e-6)


def test_tool_offset_from_matrix_and_xyz_quat(gen3):
    offset = np.eye(4)
    offset[:3, :3] = Rotation.from_euler("z", 30, degrees=True).as_matrix()
    offset[:3, 3] = [0.01, 0.0, 0.15]
    quat = Rotation.from_matrix(offset[:3, :3]).as_quat()
    q = gen3.named_pose("home")
    for spec in (offset, np.concatenate([offset[:3, 3], quat])):
        tooled = Gen3(tool_offset=spec)
        np.testing.assert_allclose(
            tooled.fk(q, TOOL_FRAME), tooled.fk(q, EE_FRAME) @ offset, atol=1e-12
        )
    # without an offset (config default: identity) the tool frame is end_effector_link
    np.testing.assert_allclose(load_robot_config().tool_offset, np.eye(4))
    np.testing.assert_allclose(gen3.fk(q, TOOL_FRAME), gen3.fk(q), atol=1e-12)


def test_bad_tool_offsets_are_rejected():
    with pytest.raises(ValueError, match="not unit"):
        Gen3(tool_offset=[0, 0, 0.1, 0, 0, 0, 2.0])
    with pytest.raises(ValueError, match="rotation"):
        Gen3(tool_offset=np.diag([1.0, 1.0, -1.0, 1.0]))
    with pytest.raises(ValueError, match="4x4"):
        Gen3(tool_offset=[0.0, 0.1])


def test_camera_frames_follow_the_mounting(gen3):
    q = np.array([0.2, 0.4, 2.9, -2.0, 0.3, 0.8, 1.2])
    ee = gen3.fk(q)
    cam = np.linalg.inv(ee) @ gen3.fk(q, "camera_link")
    np.testing.assert_allclose(cam[:3, 3], [0.0, 0.05639, -0.00305], atol=1e-12)
    np.testing.assert_allclose(cam[:3, :3], Rotation.from_euler("z", np.pi).as_matrix(), atol=1e-12)
    color = gen3.fk(q, "camera_color_frame")
    np.testing.assert_allclose(color, gen3.fk(q, "camera_link"), atol=1e-12)
    depth = np.linalg.inv(gen3.fk(q, "camera_link")) @ gen3.fk(q, "camera_depth_frame")
    np.testing.assert_allclose(depth[:3, 3], [-0.0195, -0.005, 0.0], atol=1e-12)
    # the optical axis (z) looks along the tool axis, out of the gripper
    optical = gen3.fk(q, "camera_color_optical_frame")
    np.testing.assert_allclose(optical[:3, 2], ee[:3, 2], atol=1e-12)


def test_bad_inputs_name_the_problem(gen3):
    with pytest.raises(ValueError, match="unknown frame 'gripper'"):
        gen3.fk(np.zeros(7), "gripper")
    with pytest.raises(ValueError, match="non-finite value at joint_3"):
        gen3.fk([0, 0, np.nan, 0, 0, 0, 0])
    with pytest.raises(ValueError, match="expected shape"):
        gen3.fk(np.zeros(6))
    with pytest.raises(ValueError, match="URDF not found"):
        Gen3(urdf_path="/nonexistent/gen3.urdf")
    with pytest.raises(ValueError, match="unknown named pose"):
        gen3.named_pose("park")


def test_robot_config_is_read_and_checked(tmp_path):
    config = load_robot_config()
    assert config.urdf.name == "gen3_7dof.urdf" and config.urdf.is_file()
    assert config.timing.velocity_fraction == 0.8
    broken = tmp_path / "robot.yaml"
    broken.write_text(
        "urdf: gen3_7dof.urdf\ntool_offset: {xyz: [0, 0, 0], quat_xyzw: [0, 0, 0, 1]}\n"
    )
    with pytest.raises(ValueError, match="malformed robot config"):
        load_robot_config(broken)
