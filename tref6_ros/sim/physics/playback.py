"""A recorded run shown again in the physical world: its joint states posed and rendered.

:func:`playback_frames` poses a :class:`~tref6_ros.sim.physics.world.PhysicsWorld` at
recorded instants (the arm's joints, the knuckle as the fingers' travel, the task objects'
joints such as the door's hinge) without stepping its physics, and renders one camera;
:func:`write_gif` writes the frames as an animated GIF (Pillow, matplotlib's own image
library). A run's video is made after the run from what was recorded, so rendering never
slows the simulation the run was judged by.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from tref6_ros.robot.model import ARM_JOINTS
from tref6_ros.sim.physics.gen3 import FINGER_JOINTS, knuckle_to_closure

__all__ = ["playback_frames", "write_gif"]


def _at(times: np.ndarray, values: np.ndarray, t: np.ndarray) -> np.ndarray:
    """``values`` (T,) or (T, n) at instants ``t`` (linear, held at the ends)."""
    values = np.asarray(values, dtype=float)
    if values.ndim == 1:
        return np.interp(t, times, values)
    return np.column_stack([np.interp(t, times, v) for v in values.T])


def playback_frames(world, times: np.ndarray, arm: np.ndarray, *, camera: str,
                    knuckle: np.ndarray | None = None,
                    joints: Mapping[str, tuple[np.ndarray, np.ndarray]] | None = None,
                    fps: float = 5.0, scale: int = 2) -> list[np.ndarray]:
    """RGB frames of ``camera`` at ``fps`` over a recorded motion.

    Parameters
    ----------
    world
        The world the run happened in (its task objects included).
    times, arm
        (T,) s and (T, 7) rad: the arm's recorded joint states.
    knuckle
        (T,) the gripper's knuckle (rad) at ``times``; the fingers stay where they are if None.
    joints
        Task joint name -> (its own times (s), values): e.g. the hinge angle as the
        evaluation topic carried it.
    scale
        Keep every ``scale``-th pixel (a smaller file).
    """
    import mujoco

    model, data = world.model, world.data
    times = np.asarray(times, dtype=float)
    if times.size < 2:
        raise ValueError("a playback needs at least two recorded joint states")
    instants = np.arange(times[0], times[-1] + 1e-9, 1.0 / fps)
    q = _at(times, arm, instants)
    grip = None if knuckle is None else _at(times, knuckle, instants)
    others = {name: _at(np.asarray(t, float), v, instants)
              for name, (t, v) in (joints or {}).items() if len(t) > 0}
    frames = []
    for k in range(instants.size):
        for j, name in enumerate(ARM_JOINTS):
            data.qpos[model.joint(name).qposadr[0]] = q[k, j]
        if grip is not None:
            for name in FINGER_JOINTS:
                data.qpos[model.joint(name).qposadr[0]] = knuckle_to_closure(grip[k])
        for name, values in others.items():
            data.qpos[model.joint(name).qposadr[0]] = values[k]
        mujoco.mj_forward(model, data)
        frames.append(world.render(camera).rgb[::scale, ::scale].copy())
    return frames


def write_gif(frames: Sequence[np.ndarray], path: str | Path, fps: float = 5.0) -> Path:
    """Write ``frames`` (h, w, 3 uint8) as a looping GIF at ``fps``; returns the path."""
    from PIL import Image

    if not frames:
        raise ValueError("no frames to write")
    path = Path(path)
    images = [Image.fromarray(np.asarray(f, dtype=np.uint8)) for f in frames]
    images[0].save(path, save_all=True, append_images=images[1:],
                   duration=int(round(1000.0 / fps)), loop=0, optimize=True)
    return path
