"""Analytic scene primitives that every renderer can draw: boxes, cylinders, capsules, ellipsoids.

A :class:`Solid` is one shape with a pose, a part name and an albedo. The open3d raycaster
draws their meshes (:func:`to_parts`); MuJoCo draws the same shapes as native geoms
(:mod:`tref6_ros.sim.scenes.mujoco_render`), so both renderers see the same geometry.
Sizes are full dimensions: a box's edge lengths, a cylinder's or a capsule's radius and
length (a capsule's length without its caps), an ellipsoid's three semi-axes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import open3d as o3d

from tref6_ros.sim.scenes.primitives import CIRCLE_RESOLUTION, Part, box, cylinder, merge

__all__ = ["KINDS", "Solid", "to_parts"]

KINDS = ("box", "cylinder", "capsule", "ellipsoid")
_SIZES = {"box": 3, "cylinder": 2, "capsule": 2, "ellipsoid": 3}


@dataclass(frozen=True, eq=False)
class Solid:
    """One primitive shape of a scene.

    Attributes
    ----------
    name
        Part name (segmentation truth label, e.g. ``"rod"``, ``"handle"``); several solids
        may share one.
    kind
        One of :data:`KINDS`; cylinders and capsules run along the frame's z.
    size
        See the module docstring (m).
    T
        4x4 pose of the shape's centre in ``base_link``.
    albedo
        RGB reflectance in [0, 1].
    """

    name: str
    kind: str
    size: tuple[float, ...]
    T: np.ndarray
    albedo: tuple[float, float, float]

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"solid kind must be one of {KINDS}, got {self.kind!r}")
        size = tuple(float(s) for s in self.size)
        if len(size) != _SIZES[self.kind] or min(size) <= 0:
            raise ValueError(
                f"{self.kind} {self.name!r} needs {_SIZES[self.kind]} positive sizes, got {size}"
            )
        T = np.asarray(self.T, dtype=np.float64)
        if T.shape != (4, 4):
            raise ValueError(f"solid pose must be 4x4, got {T.shape}")
        object.__setattr__(self, "size", size)
        object.__setattr__(self, "T", T)
        albedo = np.clip(np.asarray(self.albedo, dtype=np.float64).reshape(3), 0.0, 1.0)
        object.__setattr__(self, "albedo", tuple(float(a) for a in albedo))

    def mesh(self) -> o3d.geometry.TriangleMesh:
        """The shape as an open3d triangle mesh in ``base_link``."""
        if self.kind == "box":
            return box(self.size, self.T)
        if self.kind == "cylinder":
            return cylinder(self.size[0], self.size[1], self.T)
        if self.kind == "capsule":
            r, length = self.size
            ends = []
            for sign in (-1.0, 1.0):
                cap = o3d.geometry.TriangleMesh.create_sphere(r, resolution=CIRCLE_RESOLUTION // 2)
                cap.translate((0.0, 0.0, sign * length / 2))
                ends.append(cap.transform(self.T))
            return merge(cylinder(r, length, self.T), *ends)
        sphere = o3d.geometry.TriangleMesh.create_sphere(1.0, resolution=CIRCLE_RESOLUTION // 2)
        sphere.vertices = o3d.utility.Vector3dVector(
            np.asarray(sphere.vertices) * np.asarray(self.size)
        )
        sphere.compute_vertex_normals()
        return sphere.transform(self.T)


def to_parts(solids: list[Solid]) -> list[Part]:
    """One open3d :class:`Part` per solid (same order, so ids match across renderers)."""
    return [Part(s.name, s.mesh(), np.asarray(s.albedo)) for s in solids]
