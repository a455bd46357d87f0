"""Camera model, depth encodings and camera mountings."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
import yaml
from scipy.spatial.transform import Rotation

from tref6_ros.config import config_file
from tref6_ros.perception import depth as dep
from tref6_ros.perception.camera import (
    KINOVA_WRIST_COLOR,
    KINOVA_WRIST_DEPTH,
    REALSENSE_D435,
    PinholeCamera,
)
from tref6_ros.perception.mounting import (
    T_EE_CAMERA_LINK,
    fixed_camera,
    fixed_camera_from_dict,
    look_at,
    transform_from_xyz_quat,
    wrist_camera,
    wrist_camera_at_joints,
    wrist_camera_pose,
)

PLUMB_BOB = np.array([0.12, -0.25, 0.0012, -0.0008, 0.09])
RATIONAL = np.array([0.3, -0.1, 0.001, 0.0005, 0.02, 0.25, -0.05, 0.01])


def _pose() -> np.ndarray:
    return look_at([0.1, 0.3, 0.8], [0.55, -0.05, 0.1])


def _points(rng: np.random.Generator, cam: PinholeCamera, n: int = 50) -> np.ndarray:
    """Points in front of ``cam`` spread over most of its field of view."""
    xy = rng.uniform(-0.45, 0.45, size=(n, 2))
    z = rng.uniform(0.4, 2.0, size=n)
    pc = np.column_stack([xy[:, 0] * z, xy[:, 1] * z * 0.75, z])
    return cam.to_base(pc)


def _cv2_project(cam: PinholeCamera, points_base: np.ndarray, D) -> np.ndarray:
    T = cam.T_camera_base
    rvec, _ = cv2.Rodrigues(T[:3, :3])
    uv, _ = cv2.projectPoints(points_base.reshape(-1, 1, 3), rvec, T[:3, 3], cam.K, D)
    return uv.reshape(-1, 2)


@pytest.mark.parametrize("D", [None, PLUMB_BOB, RATIONAL], ids=["pinhole", "plumb_bob", "rational"])
def test_project_matches_opencv_and_round_trips(D):
    cam = PinholeCamera(REALSENSE_D435.K, 640, 480, _pose(), D=D)
    p = _points(np.random.default_rng(1), cam)
    uv, z = cam.project(p)
    expected = _cv2_project(cam, p, np.zeros(5) if D is None else D)
    np.testing.assert_allclose(uv, expected, atol=1e-6)
    np.testing.assert_allclose(z, cam.to_camera(p)[:, 2], atol=1e-12)
    back = cam.backproject(uv, z)
    np.testing.assert_allclose(back, p, atol=1e-7)


def test_distortion_moves_points_and_undistort_inverts_it():
    ideal = PinholeCamera(REALSENSE_D435.K, 640, 480, _pose())
    bent = PinholeCamera(REALSENSE_D435.K, 640, 480, _pose(), D=PLUMB_BOB)
    corner = ideal.backproject(np.array([[20.0, 20.0]]), 1.0)
    uv_ideal, _ = ideal.project(corner)
    uv_bent, _ = bent.project(corner)
    assert np.linalg.norm(uv_bent - uv_ideal) > 5.0  # k1 = 0.12 pushes the corner outwards
    und = cv2.undistortPoints(uv_bent.reshape(-1, 1, 2), bent.K, PLUMB_BOB, P=bent.K)
    np.testing.assert_allclose(und.reshape(-1, 2), uv_ideal, atol=0.05)


def test_points_behind_camera_are_not_projected():
    cam = REALSENSE_D435.at(np.eye(4))
    uv, z = cam.project(np.array([[0.1, 0.0, 1.0], [0.1, 0.0, -1.0], [0.0, 0.0, 0.0]]))
    assert np.all(np.isfinite(uv[0])) and np.all(np.isnan(uv[1:]))
    np.testing.assert_allclose(z, [1.0, -1.0, 0.0])
    assert cam.in_image(uv).tolist() == [True, False, False]
    np.testing.assert_allclose(uv[0], [386 * 0.1 + 323, 235])


def test_from_camera_info_and_back():
    k = [600.0, 0.0, 320.5, 0.0, 601.0, 240.5, 0.0, 0.0, 1.0]
    T = _pose()
    cam = PinholeCamera.from_camera_info(k, [0.0] * 5, 640, 480, "cam_optical", T)
    assert not cam.has_distortion and cam.frame_id == "cam_optical"
    assert (cam.fx, cam.fy, cam.cx, cam.cy) == (600.0, 601.0, 320.5, 240.5)
    np.testing.assert_allclose(cam.T_base_camera, T)
    bent = PinholeCamera.from_camera_info(k, PLUMB_BOB, 640, 480, "c", T, "plumb_bob")
    np.testing.assert_allclose(bent.D, PLUMB_BOB)
    info = bent.to_camera_info()
    assert info["distortion_model"] == "plumb_bob" and info["k"] == k
    assert info["p"][:3] == k[:3] and info["p"][3] == 0.0
    again = PinholeCamera.from_camera_info(
        info["k"], info["d"], info["width"], info["height"], info["frame_id"], T
    )
    p = _points(np.random.default_rng(2), again, 5)
    np.testing.assert_allclose(again.project(p)[0], bent.project(p)[0])
    # Zero coefficients under another model's name are an ideal pinhole.
    assert not PinholeCamera.from_camera_info(k, [0] * 5, 64, 48, "c", T, "").has_distortion


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"d": [0.1, 0.0, 0.0]}, "expects"),
        ({"d": [0.1] * 5, "distortion_model": "equidistant"}, "unsupported distortion_model"),
        ({"k": [0.0] * 9}, "focal lengths"),
        ({"k": [1.0, 2.0]}, "K must be 3x3"),
        ({"width": 0}, "image size"),
        ({"T_base_camera": np.ones((4, 4))}, "rotation"),
        ({"d": [np.nan] * 5}, "non-finite"),
    ],
)
def test_bad_camera_info_is_a_clear_error(kwargs, match):
    args = {
        "k": [600.0, 0.0, 320.0, 0.0, 600.0, 240.0, 0.0, 0.0, 1.0],
        "d": [],
        "width": 640,
        "height": 480,
        "frame_id": "c",
        "T_base_camera": np.eye(4),
        "distortion_model": "plumb_bob",
    }
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        PinholeCamera.from_camera_info(**args)


def test_depth_to_points_of_a_plane():
    T = _pose()
    cam = REALSENSE_D435.at(T).resized(160, 120)
    depth = np.full((120, 160), 1.25, dtype=np.float32)
    depth[10:20, 30:40] = np.nan
    depth[0, 0] = 0.0
    pts_cam = cam.depth_to_points(depth, frame="camera")
    assert pts_cam.shape == (120, 160, 3)
    assert np.isnan(pts_cam[15, 35]).all() and np.isnan(pts_cam[0, 0]).all()
    np.testing.assert_allclose(
        pts_cam[50, 60],
        [(60 - cam.cx) / cam.fx * 1.25, (50 - cam.cy) / cam.fy * 1.25, 1.25],
        atol=1e-6,
    )
    pts = cam.depth_to_points(depth)
    np.testing.assert_allclose(pts[50, 60], cam.to_base(pts_cam[50, 60])[0], atol=1e-9)
    mask = np.zeros_like(depth, dtype=bool)
    mask[5:25, 25:45] = True  # 400 pixels, 100 of them without depth
    masked = cam.depth_to_points(depth, mask)
    assert masked.shape == (300, 3)
    # All points lie on the plane z = 1.25 of the optical frame.
    np.testing.assert_allclose(cam.to_camera(masked)[:, 2], 1.25, atol=1e-9)
    with pytest.raises(ValueError, match="to_metres"):
        cam.depth_to_points(np.zeros((120, 160), np.uint16))
    with pytest.raises(ValueError, match="depth image is"):
        cam.depth_to_points(np.zeros((10, 10), np.float32))


def test_resized_camera_sees_the_same_point_at_scaled_pixels():
    cam = KINOVA_WRIST_COLOR.at(_pose())
    half = cam.resized(320, 240)
    p = _points(np.random.default_rng(4), cam, 10)
    uv, _ = cam.project(p)
    uv_half, _ = half.project(p)
    np.testing.assert_allclose(uv_half, (uv + 0.5) / 2 - 0.5, atol=1e-9)


def test_presets_hold_the_documented_calibrations():
    assert (KINOVA_WRIST_COLOR.fx, KINOVA_WRIST_COLOR.fy) == (653.68, 651.86)
    assert (KINOVA_WRIST_COLOR.cx, KINOVA_WRIST_COLOR.cy) == (311.75, 232.40)
    assert (KINOVA_WRIST_DEPTH.width, KINOVA_WRIST_DEPTH.height, KINOVA_WRIST_DEPTH.fx) == (
        480,
        270,
        360.01,
    )
    assert (REALSENSE_D435.fx, REALSENSE_D435.cx, REALSENSE_D435.cy) == (386.0, 323.0, 235.0)


# ---------------------------------------------------------------------- depth encodings


def test_16uc1_round_trip_with_missing_readings():
    mm = np.array([[0, 1, 1000], [1234, 65535, 0]], dtype=np.uint16)
    m = dep.depth_from_16uc1(mm)
    assert m.dtype == np.float32
    assert np.isnan(m[0, 0]) and np.isnan(m[1, 2])
    np.testing.assert_allclose(
        m[[0, 0, 1, 1], [1, 2, 0, 1]], [0.001, 1.0, 1.234, 65.535], rtol=1e-6
    )
    np.testing.assert_array_equal(dep.depth_to_16uc1(m), mm)
    metres = np.array([[np.nan, 0.0, 1.0004, 1.0006], [np.inf, 70.0, 0.0004, 2.5]], np.float32)
    np.testing.assert_array_equal(dep.depth_to_16uc1(metres), [[0, 0, 1000, 1001], [0, 0, 0, 2500]])


def test_32fc1_and_dispatch():
    raw = np.array([[0.0, np.inf, 1.5], [np.nan, -1.0, 0.25]], np.float64)
    m = dep.depth_from_32fc1(raw)
    assert m.dtype == np.float32
    np.testing.assert_array_equal(np.isnan(m), [[True, True, False], [True, True, False]])
    np.testing.assert_allclose(dep.to_metres(np.array([[1500]], np.uint16)), [[1.5]])
    np.testing.assert_allclose(dep.decode_depth(dep.encode_depth(m, "16UC1"), "16UC1")[0, 2], 1.5)
    np.testing.assert_array_equal(np.isnan(dep.encode_depth(m, "32FC1")), np.isnan(m))


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: dep.depth_from_16uc1(np.zeros((2, 2), np.float32)), "uint16"),
        (lambda: dep.depth_to_16uc1(np.array([[-0.5, 1.0]])), "negative"),
        (lambda: dep.depth_to_16uc1(np.zeros((2, 2), np.uint16)), "floating"),
        (lambda: dep.to_metres(np.zeros((2, 2), np.int32)), "uint16 millimetres"),
        (lambda: dep.decode_depth(np.zeros((2, 2), np.uint16), "8UC1"), "unsupported"),
        (lambda: dep.depth_from_32fc1(np.zeros(4, np.float32)), "2-D"),
    ],
)
def test_bad_depth_is_a_clear_error(call, match):
    with pytest.raises(ValueError, match=match):
        call()


# ---------------------------------------------------------------------- mountings


def _ee_at_zero() -> np.ndarray:
    """end_effector_link at q = 0, from kinova-gen3.md: (0, -0.02486, 1.18738), R = I."""
    T = np.eye(4)
    T[:3, 3] = [0.0, -0.02486, 1.18738]
    return T


def test_wrist_mounting_composition():
    np.testing.assert_allclose(T_EE_CAMERA_LINK[:3, 3], [0.0, 0.05639, -0.00305])
    # rpy (pi, pi, 0) is a half turn about z: the camera keeps looking along the tool axis.
    np.testing.assert_allclose(T_EE_CAMERA_LINK[:3, :3], np.diag([-1.0, -1.0, 1.0]), atol=1e-12)
    T = wrist_camera_pose(_ee_at_zero())
    np.testing.assert_allclose(T[:3, 3], [0.0, -0.02486 + 0.05639, 1.18738 - 0.00305], atol=1e-12)
    np.testing.assert_allclose(T[:3, :3], np.diag([-1.0, -1.0, 1.0]), atol=1e-12)
    # camera_depth_frame is (-0.0195, -0.005, 0) in camera_link, whose x and y are flipped.
    Td = wrist_camera_pose(_ee_at_zero(), stream="depth")
    np.testing.assert_allclose(Td[:3, 3], [0.0195, 0.03153 + 0.005, 1.18433], atol=1e-12)
    cam = wrist_camera(_ee_at_zero())
    assert cam.frame_id == "camera_color_frame" and cam.width == 640 and cam.fx == 653.68
    # Straight up along the tool axis, 1 m away: the principal point.
    uv, z = cam.project(T[:3, 3] + [0.0, 0.0, 1.0])
    np.testing.assert_allclose(uv[0], [cam.cx, cam.cy], atol=1e-9)
    np.testing.assert_allclose(z, [1.0])
    # A rotated arm: the camera pose follows the flange rigidly.
    T_ee = transform_from_xyz_quat(
        [0.4, 0.1, 0.5], Rotation.from_euler("xyz", [2.8, 0.3, -0.4]).as_quat()
    )
    np.testing.assert_allclose(wrist_camera_pose(T_ee), T_ee @ T_EE_CAMERA_LINK, atol=1e-12)
    with pytest.raises(ValueError, match="stream"):
        wrist_camera_pose(_ee_at_zero(), stream="ir")


def test_wrist_camera_from_joints_uses_forward_kinematics():
    robot = pytest.importorskip("tref6_ros.robot")
    gen3 = robot.Gen3()
    for q in (np.zeros(7), gen3.named_pose("home")):
        cam = wrist_camera_at_joints(q, gen3)
        np.testing.assert_allclose(cam.T_base_camera, gen3.fk(q) @ T_EE_CAMERA_LINK, atol=1e-12)
        # The robot model's URDF carries the same camera frames.
        np.testing.assert_allclose(cam.T_base_camera, gen3.fk(q, "camera_color_frame"), atol=1e-9)
        depth = wrist_camera_pose(gen3.fk(q), stream="depth")
        np.testing.assert_allclose(depth, gen3.fk(q, "camera_depth_frame"), atol=1e-9)
    np.testing.assert_allclose(
        wrist_camera_at_joints(np.zeros(7)).position, [0.0, 0.03153, 1.18433], atol=1e-4
    )


def test_look_at_builds_an_optical_frame():
    eye, target = np.array([0.0, 0.2, 0.8]), np.array([0.5, 0.0, 0.1])
    T = look_at(eye, target)
    cam = REALSENSE_D435.at(T)
    uv, z = cam.project(np.vstack([target, target + [0.0, 0.0, 0.1], target + [0.0, -0.1, 0.0]]))
    np.testing.assert_allclose(uv[0], [cam.cx, cam.cy], atol=1e-9)
    np.testing.assert_allclose(z[0], np.linalg.norm(target - eye))
    assert uv[1, 1] < cam.cy  # world up is image up
    assert uv[2, 0] > cam.cx  # -y (the arm's right) is image right when looking along +x
    with pytest.raises(ValueError, match="parallel"):
        look_at([0, 0, 1], [0, 0, 0])


def test_fixed_camera_from_config():
    cam = fixed_camera()
    with open(config_file("cameras.yaml")) as f:
        spec = yaml.safe_load(f)["fixed"]["cameras"]["realsense_front"]
    assert cam.frame_id == "camera_color_optical_frame" and (cam.width, cam.height) == (640, 480)
    np.testing.assert_allclose(cam.position, spec["xyz"])
    # The stored quaternion is the look-at written beside it in the file.
    np.testing.assert_allclose(
        cam.T_base_camera, look_at(spec["xyz"], [0.52, 0.0, 0.10]), atol=1e-5
    )
    same = fixed_camera_from_dict({"look_at": {"eye": spec["xyz"], "target": [0.52, 0.0, 0.10]}})
    np.testing.assert_allclose(same.T_base_camera, cam.T_base_camera, atol=1e-5)
    custom = fixed_camera_from_dict(
        {
            "intrinsics": {"fx": 500, "fy": 501, "cx": 300, "cy": 200, "width": 600, "height": 400},
            "xyz": [0, 0, 1],
            "quat_xyzw": [1, 0, 0, 0],
            "frame_id": "ext",
        }
    )
    assert (custom.fy, custom.width, custom.frame_id) == (501.0, 600, "ext")
    with pytest.raises(ValueError, match="needs 'xyz'"):
        fixed_camera_from_dict({"intrinsics": "REALSENSE_D435"})
    with pytest.raises(ValueError, match="unknown intrinsics preset"):
        fixed_camera_from_dict({"intrinsics": "NOPE", "xyz": [0, 0, 1], "quat_xyzw": [0, 0, 0, 1]})
    with pytest.raises(ValueError, match="unit quaternion"):
        fixed_camera_from_dict({"xyz": [0, 0, 1], "quat_xyzw": [0, 0, 0, 2]})
    with pytest.raises(ValueError, match="no fixed camera"):
        fixed_camera("missing")
