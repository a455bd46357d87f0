"""Headless RGB-D rendering by ray casting (open3d ``RaycastingScene``).

One ray per pixel centre through the (possibly distorted) camera model gives exact depth;
colour is the hit part's albedo times Lambert shading from one directional light plus an
ambient term, times the light's colour; the hit part's index is the segmentation truth.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import open3d as o3d

from tref6_ros.perception.camera import PinholeCamera
from tref6_ros.sim.scenes.primitives import Part

__all__ = ["Lighting", "RenderResult", "render"]


@dataclass(frozen=True)
class Lighting:
    """Simple shading: ``albedo * (ambient + diffuse * max(0, n . l))``, clipped to 1.

    Attributes
    ----------
    direction
        Direction *towards* the light in ``base_link`` (normalised on use).
    ambient, diffuse
        Weights of the two terms.
    colour
        RGB of the light, multiplying the shaded colour (its intensity and colour
        temperature; white by default).
    """

    direction: tuple[float, float, float] = (-0.4, 0.3, 1.0)
    ambient: float = 0.4
    diffuse: float = 0.6
    colour: tuple[float, float, float] = (1.0, 1.0, 1.0)


@dataclass
class RenderResult:
    """Exact render of a scene.

    Attributes
    ----------
    rgb
        (H, W, 3) uint8.
    depth
        (H, W) float32 optical-frame z (m), NaN where the ray hits nothing.
    ids
        (H, W) int32: 1 + index of the part hit, 0 for nothing.
    cos_incidence
        (H, W) float32 cosine between the surface normal and the reversed ray, in [0, 1]
        (1 = surface faces the camera, 0 = grazing); NaN where nothing is hit.
    """

    rgb: np.ndarray
    depth: np.ndarray
    ids: np.ndarray
    cos_incidence: np.ndarray


def render(
    parts: list[Part], camera: PinholeCamera, lighting: Lighting | None = None
) -> RenderResult:
    """Ray-cast ``parts`` as seen by ``camera``.

    Parameters
    ----------
    parts
        Scene parts, meshes in ``base_link``.
    camera
        Camera model and pose; distortion, if set, bends the rays as the lens would.
    lighting
        Shading parameters; the defaults of :class:`Lighting` when ``None``.
    """
    if not parts:
        raise ValueError("render needs at least one part")
    lighting = lighting or Lighting()
    scene = o3d.t.geometry.RaycastingScene()
    for part in parts:
        scene.add_triangles(o3d.t.geometry.TriangleMesh.from_legacy(part.mesh))

    origin, dirs = camera.pixel_rays()
    h, w = camera.height, camera.width
    d = dirs.reshape(-1, 3)
    rays = np.empty((d.shape[0], 6), dtype=np.float32)
    rays[:, :3] = origin
    rays[:, 3:] = d
    hit = scene.cast_rays(o3d.core.Tensor(rays))
    t = hit["t_hit"].numpy()
    gid = hit["geometry_ids"].numpy()
    normals = hit["primitive_normals"].numpy()

    valid = np.isfinite(t) & (gid != o3d.t.geometry.RaycastingScene.INVALID_ID)
    depth = np.where(valid, t, np.float32(np.nan))
    ids = np.where(valid, gid.astype(np.int32) + 1, 0).astype(np.int32)

    dirs32 = rays[:, 3:]
    unit = dirs32 / np.linalg.norm(dirs32, axis=1, keepdims=True)
    facing = np.einsum("ij,ij->i", normals, unit)
    cos_inc = np.where(valid, np.abs(facing), np.float32(np.nan))

    light = np.asarray(lighting.direction, dtype=np.float32)
    light /= np.linalg.norm(light)
    n_dot_l = normals @ light
    n_dot_l = np.where(facing > 0, -n_dot_l, n_dot_l)  # shade the side the camera sees
    shade = np.clip(lighting.ambient + lighting.diffuse * np.clip(n_dot_l, 0.0, None), 0.0, 1.0)
    albedo = np.zeros((len(parts) + 1, 3), dtype=np.float32)
    albedo[1:] = np.stack([p.albedo for p in parts])
    colour = albedo[ids] * (255.0 * shade.astype(np.float32))[:, None]
    colour *= np.asarray(lighting.colour, dtype=np.float32)
    rgb = np.rint(np.clip(colour, 0.0, 255.0)).astype(np.uint8)

    return RenderResult(
        rgb=rgb.reshape(h, w, 3),
        depth=depth.reshape(h, w),
        ids=ids.reshape(h, w),
        cos_incidence=cos_inc.reshape(h, w),
    )
