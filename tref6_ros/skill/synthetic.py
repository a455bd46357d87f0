"""Synthetic pose demonstrations with known geometry, for tests and benchmarks.

Three motions of the paper's kind: a minimum-jerk point-to-point move, a door handle pulled
along a circular arc about a hinge (the tool turning with the door), and a zig-zag wiping
pattern on a plane. Each returns ``(times (T,), positions (T, 3), quaternions (T, 4))`` with
quaternions in ROS order (x, y, z, w), starting and ending at rest. :class:`DoorScene` and
:func:`door_demonstration` build a whole door-opening demonstration (reach, grasp, pull) with
the geometry needed to check a generalised skill against the true arc.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from tref6_ros.frames import TaskFrame
from tref6_ros.skill.reach import minimum_jerk
from tref6_ros.skill.trajectory import Demonstration

Pose = tuple[np.ndarray, np.ndarray, np.ndarray]


def minimum_jerk_demo(
    n: int = 1000,
    duration: float = 3.0,
    start: tuple[float, float, float] = (0.45, -0.15, 0.30),
    goal: tuple[float, float, float] = (0.60, 0.20, 0.15),
    rotvec: tuple[float, float, float] = (0.4, -0.3, 0.8),
) -> Pose:
    """Straight minimum-jerk move while the tool turns by ``rotvec`` (rad) about a fixed axis."""
    times = np.linspace(0.0, duration, n)
    s = minimum_jerk(times / duration)[:, None]
    positions = np.asarray(start) + s * (np.asarray(goal) - np.asarray(start))
    q0 = Rotation.from_euler("xyz", [np.pi, 0.0, 0.3])
    quaternions = (Rotation.from_rotvec(s * np.asarray(rotvec)) * q0).as_quat()
    return times, positions, quaternions


def door_arc_demo(
    n: int = 1000,
    duration: float = 3.0,
    hinge: tuple[float, float, float] = (0.70, 0.25, 0.35),
    radius: float = 0.40,
    start_angle: float = -np.pi / 2,
    opening: float = np.radians(70.0),
    grasp: Rotation | None = None,
) -> Pose:
    """Handle pulled on a circle of ``radius`` about a vertical hinge axis through ``hinge``.

    The handle starts at ``start_angle`` (rad, about +z from +x) and turns by ``opening``; the
    tool orientation is ``Rz(angle) * grasp``, so it turns with the door.
    """
    times = np.linspace(0.0, duration, n)
    angle = start_angle + opening * minimum_jerk(times / duration)
    positions = np.asarray(hinge) + radius * np.column_stack(
        (np.cos(angle), np.sin(angle), np.zeros_like(angle)))
    grasp = Rotation.from_euler("xyz", [0.0, np.pi / 2, 0.0]) if grasp is None else grasp
    turn = Rotation.from_euler("z", (angle - start_angle)[:, None])
    return times, positions, (turn * grasp).as_quat()


def zigzag_demo(
    n: int = 1000,
    duration: float = 3.0,
    center: tuple[float, float, float] = (0.55, 0.0, 0.10),
    width: float = 0.20,
    advance: float = 0.12,
    strokes: int = 4,
) -> Pose:
    """Wiping: ``strokes`` sideways strokes of ``width`` while advancing ``advance``, on z = const.

    The tool points down, tilted a few degrees in the stroke direction as a brush would be.
    """
    times = np.linspace(0.0, duration, n)
    s = minimum_jerk(times / duration)
    side = 0.5 * width * np.sin(np.pi * strokes * s)
    positions = np.asarray(center) + np.column_stack(
        (advance * (s - 0.5), side, 0.01 * np.sin(np.pi * s)))
    tilt = np.radians(8.0) * np.sin(np.pi * strokes * s)
    down = Rotation.from_euler("xyz", [np.pi, 0.0, 0.0])
    return times, positions, (Rotation.from_euler("x", tilt[:, None]) * down).as_quat()


@dataclass(frozen=True)
class DoorScene:
    """A cabinet door on a vertical hinge axis, seen from a robot looking along +x.

    In cabinet coordinates the hinge axis is the z axis through the origin, the closed door
    runs from the hinge along -y to the handle at distance ``radius``, its outward normal is -x
    (towards the robot), and opening turns it about +z by a negative angle (the handle comes
    towards the robot). The cabinet is turned by ``yaw`` about the vertical and placed with the
    hinge axis through ``hinge`` (at handle height).

    Parameters
    ----------
    hinge
        Point of the hinge axis at handle height, base frame, m.
    yaw
        Cabinet rotation about the vertical, rad.
    radius
        Handle distance from the hinge axis, m.
    hinge_point_height
        Height of the refined influence point on the hinge axis relative to the handle, m.
    """

    hinge: tuple[float, float, float] = (0.70, 0.25, 0.35)
    yaw: float = 0.0
    radius: float = 0.40
    hinge_point_height: float = 0.0

    @property
    def rotation(self) -> Rotation:
        """Cabinet orientation in the base frame."""
        return Rotation.from_euler("z", self.yaw)

    def handle(self, angle: np.ndarray | float = 0.0) -> np.ndarray:
        """Handle position(s) at door opening ``angle`` (rad, negative opens)."""
        angle = np.asarray(angle, dtype=float)
        local = self.radius * np.stack(
            (np.sin(angle), -np.cos(angle), np.zeros_like(angle)), axis=-1)
        return self.rotation.apply(local) + np.asarray(self.hinge)

    def normal(self, angle: float = 0.0) -> np.ndarray:
        """Outward unit normal of the door surface at opening ``angle``."""
        return self.rotation.apply(Rotation.from_euler("z", angle).apply([-1.0, 0.0, 0.0]))

    def hinge_point(self) -> np.ndarray:
        """The refined influence point: on the hinge axis, ``hinge_point_height`` off the handle."""
        return np.asarray(self.hinge) + np.array([0.0, 0.0, self.hinge_point_height])

    def grasp(self, angle: np.ndarray | float = 0.0) -> Rotation:
        """Tool orientation holding the handle: tool z into the door, turning with the door."""
        base = Rotation.from_euler("xyz", [0.0, np.pi / 2, 0.0])  # tool z along +x
        turn = Rotation.from_euler("z", np.atleast_1d(angle)[:, None])
        return self.rotation * turn * base

    def frame(self) -> TaskFrame:
        """Task frame of the paper: hinge point, door normal, handle as interaction point."""
        return TaskFrame.from_normal_and_interaction(self.hinge_point(), self.normal(),
                                                     self.handle())

    def arc_deviation(self, points: np.ndarray) -> np.ndarray:
        """Distance (m) of each point (T, 3) from the handle's circle about the hinge axis."""
        rel = np.asarray(points) - np.asarray(self.hinge)
        radial = np.hypot(rel[:, 0], rel[:, 1])
        return np.hypot(radial - self.radius, rel[:, 2])

    def opening_angle(self, points: np.ndarray) -> np.ndarray:
        """Door angle (rad) at which the handle is nearest each point (T, 3)."""
        rel = self.rotation.inv().apply(np.asarray(points) - np.asarray(self.hinge))
        return np.arctan2(rel[:, 0], -rel[:, 1])


def door_demonstration(
    scene: DoorScene,
    home: tuple[float, float, float] = (0.35, 0.0, 0.50),
    opening: float = np.radians(-70.0),
    reach_time: float = 2.0,
    close_time: float = 0.5,
    open_time: float = 3.0,
    rate: float = 200.0,
    jitter: float = 0.2,
    seed: int = 0,
) -> Demonstration:
    """Reach from ``home`` to the handle (gripper open), close, pull the door open on its arc.

    Samples at about ``rate`` Hz with each interval jittered by up to ``jitter`` of itself, so
    the sampling is uneven as a recorded bag's would be.
    """
    rng = np.random.default_rng(seed)
    total = reach_time + close_time + open_time
    steps = (1.0 + jitter * rng.uniform(-1.0, 1.0, int(total * rate))) / rate
    times = np.concatenate(([0.0], np.cumsum(steps)))
    times = times[times <= total]
    grasp0 = scene.grasp(0.0)[0]
    home_q = Rotation.from_euler("xyz", [np.pi, 0.6, 0.0])
    u_reach = minimum_jerk(times / reach_time)[:, None]
    positions = np.asarray(home) + u_reach * (scene.handle() - np.asarray(home))
    turn = (grasp0 * home_q.inv()).as_rotvec()
    quaternions = (Rotation.from_rotvec(u_reach * turn) * home_q).as_quat()
    opening_phase = times >= reach_time + close_time
    angle = opening * minimum_jerk((times[opening_phase] - reach_time - close_time) / open_time)
    positions[opening_phase] = scene.handle(angle)
    quaternions[opening_phase] = scene.grasp(angle).as_quat()
    gripper = minimum_jerk((times - reach_time) / close_time)
    return Demonstration(times, positions, quaternions, gripper)
