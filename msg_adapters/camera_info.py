"""sensor_msgs/CameraInfo <-> intrinsics arrays and the core's PinholeCamera."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from msg_adapters.header import header_fields, header_msg
from msg_adapters.types import RCLPY, MessageFactory


@dataclass(frozen=True)
class CameraInfoFields:
    """The fields of a CameraInfo the core needs, as numpy arrays (SI, pixels)."""

    k: np.ndarray  # (3, 3) intrinsic matrix
    d: np.ndarray  # (n,) distortion coefficients
    width: int
    height: int
    frame_id: str
    distortion_model: str
    stamp: float  # seconds


def camera_info_fields(msg: Any) -> CameraInfoFields:
    """Read a CameraInfo message into :class:`CameraInfoFields`.

    Raises
    ------
    ValueError
        If the image size is zero or the intrinsic matrix is not finite with positive focal
        lengths (an uncalibrated camera publishes K = 0).
    """
    k = np.asarray(msg.k, dtype=np.float64).reshape(3, 3).copy()
    d = np.asarray(msg.d, dtype=np.float64).copy()
    width, height = int(msg.width), int(msg.height)
    if width <= 0 or height <= 0:
        raise ValueError(f"camera_info has an empty image size {width}x{height}")
    if not np.all(np.isfinite(k)) or k[0, 0] <= 0 or k[1, 1] <= 0:
        raise ValueError(
            f"camera_info K is not a calibrated intrinsic matrix: {k.ravel().tolist()}"
        )
    if not np.all(np.isfinite(d)):
        raise ValueError("camera_info distortion coefficients contain NaN/inf")
    stamp, frame_id = header_fields(msg.header)
    return CameraInfoFields(
        k=k,
        d=d,
        width=width,
        height=height,
        frame_id=frame_id,
        distortion_model=str(msg.distortion_model),
        stamp=stamp,
    )


def camera_info_to_camera(msg: Any, T_base_camera: np.ndarray) -> Any:
    """Build the core's ``PinholeCamera`` from a CameraInfo and the camera's pose in base_link.

    Parameters
    ----------
    msg
        CameraInfo (rclpy or rosbags object).
    T_base_camera
        (4, 4) pose of the camera optical frame in base_link (from tf or the mounting).
    """
    from tref6_ros.perception.camera import PinholeCamera

    f = camera_info_fields(msg)
    return PinholeCamera.from_camera_info(
        k=f.k,
        d=f.d,
        width=f.width,
        height=f.height,
        frame_id=f.frame_id,
        T_base_camera=np.asarray(T_base_camera, dtype=np.float64),
        distortion_model=f.distortion_model,
    )


def camera_from_info(
    msg: Any, mount: str, *, camera_name: str = "", joints: Any = None, robot: Any = None
) -> tuple[Any, str]:
    """The PinholeCamera of a colour CameraInfo at its mounting's pose in base_link, and a note.

    Parameters
    ----------
    msg : sensor_msgs/CameraInfo of the colour stream (intrinsics and size are taken from it).
    mount : ``"fixed"`` or ``"wrist"`` (:func:`tref6_ros.perception.mounting.camera_mounting`).
    camera_name : fixed mount: camera entry of config/cameras.yaml ('' = its default).
    joints : sensor_msgs/JointState of the arm when the image was taken (wrist only).
    robot : object with ``fk(q, frame)``; a ``tref6_ros.robot.Gen3`` by default.

    Returns
    -------
    camera, note : ``note`` says when the CameraInfo's frame differs from the mounting's
        (the mounting's pose is used all the same); empty otherwise.
    """
    from msg_adapters.joint_state import joint_state_to_arrays
    from tref6_ros.perception.mounting import camera_mounting

    q = None if joints is None or mount != "wrist" else joint_state_to_arrays(joints).positions
    mounting = camera_mounting(mount, camera_name=camera_name, q=q, robot=robot)
    camera = camera_info_to_camera(msg, mounting.T_base_camera)
    return camera, mounting.frame_note(camera.frame_id)


def camera_to_camera_info(
    camera: Any,
    *,
    stamp: float | None = None,
    stamp_ns: int | None = None,
    types: MessageFactory = RCLPY,
) -> Any:
    """Return the CameraInfo of a core ``PinholeCamera`` (its ``to_camera_info()`` fields)."""
    f = camera.to_camera_info()
    return types.new(
        "sensor_msgs/msg/CameraInfo",
        header=header_msg(f["frame_id"], stamp, stamp_ns=stamp_ns, types=types),
        height=int(f["height"]),
        width=int(f["width"]),
        distortion_model=str(f["distortion_model"]),
        d=np.asarray(f["d"], dtype=np.float64),
        k=np.asarray(f["k"], dtype=np.float64),
        r=np.asarray(f["r"], dtype=np.float64),
        p=np.asarray(f["p"], dtype=np.float64),
    )


def camera_info_msg(
    k: np.ndarray,
    width: int,
    height: int,
    *,
    d: np.ndarray | None = None,
    frame_id: str = "",
    distortion_model: str = "plumb_bob",
    stamp: float | None = None,
    stamp_ns: int | None = None,
    types: MessageFactory = RCLPY,
) -> Any:
    """Return a monocular CameraInfo (R = I, P = [K | 0]) for intrinsics ``k`` (3x3)."""
    k = np.asarray(k, dtype=np.float64)
    if k.shape != (3, 3) or not np.all(np.isfinite(k)):
        raise ValueError(f"K must be a finite 3x3 matrix, got shape {k.shape}")
    if width <= 0 or height <= 0:
        raise ValueError(f"image size must be positive, got {width}x{height}")
    d = np.zeros(5) if d is None else np.asarray(d, dtype=np.float64).ravel()
    p = np.hstack([k, np.zeros((3, 1))])
    return types.new(
        "sensor_msgs/msg/CameraInfo",
        header=header_msg(frame_id, stamp, stamp_ns=stamp_ns, types=types),
        height=int(height),
        width=int(width),
        distortion_model=str(distortion_model),
        d=d,
        k=k.ravel(),
        r=np.eye(3).ravel(),
        p=p.ravel(),
    )
