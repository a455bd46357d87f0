"""One aligned RGB-D frame with its camera, checked once and shared by the grounding steps."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any

import cv2
import numpy as np

from tref6_ros.perception.depth import noise_at_one_metre, to_metres
from tref6_ros.perception.grounding.config import section

if TYPE_CHECKING:
    from tref6_ros.perception.camera import PinholeCamera

#: A mask needing more than this fraction of the frame's valid pixels back-projected has the
#: whole frame back-projected at once (one pass instead of many).
FULL_BACKPROJECTION = 0.2


@dataclass(eq=False)
class RGBD:
    """An RGB image, its depth in metres (NaN = no reading) and the camera that took both.

    Build with :meth:`from_images`, which accepts either ROS depth encoding.
    ``tolerance_scale`` (>= 1) multiplies every depth tolerance of grounding (depth steps,
    plane inlier distances): grounding.yaml's tolerances are set for a sensor of its
    ``depth.reference_noise_m``, and a frame measured noisier scales them up.
    """

    rgb: np.ndarray
    depth: np.ndarray
    camera: PinholeCamera
    tolerance_scale: float = 1.0

    @classmethod
    def from_images(
        cls,
        rgb: np.ndarray,
        depth: np.ndarray,
        camera: PinholeCamera,
        *,
        adapt_to_noise: bool | None = None,
    ) -> RGBD:
        """Check and convert the images, and measure the frame's depth noise.

        Depth may be float metres with NaN or uint16 millimetres; the noise sets
        ``tolerance_scale`` (:func:`tolerance_scale`; ``adapt_to_noise`` None keeps
        grounding.yaml's choice, False fixes the scale at 1).

        Raises
        ------
        ValueError
            If the image is not (H, W, 3) uint8, the depth is not (H, W) in a known
            encoding, or the sizes disagree with each other or with the camera.
        """
        rgb = np.asarray(rgb)
        if rgb.dtype != np.uint8 or rgb.ndim != 3 or rgb.shape[2] != 3:
            raise ValueError(f"rgb must be an (H, W, 3) uint8 image, got {rgb.dtype} {rgb.shape}")
        depth_m = to_metres(depth)
        if depth_m.shape != rgb.shape[:2]:
            raise ValueError(f"depth is {depth_m.shape}, rgb is {rgb.shape[:2]}: not aligned")
        if (camera.height, camera.width) != depth_m.shape:
            raise ValueError(
                f"camera is {camera.width}x{camera.height}, images are "
                f"{depth_m.shape[1]}x{depth_m.shape[0]}"
            )
        choice = {} if adapt_to_noise is None else {"adapt_to_noise": bool(adapt_to_noise)}
        return cls(rgb, depth_m, camera, tolerance_scale(depth_m, **choice))

    @property
    def shape(self) -> tuple[int, int]:
        """(H, W)."""
        return self.depth.shape

    @cached_property
    def _point_cache(self) -> tuple[np.ndarray, np.ndarray]:
        h, w = self.depth.shape
        return np.full((h * w, 3), np.nan), np.zeros(h * w, dtype=bool)

    def points_of(self, mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Base-frame points of the masked pixels that have depth, and their flat indices.

        Points are back-projected once per pixel and kept, so several masks over the same
        region cost one back-projection.

        Returns
        -------
        points : (M, 3) metres, row-major pixel order.
        index : (M,) flat pixel indices (``v * W + u``).
        """
        mask = np.asarray(mask, dtype=bool)
        if mask.shape != self.depth.shape:
            raise ValueError(f"mask is {mask.shape}, image is {self.depth.shape}")
        cache, done = self._point_cache
        index = np.flatnonzero(mask & self.valid)
        missing = index[~done[index]]
        if missing.size > FULL_BACKPROJECTION * self._n_valid:  # a plane: all at once
            cache[:] = self.camera.depth_to_points(self.depth).reshape(-1, 3)
            done[:] = True
        elif missing.size:
            todo = np.zeros(self.depth.shape, dtype=bool)
            todo.ravel()[missing] = True
            cache[missing] = self.camera.depth_to_points(self.depth, todo)
            done[missing] = True
        return cache[index], index

    def memo(self, key: object, compute: Callable[[], Any]) -> Any:
        """``compute()`` once per frame and key (e.g. the depth-edge map of a threshold)."""
        store = self.__dict__.setdefault("_memo", {})
        if key not in store:
            store[key] = compute()
        return store[key]

    def box_mask(self, u0: int, v0: int, u1: int, v1: int) -> np.ndarray:
        """(H, W) bool mask of the pixel box [u0, u1) x [v0, v1), clipped to the image."""
        mask = np.zeros(self.depth.shape, dtype=bool)
        h, w = self.depth.shape
        mask[max(0, v0) : min(h, v1), max(0, u0) : min(w, u1)] = True
        return mask

    @cached_property
    def hsv(self) -> np.ndarray:
        """The image in OpenCV HSV (H in [0, 180))."""
        return cv2.cvtColor(self.rgb, cv2.COLOR_RGB2HSV)

    @cached_property
    def hue_chroma(self) -> tuple[np.ndarray, np.ndarray, float]:
        """Cast-corrected CIELAB hue, chroma and chroma threshold (see ``vocabulary``)."""
        from tref6_ros.perception.grounding.vocabulary import hue_chroma

        return hue_chroma(self.rgb)

    @cached_property
    def _n_valid(self) -> int:
        return int(np.count_nonzero(self.valid))

    @cached_property
    def valid(self) -> np.ndarray:
        """(H, W) bool: pixels with a depth reading."""
        return np.isfinite(self.depth)

    def pixel_of(self, point: np.ndarray, what: str) -> tuple[float, float]:
        """Pixel (u, v) of a base-frame point (see :func:`pixel_of`)."""
        return pixel_of(self.camera, point, what)


def tolerance_scale(depth_m: np.ndarray, **overrides: Any) -> float:
    """How much noisier than the reference sensor a depth image is (>= 1).

    max(1, measured noise at 1 m / ``reference_noise_m``) with grounding.yaml's ``depth``
    section (``overrides`` replace its keys); 1 when ``adapt_to_noise`` is off or the image
    has too little depth to measure.
    """
    cfg = section("depth", overrides)
    reference = float(cfg["reference_noise_m"])
    if reference <= 0:
        raise ValueError(f"depth.reference_noise_m must be > 0, got {reference}")
    if not cfg["adapt_to_noise"]:
        return 1.0
    measured = noise_at_one_metre(depth_m)
    return max(1.0, measured / reference) if np.isfinite(measured) else 1.0


def pixel_of(camera: PinholeCamera, point: np.ndarray, what: str) -> tuple[float, float]:
    """Pixel (u, v) of a base-frame point.

    Raises
    ------
    ValueError
        If the point is not finite, is behind the camera or projects outside the image.
    """
    point = np.asarray(point, dtype=float).reshape(-1)
    if point.shape != (3,) or not np.all(np.isfinite(point)):
        raise ValueError(f"{what} must be a finite 3-vector, got {point}")
    uv, z = camera.project(point.reshape(1, 3))
    if not z[0] > 0:
        raise ValueError(f"{what} is behind the camera (optical-frame z = {z[0]:.3f} m)")
    if not camera.in_image(uv)[0]:
        raise ValueError(
            f"{what} projects outside the {camera.width}x{camera.height} image, "
            f"at pixel ({uv[0, 0]:.0f}, {uv[0, 1]:.0f})"
        )
    return float(uv[0, 0]), float(uv[0, 1])
