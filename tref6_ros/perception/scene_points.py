"""The scene as the camera saw it, as obstacle points for the collision check (ROS-free).

:func:`scene_points` back-projects a depth image into ``base_link`` and thins it with open3d's
voxel grid (one point, the centroid, per occupied voxel), so the cloud ground_node publishes
and dmp_node checks a plan against stays a few thousand points whatever the camera.
"""

from __future__ import annotations

import numpy as np
import open3d as o3d

from tref6_ros.perception.camera import PinholeCamera


def scene_points(depth: np.ndarray, camera: PinholeCamera, voxel: float) -> np.ndarray:
    """(N, 3) ``base_link`` points of every valid depth pixel, one per ``voxel`` (m) cube.

    Raises
    ------
    ValueError
        When ``voxel`` is not positive or the depth image does not fit the camera.
    """
    if not voxel > 0:
        raise ValueError(f"voxel must be > 0 m, got {voxel}")
    depth = np.asarray(depth)
    valid = np.isfinite(depth) & (depth > 0)
    points = camera.depth_to_points(depth, mask=valid)
    if not len(points):
        return np.zeros((0, 3))
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    return np.asarray(cloud.voxel_down_sample(float(voxel)).points)


__all__ = ["scene_points"]
