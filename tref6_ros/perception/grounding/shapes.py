"""What an image segment looks like in 3D: extents, principal axes, whether it stands out.

A :class:`Segment` is a pixel mask with the base-frame points of its valid depth readings.
:func:`classify` sorts it into the shape classes of
:mod:`~tref6_ros.perception.grounding.vocabulary` from three measurements:

- its extents along its principal axes (PCA of its points; 2nd to 98th percentile);
- the fraction of the pixels in a ring around it whose depth lies clearly *behind* the
  segment's nearby depth ("stands out": a rod before the table, a handle before the door) as
  opposed to level with it ("flush": a seam on the door, a stain on the board); elongated
  segments must stand out on both sides to be a rod (a tape along an edge does on one);
- its colour (a protruding grey part is taken for a metal handle).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cached_property

import cv2
import numpy as np
import open3d as o3d

from tref6_ros.perception.grounding.rgbd import RGBD
from tref6_ros.perception.grounding.vocabulary import HANDLE, OBJECT, PLANE, ROD, STAIN, STRIP


@dataclass(frozen=True)
class ShapeParams:
    """Thresholds of :func:`classify` (``segmentation.offline.shape`` in grounding.yaml)."""

    elongation: float = 3.0  # length / width above this: rod or strip
    plane_width_m: float = 0.10  # second extent above this: a plane
    stand_out: float = 0.3  # ring fraction behind the segment above this: stands out
    jump_m: float = 0.012  # ring depth this much behind the segment counts as behind
    ring_px: tuple[int, int] = (2, 6)  # ring between these dilation radii (pixels)


@dataclass(eq=False)
class Segment:
    """An image segment, its 3D points (base frame, metres) and their flat pixel indices.

    ``points`` may be a strided sample of the mask's valid pixels (see :func:`make_segment`);
    ``index`` always says which pixels they are.
    """

    mask: np.ndarray
    points: np.ndarray
    index: np.ndarray
    colour: str | None = None
    stand_out_fraction: float = 0.0
    two_sided_stand_out: float = 0.0

    @property
    def n_points(self) -> int:
        """Number of valid 3D points."""
        return int(len(self.points))

    @cached_property
    def centroid(self) -> np.ndarray:
        """Mean of the points."""
        return self.points.mean(axis=0)

    @cached_property
    def axes(self) -> np.ndarray:
        """(3, 3) principal axes as columns, largest spread first."""
        cov = np.cov((self.points - self.centroid).T) if self.n_points > 2 else np.eye(3)
        _, vectors = np.linalg.eigh(cov)
        return vectors[:, ::-1]

    @cached_property
    def extents(self) -> np.ndarray:
        """(3,) 2nd-to-98th-percentile spread along each principal axis, metres."""
        coords = (self.points - self.centroid) @ self.axes
        lo, hi = np.percentile(coords, [2.0, 98.0], axis=0)
        return hi - lo


def pca(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(eigenvalues ascending, eigenvectors as columns) of the points' covariance."""
    return np.linalg.eigh(np.cov((points - points.mean(axis=0)).T))


def direction_std_deg(values: np.ndarray, n: int, axis: bool = False) -> float:
    """Standard deviation (deg) of a PCA direction fitted to ``n`` points.

    ``values`` are the covariance's eigenvalues (ascending). A plane's normal (the smallest
    eigenvector) tilts by sqrt(l0 / ((n - 3) l1)); a line's axis (``axis=True``, the largest)
    by sqrt(l1 / ((n - 3) l2)).
    """
    lo, hi = (values[1], values[2]) if axis else (values[0], values[1])
    dof = max(n - 3, 1)
    return float(np.degrees(np.sqrt(max(lo, 0.0) / (dof * max(hi, 1e-12)))))


def dominant_plane(points: np.ndarray, inlier: float, rounds: int = 3) -> np.ndarray:
    """Mask of the points on the dominant plane: open3d RANSAC, then least-squares rounds.

    open3d's RANSAC runs in parallel threads and is not repeatable to the last sample; the
    least-squares rounds (PCA plane of the inliers, inliers re-selected) settle on the same
    plane from any good RANSAC start, so the same frame gives the same normal.
    """
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    o3d.utility.random.seed(0)
    _, first = cloud.segment_plane(inlier, 3, 100)
    keep = np.zeros(len(points), dtype=bool)
    keep[np.asarray(first, dtype=np.int64)] = True
    for _ in range(rounds):
        centre = points[keep].mean(axis=0)
        _, vectors = pca(points[keep])
        new = np.abs((points - centre) @ vectors[:, 0]) <= inlier
        if np.array_equal(new, keep) or new.sum() < 3:
            break
        keep = new
    return keep


def _disk(radius: int) -> np.ndarray:
    return cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1, 2 * radius + 1))


def dilate(mask: np.ndarray, radius: int) -> np.ndarray:
    """(H, W) bool: ``mask`` grown by a disc of ``radius`` pixels (itself when 0)."""
    if radius <= 0:
        return np.asarray(mask, dtype=bool)
    return cv2.dilate(np.asarray(mask, dtype=np.uint8), _disk(radius)).astype(bool)


def stand_out_fractions(
    mask: np.ndarray, depth: np.ndarray, params: ShapeParams
) -> tuple[float, float]:
    """(all-round, two-sided) fractions of the ring around ``mask`` lying behind it.

    A ring pixel is behind when its depth exceeds by ``jump_m`` the farthest segment depth
    within the outer ring radius (a grey-level dilation of the segment's depth), so a slanted
    surface the segment lies on does not count. The two-sided fraction is the smaller of the
    fractions on either side of the mask's principal image axis: a rod stands out on both
    sides, a tape along an edge on one only. Works on the mask's bounding box.
    """
    inner, outer = params.ring_px
    rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    if rows.size == 0:
        return 0.0, 0.0
    pad = outer + 2
    v0, v1 = max(0, rows[0] - pad), min(mask.shape[0], rows[-1] + pad + 1)
    u0, u1 = max(0, cols[0] - pad), min(mask.shape[1], cols[-1] + pad + 1)
    m, d = mask[v0:v1, u0:u1], depth[v0:v1, u0:u1]
    m8 = m.astype(np.uint8)
    ring = cv2.dilate(m8, _disk(outer)).astype(bool) & ~cv2.dilate(m8, _disk(inner)).astype(bool)
    # the silhouette's own pixels may read the background (flying pixels): the interior
    # decides how far the segment reaches, unless the segment is too thin to have one
    seen = m & np.isfinite(d)
    inside = cv2.erode(m8, np.ones((3, 3), np.uint8)).astype(bool) & seen
    body = inside if np.count_nonzero(inside) >= 3 else seen
    seg_depth = np.where(body, d, 0.0).astype(np.float32)
    near_seg = cv2.dilate(seg_depth, _disk(outer + 1))
    valid = ring & np.isfinite(d) & (near_seg > 0)
    if not np.any(valid):
        return 0.0, 0.0
    behind = d[valid] > near_seg[valid] + params.jump_m
    vs, us = np.nonzero(m)
    centre = np.array([us.mean(), vs.mean()])
    _, vectors = np.linalg.eigh(np.cov(np.vstack([us, vs])) if len(us) > 2 else np.eye(2))
    rv, ru = np.nonzero(valid)
    side = (np.column_stack([ru, rv]) - centre) @ vectors[:, 0] > 0  # across the main axis
    halves = [
        float(np.mean(behind[side == s])) if np.any(side == s) else 0.0 for s in (False, True)
    ]
    return float(np.mean(behind)), min(halves)


def make_segment(
    mask: np.ndarray,
    image: RGBD,
    params: ShapeParams,
    colour: str | None = None,
    max_points: int | None = None,
) -> Segment:
    """A :class:`Segment` of ``image`` with its points and stand-out fraction measured.

    With ``max_points``, a larger segment keeps an evenly strided sample of its pixels' points
    (enough for its shape class, and much faster for a wall or a table).
    """
    selected = mask
    if max_points is not None:
        index = np.flatnonzero(mask & image.valid)
        if len(index) > max_points:
            selected = np.zeros(mask.shape, dtype=bool)
            selected.ravel()[index[:: -(-len(index) // max_points)]] = True
    points, index = image.points_of(selected)
    scaled = replace(params, jump_m=params.jump_m * image.tolerance_scale)
    return Segment(mask, points, index, colour, *stand_out_fractions(mask, image.depth, scaled))


def classify(segment: Segment, params: ShapeParams) -> str:
    """Shape class of a segment (see the module docstring); needs >= 3 points."""
    length, width, _ = segment.extents
    if width > params.plane_width_m:
        return PLANE
    if length > params.elongation * max(width, 1e-6):
        return ROD if segment.two_sided_stand_out > params.stand_out else STRIP
    if segment.stand_out_fraction > params.stand_out:
        return HANDLE if segment.colour == "grey" else OBJECT
    return STAIN
