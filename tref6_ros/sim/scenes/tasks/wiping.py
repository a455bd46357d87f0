"""Surface wiping: wipe a marker stain off a tilted whiteboard with a whiteboard brush.

Variations (the paper's Table "wiping"): stain colour blue, black or red (the paper's) x
board tilt 30, 45 or 90 degrees to the table (90 = upright; the board leans away from the
arm); named ``"<colour>_stain-tilt_<deg>"``, e.g. ``"black_stain-tilt_30"``; plus ``"demo"``
(blue stain, 45 degrees).

Truth: the influence point is the stain's centre on its surface, the normal is the board's
writing-surface normal, the interaction point is the top centre of the brush (where it is
grasped), the constraint is the board's plane (through the writing surface).
"""

from __future__ import annotations

import numpy as np

from tref6_ros.sim.scenes.layout import jittered, vec
from tref6_ros.sim.scenes.primitives import Part, box, cylinder, frame_from_axes
from tref6_ros.sim.scenes.scene import Constraint, SceneTruth

__all__ = ["OPTIONS", "build", "variations"]

#: Task-specific keyword options of :func:`build` (besides layout and jitter).
OPTIONS: tuple[str, ...] = ()


def variations(cfg: dict) -> list[str]:
    """Variation names, stain colour major, tilt minor."""
    task = cfg["wiping"]
    return [f"{c}_stain-tilt_{int(t)}" for c in task["stains"] for t in task["tilts"]]


def _parse(cfg: dict, variation: str) -> tuple[str, int]:
    task = cfg["wiping"]
    if variation == "demo":
        return task["demo"]["stain"], int(task["demo"]["tilt"])
    stain, sep, tilt = variation.partition("-")
    stain = stain.removesuffix("_stain")
    tilt = tilt.removeprefix("tilt_")
    tilts = {int(t) for t in task["tilts"]}
    if not sep or stain not in task["stains"] or not tilt.isdigit() or int(tilt) not in tilts:
        raise ValueError(f"unknown wiping variation {variation!r}; known: demo, {variations(cfg)}")
    return stain, int(tilt)


def build(
    cfg: dict,
    variation: str,
    rng: np.random.Generator,
    *,
    layout: str = "variation",
    jitter: float = 0.0,
) -> tuple[list[Part], SceneTruth]:
    """Parts and truth of one wiping variation.

    Parameters
    ----------
    cfg
        The scenes configuration.
    variation
        See the module docstring.
    rng
        Generator for the placement jitter.
    layout
        ``"variation"`` or ``"demo"`` (board and brush at the demonstration's places,
        keeping the variation's tilt and stain).
    jitter
        Uniform noise (m) on the board's and brush's places.
    """
    task = cfg["wiping"]
    stain_name, tilt = _parse(cfg, variation)
    tilts = {int(k): v for k, v in task["tilts"].items()}
    if tilt not in tilts:
        raise ValueError(f"no placement for tilt {tilt} in wiping.tilts")
    if variation == "demo" or layout == "demo":
        board_xy = vec(task["demo"]["board_xy"], 2, "wiping.demo.board_xy")
        brush_xy = vec(task["demo"]["brush_xy"], 2, "wiping.demo.brush_xy")
    elif layout == "variation":
        board_xy = vec(tilts[tilt]["xy"], 2, f"wiping.tilts.{tilt}.xy")
        brush_xy = vec(task["brush"]["xy"], 2, "wiping.brush.xy")
    else:
        raise ValueError(f"layout must be 'variation' or 'demo', got {layout!r}")
    board_xy, brush_xy = jittered(board_xy, rng, jitter), jittered(brush_xy, rng, jitter)

    bd, st, br = task["board"], task["stain"], task["brush"]
    L, W, T = float(bd["length"]), float(bd["width"]), float(bd["thickness"])
    th = np.deg2rad(tilt)
    u = np.array([np.cos(th), 0.0, np.sin(th)])  # up the slope, away from the arm
    w = np.array([0.0, 1.0, 0.0])
    n = np.cross(u, w)  # writing-surface normal, towards the arm and up
    bottom = np.array([*board_xy, 0.0])
    board = Part(
        "board",
        box((L, W, T), frame_from_axes(bottom + u * L / 2 - n * T / 2, u, y=w)),
        bd["albedo"],
    )

    along, across = float(st["along"]), float(st["across"])
    if not 0.0 < along < 1.0 or abs(across) >= W / 2:
        raise ValueError("wiping.stain must lie on the board (0 < along < 1, |across| < width/2)")
    on_board = bottom + u * (along * L) + w * across
    s_thick = float(st["thickness"])
    stain_spec = task["stains"][stain_name]
    stain = Part(
        "stain",
        cylinder(float(st["radius"]), s_thick, frame_from_axes(on_board + n * s_thick / 2, u, y=w)),
        stain_spec["albedo"],
    )

    (lx, ly, lz), felt = vec(br["size"], 3, "wiping.brush.size"), float(br["felt"])
    yaw = np.deg2rad(float(br.get("yaw", 0.0)))
    heading = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    up = np.array([0.0, 0.0, 1.0])
    body = Part(
        "brush",
        box((lx, ly, lz), frame_from_axes(np.array([*brush_xy, felt + lz / 2]), heading, z=up)),
        br["albedo"],
    )
    pad = Part(
        "brush_felt",
        box((lx, ly, felt), frame_from_axes(np.array([*brush_xy, felt / 2]), heading, z=up)),
        br["felt_albedo"],
    )

    truth = SceneTruth(
        influence_point=on_board + n * s_thick,
        surface_normal=n,
        interaction_point=np.array([*brush_xy, felt + lz]),
        constraint=Constraint("plane", on_board, n),
        task_label=task["task_label"],
        feature=stain_spec["description"],
        interaction="white whiteboard brush",
        feature_part="stain",
        interaction_part="brush",
        params={
            "stain": stain_name,
            "tilt_deg": tilt,
            "board_xy": board_xy.tolist(),
            "brush_xy": brush_xy.tolist(),
            "board_up": u.tolist(),
            "board_size": [L, W],
            "stain_radius": float(st["radius"]),
            "layout": layout,
        },
    )
    return [board, stain, body, pad], truth
