"""What a synthetic scene is: images, camera, and the ground truth a benchmark checks against."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from tref6_ros.perception.camera import PinholeCamera
from tref6_ros.sim.scenes.primitives import Part

__all__ = ["Constraint", "Scene", "SceneTruth"]


def _unit(v: np.ndarray, name: str) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64).reshape(3)
    n = np.linalg.norm(v)
    if not np.isfinite(n) or n < 1e-12:
        raise ValueError(f"{name} must be a non-zero finite 3-vector")
    return v / n


@dataclass(frozen=True, eq=False)
class Constraint:
    """The task's kinematic constraint.

    Attributes
    ----------
    kind
        ``"axis"`` (a line: rod axis, hinge axis) or ``"plane"`` (the whiteboard).
    point
        A point on the line or plane, ``base_link`` (m).
    vector
        Unit direction of the line, or unit normal of the plane.
    """

    kind: str
    point: np.ndarray
    vector: np.ndarray

    def __post_init__(self) -> None:
        if self.kind not in ("axis", "plane"):
            raise ValueError(f"constraint kind must be 'axis' or 'plane', got {self.kind!r}")
        object.__setattr__(self, "point", np.asarray(self.point, dtype=np.float64).reshape(3))
        object.__setattr__(self, "vector", _unit(self.vector, "constraint vector"))

    def distance(self, points: np.ndarray) -> np.ndarray:
        """Distance (m) of points (N, 3) to the line or plane."""
        d = np.atleast_2d(np.asarray(points, dtype=np.float64)) - self.point
        along = d @ self.vector
        if self.kind == "plane":
            return np.abs(along)
        return np.linalg.norm(d - along[:, None] * self.vector, axis=1)


@dataclass(eq=False)
class SceneTruth:
    """Ground truth of a scene, all in ``base_link``.

    Attributes
    ----------
    influence_point
        True influence point: the rod's top centre, the hinge-axis point at handle height,
        the stain's centre (on the visible surface).
    surface_normal
        Unit normal there, pointing out of the surface (rod: up, its axis; door: the door's
        outward normal; board: the writing surface's normal).
    interaction_point
        Where the robot first interacts: the object's grasp point, the handle's front, the
        brush's top (on the visible surface).
    constraint
        Rod axis, hinge axis (its direction such that a positive rotation opens the door) or
        board plane.
    task_label, feature, interaction
        The task and the two features in the authors' words ("vertical thin red pin",
        "thin blue seam", "little metal door handle", "blue marker stain", "red cube", ...).
    feature_part, interaction_part
        Names of the parts those descriptions refer to (keys of ``labels``' values).
    params
        Task-specific facts (rod colour and height, hinge side, tilt, door angle, ...).
    ids
        (H, W) int32 part id per pixel from the exact render, 0 = nothing.
    labels
        Part id -> part name.
    """

    influence_point: np.ndarray
    surface_normal: np.ndarray
    interaction_point: np.ndarray
    constraint: Constraint
    task_label: str
    feature: str
    interaction: str
    feature_part: str
    interaction_part: str
    params: dict = field(default_factory=dict)
    ids: np.ndarray | None = None
    labels: dict[int, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.influence_point = np.asarray(self.influence_point, dtype=np.float64).reshape(3)
        self.interaction_point = np.asarray(self.interaction_point, dtype=np.float64).reshape(3)
        self.surface_normal = _unit(self.surface_normal, "surface_normal")

    def mask(self, name: str) -> np.ndarray:
        """(H, W) boolean mask of the pixels showing the part called ``name``."""
        if self.ids is None:
            raise ValueError("this truth has no segmentation (scene not rendered yet)")
        ids = [i for i, n in self.labels.items() if n == name]
        if not ids:
            raise ValueError(f"no part named {name!r}; parts: {sorted(set(self.labels.values()))}")
        return np.isin(self.ids, ids)

    @property
    def feature_mask(self) -> np.ndarray:
        """Pixels of the influence feature (rod, seam, stain)."""
        return self.mask(self.feature_part)

    @property
    def interaction_mask(self) -> np.ndarray:
        """Pixels of the interaction feature (object, handle, brush)."""
        return self.mask(self.interaction_part)


@dataclass(eq=False)
class Scene:
    """A rendered RGB-D frame of one task variation with its ground truth.

    Attributes
    ----------
    task, variation, seed
        What was asked of :func:`tref6_ros.sim.scenes.make_scene`.
    rgb
        (H, W, 3) uint8, RGB order.
    depth
        (H, W) float32 metres (optical-frame z), NaN = no reading; aligned to ``rgb``.
    camera
        The camera that took it (pose in ``base_link``).
    truth
        :class:`SceneTruth`.
    parts
        The scene's parts (meshes and albedos), e.g. to render it again from elsewhere.
    T_base_ee
        The arm's ``end_effector_link`` pose for a wrist-camera scene, else ``None``.
    exact_depth
        The depth image before the noise model (equal to ``depth`` when noise is off).
    """

    task: str
    variation: str
    seed: int
    rgb: np.ndarray
    depth: np.ndarray
    camera: PinholeCamera
    truth: SceneTruth
    parts: list[Part]
    T_base_ee: np.ndarray | None = None
    exact_depth: np.ndarray | None = None
