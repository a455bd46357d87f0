"""Segmentation of a described feature in an RGB-D frame, behind one small interface.

Backends (``segmenter=`` parameter, default ``segmentation.backend`` in grounding.yaml):

- ``"offline"``: :class:`OfflineSegmenter`, for descriptions made of colour and shape words
  ("thin blue seam", "vertical thin red pin", "little metal door handle"...): HSV colour
  segmentation (``cv2.inRange``) cut along depth discontinuities, connected components
  (``cv2.connectedComponentsWithStats``), parts standing out of a same-coloured plane split
  off it (open3d RANSAC plane), and the component whose 3D shape fits the shape word chosen
  (the selection rule below);
- ``"grounded_sam"``: :class:`~tref6_ros.perception.grounding.grounded_sam.GroundedSAMSegmenter`
  (GroundingDINO + SAM through ``transformers``, an optional extra).

Selection rule of the offline backend: the shape noun decides, the colour word ranks. A skill
learnt in one scene keeps that scene's words ("vertical thin red pin", "red cube", "blue
marker stain"); a new scene may hold the same kind of part in another colour, and an
open-vocabulary detector given a text whose colour is wrong still finds the part the noun
names. So, with :data:`COMPATIBILITY` scoring a segment's shape class against the noun's:

1. the named colour's segments are scored; if one is fully compatible (score 1), the best of
   them is taken, exactly as before (a distractor rod of another colour never wins);
2. otherwise the segments of every other colour are scored too, and if one scores higher than
   the named colour's best, the best-scoring segment of any colour is taken, with a logged
   warning naming the colour it has. Among equal scores the hint (3D point) decides when
   given; else, once segments under :data:`FRINGE_FRACTION` of the largest such one are
   dropped (edge fringes of another part), the colour word still ranks by family (a colour
   for a colour, a neutral tone for a neutral tone: "red cube" takes the green ring before a
   grey rod base), then the
   segment that shows its class's trait most clearly (stands out most for a rod, object or
   handle; lies most flush for a strip, stain or plane: "blue marker stain" takes the black
   stain before the brush's grey shaded side), then size;
3. otherwise the named colour's best segment is taken (a warning when even it scores 0).

A description without a shape noun is read by its colour alone (nothing else to go by).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field, replace
from typing import Any, Protocol

import cv2
import numpy as np

from tref6_ros.perception.grounding.config import build, section
from tref6_ros.perception.grounding.rgbd import RGBD
from tref6_ros.perception.grounding.shapes import (
    Segment,
    ShapeParams,
    classify,
    dominant_plane,
    make_segment,
    pca,
)
from tref6_ros.perception.grounding.surface import CarrierPlane, height_map
from tref6_ros.perception.grounding.vocabulary import (
    ACHROMATIC,
    COLOUR_RANGES,
    HANDLE,
    OBJECT,
    PLANE,
    ROD,
    STAIN,
    STRIP,
    FeatureQuery,
    chroma_mask,
    colour_mask,
    colour_of,
    has_hue,
    parse_description,
    same_family,
)

_LOG = logging.getLogger(__name__)

#: How well a found shape class answers a queried one (1 = exact; missing pairs = 0).
COMPATIBILITY: dict[tuple[str, str], float] = {
    **{(s, s): 1.0 for s in (ROD, STRIP, OBJECT, HANDLE, STAIN, PLANE)},
    (OBJECT, HANDLE): 0.8,
    (HANDLE, OBJECT): 0.8,
    (HANDLE, ROD): 0.6,
    (HANDLE, STRIP): 0.4,  # a plain bar handle barely standing out reads as a strip
    (HANDLE, STAIN): 0.3,  # ... a flat knob or plate as a stain
    (OBJECT, ROD): 0.3,
    (STRIP, ROD): 0.5,
    (ROD, STRIP): 0.5,
    (STAIN, OBJECT): 0.3,
    (OBJECT, STAIN): 0.4,
    (STRIP, STAIN): 0.3,
    (STAIN, STRIP): 0.3,
}


#: Shape classes of parts standing out of their surroundings (the others lie flush).
PROTRUDING = (ROD, OBJECT, HANDLE)
#: Without a hint, a substitute segment smaller than this fraction of the largest one that fits
#: as well is a fringe (JPEG ringing or shading at another part's edge), not the feature.
FRINGE_FRACTION = 0.2

#: Candidates keep at most this many 3D points for their shape class (a strided sample).
SAMPLE_POINTS = 3000

#: A named colour's segments all fitting the noun less than this (an unrelated class) give
#: way to another colour's segment of exactly the noun's class (strong shape evidence).
WEAK_FIT = 0.5
#: Weight a shape class compatible with nothing in the noun still keeps: a preference, no veto.
SHAPE_FLOOR = 0.25
#: A second segment of the named colour scoring more than this fraction of the best one's
#: likelihood (with a hint) or points (same shape class, without a hint) is an equal rival:
#: not twice less likely, nothing in the words tells them apart.
RIVAL_FRACTION = 0.5
#: Without a hint, shape preferences within this ratio are equally good (a rod for a
#: handle, 0.7, against an object, 0.85): ranking such candidates by class alone would be a
#: coin toss.
RIVAL_PREFERENCE = 0.75


#: A thing standing on the surface is of the named colour when this share of its pixels is.
ON_SURFACE_COLOUR = 0.8
#: ... or, for a neutral colour word, when at most this share of them is in a chromatic
#: colour's HSV range (dim light on a bluish steel reads neither grey nor blue).
NEUTRAL_HUED = 0.05


class GroundingAmbiguous(ValueError):
    """The cues disagree or do not single out one segment; the message names the ambiguity.

    A wrong task frame is worse than none: :func:`extract_task_frame` passes it on.
    """


def preference(score: float) -> float:
    """Weight of a shape compatibility ``score``: SHAPE_FLOOR + (1 - SHAPE_FLOOR) x score."""
    return SHAPE_FLOOR + (1.0 - SHAPE_FLOOR) * float(score)


def _touching(a: Candidate, b: Candidate) -> bool:
    """Whether two candidates are parts of one thing (their pixel masks touch or overlap)."""
    grown = cv2.dilate(a.segment.mask.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    return bool(np.any(grown & b.segment.mask))


class Segmenter(Protocol):
    """A segmentation backend: one description in, one (H, W) bool mask out."""

    name: str

    def segment(self, image: RGBD, description: str, hint: np.ndarray | None = None) -> np.ndarray:
        """Mask of the described feature; ``hint`` (3,) base-frame point disambiguates."""
        ...


@dataclass
class Candidate:
    """A segment the offline segmenter found, with its shape class."""

    segment: Segment
    shape: str
    score: float = 0.0
    distance: float = field(default=np.inf)
    confidence: float = 1.0


def depth_edges(depth: np.ndarray, jump_m: float) -> np.ndarray:
    """Pixels on the far side of a depth step: a 3x3 neighbour nearer by ``jump_m * max(1, z^2)``.

    The step grows with the square of range like the sensor's noise; missing depth is no edge.
    """
    valid = np.isfinite(depth)
    filled = np.where(valid, depth, np.float32(1e6)).astype(np.float32)
    nearest = cv2.erode(filled, np.ones((3, 3), np.uint8), borderType=cv2.BORDER_REPLICATE)
    limit = jump_m * np.maximum(1.0, np.where(valid, depth, 0.0) ** 2)
    return valid & (filled - nearest > limit)


def _kernel(radius: int) -> np.ndarray:
    return cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1, 2 * radius + 1))


class OfflineSegmenter:
    """Colour + shape-word segmentation with depth connectivity (no model needed).

    Parameters
    ----------
    min_component_px : components with fewer pixels (or valid 3D points) are dropped.
    depth_edge_m : depth step (at 1 m; scaled by range squared) that separates components.
    open_px, close_px : radii of the morphological opening / closing of each colour mask.
    plane_split_m : RANSAC inlier distance when splitting parts off a same-coloured plane.
    hint_radius_m : with a hint, a segment of the named colour must come this near it (the
        offline VLM's ``search_radius_m``: the demonstration's words were read there).
    shape : thresholds of :class:`~tref6_ros.perception.grounding.shapes.ShapeParams`.
    """

    name = "offline"

    def __init__(
        self,
        min_component_px: int = 12,
        depth_edge_m: float = 0.015,
        open_px: int = 0,
        close_px: int = 1,
        plane_split_m: float = 0.008,
        hint_radius_m: float = 0.06,
        shape: dict[str, Any] | None = None,
    ) -> None:
        if hint_radius_m <= 0:
            raise ValueError(f"hint_radius_m must be positive, got {hint_radius_m}")
        self.hint_radius_m = float(hint_radius_m)
        self.min_component_px = int(min_component_px)
        self.depth_edge_m = float(depth_edge_m)
        self.open_px, self.close_px = int(open_px), int(close_px)
        self.plane_split_m = float(plane_split_m)
        shape = dict(shape or {})
        if "ring_px" in shape:
            shape["ring_px"] = tuple(shape["ring_px"])
        self.shape_params = ShapeParams(**shape)

    # ------------------------------------------------------------------ candidates
    def _components(self, image: RGBD, mask: np.ndarray) -> list[np.ndarray]:
        m8 = mask.astype(np.uint8)
        if self.close_px > 0:
            m8 = cv2.morphologyEx(m8, cv2.MORPH_CLOSE, _kernel(self.close_px))
        if self.open_px > 0:
            m8 = cv2.morphologyEx(m8, cv2.MORPH_OPEN, _kernel(self.open_px))
        jump = self.depth_edge_m * image.tolerance_scale
        edges = image.memo(("depth_edges", jump), lambda: depth_edges(image.depth, jump))
        m8[~image.valid | edges] = 0
        count, labels, stats, _ = cv2.connectedComponentsWithStats(m8, connectivity=4)
        keep = [i for i in range(1, count) if stats[i, cv2.CC_STAT_AREA] >= self.min_component_px]
        return [labels == i for i in keep]

    def _split_off_plane(self, image: RGBD, segment: Segment) -> list[np.ndarray]:
        """Masks of the parts standing in front of the segment's dominant plane."""
        points = segment.points[:: max(1, len(segment.points) // 4000)]
        inlier = self.plane_split_m * image.tolerance_scale
        on_plane = dominant_plane(points, inlier)
        centre = points[on_plane].mean(axis=0)
        normal = pca(points[on_plane])[1][:, 0]
        if normal @ (image.camera.position - centre) < 0:
            normal = -normal
        height = (segment.points - centre) @ normal
        front = np.zeros(image.shape, dtype=bool)
        front.ravel()[segment.index[height > 2.0 * inlier]] = True
        return self._components(image, front)

    def candidates(self, image: RGBD, colour: str, by_hue: bool = False) -> list[Candidate]:
        """Every segment of ``colour`` (with depth readings), classified.

        By the colour's HSV range, or with ``by_hue`` by its cast-corrected Lab hue
        (:func:`~tref6_ros.perception.grounding.vocabulary.chroma_mask`: light the HSV
        ranges were not set for).
        """
        found = image.memo(("candidates", self._key, colour, by_hue),
                           lambda: self._candidates(image, colour, by_hue))
        return [replace(c) for c in found]  # the caller scores its own copies

    @property
    def _key(self) -> tuple:
        """What the candidates of an image depend on (memo key)."""
        return (self.min_component_px, self.depth_edge_m, self.open_px, self.close_px,
                self.plane_split_m, self.shape_params)

    def _candidates(self, image: RGBD, colour: str, by_hue: bool) -> list[Candidate]:
        if by_hue:
            masks = self._components(image, chroma_mask(*image.hue_chroma, colour))
        else:
            masks = self._components(image, colour_mask(image.hsv, colour))
        small = [m for m in masks if np.count_nonzero(m) <= SAMPLE_POINTS]
        if small:  # one back-projection for all the small ones
            image.points_of(np.logical_or.reduce(small))
        out = []
        for mask in masks:
            seg = make_segment(mask, image, self.shape_params, colour, SAMPLE_POINTS)
            if seg.n_points >= max(3, self.min_component_px):
                out.append(Candidate(seg, classify(seg, self.shape_params)))
        return out

    def split_candidates(self, image: RGBD, planes: list[Candidate]) -> list[Candidate]:
        """The parts standing out of same-coloured planes (a handle on a door of its colour)."""
        out = []
        for plane in planes:
            whole = make_segment(plane.segment.mask, image, self.shape_params)
            for sub in self._split_off_plane(image, whole):
                part = make_segment(
                    sub, image, self.shape_params, plane.segment.colour, SAMPLE_POINTS
                )
                if part.n_points >= max(3, self.min_component_px):
                    out.append(Candidate(part, classify(part, self.shape_params)))
        return out

    # ------------------------------------------------------------------ selection
    def find(
        self,
        image: RGBD,
        description: str | FeatureQuery,
        hint: np.ndarray | None = None,
        near: np.ndarray | None = None,
    ) -> Candidate:
        """The candidate that best answers ``description`` (the rule in the module docstring).

        With a hint (a demonstration's influence point) the named colour's segment the hint
        makes most likely is taken (:meth:`_nearest_hint`); without one the shape noun ranks
        the named colour's segments (never vetoing one), and another colour is taken only on
        strong shape evidence (with a warning). The result's ``confidence`` says how clearly
        it won. ``near`` (the other feature's centre, for the interaction) only breaks a tie
        between equal rivals (:meth:`_best_by_shape`).

        Raises
        ------
        GroundingAmbiguous
            When the cues disagree: no segment of the named colour within ``hint_radius_m``
            of the hint, or two segments of the named colour answer equally well.
        ValueError
            If the description names no known colour (and there is no hint to read one
            from), or no segment of that colour has depth readings and none of another
            colour fits the shape noun (mask empty).
        """
        query = (
            description if isinstance(description, FeatureQuery) else parse_description(description)
        )
        colour = self._query_colour(image, query, hint)
        found = self._colour_pool(image, colour, query, hint)
        if hint is not None:
            if has_hue(colour) and not any(c.distance <= self.hint_radius_m for c in found):
                found += self._scored(self.candidates(image, colour, by_hue=True), query, hint)
            return self._nearest_hint(found, colour, query, hint)
        best_score = max((c.score for c in found), default=0.0)
        if colour in ACHROMATIC and query.shape is not None and best_score < WEAK_FIT:
            found += self._scored(self.candidates(image, colour, by_hue=True), query, hint)
            best_score = max((c.score for c in found), default=0.0)
        if query.shape is not None and best_score < WEAK_FIT:
            other = self._other_colours(image, colour, query, hint, best_score)
            if other is not None and (best_score == 0.0 or other.score == 1.0):
                _LOG.warning(
                    "offline segmenter: no %s segment of shape class %s (%r); took the %s %s "
                    "(compatibility %.1f) instead",
                    colour,
                    query.shape,
                    query.text,
                    other.segment.colour,
                    other.shape,
                    other.score,
                )
                other.confidence = 0.5 * preference(other.score)
                return other
        if not found:
            also = f", and no segment of another colour fits the shape class {query.shape}"
            raise ValueError(
                f"mask empty: no {colour} segment with depth readings for {query.text!r}"
                + (also if query.shape is not None else "")
            )
        if query.shape is not None and best_score == 0.0:
            _LOG.warning(
                "offline segmenter: no segment of any colour fits shape class %s (%r); %s has %s",
                query.shape,
                query.text,
                colour,
                [c.shape for c in found],
            )
        return self._best_by_shape(found, colour, query, near)

    def find_on(
        self,
        image: RGBD,
        description: str | FeatureQuery,
        plane: CarrierPlane,
        max_height_m: float,
        exclude: np.ndarray,
        near: np.ndarray | None = None,
        min_points: int = 20,
    ) -> Candidate | None:
        """The described part among those on the surface ``plane`` (a handle on the door
        whose seam is the feature), or None when nothing of its colour is there.

        Candidates lie at a height of ``-2 x inlier`` to ``max_height_m`` above the plane,
        off ``exclude`` (the feature's mask, grown by 3 px: a proud seam's own fringe):

        - the things standing proud of the plane (over ``inlier``: connected in the image
          and in depth, whatever their colour) on its outline
          (:meth:`~tref6_ros.perception.grounding.surface.CarrierPlane.standing`), of which
          at least ``ON_SURFACE_COLOUR`` of the pixels have the named colour (HSV range or
          Lab hue; for a neutral word, or at most ``NEUTRAL_HUED`` of them in a chromatic
          colour's range: lightness and a faint cast do not tell grey from black under
          coloured light), the surest of these three kinds of evidence present deciding;
        - the named colour's flush components within the outline: for a handle only when
          nothing of its colour stands there (a recessed grip), for another protruding noun
          (object, rod: a brush, a block) or none never (flush bits of it are not it).

        Candidates with fewer than ``min_points`` depth points (too few for the frame) or a
        class the noun excludes are dropped.

        Depth relative to the fitted plane tells a handle from the door of its colour, a
        cube's shaded face does not make it black, and the cabinet, the wall or a gripper
        off the door are never candidates. Candidates whose class the noun excludes (the
        door itself, a plane, for "handle") are dropped; the rest ranked by
        :meth:`_best_by_shape`.
        """
        query = (
            description if isinstance(description, FeatureQuery) else parse_description(description)
        )
        colour = self._query_colour(image, query, None)
        h = height_map(image, plane.point, plane.normal)
        feature = cv2.dilate(exclude.astype(np.uint8), _kernel(3)).astype(bool)
        over = ~feature & (h >= -2.0 * plane.inlier_m) & (h <= max_height_m)
        raised = over & (h > plane.inlier_m)  # without specks: noise at the band's edge
        raised = cv2.morphologyEx(raised.astype(np.uint8), cv2.MORPH_OPEN, _kernel(1))
        proud = plane.standing(image, raised.astype(bool), h)
        named = colour_mask(image.hsv, colour)

        def weaker_evidence(mask: np.ndarray) -> int:
            """1: the named colour's Lab hue (a whole-image pass); 2: a neutral word, no hue
            on it; 3: none.
            """
            if colour in ACHROMATIC:
                return 2 if self._hued_share(image, mask) <= NEUTRAL_HUED else 3
            if has_hue(colour):
                hued = image.memo(("chroma_mask", colour),
                                  lambda: chroma_mask(*image.hue_chroma, colour))
                share = np.mean(named[mask] | hued[mask])
                return 1 if share >= ON_SURFACE_COLOUR else 3
            return 3

        # whole things standing on the surface, their colour judged over all their pixels;
        # only the surest colour evidence present counts (the HSV range's first)
        things = self._components(image, proud)
        found = [m for m in things if np.mean(named[m]) >= ON_SURFACE_COLOUR]
        if not found and things:
            graded = [(weaker_evidence(m), m) for m in things]
            surest = min(g for g, _ in graded)
            found = [m for g, m in graded if g == surest < 3]
        found = self._classified(image, found, colour)
        flat_noun = query.shape is not None and query.shape not in PROTRUDING
        if (not found and query.shape == HANDLE) or flat_noun:
            flush = named & over & ~proud & plane.outline
            found += self._classified(image, self._components(image, flush), colour)
        found = [c for c in self._scored(found, query, None)
                 if c.score > 0.0 and c.segment.n_points >= min_points]
        if not found:  # nothing there answers the noun (a brush lying on the table beside)
            return None
        return self._best_by_shape(found, colour, query, near)

    @staticmethod
    def _hued_share(image: RGBD, mask: np.ndarray) -> float:
        """Share of the masked pixels in a chromatic colour's HSV range (a dark bluish steel
        under dim light is in none: neither grey nor blue; an orange cube's lit faces are).
        """
        hsv = image.hsv[mask][None]
        hued = np.zeros(hsv.shape[1], dtype=bool)
        for name in COLOUR_RANGES:
            if name not in ACHROMATIC:
                hued |= colour_mask(hsv, name)[0]
        return float(np.mean(hued)) if hued.size else 0.0

    def _classified(self, image: RGBD, masks: list[np.ndarray], colour: str) -> list[Candidate]:
        """Candidates of the masks with enough depth points, their shape classes measured."""
        segments = [make_segment(m, image, self.shape_params, colour, SAMPLE_POINTS) for m in masks]
        return [Candidate(seg, classify(seg, self.shape_params)) for seg in segments
                if seg.n_points >= max(3, self.min_component_px)]

    def _nearest_hint(
        self, found: list[Candidate], colour: str, query: FeatureQuery, hint: np.ndarray
    ) -> Candidate:
        """The named colour's segment the hint and the shape noun make most likely.

        Likelihood = exp(-d^2 / (2 s^2)) x :func:`preference`, with d the segment's distance
        to the hint and s = ``hint_radius_m`` / 2 (the radius is two standard deviations of
        the hint's error): a segment where the point is beats one a few centimetres off, and
        a seam beats the door it lies on even when the door's pixels come nearer the point.
        """
        where = np.round(np.asarray(hint, float), 3).tolist()
        near = [c for c in found if c.distance <= self.hint_radius_m]
        if not near:
            nearest = min((c.distance for c in found), default=np.inf)
            raise GroundingAmbiguous(
                f"no {colour} segment within {self.hint_radius_m} m of the point {where} for "
                f"{query.text!r} (nearest {nearest:.3f} m): the colour and the point disagree"
            )
        sigma = 0.5 * self.hint_radius_m
        for cand in near:
            cand.confidence = preference(cand.score) * float(
                np.exp(-0.5 * (cand.distance / sigma) ** 2)
            )
        near.sort(key=lambda c: -c.confidence)
        best = near[0]
        rival = next(
            (c for c in near[1:] if c.confidence > RIVAL_FRACTION * best.confidence
             and not _touching(best, c)),
            None,
        )
        if rival is not None:
            raise GroundingAmbiguous(
                f"two {colour} segments near the point {where} answer {query.text!r} about "
                f"equally well ({best.shape} at {best.distance:.3f} m, {rival.shape} at "
                f"{rival.distance:.3f} m)"
            )
        runner = near[1].confidence if len(near) > 1 else 0.0
        best.confidence *= 1.0 - runner / best.confidence
        return best

    def _best_by_shape(
        self,
        found: list[Candidate],
        colour: str,
        query: FeatureQuery,
        near: np.ndarray | None = None,
    ) -> Candidate:
        """The named colour's segment the shape noun prefers; refuse on an equal rival.

        Equal rivals (shape preference within ``RIVAL_PREFERENCE``, at least
        ``RIVAL_FRACTION`` of the points, apart)
        are told apart by ``near`` when one's centre is at most ``RIVAL_FRACTION`` as far
        from it as the next one's.
        """
        ranked = sorted(found, key=lambda c: (-c.score, -c.segment.n_points))
        best = ranked[0]
        rivals = [
            c
            for c in ranked[1:]
            if preference(c.score) >= RIVAL_PREFERENCE * preference(best.score)
            and c.segment.n_points >= RIVAL_FRACTION * best.segment.n_points
            and not _touching(best, c)
        ]
        if rivals and query.shape is not None and best.score > 0.0 and near is not None:
            tied = sorted([best, *rivals], key=lambda c: np.linalg.norm(c.segment.centroid - near))
            d0, d1 = (float(np.linalg.norm(c.segment.centroid - near)) for c in tied[:2])
            if d0 <= RIVAL_FRACTION * d1:  # one of them lies by the other feature
                tied[0].confidence = preference(tied[0].score) * (1.0 - d0 / d1)
                return tied[0]
        if rivals and query.shape is not None and best.score > 0.0:
            rival = rivals[0]
            raise GroundingAmbiguous(
                f"two {colour} segments answer {query.text!r} equally well (shape class "
                f"{best.shape}, {best.segment.n_points} and {rival.segment.n_points} points, "
                f"centres {np.round(best.segment.centroid, 3).tolist()} and "
                f"{np.round(rival.segment.centroid, 3).tolist()}); give the influence point or "
                "a more specific description"
            )
        runner = ranked[1] if len(ranked) > 1 else None
        margin = 1.0 if runner is None else 1.0 - preference(runner.score) / preference(best.score)
        if runner is not None and runner.score >= best.score:  # a fringe of the same class
            margin = 1.0 - runner.segment.n_points / best.segment.n_points
        best.confidence = preference(best.score) * max(margin, 0.5)
        return best

    @staticmethod
    def _query_colour(image: RGBD, query: FeatureQuery, hint: np.ndarray | None) -> str:
        """The description's colour, or the colour under the hint when it names none."""
        if query.colour is not None:
            return query.colour
        if hint is None:
            raise ValueError(
                f"offline segmenter: {query.text!r} names no colour it knows; "
                "use colour words (e.g. 'thin blue seam') or grounded_sam"
            )
        u, v = (round(c) for c in image.pixel_of(hint, "hint point"))
        patch = image.hsv[max(0, v - 2) : v + 3, max(0, u - 2) : u + 3]
        return colour_of(patch.reshape(-1, 3))

    def _colour_pool(
        self, image: RGBD, colour: str, query: FeatureQuery, hint: np.ndarray | None
    ) -> list[Candidate]:
        """Scored segments of one colour, with parts split off its planes when none fits."""
        found = self._scored(self.candidates(image, colour), query, hint)
        if query.shape in PROTRUDING and max((c.score for c in found), default=0) < 1:
            planes = [c for c in found if c.shape == PLANE]
            parts = image.memo(("split", self._key, colour),
                               lambda: self.split_candidates(image, planes))
            found += self._scored([replace(c) for c in parts], query, hint)
        return found

    def _other_colours(
        self,
        image: RGBD,
        colour: str,
        query: FeatureQuery,
        hint: np.ndarray | None,
        to_beat: float,
    ) -> Candidate | None:
        """The best segment of a colour other than ``colour`` scoring above ``to_beat``."""
        found = [
            cand
            for other in COLOUR_RANGES
            if other != colour
            for cand in self._colour_pool(image, other, query, hint)
            if cand.score > to_beat
        ]
        if not found:
            return None
        best_score = max(c.score for c in found)
        pool = [c for c in found if c.score == best_score]
        if hint is not None:
            return min(pool, key=lambda c: c.distance)
        largest = max(c.segment.n_points for c in pool)
        pool = [c for c in pool if c.segment.n_points >= FRINGE_FRACTION * largest]
        sign = 1.0 if query.shape in PROTRUDING else -1.0
        return max(
            pool,
            key=lambda c: (
                same_family(colour, c.segment.colour),
                sign * c.segment.stand_out_fraction,
                c.segment.n_points,
            ),
        )

    @staticmethod
    def _scored(
        found: list[Candidate], query: FeatureQuery, hint: np.ndarray | None
    ) -> list[Candidate]:
        for cand in found:
            cand.score = COMPATIBILITY.get((query.shape, cand.shape), 0.0) if query.shape else 1.0
            if hint is not None:
                d = np.linalg.norm(cand.segment.points - np.asarray(hint, float), axis=1)
                cand.distance = float(d.min())
        return found

    def segment(self, image: RGBD, description: str, hint: np.ndarray | None = None) -> np.ndarray:
        """Mask (H, W bool) of the described feature (see :meth:`find`)."""
        return self.find(image, description, hint).segment.mask


def make_segmenter(name: str | None = None, **params: Any) -> Segmenter:
    """Build the backend ``name`` (default from grounding.yaml); ``params`` override its config."""
    cfg = section("segmentation")
    name = name or cfg["backend"]
    if name == "offline":
        return build(OfflineSegmenter, {**cfg["offline"], **params}, "offline segmenter")
    if name == "grounded_sam":
        from tref6_ros.perception.grounding.grounded_sam import GroundedSAMSegmenter

        return build(GroundedSAMSegmenter, {**cfg["grounded_sam"], **params}, "grounded_sam")
    raise ValueError(f"unknown segmenter {name!r} (expected 'offline' or 'grounded_sam')")
