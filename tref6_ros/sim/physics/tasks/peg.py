"""Peg-in-hole in the physical world: rods on bases (fixed) and an object with a hole (free).

Built from the open3d scene's truth (:func:`tref6_ros.sim.scenes.tasks.peg.build`) and
``config/scenes.yaml``'s sizes:

- ``peg_rods`` (fixed): the target rod ``peg_rod`` on its base ``peg_rod_base``, and with
  distractors the other rods ``peg_rod_<colour>`` on ``peg_rod_<colour>_base``;
- ``peg_object`` (a free body, its mass and friction from ``config/task_physics.yaml``): the
  red cube (four walls around a square through hole), the blue cap (a tube of
  ``segments`` boxes around its bore) or the green ring (``segments`` capsules along the
  torus's centre line); geoms ``peg_object_<k>``. Objects and rods have stiff contacts
  (``solref``), so a dropped object stops on the rod's thin base. The open3d scene draws the
  cube and the cap solid; here they have the hole that lets them drop over a rod.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tref6_ros.sim.physics.fragment import MjcfFragment
from tref6_ros.sim.physics.tasks.base import PhysicsTask, TaskTruth, geom_xml, load_physics
from tref6_ros.sim.scenes.mujoco_render import mjcf_numbers
from tref6_ros.sim.scenes.primitives import frame_from_axes, translation
from tref6_ros.sim.scenes.tasks import peg as scene_peg

__all__ = ["PegTask", "PegTruth", "object_geoms"]

UP = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True, eq=False)
class PegTruth(TaskTruth):
    """The target rod and the object (base_link).

    ``rod_top``: the rod's top centre (its axis is +z); ``rod_radius``; ``hole_radius``: the
    object's hole (half-width of the cube's); ``object_rest``: the object's centre where it
    lies at the start.
    """

    rod_top: np.ndarray
    rod_radius: float
    hole_radius: float
    object_rest: np.ndarray

    @property
    def rod_axis(self) -> np.ndarray:
        """The rod's axis direction (up)."""
        return UP.copy()


def object_geoms(spec: dict, phys: dict, segments: int
                 ) -> tuple[list[tuple[str, tuple, np.ndarray]], float, float]:
    """The object's convex pieces ``(kind, half size, pose in the object's frame)``, its
    hole's radius and its centre's height above the table when it lies flat.
    """
    shape = spec["shape"]
    pieces = []
    if shape == "cube":
        s, hole = float(spec["size"]), float(phys["hole"])
        wall = s / 2 - hole
        for sign in (-1.0, 1.0):
            pieces.append(("box", (s / 2, wall / 2, s / 2),
                           translation((0.0, sign * (hole + wall / 2), 0.0))))
            pieces.append(("box", (wall / 2, hole, s / 2),
                           translation((sign * (hole + wall / 2), 0.0, 0.0))))
        return pieces, hole, s / 2
    if shape == "cap":
        r, h, hole = float(spec["radius"]), float(spec["height"]), float(phys["hole"])
        tangential = r * np.tan(np.pi / segments)
        for k in range(segments):
            a = 2 * np.pi * k / segments
            radial = np.array([np.cos(a), np.sin(a), 0.0])
            T = frame_from_axes(radial * (r + hole) / 2, radial, z=UP)
            pieces.append(("box", ((r - hole) / 2, tangential, h / 2), T))
        return pieces, hole, h / 2
    if shape == "ring":
        big, tube = float(spec["radius"]), float(spec["tube"])
        half = big * np.sin(np.pi / segments)
        for k in range(segments):
            a = 2 * np.pi * (k + 0.5) / segments
            radial = np.array([np.cos(a), np.sin(a), 0.0])
            T = frame_from_axes(radial * big * np.cos(np.pi / segments), radial, y=UP)
            pieces.append(("capsule", (tube, half), T))
        return pieces, big - tube, tube
    raise ValueError(f"unknown peg object shape {shape!r} (cube, cap, ring)")


def _rod_xml(cfg: dict, colour: str, xy: np.ndarray, name: str, friction: str) -> str:
    rod_cfg, spec = cfg["peg"]["rod"], cfg["peg"]["rods"][colour]
    r, base_r, base_h = (float(rod_cfg[k]) for k in ("radius", "base_radius", "base_height"))
    length = float(spec["height"]) - base_h
    return "\n".join([
        geom_xml(name, "cylinder", (r, length / 2), translation((*xy, base_h + length / 2)),
                 spec["albedo"], extra=friction),
        geom_xml(f"{name}_base", "cylinder", (base_r, base_h / 2),
                 translation((*xy, base_h / 2)), rod_cfg["base_albedo"], extra=friction),
    ])


class PegTask(PhysicsTask):
    """One peg variation as MJCF (see the module docstring).

    Parameters
    ----------
    cfg, variation, rng, layout, jitter, distractors
        As :func:`tref6_ros.sim.scenes.tasks.peg.build`.
    physics
        ``config/task_physics.yaml``'s content; read when None.
    """

    def __init__(self, cfg: dict, variation: str, rng: np.random.Generator, *,
                 layout: str = "variation", jitter: float = 0.0, distractors: bool = False,
                 physics: dict | None = None) -> None:
        phys = (physics or load_physics())["peg"]
        parts, scene = scene_peg.build(cfg, variation, rng, layout=layout, jitter=jitter,
                                       distractors=distractors)
        p = scene.params
        solref = f'solref="{mjcf_numbers(phys["solref"])}"'
        rod_friction = f'friction="{mjcf_numbers(phys["rod_friction"])}" {solref}'
        rods = [_rod_xml(cfg, p["rod"], np.asarray(p["rod_xy"]), "peg_rod", rod_friction)]
        fixed = ["peg_rod", "peg_rod_base"]
        for colour in p["distractors"]:
            part = next(q for q in parts if q.name == f"rod_{colour}")
            xy = part.mesh.get_axis_aligned_bounding_box().get_center()[:2]
            rods.append(_rod_xml(cfg, colour, xy, f"peg_rod_{colour}", rod_friction))
            fixed += [f"peg_rod_{colour}", f"peg_rod_{colour}_base"]

        spec = cfg["peg"]["objects"][p["object"]]
        obj_phys = phys["objects"][p["object"]]
        friction = f'friction="{mjcf_numbers(phys["friction"])}" condim="4" {solref}'
        pieces, hole, centre_z = object_geoms(spec, obj_phys, int(phys["segments"]))
        mass = float(obj_phys["mass"]) / len(pieces)
        centre = np.array([*p["object_xy"], centre_z])
        geoms = [geom_xml(f"peg_object_{k}", kind, size, T, spec["albedo"],
                          extra=f'{friction} mass="{mass:.9g}"')
                 for k, (kind, size, T) in enumerate(pieces)]
        worldbody = "\n".join([
            '<body name="peg_rods">', *rods, "</body>",
            f'<body name="peg_object" pos="{mjcf_numbers(centre)}">', "<freejoint/>", *geoms,
            "</body>",
        ])
        truth = PegTruth(
            task="peg", fixed_geoms=tuple(fixed),
            moving_geoms=tuple(f"peg_object_{k}" for k in range(len(pieces))), scene=scene,
            rod_top=scene.influence_point.copy(), rod_radius=float(p["rod_radius"]),
            hole_radius=hole, object_rest=centre)
        super().__init__(MjcfFragment("peg", worldbody=worldbody), truth,
                         bodies=("peg_object",))
