"""Overlay images: what the VLM is shown, and a debug view of the grounding result.

Every function takes an RGB (H, W, 3) uint8 image, returns a new one (the input is not
modified) that a node can publish as ``rgb8``, and draws with OpenCV. Base-frame points are
projected with the camera's :meth:`~tref6_ros.perception.camera.PinholeCamera.project`.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import cv2
import numpy as np

from tref6_ros.perception.grounding.rgbd import pixel_of

if TYPE_CHECKING:
    from tref6_ros.frames import TaskFrame
    from tref6_ros.perception.camera import PinholeCamera

#: Colours (RGB) of the drawn items.
INFLUENCE_COLOUR = (255, 0, 255)
REFINED_COLOUR = (255, 255, 0)
INTERACTION_COLOUR = (0, 255, 255)
AXIS_COLOURS = ((255, 0, 0), (0, 255, 0), (0, 0, 255))
MASK_COLOURS = ((255, 0, 255), (0, 255, 255))


def _check_rgb(image: np.ndarray) -> np.ndarray:
    image = np.asarray(image)
    if image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] != 3:
        raise ValueError(f"expected an (H, W, 3) uint8 RGB image, got {image.dtype} {image.shape}")
    return np.ascontiguousarray(image).copy()


def _thickness(image: np.ndarray) -> int:
    return max(1, round(image.shape[1] / 320))


def _pixel(camera: PinholeCamera, point: np.ndarray, what: str) -> tuple[int, int]:
    """Integer pixel of a base-frame point; ValueError if behind the camera or off the image."""
    u, v = pixel_of(camera, point, what)
    return round(u), round(v)


def _trajectory_colour(fraction: float) -> tuple[int, int, int]:
    """Start green, end red, through yellow."""
    return (int(255 * min(1.0, 2 * fraction)), int(255 * min(1.0, 2 * (1 - fraction))), 0)


def draw_trajectory(rgb: np.ndarray, camera: PinholeCamera, trajectory: np.ndarray) -> np.ndarray:
    """The image with the (N, 3) base-frame trajectory drawn: start circle, end square.

    Segments with an end behind the camera are left out; OpenCV clips the rest to the image.
    """
    image = _check_rgb(rgb)
    points = np.asarray(trajectory, dtype=float).reshape(-1, 3)
    uv, z = camera.project(points)
    ok = (z > 0) & np.all(np.isfinite(uv), axis=1)
    if not np.any(ok):
        raise ValueError("no point of the trajectory is in front of the camera")
    t = _thickness(image)
    n = len(points)
    pix = np.round(np.where(ok[:, None], uv, 0)).astype(np.int64)
    for i in range(n - 1):
        if ok[i] and ok[i + 1]:
            cv2.line(
                image,
                tuple(map(int, pix[i])),
                tuple(map(int, pix[i + 1])),
                _trajectory_colour(i / max(1, n - 2)),
                t,
                cv2.LINE_AA,
            )
    first, last = np.flatnonzero(ok)[[0, -1]]
    cv2.circle(image, tuple(map(int, pix[first])), 4 * t, _trajectory_colour(0.0), t, cv2.LINE_AA)
    cx, cy = map(int, pix[last])
    cv2.rectangle(
        image,
        (cx - 4 * t, cy - 4 * t),
        (cx + 4 * t, cy + 4 * t),
        _trajectory_colour(1.0),
        t,
        cv2.LINE_AA,
    )
    return image


def _marker(
    image: np.ndarray,
    pixel: tuple[int, int],
    colour: tuple[int, int, int],
    radius: int,
    cross: bool,
) -> None:
    t = _thickness(image)
    cv2.circle(image, pixel, radius, colour, t, cv2.LINE_AA)
    if cross:
        cv2.drawMarker(image, pixel, colour, cv2.MARKER_CROSS, 2 * radius, t, cv2.LINE_AA)


def draw_influence_point(rgb: np.ndarray, camera: PinholeCamera, point: np.ndarray) -> np.ndarray:
    """The image with the projected influence point (magenta circle with a cross).

    Raises
    ------
    ValueError
        If the point is behind the camera or projects outside the image.
    """
    image = _check_rgb(rgb)
    _marker(
        image,
        _pixel(camera, point, "influence point"),
        INFLUENCE_COLOUR,
        6 * _thickness(image),
        cross=True,
    )
    return image


def tint_mask(
    rgb: np.ndarray, mask: np.ndarray, colour: tuple[int, int, int], alpha: float = 0.45
) -> np.ndarray:
    """The image with ``mask`` (H, W bool) blended towards ``colour``."""
    image = _check_rgb(rgb)
    mask = np.asarray(mask, dtype=bool)
    if mask.shape != image.shape[:2]:
        raise ValueError(f"mask is {mask.shape}, image is {image.shape[:2]}")
    blend = (1 - alpha) * image[mask] + alpha * np.asarray(colour, dtype=float)
    image[mask] = np.clip(blend, 0, 255).astype(np.uint8)
    return image


def draw_frame(
    rgb: np.ndarray, camera: PinholeCamera, frame: TaskFrame, axis_length: float = 0.05
) -> np.ndarray:
    """The image with the frame's x, y, z axes (red, green, blue) of ``axis_length`` metres."""
    image = _check_rgb(rgb)
    origin = np.asarray(frame.origin, dtype=float)
    ends = origin + axis_length * np.asarray(frame.rotation, dtype=float).T
    uv, z = camera.project(np.vstack([origin, ends]))
    if not np.all(z > 0):
        return image
    pix = np.round(uv).astype(np.int64)
    t = _thickness(image)
    for axis in range(3):
        cv2.arrowedLine(
            image,
            tuple(map(int, pix[0])),
            tuple(map(int, pix[axis + 1])),
            AXIS_COLOURS[axis],
            t + 1,
            cv2.LINE_AA,
            tipLength=0.2,
        )
    return image


def debug_image(
    rgb: np.ndarray,
    camera: PinholeCamera,
    *,
    trajectory: np.ndarray | None = None,
    influence_point: np.ndarray | None = None,
    refined_point: np.ndarray | None = None,
    interaction_point: np.ndarray | None = None,
    frame: TaskFrame | None = None,
    feature_mask: np.ndarray | None = None,
    interaction_mask: np.ndarray | None = None,
    axis_length: float = 0.05,
) -> np.ndarray:
    """One debug view with whatever is given: masks tinted, trajectory, points, frame axes.

    Influence point: magenta circle with a cross; refined point: filled cyan-yellow dot;
    interaction point: cyan circle. Points that fall off the image are skipped here (this
    image is for looking at, not a quality gate).
    """
    image = _check_rgb(rgb)
    for mask, colour in ((feature_mask, MASK_COLOURS[0]), (interaction_mask, MASK_COLOURS[1])):
        if mask is not None:
            image = tint_mask(image, mask, colour)
    if trajectory is not None:
        image = draw_trajectory(image, camera, trajectory)
    t = _thickness(image)
    for point, colour, cross in (
        (influence_point, INFLUENCE_COLOUR, True),
        (interaction_point, INTERACTION_COLOUR, False),
    ):
        if point is not None:
            try:
                _marker(image, _pixel(camera, point, "point"), colour, 6 * t, cross)
            except ValueError:
                continue
    if frame is not None:
        image = draw_frame(image, camera, frame, axis_length)
    if refined_point is not None:
        try:
            cv2.circle(
                image,
                _pixel(camera, refined_point, "refined point"),
                2 * t + 1,
                REFINED_COLOUR,
                -1,
                cv2.LINE_AA,
            )
        except ValueError:
            pass
    return image


def save_png(path: str | Path, rgb: np.ndarray) -> Path:
    """Write an RGB image as PNG (parent directories created); returns the path."""
    image = _check_rgb(rgb)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(path), cv2.cvtColor(image, cv2.COLOR_RGB2BGR)):
        raise ValueError(f"could not write PNG {path}")
    return path
