"""What every physical task shares: its truth, the XML of its geoms, and reading its state.

A physical task is the MJCF fragment of one variation's objects (built from the same
``config/scenes.yaml`` numbers and the same open3d :class:`SceneTruth` as the rendered scene)
plus what a judge needs to know of it (:class:`TaskTruth`). :meth:`PhysicsTask.state` reads
its objects' joints, poses, sensed forces and contacts from a running MuJoCo model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tref6_ros.config import load_yaml
from tref6_ros.sim.physics.fragment import MjcfFragment, TaskState, active_contacts
from tref6_ros.sim.scenes.mujoco_render import mjcf_numbers, mjcf_pose
from tref6_ros.sim.scenes.scene import SceneTruth

__all__ = ["PhysicsTask", "TaskTruth", "geom_xml", "load_physics", "pose_xyzw"]


def load_physics() -> dict:
    """The task objects' physical properties and the judges' thresholds (a fresh copy)."""
    return load_yaml("task_physics.yaml")


@dataclass(frozen=True, eq=False)
class TaskTruth:
    """What a judge knows of a task's objects besides their state.

    Attributes
    ----------
    task
        ``"door"``, ``"peg"`` or ``"wiping"``; every geom and body of the task starts with
        ``task + "_"``.
    fixed_geoms
        Geoms fixed to the world (cabinet, rods and bases, board): only the task's own
        moving parts may touch them.
    moving_geoms
        Geoms the robot moves (the door and its handle, the peg object, the brush): what a
        grasp holds.
    scene
        The open3d scene's truth of the same variation (influence point, constraint, ...).
    """

    task: str
    fixed_geoms: tuple[str, ...]
    moving_geoms: tuple[str, ...]
    scene: SceneTruth

    @property
    def prefix(self) -> str:
        """The prefix of the task's names."""
        return f"{self.task}_"


def rgba(albedo, alpha: float = 1.0) -> str:
    """An MJCF ``rgba`` attribute value from an albedo."""
    return mjcf_numbers([*np.asarray(albedo, dtype=float).reshape(3), alpha])


def geom_xml(name: str, kind: str, half_size, T: np.ndarray, albedo, *, collide: bool = True,
             origin: np.ndarray | None = None, extra: str = "") -> str:
    """One ``<geom>``: ``T`` its pose in base_link, placed in a body at ``origin`` (a body
    with base_link's orientation; the world when None). Non-colliding geoms are visual only.
    """
    T = np.array(T, dtype=float)
    if origin is not None:
        T[:3, 3] -= np.asarray(origin, dtype=float)
    flags = "" if collide else ' contype="0" conaffinity="0" group="1"'
    return (f'<geom name="{name}" type="{kind}" size="{mjcf_numbers(half_size)}" {mjcf_pose(T)} '
            f'rgba="{rgba(albedo)}"{flags}{(" " + extra) if extra else ""}/>')


def pose_xyzw(data, body: str) -> tuple[np.ndarray, np.ndarray]:
    """A body's position and quaternion (x, y, z, w) in the world (base_link)."""
    b = data.body(body)
    w, x, y, z = b.xquat
    return b.xpos.copy(), np.array([x, y, z, w])


class PhysicsTask:
    """One variation's objects in the physical world.

    Attributes
    ----------
    fragment
        The task's :class:`MjcfFragment` (compose it with the arm's and the environment's).
    truth
        Its :class:`TaskTruth` (a task-specific subclass).
    bodies, joints
        The bodies whose poses and the joints whose positions :meth:`state` reports.
    """

    def __init__(self, fragment: MjcfFragment, truth: TaskTruth, bodies: tuple[str, ...],
                 joints: tuple[str, ...] = ()) -> None:
        self.fragment = fragment
        self.truth = truth
        self.bodies = bodies
        self.joints = joints

    @property
    def task(self) -> str:
        """The task's name."""
        return self.truth.task

    def forces(self, model, data) -> dict[str, np.ndarray]:
        """Sensed forces (N); none unless a task senses some."""
        return {}

    def state(self, model, data) -> TaskState:
        """The task's objects at the model's current instant (call after a step/forward)."""
        return TaskState(
            time=float(data.time),
            joints={j: float(data.joint(j).qpos[0]) for j in self.joints},
            poses={b: pose_xyzw(data, b) for b in self.bodies},
            forces=self.forces(model, data),
            contacts=active_contacts(model, data, self.truth.prefix),
        )
