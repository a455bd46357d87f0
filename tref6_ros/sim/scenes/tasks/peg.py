"""Peg-in-hole dropping: pick up an object with a hole and drop it over a thin coloured rod.

Variations (the paper's Table "peg-in-hole"): 3 objects (red cube, blue cap, green ring) x
5 rods (red, blue, yellow, purple, green), each rod at its own place and height; named
``"<object>-<colour>_rod"``, e.g. ``"blue_cap-yellow_rod"``; plus ``"demo"`` (red cube, red
rod at the demonstration's places).

Truth: the influence point is the rod's top centre, the normal there is +z (the rod's axis,
up), the interaction point is the object's grasp point on its top, the constraint is the
rod's axis.
"""

from __future__ import annotations

import numpy as np

from tref6_ros.sim.scenes.layout import jittered, vec
from tref6_ros.sim.scenes.primitives import Part, box, cylinder, torus, translation
from tref6_ros.sim.scenes.scene import Constraint, SceneTruth

__all__ = ["OPTIONS", "build", "variations"]

#: Task-specific keyword options of :func:`build` (besides layout and jitter).
OPTIONS = ("distractors",)

_MIN_ROD_SPACING = 0.06


def variations(cfg: dict) -> list[str]:
    """Variation names, objects major, rods minor."""
    task = cfg["peg"]
    return [f"{obj}-{rod}_rod" for obj in task["objects"] for rod in task["rods"]]


def _parse(cfg: dict, variation: str) -> tuple[str, str]:
    task = cfg["peg"]
    if variation == "demo":
        return task["demo"]["object"], task["demo"]["rod"]
    obj, sep, rod = variation.partition("-")
    rod = rod.removesuffix("_rod")
    if not sep or obj not in task["objects"] or rod not in task["rods"]:
        raise ValueError(f"unknown peg variation {variation!r}; known: demo, {variations(cfg)}")
    return obj, rod


def _rod_parts(cfg: dict, colour: str, xy: np.ndarray, name: str) -> tuple[list[Part], float]:
    rod_cfg = cfg["peg"]["rod"]
    spec = cfg["peg"]["rods"][colour]
    r, base_r, base_h = (
        float(rod_cfg["radius"]),
        float(rod_cfg["base_radius"]),
        float(rod_cfg["base_height"]),
    )
    height = float(spec["height"])
    if height <= base_h:
        raise ValueError(f"rod {colour!r} height {height} must exceed its base ({base_h})")
    length = height - base_h
    rod = Part(name, cylinder(r, length, translation((*xy, base_h + length / 2))), spec["albedo"])
    base = Part(
        f"{name}_base",
        cylinder(base_r, base_h, translation((*xy, base_h / 2))),
        rod_cfg["base_albedo"],
    )
    return [rod, base], height


def _object_part(spec: dict, xy: np.ndarray) -> tuple[Part, np.ndarray]:
    shape = spec["shape"]
    if shape == "cube":
        s = float(spec["size"])
        return Part("object", box((s, s, s), translation((*xy, s / 2))), spec["albedo"]), np.array(
            [*xy, s]
        )
    if shape == "cap":
        r, h = float(spec["radius"]), float(spec["height"])
        return Part("object", cylinder(r, h, translation((*xy, h / 2))), spec["albedo"]), np.array(
            [*xy, h]
        )
    if shape == "ring":
        big, tube = float(spec["radius"]), float(spec["tube"])
        part = Part("object", torus(big, tube, translation((*xy, tube))), spec["albedo"])
        towards_base = -np.asarray(xy) / np.linalg.norm(xy)  # grasp the rim nearest the arm
        return part, np.array([*(np.asarray(xy) + big * towards_base), 2 * tube])
    raise ValueError(f"unknown peg object shape {shape!r} (cube, cap, ring)")


def build(
    cfg: dict,
    variation: str,
    rng: np.random.Generator,
    *,
    layout: str = "variation",
    jitter: float = 0.0,
    distractors: bool = False,
) -> tuple[list[Part], SceneTruth]:
    """Parts and truth of one peg-in-hole variation.

    Parameters
    ----------
    cfg
        The scenes configuration.
    variation
        See the module docstring.
    rng
        Generator for the placement jitter.
    layout
        ``"variation"`` (the variation's own places) or ``"demo"`` (object and rod at the
        demonstration's places: the paper's privileged baseline setup).
    jitter
        Uniform placement noise (m) on the object's and rods' places.
    distractors
        Also place the other four rods (the target rod stays the one named).
    """
    task = cfg["peg"]
    obj_name, rod_colour = _parse(cfg, variation)
    demo = task["demo"]
    if variation == "demo" or layout == "demo":
        obj_xy, rod_xy = (
            vec(demo["object_xy"], 2, "peg.demo.object_xy"),
            vec(demo["rod_xy"], 2, "peg.demo.rod_xy"),
        )
    elif layout == "variation":
        obj_xy = vec(task["objects"][obj_name]["xy"], 2, f"peg.objects.{obj_name}.xy")
        rod_xy = vec(task["rods"][rod_colour]["xy"], 2, f"peg.rods.{rod_colour}.xy")
    else:
        raise ValueError(f"layout must be 'variation' or 'demo', got {layout!r}")
    obj_xy, rod_xy = jittered(obj_xy, rng, jitter), jittered(rod_xy, rng, jitter)

    parts, height = _rod_parts(cfg, rod_colour, rod_xy, "rod")
    obj_part, grasp = _object_part(task["objects"][obj_name], obj_xy)
    parts.append(obj_part)

    others = []
    if distractors:
        own_place = vec(task["rods"][rod_colour]["xy"], 2, "rod xy")
        for colour, spec in task["rods"].items():
            if colour == rod_colour:
                continue
            xy = jittered(vec(spec["xy"], 2, f"peg.rods.{colour}.xy"), rng, jitter)
            if np.linalg.norm(xy - rod_xy) < _MIN_ROD_SPACING:
                xy = own_place  # the target took this rod's place: swap
            rod_parts, _ = _rod_parts(cfg, colour, xy, f"rod_{colour}")
            parts += rod_parts
            others.append(colour)

    top = np.array([*rod_xy, height])
    truth = SceneTruth(
        influence_point=top,
        surface_normal=(0.0, 0.0, 1.0),
        interaction_point=grasp,
        constraint=Constraint("axis", top, (0.0, 0.0, 1.0)),
        task_label=task["task_label"],
        feature=f"vertical thin {rod_colour} pin",
        interaction=obj_name.replace("_", " "),
        feature_part="rod",
        interaction_part="object",
        params={
            "object": obj_name,
            "rod": rod_colour,
            "rod_height": height,
            "rod_radius": float(task["rod"]["radius"]),
            "rod_xy": rod_xy.tolist(),
            "object_xy": obj_xy.tolist(),
            "distractors": others,
            "layout": layout,
        },
    )
    return parts, truth
