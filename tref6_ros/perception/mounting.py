"""Where the camera is: the Gen3 wrist camera (from the arm's pose) or a fixed external camera.

Wrist camera (Kinova vision module)
-----------------------------------
``end_effector_link -> camera_link`` is xyz (0, 0.05639, -0.00305), rpy (pi, pi, 0) (URDF
fixed-axis roll-pitch-yaw); ``camera_link -> camera_color_frame`` is the identity and
``camera_link -> camera_depth_frame`` is xyz (-0.0195, -0.005, 0).

``camera_color_frame`` is already an optical frame (z forward, x right, y down), so the
optical rotation on top of it is the identity (:data:`T_COLOR_FRAME_OPTICAL`): the driver
stamps the colour images with ``camera_color_frame`` and ``image_geometry`` reads them as
optical; rpy (pi, pi, 0) is a half turn about z, which keeps the camera's z on the tool axis,
the direction the wrist camera looks; and the colour-to-depth baseline lies along x, as in
an optical frame. Adding the body-to-optical rotation of REP 103 (rpy -pi/2, 0, -pi/2)
would make the camera look sideways, out of the wrist.

Fixed camera
------------
A static transform from ``config/cameras.yaml``: either ``xyz`` + ``quat_xyzw`` of the
*optical* frame in ``base_link``, or ``look_at`` (eye, target, up) which builds the same
thing; see that file.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from tref6_ros.config import config_file, load_yaml
from tref6_ros.perception import camera as _camera
from tref6_ros.perception.camera import KINOVA_WRIST_COLOR, Intrinsics, PinholeCamera

__all__ = [
    "EE_TO_CAMERA_LINK_RPY",
    "EE_TO_CAMERA_LINK_XYZ",
    "T_CAMERA_LINK_COLOR",
    "T_CAMERA_LINK_DEPTH",
    "T_COLOR_FRAME_OPTICAL",
    "T_EE_CAMERA_LINK",
    "Mounting",
    "camera_mounting",
    "config_file",
    "fixed_camera",
    "fixed_camera_from_dict",
    "look_at",
    "transform_from_xyz_quat",
    "transform_from_xyz_rpy",
    "wrist_camera",
    "wrist_camera_at_joints",
    "wrist_camera_pose",
]

#: ``end_effector_link -> camera_link`` translation (m), from Kinova's description.
EE_TO_CAMERA_LINK_XYZ = (0.0, 0.05639, -0.00305)
#: ``end_effector_link -> camera_link`` rotation, URDF rpy (rad).
EE_TO_CAMERA_LINK_RPY = (np.pi, np.pi, 0.0)


def transform_from_xyz_rpy(
    xyz: np.ndarray | list[float], rpy: np.ndarray | list[float]
) -> np.ndarray:
    """4x4 transform from a URDF origin (translation, fixed-axis roll-pitch-yaw)."""
    xyz = np.asarray(xyz, dtype=np.float64)
    rpy = np.asarray(rpy, dtype=np.float64)
    if xyz.shape != (3,) or rpy.shape != (3,):
        raise ValueError(f"xyz and rpy need 3 values each, got {xyz.shape} and {rpy.shape}")
    T = np.eye(4)
    T[:3, :3] = Rotation.from_euler("xyz", rpy).as_matrix()
    T[:3, 3] = xyz
    return T


def transform_from_xyz_quat(
    xyz: np.ndarray | list[float], quat_xyzw: np.ndarray | list[float]
) -> np.ndarray:
    """4x4 transform from a translation and a unit quaternion in ROS order (x, y, z, w)."""
    xyz = np.asarray(xyz, dtype=np.float64)
    q = np.asarray(quat_xyzw, dtype=np.float64)
    if xyz.shape != (3,) or q.shape != (4,):
        raise ValueError(f"need xyz (3) and quat_xyzw (4), got {xyz.shape} and {q.shape}")
    n = np.linalg.norm(q)
    if not np.isfinite(n) or abs(n - 1.0) > 1e-3:
        raise ValueError(f"quat_xyzw must be a unit quaternion (x, y, z, w), norm is {n}")
    T = np.eye(4)
    T[:3, :3] = Rotation.from_quat(q / n).as_matrix()
    T[:3, 3] = xyz
    return T


#: ``end_effector_link -> camera_link``.
T_EE_CAMERA_LINK = transform_from_xyz_rpy(EE_TO_CAMERA_LINK_XYZ, EE_TO_CAMERA_LINK_RPY)
#: ``camera_link -> camera_color_frame`` (identity).
T_CAMERA_LINK_COLOR = np.eye(4)
#: ``camera_link -> camera_depth_frame``.
T_CAMERA_LINK_DEPTH = transform_from_xyz_rpy((-0.0195, -0.005, 0.0), (0.0, 0.0, 0.0))
#: ``camera_color_frame -> optical``: identity, the Kinova colour frame is optical (see above).
T_COLOR_FRAME_OPTICAL = np.eye(4)


def look_at(
    eye: np.ndarray | list[float],
    target: np.ndarray | list[float],
    up: np.ndarray | list[float] = (0.0, 0.0, 1.0),
) -> np.ndarray:
    """Pose of an optical frame at ``eye`` looking at ``target`` (z forward, x right, y down).

    ``up`` is the world direction that appears up in the image (-y of the optical frame).
    """
    eye = np.asarray(eye, dtype=np.float64)
    target = np.asarray(target, dtype=np.float64)
    up = np.asarray(up, dtype=np.float64)
    if eye.shape != (3,) or target.shape != (3,) or up.shape != (3,):
        raise ValueError("eye, target and up must be 3-vectors")
    z = target - eye
    if np.linalg.norm(z) < 1e-9:
        raise ValueError("look_at: eye and target coincide")
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    if np.linalg.norm(x) < 1e-6:
        raise ValueError("look_at: viewing direction is parallel to 'up'; choose another up")
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, y, z])
    T[:3, 3] = eye
    return T


def _check_pose(T: np.ndarray, name: str) -> np.ndarray:
    T = np.asarray(T, dtype=np.float64)
    if T.shape != (4, 4):
        raise ValueError(f"{name} must be a 4x4 matrix, got shape {T.shape}")
    if not np.all(np.isfinite(T)):
        raise ValueError(f"{name} contains non-finite values")
    return T


def wrist_camera_pose(
    T_base_ee: np.ndarray, stream: str = "color", T_ee_camera_link: np.ndarray | None = None
) -> np.ndarray:
    """Pose of the wrist camera's optical frame in ``base_link`` from ``end_effector_link``'s.

    Parameters
    ----------
    T_base_ee
        4x4 pose of ``end_effector_link`` in ``base_link`` (the arm's forward kinematics).
    stream
        ``"color"`` (``camera_color_frame``) or ``"depth"`` (``camera_depth_frame``).
    T_ee_camera_link
        Override of the mounting (e.g. a hand-eye calibration); Kinova's by default.
    """
    T_base_ee = _check_pose(T_base_ee, "T_base_ee")
    mount = (
        T_EE_CAMERA_LINK
        if T_ee_camera_link is None
        else _check_pose(T_ee_camera_link, "T_ee_camera_link")
    )
    if stream == "color":
        link_to_stream = T_CAMERA_LINK_COLOR
    elif stream == "depth":
        link_to_stream = T_CAMERA_LINK_DEPTH
    else:
        raise ValueError(f"stream must be 'color' or 'depth', got {stream!r}")
    return T_base_ee @ mount @ link_to_stream @ T_COLOR_FRAME_OPTICAL


def wrist_camera(
    T_base_ee: np.ndarray,
    intrinsics: Intrinsics = KINOVA_WRIST_COLOR,
    stream: str = "color",
    T_ee_camera_link: np.ndarray | None = None,
) -> PinholeCamera:
    """The Gen3 wrist camera at the arm pose ``T_base_ee`` (see :func:`wrist_camera_pose`)."""
    frame_id = "camera_color_frame" if stream == "color" else "camera_depth_frame"
    return intrinsics.at(wrist_camera_pose(T_base_ee, stream, T_ee_camera_link), frame_id)


def wrist_camera_at_joints(
    q: np.ndarray | list[float],
    robot: object | None = None,
    intrinsics: Intrinsics = KINOVA_WRIST_COLOR,
    stream: str = "color",
) -> PinholeCamera:
    """The wrist camera at joint positions ``q`` via ``tref6_ros.robot.Gen3().fk``.

    ``robot`` is any object with ``fk(q, frame="end_effector_link") -> 4x4``; by default a
    ``tref6_ros.robot.Gen3`` (imported here, so that this module does not need it).
    """
    if robot is None:
        from tref6_ros.robot import Gen3  # imported here: the robot package is optional

        robot = Gen3()
    T = np.asarray(robot.fk(np.asarray(q, dtype=np.float64), frame="end_effector_link"))
    return wrist_camera(T, intrinsics, stream)


@dataclass(frozen=True)
class Mounting:
    """Where a camera's images are taken from: the optical frame's pose and the frame it names.

    ``frame_id`` is the optical frame the mounting expects the images to be stamped with and
    ``source`` says where the pose comes from (for messages).
    """

    T_base_camera: np.ndarray
    frame_id: str
    source: str

    def frame_note(self, frame_id: str) -> str:
        """A note when images stamped ``frame_id`` name another frame ('' when they agree)."""
        if not frame_id or frame_id == self.frame_id:
            return ""
        return (f"camera_info frame {frame_id!r} differs from {self.frame_id!r} of {self.source}: "
                f"using the pose of {self.source} for these images")


def camera_mounting(
    mount: str, *, camera_name: str = "", q: np.ndarray | None = None, robot: object | None = None
) -> Mounting:
    """The colour camera's :class:`Mounting`: ``"fixed"`` or ``"wrist"``.

    ``fixed``: the pose of ``camera_name`` in config/cameras.yaml ('' = its default).
    ``wrist``: forward kinematics of the arm's joint positions ``q`` (rad) through ``robot``
    (an object with ``fk(q, frame)``; ``tref6_ros.robot.Gen3`` by default) and Kinova's
    mounting of the colour stream.

    Raises
    ------
    ValueError
        On another ``mount``, or a wrist camera without joint positions.
    """
    if mount == "fixed":
        configured = fixed_camera(camera_name or None)
        return Mounting(configured.T_base_camera, configured.frame_id,
                        f"config/cameras.yaml camera {camera_name or '(default)'!r}")
    if mount != "wrist":
        raise ValueError(f"camera_mount must be 'fixed' or 'wrist', got {mount!r}")
    if q is None:
        raise ValueError("wrist camera: no joint state for this image")
    if robot is None:
        from tref6_ros.robot import Gen3  # imported here: the robot package is optional

        robot = Gen3()
    T_base_camera = wrist_camera_pose(np.asarray(robot.fk(q, "end_effector_link")), "color")
    return Mounting(T_base_camera, "camera_color_frame", "the wrist mounting")


# ---------------------------------------------------------------------- config


def _intrinsics_from(spec: str | dict) -> Intrinsics:
    if isinstance(spec, str):
        preset = getattr(_camera, spec, None)
        if not isinstance(preset, Intrinsics):
            raise ValueError(
                f"unknown intrinsics preset {spec!r} (see tref6_ros.perception.camera)"
            )
        return preset
    try:
        return Intrinsics(
            float(spec["fx"]),
            float(spec["fy"]),
            float(spec["cx"]),
            float(spec["cy"]),
            int(spec["width"]),
            int(spec["height"]),
            tuple(float(v) for v in spec.get("d", ())),
        )
    except KeyError as exc:
        raise ValueError(f"intrinsics need fx, fy, cx, cy, width, height; missing {exc}") from exc


def fixed_camera_from_dict(spec: dict) -> PinholeCamera:
    """A fixed camera from one entry of ``cameras.yaml``'s ``fixed`` section.

    The pose is that of the optical frame in ``base_link``, given as ``xyz`` + ``quat_xyzw``
    or as ``look_at: {eye, target, up}``.
    """
    if spec.get("parent_frame", "base_link") != "base_link":
        raise ValueError(
            f"fixed camera poses must be given in base_link, got {spec['parent_frame']}"
        )
    intr = _intrinsics_from(spec.get("intrinsics", "REALSENSE_D435"))
    if "xyz" in spec and "quat_xyzw" in spec:
        T = transform_from_xyz_quat(spec["xyz"], spec["quat_xyzw"])
    elif "look_at" in spec:
        la = spec["look_at"]
        T = look_at(la["eye"], la["target"], la.get("up", (0.0, 0.0, 1.0)))
    else:
        raise ValueError("a fixed camera needs 'xyz' and 'quat_xyzw', or 'look_at'")
    return intr.at(T, spec.get("frame_id", intr.frame_id))


def fixed_camera(name: str | None = None, path: str | Path | None = None) -> PinholeCamera:
    """A fixed external camera from ``config/cameras.yaml`` (its ``default`` when no name)."""
    path = Path(path) if path is not None else config_file("cameras.yaml")
    cfg = load_yaml(path)
    section = cfg.get("fixed", {})
    cams = section.get("cameras", {})
    name = name or section.get("default")
    if name not in cams:
        raise ValueError(f"no fixed camera {name!r} in {path}; have {sorted(cams)}")
    return fixed_camera_from_dict(cams[name])
