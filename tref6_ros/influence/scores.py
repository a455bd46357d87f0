"""The published score functions, evaluated for a batch of candidate points at once.

Each takes candidate points ``points`` (M, D), sample positions ``x`` (N, D) and
accelerations ``a`` (N, D) and returns the M scores (higher is better), computed exactly
as the protocol defines them (influence-protocol.md, paper Appendix "Definition of
Baselines"); evaluating all candidates in one call changes no result, only the speed.
"""

from __future__ import annotations

import numpy as np

DIRECTIONAL_EPS = 1e-6
COSINE_EPS = 1e-8


def directional_consistency(points: np.ndarray, x: np.ndarray, a: np.ndarray) -> np.ndarray:
    """S(p) = -mean_t |(p - x_t) / (|p - x_t| + 1e-6) - a_t| with raw accelerations a_t."""
    vectors = points[:, None, :] - x[None, :, :]
    norms = np.linalg.norm(vectors, axis=2, keepdims=True)
    residuals = vectors / (norms + DIRECTIONAL_EPS) - a[None, :, :]
    return -np.mean(np.linalg.norm(residuals, axis=2), axis=1)


def absolute_cosine(points: np.ndarray, x: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Score_cos(p) = mean_t |(x_t - p).a_t / (|x_t - p| |a_t| + 1e-8)|."""
    vectors = x[None, :, :] - points[:, None, :]
    dot = np.einsum("mij,ij->mi", vectors, a)
    norms = np.linalg.norm(vectors, axis=2) * np.linalg.norm(a, axis=1)[None, :]
    return np.mean(np.abs(dot / (norms + COSINE_EPS)), axis=1)


def quadratic_residual(points: np.ndarray, x: np.ndarray, a: np.ndarray) -> np.ndarray:
    """-Score_quad(p) = -mean_t |(p - x_t) - a_t|^2 (negated so that higher is better)."""
    residuals = points[:, None, :] - x[None, :, :] - a[None, :, :]
    return -np.mean(np.linalg.norm(residuals, axis=2) ** 2, axis=1)


SCORES = {
    "directional": directional_consistency,
    "cosine": absolute_cosine,
    "quadratic": quadratic_residual,
}
