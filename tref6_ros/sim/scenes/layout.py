"""Scene configuration (``config/scenes.yaml``) and the parts every scene shares (table, wall)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from tref6_ros.config import load_yaml
from tref6_ros.sim.scenes.primitives import Part, box, translation

__all__ = ["environment_parts", "jittered", "load_config", "rotation_about", "vec"]


def load_config(path: str | Path | None = None) -> dict:
    """The scenes configuration (``config/scenes.yaml`` unless ``path`` is given), a copy."""
    return load_yaml(path if path is not None else "scenes.yaml")


def vec(values: object, n: int, name: str) -> np.ndarray:
    """A float vector of length ``n`` from config, with a clear error otherwise."""
    a = np.asarray(values, dtype=np.float64).ravel()
    if a.shape != (n,) or not np.all(np.isfinite(a)):
        raise ValueError(f"scene config {name!r} must be {n} finite numbers, got {values!r}")
    return a


def jittered(xy: np.ndarray, rng: np.random.Generator, jitter: float) -> np.ndarray:
    """``xy`` moved by a uniform offset in [-jitter, jitter]^2 (unchanged when 0)."""
    if jitter < 0:
        raise ValueError(f"jitter must be >= 0 metres, got {jitter}")
    if jitter == 0:
        return np.asarray(xy, dtype=np.float64).copy()
    return np.asarray(xy, dtype=np.float64) + rng.uniform(-jitter, jitter, size=2)


def rotation_about(point: np.ndarray, axis: np.ndarray, angle: float) -> np.ndarray:
    """4x4 rotation by ``angle`` (rad) about the line through ``point`` along ``axis``."""
    axis = np.asarray(axis, dtype=np.float64)
    R = Rotation.from_rotvec(axis / np.linalg.norm(axis) * angle).as_matrix()
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = np.asarray(point) - R @ np.asarray(point)
    return T


def environment_parts(cfg: dict) -> list[Part]:
    """The table (top at z = 0) and a wall behind the work area."""
    env = cfg["environment"]
    t = env["table"]
    cx, cy = vec(t["center"], 2, "table.center")
    sx, sy = vec(t["size"], 2, "table.size")
    th = float(t["thickness"])
    table = Part("table", box((sx, sy, th), translation((cx, cy, -th / 2))), t["albedo"])
    w = env["wall"]
    wh, wt = float(w["height"]), float(w["thickness"])
    wall_x = float(w["x"]) + wt / 2
    wall = Part("wall", box((wt, sy, wh), translation((wall_x, cy, wh / 2))), w["albedo"])
    return [table, wall]
