"""A collision model of the Kinova Gen3: one volume per link, held by pinocchio, coal distances.

Each link is a capsule (or a flat-ended cylinder: ``base_link`` standing on the table and
``bracelet_link`` ending at the tool flange) around the segment from its joint to the next
joint, so its length is Kinova's (read from the URDF's joint origins) and its radius is
``collision.radii`` in ``config/robot.yaml``. A tool offset longer than 1 mm adds the tool: a
cylinder from ``end_effector_link`` to ``tool_frame``. The volumes and the table (a coal
half-space) are a ``pinocchio.GeometryModel``; :meth:`CollisionModel.pair_distances` runs
``pinocchio.computeDistances`` (coal) over its pairs.

Self-collision pairs are the links two or more joints apart, except a pair that the two joints
between them alone can fold within ``self_clearance`` inside their limits (the wrist: the
10.6 cm spherical_wrist_2 link lets spherical_wrist_1 and the bracelet meet at joint_6's limit,
which Kinova's housings are shaped for; a grid over the two joints decides, at construction).
Adjacent links touch at their shared joint and are never a pair.
"""

from __future__ import annotations

from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from tref6_ros.robot.config import CollisionSettings, load_robot_config
from tref6_ros.robot.model import BASE_FRAME, EE_FRAME, TOOL_FRAME, Gen3

#: The links in chain order (the name of the volume is the link's; the tool is "tool").
LINKS = ("base_link", "shoulder_link", "half_arm_1_link", "half_arm_2_link", "forearm_link",
         "spherical_wrist_1_link", "spherical_wrist_2_link", "bracelet_link")
TOOL = "tool"
TABLE = "table"
#: Flat-ended volumes (the others are capsules).
CYLINDERS = frozenset({"base_link", "bracelet_link", TOOL})
#: Volumes whose place the tool's pose alone fixes, whatever the posture: joint_6's origin lies
#: on the axes of joints 5, 6 and 7 (the Gen3's wrist centre; the URDF puts it 0.175 mm off
#: joint_5's axis), and these volumes run from it along joint_7's axis to the tool point. No
#: other IK branch moves them by more than 0.4 mm.
TOOL_FIXED = frozenset({"spherical_wrist_2_link", "bracelet_link", TOOL})
#: Grid points per joint when deciding which two-joints-apart pairs can fold together.
FOLD_GRID = 25
_MIN_TOOL = 1e-3  # m, a shorter tool offset has no tool volume


@dataclass(frozen=True)
class Volume:
    """One link volume: a segment (ends in its joint's frame), a radius, capsule or cylinder."""

    name: str
    joint: int
    start: np.ndarray
    end: np.ndarray
    radius: float
    capsule: bool

    @property
    def length(self) -> float:
        """Segment length (m)."""
        return float(np.linalg.norm(self.end - self.start))


def _segment_placement(start: np.ndarray, end: np.ndarray) -> pin.SE3:
    """Pose of a coal capsule/cylinder (centred, along its z) covering ``start``-``end``."""
    axis = end - start
    z = axis / np.linalg.norm(axis)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return pin.SE3(np.column_stack([x, np.cross(z, x), z]), (start + end) / 2)


class CollisionModel:
    """The Gen3's link volumes, self-collision pairs and the table, in a pinocchio GeometryModel.

    Parameters
    ----------
    robot : Gen3, optional
        Kinematics (default: a new :class:`Gen3`); its tool offset gives the tool volume.
    settings : CollisionSettings, optional
        Radii and clearances; default ``collision`` of ``config/robot.yaml``.
    """

    def __init__(self, robot: Gen3 | None = None, settings: CollisionSettings | None = None
                 ) -> None:
        self.robot = robot or Gen3()
        self.settings = settings or load_robot_config().collision
        missing = [name for name in LINKS if name not in self.settings.radii]
        if missing:
            raise ValueError(f"collision.radii has no radius for {missing}")
        self.volumes = self._volumes()
        self.names = tuple(v.name for v in self.volumes)
        self.geometry = pin.GeometryModel()
        for volume in self.volumes:
            self.geometry.addGeometryObject(self._geometry_object(volume))
        table = coal.Halfspace(np.array([0.0, 0.0, 1.0]), 0.0)  # solid below z = 0 ...
        self._table = self.geometry.addGeometryObject(  # ... moved to the table's height
            pin.GeometryObject(TABLE, 0, 0, pin.SE3.Identity(), table))
        self.self_pairs = tuple(self._self_pairs())
        self.table_pairs = tuple(i for i, v in enumerate(self.volumes) if v.joint > 0)
        for i, j in self.self_pairs:
            self.geometry.addCollisionPair(pin.CollisionPair(i, j))
        for i in self.table_pairs:
            self.geometry.addCollisionPair(pin.CollisionPair(i, self._table))
        self._data = self.geometry.createData()
        self._pair_of = [(p.first, p.second) for p in self.geometry.collisionPairs]
        self.joint_reach = self._joint_reach()
        self._placements = [p.homogeneous for p in list(self.robot.model.jointPlacements)[1:]]
        self._joints = [v.joint for v in self.volumes]
        self._local = np.stack([np.stack([v.start, v.end]) for v in self.volumes])
        tool = self.robot.model.frames[self.robot.frame_id(TOOL_FRAME)]
        if tool.parentJoint != self.robot.n_joints:
            raise ValueError("tool_frame must move with joint_7")
        self._tool_local = np.array(tool.placement.translation)
        self.pair_reach = self._pair_reach()

    # ------------------------------------------------------------------ construction
    def _volumes(self) -> list[Volume]:
        model, radii = self.robot.model, self.settings.radii
        out = []
        for joint, name in enumerate(LINKS):
            if name == "bracelet_link":
                end = model.frames[self.robot.frame_id(EE_FRAME)].placement.translation
            else:
                end = model.jointPlacements[joint + 1].translation
            out.append(Volume(name, joint, np.zeros(3), np.array(end), float(radii[name]),
                              name not in CYLINDERS))
        flange = model.frames[self.robot.frame_id(EE_FRAME)].placement
        tool = model.frames[self.robot.frame_id(TOOL_FRAME)].placement
        if np.linalg.norm(tool.translation - flange.translation) > _MIN_TOOL:
            out.append(Volume(TOOL, len(LINKS) - 1, np.array(flange.translation),
                              np.array(tool.translation), float(self.settings.tool_radius),
                              False))
        return out

    def _geometry_object(self, volume: Volume) -> pin.GeometryObject:
        shape = (coal.Capsule(volume.radius, volume.length) if volume.capsule
                 else coal.Cylinder(volume.radius, volume.length))
        frame = self.robot.frame_id(BASE_FRAME if volume.joint == 0 else LINKS[volume.joint])
        placement = _segment_placement(volume.start, volume.end)
        return pin.GeometryObject(volume.name, volume.joint, frame, placement, shape)

    def _self_pairs(self) -> list[tuple[int, int]]:
        """Pairs two or more joints apart that the joints between them cannot fold together."""
        pairs = []
        for i, a in enumerate(self.volumes):
            for j in range(i + 1, len(self.volumes)):
                gap = self.volumes[j].joint - a.joint
                if gap >= 3 or (gap == 2 and not self._folds(i, j)):
                    pairs.append((i, j))
        return pairs

    def _folds(self, i: int, j: int) -> bool:
        """True when the two joints between volumes i and j bring them within self_clearance."""
        first = self.volumes[i].joint  # joints first+1 and first+2 move j relative to i
        limits = self.robot.limits
        lower = np.where(limits.continuous, -np.pi, limits.lower)
        upper = np.where(limits.continuous, np.pi, limits.upper)
        grid = [np.linspace(lower[k], upper[k], FOLD_GRID) for k in (first, first + 1)]
        geometry = pin.GeometryModel()
        for k in (i, j):
            geometry.addGeometryObject(self._geometry_object(self.volumes[k]))
        geometry.addCollisionPair(pin.CollisionPair(0, 1))
        data = geometry.createData()
        q = np.zeros(self.robot.n_joints)
        for a in grid[0]:
            for b in grid[1]:
                q[first], q[first + 1] = a, b
                pin.computeDistances(self.robot.model, self.robot.data, geometry, data,
                                     self.robot.to_pinocchio(q))
                if data.distanceResults[0].min_distance < self.settings.self_clearance:
                    return True
        return False

    def _joint_reach(self) -> np.ndarray:
        """(volumes, 7): how far any point of a volume can be from each joint's origin (m).

        A chain-length bound (the joint offsets between, plus the segment's far end and its
        radius), valid in every configuration: turning joint k by d rad moves every point of
        volume v by at most ``reach[v, k] * |d|``.
        """
        offsets = [np.linalg.norm(p.translation) for p in self.robot.model.jointPlacements]
        reach = np.zeros((len(self.volumes), self.robot.n_joints))
        for v, volume in enumerate(self.volumes):
            tip = max(np.linalg.norm(volume.start), np.linalg.norm(volume.end)) + volume.radius
            for k in range(1, volume.joint + 1):  # joint k (1-based) moves volume v
                reach[v, k - 1] = sum(offsets[k + 1:volume.joint + 1]) + tip
        return reach

    def _pair_reach(self) -> np.ndarray:
        """(self pairs, 7): ``joint_reach`` of a pair's second volume through the joints between.

        Only the joints between two volumes change their relative pose.
        """
        out = np.zeros((len(self.self_pairs), self.robot.n_joints))
        for n, (i, j) in enumerate(self.self_pairs):
            first, last = self.volumes[i].joint, self.volumes[j].joint
            out[n, first:last] = self.joint_reach[j, first:last]
        return out

    # ------------------------------------------------------------------ queries
    @property
    def radii(self) -> np.ndarray:
        """Radius of each volume (m)."""
        return np.array([v.radius for v in self.volumes])

    @property
    def capsules(self) -> np.ndarray:
        """True for capsules, False for flat-ended cylinders."""
        return np.array([v.capsule for v in self.volumes])

    def joint_poses(self, q: np.ndarray) -> np.ndarray:
        """(N, 8, 4, 4) poses of the universe and the 7 joints in base_link, batched.

        The chain of pinocchio's joint placements, each followed by the joint's rotation about
        its z axis, for every configuration at once (pinocchio computes one configuration per
        call; a plan has a thousand). Equal to ``pinocchio.forwardKinematics``'s ``oMi``.
        """
        q = np.atleast_2d(np.asarray(q, dtype=float))
        out = np.empty((len(q), len(self._placements) + 1, 4, 4))
        out[:, 0] = np.eye(4)
        c, s = np.cos(q), np.sin(q)
        rot = np.zeros((len(q), 4, 4))
        rot[:, 2, 2] = rot[:, 3, 3] = 1.0
        for k, placement in enumerate(self._placements):
            rot[:, 0, 0], rot[:, 0, 1] = c[:, k], -s[:, k]
            rot[:, 1, 0], rot[:, 1, 1] = s[:, k], c[:, k]
            out[:, k + 1] = out[:, k] @ placement @ rot
        return out

    def segments(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """World segment ends of every volume and the tool point, for each configuration.

        Returns
        -------
        start, end : ndarray (N, volumes, 3)
        tool : ndarray (N, 3)
            ``tool_frame`` position.
        """
        poses = self.joint_poses(q)[:, self._joints]  # (N, V, 4, 4)
        rot, pos = poses[..., :3, :3], poses[..., :3, 3]
        start = np.einsum("nvij,vj->nvi", rot, self._local[:, 0]) + pos
        end = np.einsum("nvij,vj->nvi", rot, self._local[:, 1]) + pos
        flange = poses[:, -1]
        tool = flange[:, :3, :3] @ self._tool_local + flange[:, :3, 3]
        return start, end, tool

    @property
    def table_pair_ids(self) -> np.ndarray:
        """Collision-pair index of each volume with the table (-1: the base, never checked)."""
        ids = np.full(len(self.volumes), -1)
        ids[list(self.table_pairs)] = len(self.self_pairs) + np.arange(len(self.table_pairs))
        return ids

    def pair_distances(self, q: np.ndarray, table_height: float | None,
                       pairs: np.ndarray | None = None
                       ) -> list[tuple[str, str, float, np.ndarray]]:
        """Coal distances of the self pairs and (with a table height) the links to the table.

        ``pairs``: the collision-pair indices to compute (the self pairs first, in
        ``self_pairs`` order, then ``table_pair_ids``); None: every pair.

        Returns
        -------
        list of (volume, other, distance m, nearest point on ``other`` in base_link)
        """
        if table_height is not None:
            self.geometry.geometryObjects[self._table].placement = pin.SE3(
                np.eye(3), np.array([0.0, 0.0, float(table_height)]))
        config = self.robot.to_pinocchio(np.asarray(q, dtype=float))
        if pairs is None:
            pin.computeDistances(self.robot.model, self.robot.data, self.geometry, self._data,
                                 config)
            results = list(enumerate(self._data.distanceResults))
        else:
            pin.updateGeometryPlacements(self.robot.model, self.robot.data, self.geometry,
                                         self._data, config)
            results = [(int(k), pin.computeDistance(self.geometry, self._data, int(k)))
                       for k in pairs]
        out = []
        names = [*self.names, TABLE]
        for k, result in results:
            a, b = self._pair_of[k]
            if b == self._table and table_height is None:
                continue
            out.append((names[a], names[b], float(result.min_distance),
                        np.array(result.getNearestPoint2())))
        return out

    def point_distances(self, start: np.ndarray, end: np.ndarray, points: np.ndarray,
                        volumes: np.ndarray) -> np.ndarray:
        """Exact distances (m) of ``points`` (M, 3) to volumes (negative inside).

        ``start``/``end`` (M, 3) are the volumes' world segment ends and ``volumes`` (M,) their
        indices, one row per (volume, point) pair.
        """
        axis = end - start
        length = np.linalg.norm(axis, axis=1)
        unit = axis / np.where(length > 0, length, 1.0)[:, None]
        rel = points - start
        along = np.einsum("ij,ij->i", rel, unit)
        radius = self.radii[volumes]
        capsule = self.capsules[volumes]
        clamped = np.clip(along, 0.0, length)
        to_axis = np.linalg.norm(rel - clamped[:, None] * unit, axis=1)
        radial = np.linalg.norm(rel - along[:, None] * unit, axis=1)
        beyond = np.maximum(np.maximum(-along, along - length), 0.0)
        outside = np.hypot(beyond, np.maximum(radial - radius, 0.0))
        inside = -np.minimum(radius - radial, np.minimum(along, length - along))
        cylinder = np.where((beyond > 0) | (radial > radius), outside, inside)
        return np.where(capsule, to_axis - radius, cylinder)


__all__ = ["CYLINDERS", "LINKS", "TABLE", "TOOL", "TOOL_FIXED", "CollisionModel", "Volume"]
