"""Scene parts: open3d triangle meshes (boxes, cylinders, discs, tori) with a name and an albedo.

Every factory takes a 4x4 pose ``T`` of the primitive's own frame in ``base_link``; the
primitive is centred on that frame's origin (see each function for its axes).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import open3d as o3d

__all__ = ["Part", "box", "cylinder", "frame_from_axes", "merge", "torus", "translation"]

#: Facets around a circle: small enough to keep a scene fast, enough for a 6 mm rod.
CIRCLE_RESOLUTION = 32


@dataclass
class Part:
    """One labelled object of a scene: its mesh (in ``base_link``) and colour.

    Attributes
    ----------
    name
        Label of the part in the scene's segmentation truth (e.g. ``"rod"``, ``"seam"``).
    mesh
        Legacy open3d triangle mesh, already placed in ``base_link``.
    albedo
        RGB reflectance in [0, 1].
    """

    name: str
    mesh: o3d.geometry.TriangleMesh
    albedo: np.ndarray

    def __post_init__(self) -> None:
        self.albedo = np.clip(np.asarray(self.albedo, dtype=np.float64).reshape(3), 0.0, 1.0)
        if len(self.mesh.triangles) == 0:
            raise ValueError(f"part {self.name!r} has an empty mesh")


def translation(xyz: np.ndarray | list[float]) -> np.ndarray:
    """4x4 pure translation."""
    T = np.eye(4)
    T[:3, 3] = np.asarray(xyz, dtype=np.float64)
    return T


def frame_from_axes(
    origin: np.ndarray, x: np.ndarray, y: np.ndarray | None = None, z: np.ndarray | None = None
) -> np.ndarray:
    """4x4 pose from an origin and two of its axes (the third by the right-hand rule).

    ``x`` is kept exactly; the second given axis is orthogonalised against it.
    """
    x = np.asarray(x, dtype=np.float64)
    x = x / np.linalg.norm(x)
    if z is not None:
        z = np.asarray(z, dtype=np.float64)
        z = z - x * (x @ z)
        z /= np.linalg.norm(z)
        y = np.cross(z, x)
    elif y is not None:
        y = np.asarray(y, dtype=np.float64)
        y = y - x * (x @ y)
        y /= np.linalg.norm(y)
        z = np.cross(x, y)
    else:
        raise ValueError("frame_from_axes needs y or z besides x")
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, y, z])
    T[:3, 3] = np.asarray(origin, dtype=np.float64)
    return T


def _placed(mesh: o3d.geometry.TriangleMesh, T: np.ndarray) -> o3d.geometry.TriangleMesh:
    T = np.asarray(T, dtype=np.float64)
    if T.shape != (4, 4):
        raise ValueError(f"primitive pose must be 4x4, got {T.shape}")
    mesh.transform(T)
    return mesh


def box(size: tuple[float, float, float] | np.ndarray, T: np.ndarray) -> o3d.geometry.TriangleMesh:
    """Box of edge lengths ``size`` (along the frame's x, y, z), centred on ``T``'s origin."""
    sx, sy, sz = (float(s) for s in size)
    if min(sx, sy, sz) <= 0:
        raise ValueError(f"box size must be positive, got {size}")
    mesh = o3d.geometry.TriangleMesh.create_box(sx, sy, sz)
    mesh.translate((-sx / 2, -sy / 2, -sz / 2))
    return _placed(mesh, T)


def cylinder(radius: float, height: float, T: np.ndarray) -> o3d.geometry.TriangleMesh:
    """Closed cylinder along the frame's z, centred on ``T``'s origin (a disc when thin)."""
    if radius <= 0 or height <= 0:
        raise ValueError(f"cylinder radius and height must be positive, got {radius}, {height}")
    mesh = o3d.geometry.TriangleMesh.create_cylinder(
        radius=float(radius), height=float(height), resolution=CIRCLE_RESOLUTION, split=1
    )
    return _placed(mesh, T)


def torus(radius: float, tube_radius: float, T: np.ndarray) -> o3d.geometry.TriangleMesh:
    """Torus around the frame's z (lying in its xy-plane), centred on ``T``'s origin."""
    if tube_radius <= 0 or radius <= tube_radius:
        raise ValueError(f"torus needs 0 < tube_radius < radius, got {tube_radius}, {radius}")
    mesh = o3d.geometry.TriangleMesh.create_torus(
        torus_radius=float(radius),
        tube_radius=float(tube_radius),
        radial_resolution=CIRCLE_RESOLUTION,
        tubular_resolution=16,
    )
    return _placed(mesh, T)


def merge(*meshes: o3d.geometry.TriangleMesh) -> o3d.geometry.TriangleMesh:
    """One mesh made of several (for a part built from a few primitives)."""
    if not meshes:
        raise ValueError("merge needs at least one mesh")
    out = o3d.geometry.TriangleMesh()
    for m in meshes:
        out += m
    return out
