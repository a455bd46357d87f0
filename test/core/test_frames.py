"""Task frames: construction per the paper's "Semantic Grounding", transforms, bad input."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tref6_ros.frames import (
    TaskFrame,
    continuous_quaternions,
    unit_quaternions,
)


def random_frame(seed: int) -> TaskFrame:
    rng = np.random.default_rng(seed)
    return TaskFrame(rng.uniform(-1, 1, 3), Rotation.random(random_state=seed).as_matrix())


# ---------------------------------------------------------------- construction per the paper


def test_frame_from_normal_and_interaction_worked_example():
    # normal +z (unnormalised), interaction point 1 m along +y and 0.5 m up from the origin.
    frame = TaskFrame.from_normal_and_interaction([1.0, 2.0, 3.0], [0.0, 0.0, 2.0],
                                                  [1.0, 3.0, 3.5])
    np.testing.assert_allclose(frame.rotation, np.eye(3), atol=1e-15)
    np.testing.assert_array_equal(frame.origin, [1.0, 2.0, 3.0])
    assert frame.frame_id == "base_link"


@pytest.mark.parametrize("seed", range(5))
def test_frame_axes_follow_the_paper(seed):
    rng = np.random.default_rng(seed)
    origin, normal = rng.normal(size=3), rng.normal(size=3)
    interaction = origin + rng.normal(size=3)
    frame = TaskFrame.from_normal_and_interaction(origin, normal, interaction)
    x, y, z = frame.rotation.T
    v = interaction - origin
    # z is the surface normal.
    np.testing.assert_allclose(z, normal / np.linalg.norm(normal), atol=1e-12)
    # The yz-plane holds z and v: x is orthogonal to both, and v points to +y.
    assert abs(x @ v) < 1e-12 and abs(x @ z) < 1e-12
    assert y @ v > 0.0
    # y = z cross x, right-handed orthonormal frame.
    np.testing.assert_allclose(y, np.cross(z, x), atol=1e-12)
    np.testing.assert_allclose(frame.rotation.T @ frame.rotation, np.eye(3), atol=1e-12)
    assert np.linalg.det(frame.rotation) == pytest.approx(1.0)
    # The interaction point, in the frame, has x = 0 and y = |v - (v.z) z| > 0.
    local = frame.to_local_positions(interaction)
    assert local[0] == pytest.approx(0.0, abs=1e-12)
    assert local[1] == pytest.approx(np.linalg.norm(v - (v @ z) * z))
    assert local[2] == pytest.approx(v @ z)


@pytest.mark.parametrize(
    ("normal", "interaction", "match"),
    [
        ([0.0, 0.0, 1.0], [0.0, 0.0, 0.7], "parallel"),
        ([0.0, 0.0, 1.0], [0.0, 0.0, -0.7], "parallel"),
        ([0.0, 0.0, 1.0], [1e-5, 0.0, 0.7], "parallel"),  # 0.0008 deg off the normal
        ([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], "normal has zero length"),
        ([0.0, 0.0, 1.0], [0.0, 0.0, 0.0], "zero length"),
        ([np.nan, 0.0, 1.0], [1.0, 0.0, 0.0], "NaN"),
        ([0.0, 0.0, 1.0], [1.0, np.inf, 0.0], "NaN or inf"),
        ([0.0, 1.0], [1.0, 0.0, 0.0], "shape"),
    ],
)
def test_degenerate_frames_raise(normal, interaction, match):
    with pytest.raises(ValueError, match=match):
        TaskFrame.from_normal_and_interaction([0.0, 0.0, 0.0], normal, interaction)


def test_nearly_parallel_but_resolvable_is_accepted():
    # 0.5 degree between normal and v is well above the 0.06 degree limit.
    angle = np.radians(0.5)
    frame = TaskFrame.from_normal_and_interaction(
        [0, 0, 0], [0, 0, 1], [np.sin(angle), 0.0, np.cos(angle)])
    np.testing.assert_allclose(frame.rotation[:, 1], [1.0, 0.0, 0.0], atol=1e-12)


@pytest.mark.parametrize(
    ("rotation", "match"),
    [
        (np.diag([1.0, 1.0, -1.0]), "proper rotation"),
        (np.eye(3) * 1.01, "proper rotation"),
        (np.eye(2), "shape"),
    ],
)
def test_bad_rotation_raises(rotation, match):
    with pytest.raises(ValueError, match=match):
        TaskFrame([0, 0, 0], rotation)


def test_bad_origin_raises():
    with pytest.raises(ValueError, match="NaN"):
        TaskFrame([0, np.nan, 0], np.eye(3))
    with pytest.raises(ValueError, match="shape"):
        TaskFrame([0, 0], np.eye(3))


# ------------------------------------------------------------------------------ transforms


def test_position_transforms_match_the_matrix_and_round_trip():
    frame = random_frame(1)
    points = np.random.default_rng(2).normal(size=(50, 3))
    local = frame.to_local_positions(points)
    homogeneous = np.c_[local, np.ones(50)] @ frame.as_matrix().T
    np.testing.assert_allclose(homogeneous[:, :3], points, atol=1e-14)
    np.testing.assert_allclose(frame.to_base_positions(local), points, atol=1e-14)
    np.testing.assert_allclose(frame.to_local_positions(points[7]), local[7], atol=1e-15)


def test_quaternion_transforms_compose_rotations_and_round_trip():
    frame = random_frame(3)
    quats = Rotation.random(40, random_state=4).as_quat()
    local = frame.to_local_quaternions(quats)
    np.testing.assert_allclose(
        frame.rotation @ Rotation.from_quat(local).as_matrix(),
        Rotation.from_quat(quats).as_matrix(), atol=1e-12)
    np.testing.assert_allclose(frame.to_base_quaternions(local), quats, atol=1e-14)
    np.testing.assert_allclose(frame.to_local_quaternions(quats[5]), local[5], atol=1e-15)


def test_quaternion_transform_keeps_sign_continuity():
    frame = random_frame(5)
    path = Rotation.from_rotvec(np.linspace(0, 5.0, 200)[:, None] * [0.3, -0.5, 0.8])
    quats = continuous_quaternions(path.as_quat())
    local = frame.to_local_quaternions(quats)
    assert np.min(np.einsum("ij,ij->i", local[1:], local[:-1])) > 0.99


def test_matrix_transforms_round_trip():
    frame = random_frame(6)
    pose = random_frame(7).as_matrix()
    np.testing.assert_allclose(frame.to_base_matrix(frame.to_local_matrix(pose)), pose,
                               atol=1e-14)


def test_pose_and_constructors_agree():
    frame = random_frame(8)
    position, quaternion = frame.pose()
    np.testing.assert_array_equal(position, frame.origin)
    np.testing.assert_allclose(Rotation.from_quat(quaternion).as_matrix(), frame.rotation,
                               atol=1e-14)
    again = TaskFrame.from_pose(position, quaternion)
    np.testing.assert_allclose(again.as_matrix(), frame.as_matrix(), atol=1e-14)
    np.testing.assert_array_equal(TaskFrame.from_matrix(frame.as_matrix()).rotation,
                                  frame.rotation)
    with pytest.raises(ValueError, match="homogeneous"):
        TaskFrame.from_matrix(np.ones((4, 4)))


def test_frame_arrays_are_read_only():
    frame = random_frame(9)
    with pytest.raises(ValueError):
        frame.origin[0] = 1.0


def test_dict_round_trip_is_exact():
    frame = random_frame(10)
    again = TaskFrame.from_dict(frame.to_dict())
    np.testing.assert_array_equal(again.as_matrix(), frame.as_matrix())
    assert again.frame_id == frame.frame_id
    with pytest.raises(ValueError, match="not a TaskFrame"):
        TaskFrame.from_dict({"origin": [0, 0, 0]})


# ---------------------------------------------------------------------------- quaternions


def test_unit_quaternions_normalises_fixable_and_rejects_zero():
    np.testing.assert_allclose(unit_quaternions([0.0, 0.0, 0.0, 3.0]), [0, 0, 0, 1])
    with pytest.raises(ValueError, match="zero-norm quaternion.*index \\[1\\]"):
        unit_quaternions([[0, 0, 0, 1], [0, 0, 0, 0]])
    with pytest.raises(ValueError, match="NaN"):
        unit_quaternions([0, 0, np.nan, 1])
    with pytest.raises(ValueError, match="shape"):
        unit_quaternions([0, 0, 1])


def test_continuous_quaternions_flips_the_far_hemisphere():
    q = np.array([[0, 0, 0, 1.0], [0, 0, 0.1, -0.995], [0, 0, -0.2, 0.98]])
    fixed = continuous_quaternions(q)
    np.testing.assert_array_equal(fixed[0], q[0])
    np.testing.assert_array_equal(fixed[1], -q[1])
    np.testing.assert_array_equal(fixed[2], q[2])
