"""The public entry point: a 6-DoF task frame from one RGB-D frame and two descriptions.

:func:`extract_task_frame` segments the influence feature, fits the plane of the surface
carrying it (a flush feature; refused when no single plane), segments the interaction
feature among the things on that surface (a handle on its door), refines the influence
point onto the feature, takes the normal from that plane (a rod's from the surface it stands
on), takes the interaction point from the second mask and builds the frame with
:meth:`tref6_ros.frames.TaskFrame.from_normal_and_interaction` (z = normal, yz-plane through
the interaction point). The rules are in :mod:`~tref6_ros.perception.grounding.refine`.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field, fields
from typing import TYPE_CHECKING, Any

import numpy as np

from tref6_ros.frames import TaskFrame
from tref6_ros.perception.grounding import overlays
from tref6_ros.perception.grounding.config import section
from tref6_ros.perception.grounding.refine import (
    RefineParams,
    SurfaceFit,
    anchor_point,
    carrier,
    interaction_centre,
    require_points,
    surface_normal,
)
from tref6_ros.perception.grounding.rgbd import RGBD, pixel_of
from tref6_ros.perception.grounding.segmentation import (
    GroundingAmbiguous,
    OfflineSegmenter,
    Segmenter,
    make_segmenter,
)
from tref6_ros.perception.grounding.shapes import Segment, classify, make_segment
from tref6_ros.perception.grounding.surface import CarrierPlane
from tref6_ros.perception.grounding.vocabulary import HANDLE, ROD, parse_description

if TYPE_CHECKING:
    from tref6_ros.perception.camera import PinholeCamera

_LOG = logging.getLogger(__name__)


@dataclass(eq=False)
class TaskFrameResult:
    """What :func:`extract_task_frame` found.

    Attributes
    ----------
    frame : the task frame (origin = refined point, z = normal) in ``base_link``.
    refined_point, normal, interaction_point : (3,) base frame, metres / unit.
    feature_mask, interaction_mask : (H, W) bool masks of the two features.
    influence_point : the point given (None for a new scene).
    feature_shape : shape class the refinement rule was chosen by (``rod``, ``strip``...).
    timings_s : seconds spent per step (``segment_feature``, ``segment_interaction``,
        ``geometry``, ``total``).
    depth_tolerance_scale : how much the depth tolerances were widened for this frame's
        measured depth noise (1 = the reference sensor's or quieter).
    normal_std_deg : standard deviation of the normal's (a rod's axis's) direction, degrees,
        from the covariance of the points it was fitted to.
    normal_inliers : number of those points.
    confidence : how sure the segmenter is of the feature's segment, in [0, 1] (see
        :attr:`~tref6_ros.perception.grounding.segmentation.Candidate.confidence`; 1 for a
        backend that gives none).
    """

    frame: TaskFrame
    refined_point: np.ndarray
    normal: np.ndarray
    interaction_point: np.ndarray
    feature_mask: np.ndarray = field(repr=False)
    interaction_mask: np.ndarray = field(repr=False)
    influence_point: np.ndarray | None
    feature_shape: str
    timings_s: dict[str, float] = field(default_factory=dict)
    depth_tolerance_scale: float = 1.0
    normal_std_deg: float = 0.0
    normal_inliers: int = 0
    confidence: float = 1.0

    def summary(self) -> dict[str, Any]:
        """The result's numbers for status lines (positions to 0.1 mm, axes to 1e-4).

        ``refined_point`` only when an influence point was given (a demonstration).
        """
        out: dict[str, Any] = {
            "origin": self.frame.origin.round(4).tolist(),
            "z_axis": np.asarray(self.frame.rotation)[:, 2].round(4).tolist(),
        }
        if self.influence_point is not None:
            out["refined_point"] = self.refined_point.round(4).tolist()
        out.update(interaction_point=self.interaction_point.round(4).tolist(),
                   feature_shape=self.feature_shape,
                   depth_tolerance_scale=round(self.depth_tolerance_scale, 2),
                   normal_std_deg=round(self.normal_std_deg, 3),
                   normal_inliers=self.normal_inliers,
                   confidence=round(self.confidence, 3))
        return out

    def debug_image(
        self,
        rgb: np.ndarray,
        camera: PinholeCamera,
        trajectory: np.ndarray | None = None,
        axis_length: float = 0.05,
    ) -> np.ndarray:
        """Debug overlay: masks, trajectory, influence and refined points, frame axes."""
        return overlays.debug_image(
            rgb,
            camera,
            trajectory=trajectory,
            influence_point=self.influence_point,
            refined_point=self.refined_point,
            interaction_point=self.interaction_point,
            frame=self.frame,
            feature_mask=self.feature_mask,
            interaction_mask=self.interaction_mask,
            axis_length=axis_length,
        )


_REFINE_KEYS = {f.name for f in fields(RefineParams)}


def refine_params(**overrides: Any) -> RefineParams:
    """:class:`RefineParams` from grounding.yaml's ``refine`` section plus ``overrides``."""
    cfg = section("refine", overrides)
    unknown = set(cfg) - _REFINE_KEYS
    if unknown:
        raise ValueError(
            f"unknown refine parameters {sorted(unknown)}; known: {sorted(_REFINE_KEYS)}"
        )
    return RefineParams(**cfg)


def _shape_of(segmenter: Segmenter, description: str, segment) -> str:
    """Shape class: the description's word if it names one, else measured from the points."""
    query = parse_description(description)
    if query.shape is not None:
        return query.shape
    params = getattr(segmenter, "shape_params", None) or OfflineSegmenter().shape_params
    return classify(segment, params)


def _interaction_mask(
    segmenter: Segmenter,
    image: RGBD,
    interaction: str,
    feature: Segment,
    plane: CarrierPlane | None,
    params: RefineParams,
) -> np.ndarray:
    """Mask of the interaction feature: on the feature's surface when it has one.

    The offline segmenter looks first among the parts on that surface
    (:meth:`~tref6_ros.perception.grounding.segmentation.OfflineSegmenter.find_on`). A
    handle is mounted on the surface its door's seam lies on: none there is a refusal (one
    taken from the cabinet, the gripper or a distractor of another colour would be a wrong
    frame). Anything else may lie beside it (a brush on the table beside the board): with
    nothing on the surface, or equal rivals there, the whole image's segments, an equal
    rival told apart by its distance to the feature.

    Raises
    ------
    GroundingAmbiguous
        A handle with nothing of its colour on the feature's surface, or two equal there.
    """
    if not isinstance(segmenter, OfflineSegmenter):
        return np.asarray(segmenter.segment(image, interaction, hint=None), bool)
    if plane is not None:
        query = parse_description(interaction)
        try:
            found = segmenter.find_on(image, interaction, plane, params.max_height_m,
                                      feature.mask, near=feature.centroid,
                                      min_points=params.min_points)
        except GroundingAmbiguous:
            if query.shape == HANDLE:
                raise
            found = None  # equal rivals on the surface: the thing may lie beside it
        if found is not None:
            return found.segment.mask
        if query.shape == HANDLE:
            raise GroundingAmbiguous(
                f"nothing {query.colour or ''} on the surface the feature lies on answers "
                f"{interaction!r} (a handle stands on its door): the colour and the surface "
                "disagree"
            )
    return segmenter.find(image, interaction, near=feature.centroid).segment.mask


def extract_task_frame(
    rgb: np.ndarray,
    depth: np.ndarray,
    camera: PinholeCamera,
    influence_point: np.ndarray | None,
    feature: str,
    interaction: str,
    *,
    segmenter: str | Segmenter = "offline",
    adapt_to_noise: bool | None = None,
    **params: Any,
) -> TaskFrameResult:
    """Build the task frame of one RGB-D frame.

    Parameters
    ----------
    rgb : (H, W, 3) uint8 colour image.
    depth : (H, W) depth aligned with ``rgb``: float32 metres with NaN for no reading, or
        uint16 (16UC1) millimetres with 0 for no reading.
    camera : the camera that took both (its pose in ``base_link``).
    influence_point : (3,) inferred influence point in ``base_link``, or None in a new scene
        (then the feature's own anchor point is taken, see
        :mod:`~tref6_ros.perception.grounding.refine`).
    feature, interaction : descriptions of the influence feature and of where the robot
        interacts ("thin blue seam", "little metal door handle").
    segmenter : ``"offline"``, ``"grounded_sam"`` or a :class:`Segmenter` instance.
    adapt_to_noise : scale the depth tolerances by the frame's measured depth noise
        (:func:`~tref6_ros.perception.grounding.rgbd.tolerance_scale`); None keeps
        grounding.yaml's ``depth.adapt_to_noise``.
    **params : keys of :class:`~tref6_ros.perception.grounding.refine.RefineParams` override
        grounding.yaml's ``refine`` section; any other key goes to the segmenter's constructor.

    Raises
    ------
    GroundingAmbiguous
        (a ValueError) When the segmenter's cues disagree: no segment of the named colour
        near the influence point, or two segments answering the description equally well.
    ValueError
        With the reason: bad images, influence point not finite / behind the camera /
        outside the image, a mask empty or with too few valid depth points, the normal
        undefined, the normal parallel to the direction to the interaction point.
    """
    start = time.perf_counter()
    refine_overrides = {k: v for k, v in params.items() if k in _REFINE_KEYS}
    rparams = refine_params(**refine_overrides)
    if isinstance(segmenter, str):
        seg_params = {k: v for k, v in params.items() if k not in _REFINE_KEYS}
        segmenter = make_segmenter(segmenter, **seg_params)
    image = RGBD.from_images(rgb, depth, camera, adapt_to_noise=adapt_to_noise)
    point = None
    if influence_point is not None:
        point = np.asarray(influence_point, dtype=float).reshape(-1)
        pixel_of(camera, point, "influence point")  # gate: finite, in front, inside the image

    timings = {}
    t0 = time.perf_counter()
    confidence = 1.0
    if isinstance(segmenter, OfflineSegmenter):  # the one backend that rates its answer
        found = segmenter.find(image, feature, hint=point)
        feature_mask, confidence = found.segment.mask, found.confidence
    else:
        feature_mask = np.asarray(segmenter.segment(image, feature, hint=point), dtype=bool)
    timings["segment_feature"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    shape_params = getattr(segmenter, "shape_params", None) or OfflineSegmenter().shape_params
    feature_seg = make_segment(feature_mask, image, shape_params)
    require_points(feature_seg, f"feature {feature!r}", rparams)
    shape = _shape_of(segmenter, feature, feature_seg)
    surface = shape != ROD and rparams.normal_support == "surface"
    plane = carrier(image, feature_seg, point, rparams) if surface else None
    if plane is not None and plane.rms_ratio > rparams.max_rms_ratio:
        raise GroundingAmbiguous(
            f"the surface around {feature!r} is no single plane: its fit's residuals have an "
            f"RMS of {plane.rms_ratio:.2f} of the inlier band (a single noisy plane: "
            f"<= {rparams.max_rms_ratio}); a frame from it would be tilted"
        )
    timings["geometry"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    interaction_mask = _interaction_mask(segmenter, image, interaction, feature_seg, plane,
                                         rparams)
    timings["segment_interaction"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    interaction_seg = make_segment(interaction_mask, image, shape_params)
    require_points(interaction_seg, f"interaction {interaction!r}", rparams)
    interaction_point = interaction_centre(interaction_seg)
    stands_out = feature_seg.stand_out_fraction > shape_params.stand_out
    axis = None
    if shape == ROD:  # its axis first: the top lies along it
        fit = surface_normal(image, feature_seg, shape, feature_seg.centroid, rparams, stands_out)
        axis = fit.normal
    refined = anchor_point(feature_seg, shape, point, interaction_point, image, rparams, axis)
    pixel_of(camera, refined, "refined point")
    if plane is not None:
        fit = SurfaceFit(plane.normal, plane.std_deg, plane.inliers)
    elif shape != ROD:
        fit = surface_normal(image, feature_seg, shape, refined, rparams, stands_out)
    normal = fit.normal
    try:
        frame = TaskFrame.from_normal_and_interaction(refined, normal, interaction_point)
    except ValueError as err:
        raise ValueError(f"task frame undefined: {err}") from err
    timings["geometry"] += time.perf_counter() - t0
    timings["total"] = time.perf_counter() - start
    _LOG.debug(
        "task frame: %s %r at %s, normal %s",
        shape,
        feature,
        np.round(refined, 4),
        np.round(normal, 3),
    )
    return TaskFrameResult(
        frame,
        refined,
        normal,
        interaction_point,
        feature_mask,
        interaction_mask,
        point,
        shape,
        timings,
        image.tolerance_scale,
        fit.std_deg,
        fit.inliers,
        confidence,
    )
