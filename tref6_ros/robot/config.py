"""Defaults of the robot package, read from ``config/robot.yaml``.

The YAML file is the single place where the numbers live; the dataclasses below only give them
names and types. Functions of :mod:`tref6_ros.robot` take ``None`` for a parameter to mean "the
value from this configuration".
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from tref6_ros.config import config_file, load_yaml

CONFIG_NAME = "robot.yaml"


@dataclass(frozen=True)
class IKSettings:
    """Damped least-squares IK settings (see :func:`tref6_ros.robot.ik.solve_ik`)."""

    position_tolerance: float
    orientation_tolerance: float
    max_iterations: int
    damping: float
    max_step: float
    restarts: int
    random_seed: int
    posture_gain: float = 0.0


@dataclass(frozen=True)
class CartesianSettings:
    """Whole-trajectory conversion settings (see :func:`tref6_ros.robot.cartesian_to_joint`)."""

    first_restarts: int
    max_joint_step: float


@dataclass(frozen=True)
class TimingSettings:
    """Time-parameterisation settings (see :func:`tref6_ros.robot.time_parameterize`)."""

    velocity_fraction: float
    acceleration_limit: float
    max_duration: float
    min_segment: float
    smoothing_window: float


@dataclass(frozen=True)
class CollisionSettings:
    """Collision model and plan-check settings (see :mod:`tref6_ros.robot.collision`)."""

    radii: dict[str, float]
    tool_radius: float
    self_clearance: float
    sweep_margin: float
    self_filter: float
    table_band: float


@dataclass(frozen=True)
class RobotConfig:
    """Everything in ``robot.yaml``: URDF path, tool offset (4x4) and the four sections."""

    urdf: Path
    tool_offset: np.ndarray
    ik: IKSettings
    cartesian: CartesianSettings
    timing: TimingSettings
    collision: CollisionSettings


def config_dir() -> Path:
    """Directory holding ``robot.yaml`` (the package-wide lookup of :mod:`tref6_ros.config`)."""
    return config_file(CONFIG_NAME).parent


def pose_to_matrix(xyz: object, quat_xyzw: object, name: str = "pose") -> np.ndarray:
    """4x4 homogeneous transform from a translation (m) and a unit quaternion (x, y, z, w).

    Raises
    ------
    ValueError
        On wrong sizes, non-finite values or a quaternion far from unit norm.
    """
    p = np.asarray(xyz, dtype=float)
    q = np.asarray(quat_xyzw, dtype=float)
    if p.shape != (3,) or q.shape != (4,):
        raise ValueError(
            f"{name}: expected xyz of 3 and quat_xyzw of 4 numbers, got {p.shape}, {q.shape}"
        )
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(q))):
        raise ValueError(f"{name}: non-finite values in {p.tolist()} / {q.tolist()}")
    norm = float(np.linalg.norm(q))
    if abs(norm - 1.0) > 1e-3:
        raise ValueError(f"{name}: quaternion {q.tolist()} is not unit (norm {norm:.6f})")
    out = np.eye(4)
    out[:3, :3] = Rotation.from_quat(q / norm).as_matrix()
    out[:3, 3] = p
    return out


def load_robot_config(path: str | Path | None = None) -> RobotConfig:
    """Read ``robot.yaml`` (default: the package's own) into a :class:`RobotConfig`."""
    if path is None:
        return _default_config()
    return _read(Path(path))


@functools.cache
def _default_config() -> RobotConfig:
    return _read(config_dir() / CONFIG_NAME)


def _read(path: Path) -> RobotConfig:
    raw = load_yaml(path)
    try:
        urdf = Path(raw["urdf"])
        offset = raw["tool_offset"]
        return RobotConfig(
            urdf=urdf if urdf.is_absolute() else path.parent / urdf,
            tool_offset=pose_to_matrix(offset["xyz"], offset["quat_xyzw"], f"{path}: tool_offset"),
            ik=IKSettings(**raw["ik"]),
            cartesian=CartesianSettings(**raw["cartesian"]),
            timing=TimingSettings(**raw["timing"]),
            collision=CollisionSettings(**raw["collision"]),
        )
    except (KeyError, TypeError) as exc:
        raise ValueError(f"{path}: malformed robot config ({exc})") from exc
