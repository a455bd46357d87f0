"""3-D matplotlib axes shared by the figures: one cube around the points, labelled in metres."""

from __future__ import annotations

from typing import Any

import numpy as np


def equal_axes(ax: Any, points: np.ndarray, *, margin: float = 1.0, frame: str = "") -> None:
    """Fit a cube around ``points`` (N, 3) on the 3-D axes ``ax`` and label its axes in m.

    Equal scales on x, y and z keep circles circular (a door arc, a wiping loop). The cube's
    half side is at least 5 cm, times ``margin``; ``frame`` (e.g. ``base_link``) is named on
    the x label.
    """
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre, half = (lo + hi) / 2.0, max(float((hi - lo).max()) / 2.0, 0.05) * margin
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1.0, 1.0, 1.0))
    ax.set_xlabel(f"x (m, {frame})" if frame else "x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
