"""The surface a feature lies on, fitted over its whole extent, and what stands on it.

A seam taped along a door's hinge edge lies millimetres from that edge: a few centimetres
around it hold as much cabinet rim as door face, and a plane through both is tilted by tens
of degrees. :func:`carrier_plane` fits the surface over a wide window (``surface_radius_m``)
instead, with the feature's own pixels (its mask dilated by ``exclude_px``) and the depth
edges left out: an open3d RANSAC plane refined by least squares
(:func:`~tref6_ros.perception.grounding.shapes.dominant_plane`). Its quality is measured, not
assumed: the normal's standard deviation from the inliers' covariance, the inliers' RMS
distance from the plane against the inlier distance (a plane through two surfaces has its
residuals spread evenly over the inlier band, RMS ~ 0.58 of it; one surface with Gaussian
noise ~ 0.35), and the share of the window it explains.

The plane's *region* is the image-connected set of pixels lying within the inlier distance of
it that holds most of the window's inliers (the door face, not another parallel surface);
its filled convex hull, with the feature, *outlines* the surface in the image. What stands
on the surface (a handle on a door, a brush on a board) lies inside the outline at a height
above the plane between ``-2 x inlier`` and ``max_height_m``: :func:`height_map` gives every
pixel's height without back-projecting the image.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from tref6_ros.perception.grounding.rgbd import RGBD
from tref6_ros.perception.grounding.shapes import (
    Segment,
    dilate,
    direction_std_deg,
    dominant_plane,
    pca,
)

#: The wide fit keeps at most this many points (an even pixel grid over the window).
WINDOW_POINTS = 3000
#: Planes tried in the window (the door face, the cabinet's side, the wall behind).
MAX_PLANES = 3
#: A feature's own points whose normal is surer than this (deg) give the carrier's attitude.
MAX_OWN_STD_DEG = 2.0
#: Inlier band of the refined plane, in robust standard deviations of its residuals.
TIGHTEN_SIGMAS = 2.5


@dataclass(eq=False)
class CarrierPlane:
    """A fitted supporting plane and its quality (see the module docstring).

    Attributes
    ----------
    point, normal : (3,) a point of the plane (inliers' centroid) and its unit normal
        towards the camera, ``base_link``.
    std_deg : standard deviation of the normal's direction (degrees).
    inliers : number of window points on the plane.
    share : fraction of the window's candidate points on the plane.
    rms_ratio : inliers' RMS distance from the plane over the inlier distance.
    inlier_m : inlier distance used (metres, at the window's range).
    outline : (H, W) bool, the filled convex hull of the plane's region (the pixels on it
        connected to the window's inliers) and the feature's mask.
    """

    point: np.ndarray
    normal: np.ndarray
    std_deg: float
    inliers: int
    share: float
    rms_ratio: float
    inlier_m: float
    outline: np.ndarray = field(repr=False)

    def standing(self, image: RGBD, mask: np.ndarray, heights: np.ndarray) -> np.ndarray:
        """(H, W) bool: the pixels of ``mask`` whose point stands on the surface, i.e. whose
        foot (the point moved down the normal by its height in ``heights``) projects inside
        the outline (a handle seen obliquely projects beside the door; its feet do not).
        """
        points, index = image.points_of(mask)
        out = np.zeros(self.outline.shape, dtype=bool)
        if len(points) == 0:
            return out
        feet = points - heights.ravel()[index][:, None] * self.normal
        uv, z = image.camera.project(feet)
        h, w = self.outline.shape
        u, v = np.round(uv[:, 0]), np.round(uv[:, 1])
        ok = (z > 0) & (u >= 0) & (u < w) & (v >= 0) & (v < h)
        ok[ok] = self.outline[v[ok].astype(int), u[ok].astype(int)]
        out.ravel()[index[ok]] = True
        return out


def height_map(image: RGBD, point: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """(H, W) height (m) of every pixel's depth point above the plane (NaN without depth).

    A pixel's point is C + z R (x, y, 1) (optical centre C, rotation R, normalised ray
    (x, y)), so its height is (C - point) . n + z ((x, y, 1) . R^T n).
    """
    cam = image.camera
    m = cam.T_base_camera[:3, :3].T @ np.asarray(normal, float)
    xy = cam._ray_grid
    offset = float((cam.position - np.asarray(point, float)) @ normal)
    return offset + image.depth * (xy[..., 0] * m[0] + xy[..., 1] * m[1] + m[2])


def window_points(
    image: RGBD, anchor: np.ndarray, radius: float, excluded: np.ndarray, ball: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """Valid points off ``excluded`` in the image box spanning ``radius`` about the anchor
    at its range, on an even pixel grid; with ``ball`` only those within ``radius`` of it
    in 3D (without: a rod seen end-on, its points far above the surface it stands on).
    """
    u, v = image.pixel_of(anchor, "refined point")
    z = max(float(image.camera.to_camera(anchor)[0, 2]), 1e-3)
    half = int(np.ceil(radius * max(image.camera.fx, image.camera.fy) / z)) + 2
    step = max(1, int(np.ceil(2 * half / np.sqrt(4 * WINDOW_POINTS))))
    grid = np.zeros(image.shape, dtype=bool)
    v0, u0 = max(0, round(v) - half), max(0, round(u) - half)
    grid[v0 : round(v) + half + 1 : step, u0 : round(u) + half + 1 : step] = True
    points, index = image.points_of(grid & ~excluded)
    if not ball:
        return points, index
    close = np.linalg.norm(points - anchor, axis=1) <= radius
    return points[close], index[close]


def carrier_plane(
    image: RGBD,
    segment: Segment,
    anchor: np.ndarray,
    radius: float,
    inlier: float,
    exclude_px: int,
    edges: np.ndarray,
    min_points: int,
) -> CarrierPlane | None:
    """The plane of the surface carrying ``segment`` (module docstring), or None when fewer
    than ``min_points`` points surround it or they span no plane.

    ``inlier`` is the RANSAC inlier distance at the anchor's range; ``edges`` the (H, W)
    depth-edge map left out with the feature's mask dilated by ``exclude_px``.
    """
    excluded = dilate(segment.mask, exclude_px) | dilate(edges, 1)
    points, index = window_points(image, anchor, radius, excluded)
    if len(points) < min_points:
        return None
    keep = _plane_of_feature(points, segment, inlier, min_points)
    if keep is None:
        return None
    keep = tighten(points, keep, inlier, min_points)
    values, vectors = pca(points[keep])
    if values[0] > 0.3 * values[1]:
        return None
    centre = points[keep].mean(axis=0)
    normal = vectors[:, 0]
    if normal @ (image.camera.position - centre) < 0:
        normal = -normal
    residual = (points[keep] - centre) @ normal
    rms_ratio = float(np.sqrt(np.mean(residual**2))) / inlier
    std = direction_std_deg(values, int(keep.sum()))
    h = height_map(image, centre, normal)
    on = np.isfinite(h) & (np.abs(h) <= inlier) & ~dilate(edges, 1)
    _, labels = cv2.connectedComponents(on.astype(np.uint8), connectivity=8)
    hits = labels.ravel()[index[keep]]
    hits = hits[hits > 0]
    if hits.size == 0:
        return None
    region = labels == np.bincount(hits).argmax()
    outline = _filled_hull(region | segment.mask)
    return CarrierPlane(centre, normal, std, int(keep.sum()), float(keep.mean()), rms_ratio,
                        float(inlier), outline)


def _plane_of_feature(
    points: np.ndarray, segment: Segment, inlier: float, min_points: int
) -> np.ndarray | None:
    """Inlier mask of the plane the feature lies on, or None.

    A feature that spans a surface of its own (a seam's or a stain's face, its normal's
    standard deviation under ``MAX_OWN_STD_DEG``) lies parallel to its carrier: the window's
    points are taken in the densest band ``inlier`` wide parallel to it, within
    ``3 x inlier`` of its height (the feature may stand proud); otherwise, of up to
    ``MAX_PLANES`` RANSAC planes, the largest that the feature's points lie on (median
    height within ``3 x inlier``).
    """
    own = segment.points
    values, vectors = pca(own)
    own_std = direction_std_deg(values, len(own))
    if values[0] <= 0.3 * values[1] and own_std <= MAX_OWN_STD_DEG:
        resid = (points - own.mean(axis=0)) @ vectors[:, 0]
        offsets = np.linspace(-3.0 * inlier, 3.0 * inlier, 25)
        counts = [np.count_nonzero(np.abs(resid - c) <= inlier) for c in offsets]
        keep = np.abs(resid - offsets[int(np.argmax(counts))]) <= inlier
        return keep if keep.sum() >= min_points else None
    left = np.ones(len(points), dtype=bool)
    best, best_count = None, 0
    for _ in range(MAX_PLANES):
        if left.sum() < max(min_points, 0.1 * len(points)):
            break
        idx = np.flatnonzero(left)
        on = dominant_plane(points[idx], inlier)
        keep = np.zeros(len(points), dtype=bool)
        keep[idx[on]] = True
        left &= ~keep
        if keep.sum() < min_points:
            continue
        centre = points[keep].mean(axis=0)
        normal = pca(points[keep])[1][:, 0]
        lies_on = abs(float(np.median((own - centre) @ normal))) <= 3.0 * inlier
        if lies_on and keep.sum() > best_count:
            best, best_count = keep, int(keep.sum())
    return best


def tighten(points: np.ndarray, keep: np.ndarray, inlier: float, min_points: int,
             rounds: int = 5) -> np.ndarray:
    """Inliers re-selected within ``TIGHTEN_SIGMAS`` robust standard deviations (1.4826 MAD
    of the inliers' residuals) of their least-squares plane, at most ``inlier`` away: a
    RANSAC band wide enough for the noise also holds a plane tilted across two surfaces (a
    door face and the rim behind it); the tighter band settles on the one with more points.
    """
    for _ in range(rounds):
        centre = points[keep].mean(axis=0)
        normal = pca(points[keep])[1][:, 0]
        resid = (points - centre) @ normal
        sigma = 1.4826 * float(np.median(np.abs(resid[keep])))
        new = np.abs(resid) <= min(inlier, TIGHTEN_SIGMAS * max(sigma, 1e-4))
        if new.sum() < min_points or np.array_equal(new, keep):
            break
        keep = new
    return keep


def _filled_hull(mask: np.ndarray) -> np.ndarray:
    """(H, W) bool: the filled convex hull of the mask's pixels (of its outer contours)."""
    m8 = mask.astype(np.uint8)
    contours, _ = cv2.findContours(m8, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    if contours:
        hull = cv2.convexHull(np.concatenate(contours))
        cv2.fillConvexPoly(m8, hull, 1)
    return m8.astype(bool)
