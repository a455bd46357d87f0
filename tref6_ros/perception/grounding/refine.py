"""The geometric half of grounding: anchor point, surface normal and interaction point.

Rules (what :func:`~tref6_ros.perception.grounding.task_frame.extract_task_frame` applies):

Refined point ("anchor"). The influence point moves to the segmented feature, onto a point
chosen by the feature's shape class so that the demonstration (influence point known, with
its inference error) and a new scene (``influence_point=None``) land on the same physical
point; the influence point itself only picks the segment (the one nearest to it):

- rod / pin (``rod``): its top centre, a single point: the axis is the principal direction
  of the rod's points, shifted away from the camera by pi/4 times the radius (the visible
  half-cylinder's mean lies that much in front of the axis; radius = sqrt(3) x the points'
  spread across the view), and the top is the median axial position of the points within
  ``rod_top_band_m`` of the top (the cap and the rim, robust to depth noise);
- seam / strip (``strip``): the point of its centre line (principal axis through its
  centroid, clamped to its extent) level with the interaction point, i.e. the foot of the
  interaction point on that line: for the authors' taped seam, the hinge-axis point at
  handle height (an along-the-seam error of the inferred point would otherwise carry over);
- stain, object, handle: their centroid, a single point;
- plane: the mask's 3D point nearest the influence point (nearest the interaction point in a
  new scene): the plain "nearest 3D point of the mask".

``anchor="nearest"`` uses that plain rule for every class.

Normal. Rods: the normal of the surface they stand on (the valid depth in an image box
``surface_radius_m`` wide at the rod's range, its mask and depth edges left out: a RANSAC
plane, MAD-tightened) when that lies within ``max_rod_tilt_deg`` of the axis of the rod's own
points (PCA), else that axis; pointing to the camera's side. A rod seen along its axis (no
clear one in its points) takes the surface's normal, and is refused when that surface is
seen more than ``max_end_on_deg`` off its normal (it would show its length). Its axis point:
a least-squares circle through its side points, or its cap's centroid (:func:`rod_centre`).

Everything else, with ``normal_support="surface"`` (default): the normal of the feature's
*carrier plane* (:func:`carrier`, :mod:`~tref6_ros.perception.grounding.surface`), fitted
over ``surface_radius_m`` without the feature's own pixels and depth edges, parallel to the
feature's own face; a fit whose residuals fill its inlier band (RMS over ``max_rms_ratio`` of
it: two surfaces) is refused by the caller. When no carrier plane is found (a feature filling
the window), the local fit: the points within ``normal_radius_m`` (at most
``normal_max_nn``) of the refined point by open3d's KD-tree and a PCA, oriented towards the
camera; those points are the inliers of an open3d RANSAC plane through the valid depth points
around the feature *without the feature's own pixels* (its mask dilated by ``exclude_px``: a
seam standing 4 mm proud of a door would tilt the fit) and without the pixels at depth
discontinuities (``edge_jump_m``, scaled like the segmenter's); a feature so large that
nothing else is near (a board, a plane) keeps its own points. ``"mask"``: only the feature's
own points. Every fit reports its uncertainty (:class:`SurfaceFit`): the standard deviation
of the normal's (or the axis's) direction from the inliers' covariance,
sqrt(lambda_min / ((n - 3) lambda_mid)), and the number of inliers.

Interaction point: the centre of the interaction feature's visible 3D points: their centroid,
moved along their principal axis to the middle of their extent there (2nd-98th percentile),
because a part seen from above shows more of its upper end (a vertical handle's visible
points centre ~1 cm above its middle).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import open3d as o3d
from scipy.optimize import least_squares

from tref6_ros.perception.grounding.rgbd import RGBD
from tref6_ros.perception.grounding.segmentation import GroundingAmbiguous, depth_edges
from tref6_ros.perception.grounding.shapes import (
    Segment,
    dilate,
    direction_std_deg,
    dominant_plane,
    pca,
)
from tref6_ros.perception.grounding.surface import (
    CarrierPlane,
    carrier_plane,
    tighten,
    window_points,
)
from tref6_ros.perception.grounding.vocabulary import PLANE, ROD, STRIP

#: The surface support keeps at most this many points (an even stride over the window).
SUPPORT_POINTS = 2000


@dataclass(frozen=True)
class RefineParams:
    """Parameters of the geometric half (section ``refine`` of grounding.yaml)."""

    normal_radius_m: float = 0.04
    normal_max_nn: int = 1000
    normal_support: str = "surface"
    plane_inlier_m: float = 0.006
    min_points: int = 20
    min_normal_points: int = 10
    max_flatness: float = 0.3
    min_width_px: float = 0.75
    rod_top_band_m: float = 0.006
    max_normal_deviation_deg: float = 25.0
    anchor: str = "shape"
    exclude_px: int = 2
    edge_jump_m: float = 0.015
    max_normal_std_deg: float = 0.5
    max_radius_growth: float = 2.0
    surface_radius_m: float = 0.12
    max_rms_ratio: float = 0.45
    max_height_m: float = 0.1
    max_rod_tilt_deg: float = 20.0
    max_end_on_deg: float = 45.0

    def __post_init__(self) -> None:
        if self.normal_support not in ("surface", "mask"):
            raise ValueError(
                f"normal_support must be 'surface' or 'mask', got {self.normal_support!r}"
            )
        if self.anchor not in ("shape", "nearest"):
            raise ValueError(f"anchor must be 'shape' or 'nearest', got {self.anchor!r}")
        if self.normal_radius_m <= 0 or self.normal_max_nn < 3:
            raise ValueError("normal_radius_m must be > 0 and normal_max_nn >= 3")
        if self.exclude_px < 0 or self.edge_jump_m <= 0:
            raise ValueError("exclude_px must be >= 0 and edge_jump_m > 0")
        if self.max_normal_std_deg <= 0 or self.max_radius_growth < 1:
            raise ValueError("max_normal_std_deg must be > 0 and max_radius_growth >= 1")
        if self.surface_radius_m <= 0 or not 0 < self.max_rms_ratio < 1 or self.max_height_m <= 0:
            raise ValueError(
                "surface_radius_m and max_height_m must be > 0 and max_rms_ratio in (0, 1)"
            )
        if not 0 < self.max_rod_tilt_deg < 90 or not 0 < self.max_end_on_deg < 90:
            raise ValueError("max_rod_tilt_deg and max_end_on_deg must lie in (0, 90)")


@dataclass(frozen=True)
class SurfaceFit:
    """A fitted direction: the surface normal (or a rod's axis) and how well it is known.

    Attributes
    ----------
    normal : (3,) unit vector, towards the camera's side.
    std_deg : standard deviation of its direction, degrees (from the inliers' covariance).
    inliers : number of points the fit rests on.
    """

    normal: np.ndarray
    std_deg: float
    inliers: int


def carrier(
    image: RGBD, segment: Segment, near: np.ndarray | None, params: RefineParams
) -> CarrierPlane | None:
    """The plane of the surface carrying a flush feature, fitted within
    ``surface_radius_m`` of its point nearest ``near`` (its centroid without one); see
    :func:`~tref6_ros.perception.grounding.surface.carrier_plane`. Inlier distance and depth
    edges as for the local fit (``plane_inlier_m``, ``edge_jump_m``, scaled by the noise).
    """
    reference = segment.centroid if near is None else np.asarray(near, float)
    anchor = segment.points[int(np.argmin(np.linalg.norm(segment.points - reference, axis=1)))]
    z = max(float(image.camera.to_camera(anchor)[0, 2]), 1e-3)
    inlier = params.plane_inlier_m * image.tolerance_scale * max(1.0, z * z)
    jump = params.edge_jump_m * image.tolerance_scale
    edges = image.memo(("depth_edges", jump), lambda: depth_edges(image.depth, jump))
    return carrier_plane(image, segment, anchor, params.surface_radius_m, inlier,
                         params.exclude_px, edges, params.min_points)


def require_points(segment: Segment, what: str, params: RefineParams) -> None:
    """Quality gate: the mask is not empty and has at least ``min_points`` valid depth points.

    Raises
    ------
    ValueError
        Naming the mask and the counts.
    """
    pixels = int(np.count_nonzero(segment.mask))
    if pixels == 0:
        raise ValueError(f"{what}: mask empty")
    if segment.n_points < params.min_points:
        raise ValueError(
            f"{what}: too few valid depth points ({segment.n_points} of {pixels} "
            f"mask pixels have depth; need {params.min_points})"
        )


def _towards(vector: np.ndarray, direction: np.ndarray) -> np.ndarray:
    return vector if vector @ direction >= 0 else -vector


def rod_axis(
    segment: Segment,
    image: RGBD,
    axis: np.ndarray | None = None,
    params: RefineParams | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """(point on the axis, unit direction towards the camera's side) of a rod's points;
    the direction is ``axis`` when given (the normal of the surface it stands on), else the
    points' principal one. The point: the centroid moved away from the camera by pi/4 of
    the radius (the visible half-cylinder's bias), refined with ``params`` by
    :func:`rod_centre` (a thick rod's circle, or its cap seen from above).
    """
    to_camera = image.camera.position - segment.centroid
    direction = _towards(segment.axes[:, 0] if axis is None else np.asarray(axis), to_camera)
    view = -to_camera / np.linalg.norm(to_camera)
    across_view = view - direction * (view @ direction)
    norm = np.linalg.norm(across_view)
    if norm < 1e-6:  # looking along the rod: no visible-side bias to correct
        return segment.centroid, direction
    across_view /= norm
    lateral = np.cross(direction, across_view)
    radius = np.sqrt(3.0) * np.std((segment.points - segment.centroid) @ lateral)
    centre = segment.centroid + across_view * (np.pi / 4.0) * radius
    if params is not None:
        centre = rod_centre(segment.points, direction, centre, radius, image, params)
    return centre, direction


def rod_centre(
    points: np.ndarray,
    direction: np.ndarray,
    centre: np.ndarray,
    radius: float,
    image: RGBD,
    params: RefineParams,
) -> np.ndarray:
    """A point on a rod's axis from its points seen across the axis.

    The points below the top band (``rod_top_band_m``) lie on the side: a least-squares
    circle (scipy ``least_squares``, soft-L1 loss at the depth noise) through their
    projection orthogonal to the axis gives the axis, kept when its radius is within a
    factor 2 of the spread's and its centre within two radii of ``centre``. Else the cap
    (the points in the band, a whole disc seen from above) gives it by its centroid when it
    holds at least ``min_normal_points``; else ``centre`` stays.
    """
    e1 = np.cross(direction, [1.0, 0.0, 0.0])
    if np.linalg.norm(e1) < 0.1:
        e1 = np.cross(direction, [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(direction, e1)
    rel = points - centre
    q, t = rel @ np.column_stack([e1, e2]), rel @ direction
    band = params.rod_top_band_m * image.tolerance_scale
    cap = t >= np.sort(t)[-min(3, len(t))] - band
    z = max(float(np.median(image.camera.to_camera(points)[:, 2])), 1e-3)
    noise = params.plane_inlier_m * image.tolerance_scale * max(1.0, z * z) / 3.0
    side = q[~cap]
    if len(side) >= params.min_normal_points and radius > 0:
        fit = least_squares(lambda p: np.hypot(*(side - p[:2]).T) - p[2], [0.0, 0.0, radius],
                            loss="soft_l1", f_scale=noise)
        c, r = fit.x[:2], fit.x[2]
        if 0.5 * radius <= r <= 2.0 * radius and np.hypot(*c) <= 2.0 * radius:
            return centre + c[0] * e1 + c[1] * e2
    if cap.sum() >= params.min_normal_points:
        c = q[cap].mean(axis=0)
        return centre + c[0] * e1 + c[1] * e2
    return centre


def rod_top(
    segment: Segment, image: RGBD, params: RefineParams, axis: np.ndarray | None = None
) -> np.ndarray:
    """Top centre of a rod (see the module docstring), along ``axis`` when given."""
    point, direction = rod_axis(segment, image, axis, params)
    t = (segment.points - point) @ direction
    ranked = np.sort(t)
    high = ranked[-min(3, len(ranked))]
    band = params.rod_top_band_m * image.tolerance_scale
    return point + float(np.median(t[t >= high - band])) * direction


def anchor_point(
    segment: Segment,
    shape: str,
    influence_point: np.ndarray | None,
    interaction_point: np.ndarray,
    image: RGBD,
    params: RefineParams,
    axis: np.ndarray | None = None,
) -> np.ndarray:
    """The refined point (rules in the module docstring); ``axis``: a rod's direction."""
    if params.anchor == "nearest" or shape == PLANE:
        reference = interaction_point if influence_point is None else influence_point
        d = np.linalg.norm(segment.points - reference, axis=1)
        return segment.points[int(np.argmin(d))]
    if shape == ROD:
        return rod_top(segment, image, params, axis)
    if shape == STRIP:
        axis = segment.axes[:, 0]
        t = (segment.points - segment.centroid) @ axis
        along = float((interaction_point - segment.centroid) @ axis)
        return segment.centroid + float(np.clip(along, t.min(), t.max())) * axis
    return segment.centroid


def image_width_px(image: RGBD, points: np.ndarray) -> float:
    """Spread (std, pixels) of the points' image projections across their main image line.

    Points seen along one pixel line span no surface the camera can measure (their 3D
    spread across that line is depth noise), whatever their 3D eigenvalues say.
    """
    uv, _ = image.camera.project(points)
    uv = uv[np.all(np.isfinite(uv), axis=1)]
    if len(uv) < 3:
        return 0.0
    return float(np.sqrt(max(np.linalg.eigvalsh(np.cov(uv.T))[0], 0.0)))


def _support_window(
    image: RGBD, segment: Segment, anchor: np.ndarray, params: RefineParams
) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Valid points within ``normal_radius_m`` of the anchor (strided), whether each is the
    feature's own (its mask), whether each may carry the surface (not the feature's dilated
    mask, not a depth edge), and the inlier distance at the anchor's range.
    """
    radius = params.normal_radius_m
    u, v = image.pixel_of(anchor, "refined point")
    z = max(float(image.camera.to_camera(anchor)[0, 2]), 1e-3)
    inlier = params.plane_inlier_m * image.tolerance_scale * max(1.0, z * z)
    half = int(np.ceil(radius * max(image.camera.fx, image.camera.fy) / z)) + 2
    box = image.box_mask(round(u) - half, round(v) - half, round(u) + half + 1, round(v) + half + 1)
    points, index = image.points_of(box)
    close = np.linalg.norm(points - anchor, axis=1) <= radius
    step = -(-int(close.sum()) // SUPPORT_POINTS)  # a close camera sees thousands
    points, index = points[close][::step], index[close][::step]
    jump = params.edge_jump_m * image.tolerance_scale
    edges = image.memo(("depth_edges", jump), lambda: depth_edges(image.depth, jump))
    own = segment.mask.ravel()[index]
    near_feature = dilate(segment.mask, params.exclude_px).ravel()[index]
    carrier = ~(near_feature | dilate(edges, 1).ravel()[index])
    return points, own, carrier, inlier


def _stands_proud(carrier: np.ndarray, own: np.ndarray, inlier: float) -> bool:
    """Whether the feature's points lie off the plane of the surface around it.

    Off = their median distance from the surrounding points' RANSAC plane exceeds the
    surrounding inliers' robust spread (1.4826 MAD, one standard deviation): a seam standing
    3-5 mm proud on a good sensor is; flush tape is not, nor is a proud seam lost in a noisy
    sensor's scatter (its points then steady the fit more than they tilt it).
    """
    if len(own) < 3 or len(carrier) < 3:
        return len(own) >= 3
    keep = dominant_plane(carrier, inlier)
    centre = carrier[keep].mean(axis=0)
    normal = pca(carrier[keep])[1][:, 0]
    spread = 1.4826 * float(np.median(np.abs((carrier[keep] - centre) @ normal)))
    offset = abs(float(np.median((own - centre) @ normal)))
    return offset > max(spread, 1e-4)


def _surface_support(
    image: RGBD, segment: Segment, anchor: np.ndarray, params: RefineParams, exclude: bool = True
) -> np.ndarray:
    """Points of the surface the feature lies on, within ``normal_radius_m`` of the anchor.

    A first plane from the feature's own nearby points selects the valid depth points around
    it that lie within a slab about that plane; of those, the ones off the feature (dilated
    mask) and off depth edges are the candidates (all of them when too few are left: a
    feature filling the window is its own surface), with the feature's own points back in
    when it lies flush (:func:`_stands_proud`); an open3d RANSAC plane through them keeps
    its inliers, and of those only the points whose own open3d normal (estimated over a third
    of the radius) is within ``max_normal_deviation_deg`` of the plane's: so a table or a side
    wall meeting the feature's surface at an edge stays out (unless that drops more than half
    the inliers: then the per-point normals are noise, not another surface).
    """
    radius = params.normal_radius_m
    points, own, carrier, inlier = _support_window(image, segment, anchor, params)
    if own.sum() >= params.min_normal_points and image_width_px(image, points[own]) >= (
        params.min_width_px
    ):
        first = pca(points[own])[1][:, 0]
        slab = np.abs((points - points[own].mean(axis=0)) @ first) <= 2.0 * inlier
        points, carrier, own = points[slab], carrier[slab], own[slab]
    enough = carrier.sum() >= max(params.min_normal_points, 0.2 * len(points))
    if exclude and enough and image_width_px(image, points[carrier]) >= params.min_width_px:
        if _stands_proud(points[carrier], points[own], inlier):
            points = points[carrier]
        else:  # flush with its surface: its points are more of that surface
            points = points[carrier | own]
    if len(points) < params.min_normal_points:
        return points
    keep = dominant_plane(points, inlier)
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    cloud.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius / 3.0, 30))
    aligned = np.abs(np.asarray(cloud.normals) @ pca(points[keep])[1][:, 0])
    agree = keep & (aligned >= np.cos(np.deg2rad(params.max_normal_deviation_deg)))
    # per-point normals too noisy to judge (a noisy sensor, a sparse ring around a mark):
    # the plane's inliers stand
    return points[agree] if agree.sum() >= 0.5 * keep.sum() else points[keep]


def surface_normal(
    image: RGBD,
    segment: Segment,
    shape: str,
    anchor: np.ndarray,
    params: RefineParams,
    stands_out: bool = True,
) -> SurfaceFit:
    """Unit normal at the refined point (module docstring), pointing towards the camera.

    The normal is the smallest principal direction of the ``normal_max_nn`` support points
    nearest the anchor within ``normal_radius_m`` (open3d KD-tree); for a rod, its axis (or,
    when its points show none and it ``stands_out`` of its surroundings, the normal of the
    surface it stands on). When
    the normal's standard deviation exceeds ``max_normal_std_deg`` (a narrow strip of
    surface beside a seam, a noisy sensor), the window grows by 1.5 up to
    ``max_radius_growth`` times the radius, keeping the last fit that succeeded.

    Raises
    ------
    ValueError
        "normal undefined" when too few points lie near the anchor, or they are collinear,
        or they do not lie on a surface.
    """
    if shape == ROD:
        if segment.extents[0] < 3.0 * max(segment.extents[1], 1e-6):
            if not stands_out:  # a flush mark called a pin: nothing stands on the surface
                raise ValueError(
                    "normal undefined: the rod's points show no clear axis (extents "
                    f"{np.round(segment.extents, 3).tolist()} m) and it does not stand out"
                )
            fit = _standing_on(image, segment, params)
            to_camera = image.camera.position - segment.centroid
            seen_at = np.degrees(np.arccos(abs(fit.normal @ to_camera) / np.linalg.norm(to_camera)))
            if seen_at > params.max_end_on_deg:  # a rod seen that obliquely shows its length
                raise GroundingAmbiguous(
                    f"the rod's points show no axis (extents "
                    f"{np.round(segment.extents, 3).tolist()} m), as if seen end-on, but the "
                    f"surface around it is seen {seen_at:.0f} deg off its normal: the rod is "
                    "hidden or is not standing on that surface"
                )
            return fit
        values = pca(segment.points)[0]
        std = direction_std_deg(values, segment.n_points, axis=True)
        own = SurfaceFit(rod_axis(segment, image)[1], std, segment.n_points)
        try:
            base = _standing_on(image, segment, params)
        except ValueError:
            return own
        # a rod stands square on its surface: that plane's normal, fitted to many more
        # points, is its axis unless the rod's own points clearly say otherwise
        if abs(float(base.normal @ own.normal)) >= np.cos(np.deg2rad(params.max_rod_tilt_deg)):
            return base
        return own
    radius, fit = params.normal_radius_m, None
    while fit is None or (
        params.normal_support == "surface"
        and fit.std_deg > params.max_normal_std_deg
        and radius * 1.5 <= params.max_radius_growth * params.normal_radius_m + 1e-9
    ):
        if fit is not None:  # too few points for a sure normal: a wider window
            radius *= 1.5
        try:
            fit = _plane_fit(image, segment, anchor, replace(params, normal_radius_m=radius))
        except ValueError:
            if fit is None:  # nothing left beside the feature is a surface: with its points
                return _plane_fit(image, segment, anchor, params, exclude=False)
            break
    return fit


def _standing_on(image: RGBD, segment: Segment, params: RefineParams) -> SurfaceFit:
    """A rod seen along its axis (its points show none): the normal of what it stands on.

    The surface is the valid depth around the rod's silhouette (in the image box spanning
    ``surface_radius_m`` about it at its range, its dilated mask and depth edges left out,
    an even pixel grid): its RANSAC plane, tightened
    (:func:`~tref6_ros.perception.grounding.surface.tighten`: a base's top and side are near
    the rod too), has the normal, towards the camera's side, that is the axis of a rod
    standing on it.

    Raises
    ------
    ValueError
        "normal undefined" when too few points surround the rod or they lie on no plane.
    """
    extents = np.round(segment.extents, 3).tolist()
    z = max(float(np.median(image.camera.to_camera(segment.points)[:, 2])), 1e-3)
    jump = params.edge_jump_m * image.tolerance_scale
    edges = image.memo(("depth_edges", jump), lambda: depth_edges(image.depth, jump))
    excluded = dilate(segment.mask, params.exclude_px + 1) | dilate(edges, 1)
    points, _ = window_points(image, segment.centroid, params.surface_radius_m, excluded,
                              ball=False)
    if len(points) < params.min_normal_points:
        raise ValueError(
            f"normal undefined: the rod's points show no clear axis (extents {extents} m) "
            f"and only {len(points)} surface points surround it"
        )
    inlier = params.plane_inlier_m * image.tolerance_scale * max(1.0, z * z)
    support = points[tighten(points, dominant_plane(points, inlier), inlier,
                             params.min_normal_points)]
    values, vectors = pca(support)
    if len(support) < params.min_normal_points or values[0] > params.max_flatness * values[1]:
        raise ValueError(
            f"normal undefined: the rod's points show no clear axis (extents {extents} m) "
            "and the surface around it is no plane"
        )
    normal = _towards(vectors[:, 0], image.camera.position - segment.centroid)
    return SurfaceFit(normal, direction_std_deg(values, len(support)), len(support))


def _plane_fit(
    image: RGBD,
    segment: Segment,
    anchor: np.ndarray,
    params: RefineParams,
    exclude: bool = True,
) -> SurfaceFit:
    """The normal from the support within ``params.normal_radius_m`` (see surface_normal);
    ``exclude=False`` keeps the feature's own pixels and the depth edges in the support.
    """
    to_camera = image.camera.position - anchor
    if params.normal_support == "surface":
        support = _surface_support(image, segment, anchor, params, exclude)
    else:
        support = segment.points
    if len(support) < params.min_normal_points:
        raise ValueError(
            f"normal undefined: {len(support)} points within "
            f"{params.normal_radius_m} m of the refined point (need "
            f"{params.min_normal_points})"
        )
    tree = o3d.geometry.KDTreeFlann(o3d.geometry.PointCloud(o3d.utility.Vector3dVector(support)))
    count, idx, _ = tree.search_hybrid_vector_3d(
        anchor, params.normal_radius_m, params.normal_max_nn
    )
    if count < params.min_normal_points:
        raise ValueError(
            f"normal undefined: {count} points within {params.normal_radius_m} m "
            f"of the refined point (need {params.min_normal_points})"
        )
    idx = np.asarray(idx, dtype=np.int64)
    width = image_width_px(image, support[idx])
    if width < params.min_width_px:
        raise ValueError(
            "normal undefined: the points near the refined point are collinear "
            f"(they span {width:.2f} px across one image line)"
        )
    values, vectors = pca(support[idx])
    if values[0] > params.max_flatness * values[1]:
        raise ValueError(
            "normal undefined: the points near the refined point do not lie on "
            f"a surface (eigenvalue ratio {values[0] / values[1]:.2f})"
        )
    normal = _towards(vectors[:, 0], to_camera)
    return SurfaceFit(normal, direction_std_deg(values, len(idx)), len(idx))


def interaction_centre(segment: Segment) -> np.ndarray:
    """The interaction point: centre of the feature's visible points (module docstring)."""
    axis = segment.axes[:, 0]
    lo, hi = np.percentile((segment.points - segment.centroid) @ axis, [2.0, 98.0])
    return segment.centroid + 0.5 * (lo + hi) * axis
