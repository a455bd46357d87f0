"""Depth-noise model of an active-stereo RGB-D sensor (RealSense D4xx, Kinova's vision module).

Applied to an exact rendered depth image:

- axial noise, Gaussian with ``sigma = (sigma0 + k_range2 * z**2) * (1 + k_angle * a)``
  where ``a = theta**2 / (pi/2 - theta)**2`` grows with the incidence angle ``theta``
  (stereo depth error grows with the square of range; the angle term follows Nguyen, Izadi
  and Lovell, "Modeling Kinect sensor noise", 3DIMPVT 2012);
- dropouts (NaN): at grazing incidence (probability rising linearly from
  ``grazing_start_deg`` to 1 at ``grazing_full_deg``), on the far side of depth edges
  (occlusion shadows, ``edge_width`` pixels wide, probability ``edge_dropout``), randomly
  (``speckle_dropout``) and outside ``[min_range, max_range]``;
- flying pixels: with probability ``flying_pixels``, a pixel at a depth edge (within
  ``edge_width`` of a jump larger than ``edge_jump``, on either side) reads a depth drawn
  uniformly between the nearest and farthest surface around it, as mixed returns along
  silhouettes do (0 by default: the shipped bags do not have them);
- quantisation to ``quantisation`` metres (1 mm, the 16UC1 step).

Colour gets Gaussian sensor noise of ``rgb_sigma`` levels.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import cv2
import numpy as np

__all__ = ["DepthNoise", "apply_depth_noise", "apply_rgb_noise", "axial_sigma", "depth_edges"]


@dataclass(frozen=True)
class DepthNoise:
    """Parameters of the noise model (defaults in ``config/scenes.yaml``, section ``noise``)."""

    sigma0: float = 0.0005
    k_range2: float = 0.002
    k_angle: float = 0.05
    grazing_start_deg: float = 75.0
    grazing_full_deg: float = 88.0
    edge_jump: float = 0.02
    edge_width: int = 1
    edge_dropout: float = 0.5
    speckle_dropout: float = 0.002
    flying_pixels: float = 0.0
    quantisation: float = 0.001
    min_range: float = 0.15
    max_range: float = 6.0
    rgb_sigma: float = 2.0

    @classmethod
    def from_dict(cls, values: dict | None) -> DepthNoise:
        """Build from a mapping, rejecting unknown keys by name."""
        values = dict(values or {})
        known = {f.name for f in fields(cls)}
        unknown = set(values) - known
        if unknown:
            raise ValueError(
                f"unknown depth-noise parameters {sorted(unknown)}; known: {sorted(known)}"
            )
        noise = cls(**values)
        for name in ("sigma0", "k_range2", "k_angle", "edge_jump", "quantisation", "rgb_sigma"):
            if getattr(noise, name) < 0:
                raise ValueError(f"depth-noise parameter {name} must be >= 0")
        for name in ("edge_dropout", "speckle_dropout", "flying_pixels"):
            if not 0.0 <= getattr(noise, name) <= 1.0:
                raise ValueError(f"depth-noise parameter {name} must be a probability in [0, 1]")
        if not noise.grazing_start_deg < noise.grazing_full_deg <= 90.0:
            raise ValueError("need grazing_start_deg < grazing_full_deg <= 90")
        return noise


def axial_sigma(z: np.ndarray, cos_incidence: np.ndarray, noise: DepthNoise) -> np.ndarray:
    """Standard deviation (m) of the depth noise at depth ``z`` and incidence cosine."""
    theta = np.arccos(np.clip(np.nan_to_num(cos_incidence, nan=1.0), 0.0, 1.0))
    theta = np.minimum(theta, np.deg2rad(89.0))
    angle = theta**2 / (np.pi / 2 - theta) ** 2
    return (noise.sigma0 + noise.k_range2 * z**2) * (1.0 + noise.k_angle * angle)


def depth_edges(depth: np.ndarray, jump: float, width: int = 1) -> np.ndarray:
    """Pixels on the far side of a depth discontinuity larger than ``jump`` metres.

    A pixel is marked when some pixel within ``width`` of it is nearer by more than
    ``jump``; pixels without depth count as infinitely far.
    """
    filled = np.where(np.isfinite(depth), depth, np.float32(1e6)).astype(np.float32)
    return np.isfinite(depth) & (filled - _neighbourhood(filled, width, cv2.erode) > jump)


def _neighbourhood(depth: np.ndarray, width: int, operation) -> np.ndarray:
    """Nearest (``cv2.erode``) or farthest (``cv2.dilate``) depth within ``width`` pixels."""
    kernel = np.ones((2 * width + 1, 2 * width + 1), np.uint8)
    return operation(depth.astype(np.float32), kernel, borderType=cv2.BORDER_REPLICATE)


def apply_depth_noise(
    depth: np.ndarray, cos_incidence: np.ndarray, rng: np.random.Generator, noise: DepthNoise
) -> np.ndarray:
    """Noisy copy of an exact depth image (float32 metres, NaN = no reading).

    Parameters
    ----------
    depth
        (H, W) exact depth, NaN where nothing was hit.
    cos_incidence
        (H, W) cosine of the angle between surface normal and viewing ray.
    rng
        Random generator (the scene's, for determinism).
    noise
        Model parameters.
    """
    depth = np.asarray(depth, dtype=np.float64)
    cos_incidence = np.asarray(cos_incidence, dtype=np.float64)
    if depth.ndim != 2 or cos_incidence.shape != depth.shape:
        raise ValueError(
            f"depth must be (H, W) and cos_incidence the same shape, got {depth.shape}, "
            f"{cos_incidence.shape}"
        )
    valid = np.isfinite(depth)
    z = np.where(valid, depth, 0.0)
    noisy = z + rng.standard_normal(z.shape) * axial_sigma(z, cos_incidence, noise)

    theta = np.degrees(np.arccos(np.clip(np.nan_to_num(cos_incidence, nan=1.0), 0.0, 1.0)))
    p_graze = np.clip(
        (theta - noise.grazing_start_deg) / (noise.grazing_full_deg - noise.grazing_start_deg),
        0.0,
        1.0,
    )
    p_edge = (
        depth_edges(depth.astype(np.float32), noise.edge_jump, noise.edge_width)
        * noise.edge_dropout
    )
    p_keep = (1.0 - p_graze) * (1.0 - p_edge) * (1.0 - noise.speckle_dropout)
    keep = valid & (rng.random(z.shape) < p_keep)
    keep &= (noisy >= noise.min_range) & (noisy <= noise.max_range)

    if noise.flying_pixels > 0:  # no draws otherwise: the default noise stays as it was
        noisy = _flying_pixels(depth, noisy, rng, noise)
    if noise.quantisation > 0:
        noisy = np.rint(noisy / noise.quantisation) * noise.quantisation
    return np.where(keep, noisy, np.nan).astype(np.float32)


def _flying_pixels(
    depth: np.ndarray, noisy: np.ndarray, rng: np.random.Generator, noise: DepthNoise
) -> np.ndarray:
    """``noisy`` with some edge pixels moved to a depth between the surfaces around them."""
    valid = np.isfinite(depth)
    near = _neighbourhood(np.where(valid, depth, 1e6), noise.edge_width, cv2.erode)
    far = _neighbourhood(np.where(valid, depth, 0.0), noise.edge_width, cv2.dilate)
    edge = valid & (far - near > noise.edge_jump)
    flying = edge & (rng.random(depth.shape) < noise.flying_pixels)
    mix = rng.random(depth.shape)
    return np.where(flying, near + mix * (far - near), noisy)


def apply_rgb_noise(rgb: np.ndarray, rng: np.random.Generator, sigma: float) -> np.ndarray:
    """Colour image with additive Gaussian sensor noise of ``sigma`` grey levels."""
    if sigma <= 0:
        return np.asarray(rgb, dtype=np.uint8).copy()
    noisy = np.asarray(rgb, dtype=np.float64) + rng.standard_normal(np.shape(rgb)) * sigma
    return np.clip(np.rint(noisy), 0, 255).astype(np.uint8)
