"""The cabinet door in the physical world: a fixed cabinet, a door on a hinge, a bar handle.

Built from the open3d scene's own truth (:func:`tref6_ros.sim.scenes.tasks.door.build`) and
``config/scenes.yaml``'s sizes, so the hinge axis, the door and the handle are where the
rendered scene has them:

- ``door_cabinet`` (fixed): the cabinet box ``door_cabinet_box`` and, for a raised cabinet,
  its plinth ``door_plinth``;
- ``door_door``: the door panel ``door_panel``, the blue tape over the seam ``door_tape``
  (visual only), the handle bar ``door_handle_bar`` on two posts ``door_handle_post_<k>``
  (colliding, with the handle's friction), on the hinge joint ``door_hinge`` (axis through
  the tape's centre line, positive = opening, range 0 .. ``range_deg``, damping, friction
  loss; ``config/task_physics.yaml``).

The door sits inside the cabinet's outline as in the open3d scene (a solid box): their
contacts are excluded and the hinge's range keeps the door from swinging in.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tref6_ros.sim.physics.fragment import MjcfFragment
from tref6_ros.sim.physics.tasks.base import PhysicsTask, TaskTruth, geom_xml, load_physics
from tref6_ros.sim.scenes.mujoco_render import mjcf_numbers
from tref6_ros.sim.scenes.primitives import frame_from_axes
from tref6_ros.sim.scenes.tasks import door as scene_door

__all__ = ["DoorTask", "DoorTruth"]

UP = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True, eq=False)
class DoorTruth(TaskTruth):
    """The door's hinge and handle (base_link, door closed).

    ``axis_point``, ``axis_dir``: the hinge axis (positive rotation opens); ``handle_point``:
    the front of the handle bar's centre (the scene's interaction point); ``normal``: the
    closed door's outward normal; ``range``: the hinge's upper limit (rad).
    """

    axis_point: np.ndarray
    axis_dir: np.ndarray
    handle_point: np.ndarray
    normal: np.ndarray
    range: float


class DoorTask(PhysicsTask):
    """One door variation as MJCF (see the module docstring).

    Parameters
    ----------
    cfg
        The scenes configuration (``config/scenes.yaml``, or a drawn one).
    variation, rng, layout, jitter
        As :func:`tref6_ros.sim.scenes.tasks.door.build` (the same ``rng`` state gives the
        same jittered place).
    physics
        ``config/task_physics.yaml``'s content; read when None.
    """

    def __init__(self, cfg: dict, variation: str, rng: np.random.Generator, *,
                 layout: str = "variation", jitter: float = 0.0,
                 physics: dict | None = None) -> None:
        phys = (physics or load_physics())["door"]
        _, scene = scene_door.build(cfg, variation, rng, layout=layout, jitter=jitter)
        task = cfg["door"]
        cab, dr, seam, hd = task["cabinet"], task["door"], task["seam"], task["handle"]
        p = scene.params
        W, H, D = float(cab["width"]), float(cab["height"]), float(cab["depth"])
        margin, thick, proud = float(dr["margin"]), float(dr["thickness"]), float(dr["proud"])
        st, sw = float(seam["thickness"]), float(seam["width"])
        bar, standoff, post, length, inset = (
            float(hd[k]) for k in ("bar", "standoff", "post", "length", "inset"))
        n = np.asarray(p["closed_normal"], dtype=float)
        axis_point, axis_dir = scene.constraint.point, scene.constraint.vector
        to_handle = np.cross(n, axis_dir)  # in the door's plane, from the hinge to the handle
        vertical = p["hinge"] in ("right", "left")
        span, edge_len = (W - 2 * margin, H - 2 * margin)[:: 1 if vertical else -1]
        edge_centre = axis_point - n * st  # the hinge edge's centre on the door's front
        door_front = edge_centre + to_handle * span / 2
        front = door_front - n * proud  # the cabinet's front face centre
        bottom_z = float(p["bottom_z"])

        fixed = [geom_xml("door_cabinet_box", "box", (D / 2, W / 2, H / 2),
                          frame_from_axes(front - n * D / 2, -n, z=UP), cab["albedo"])]
        fixed_names = ["door_cabinet_box"]
        if bottom_z > 0:
            centre = np.array([*front[:2], bottom_z / 2]) - n * D / 2
            fixed.append(geom_xml("door_plinth", "box", (D / 2, W / 2, bottom_z / 2),
                                  frame_from_axes(centre, -n, z=UP), cab["albedo"]))
            fixed_names.append("door_plinth")

        at = axis_point
        friction = f'friction="{mjcf_numbers(phys["handle_friction"])}" condim="4"'
        on_face = edge_centre + to_handle * (span - inset)
        bar_centre = on_face + n * (standoff + bar / 2)
        panel_size = np.array([thick, W - 2 * margin, H - 2 * margin])
        panel = frame_from_axes(door_front - n * thick / 2, -n, z=UP)
        door_geoms = [
            geom_xml("door_panel", "box", panel_size / 2, panel, dr["albedo"], origin=at),
            geom_xml("door_tape", "box", (st / 2, sw / 2, edge_len / 2),
                     frame_from_axes(edge_centre + n * st / 2, n, y=to_handle), seam["albedo"],
                     origin=at, collide=False),
            geom_xml("door_handle_bar", "box", (bar / 2, bar / 2, length / 2),
                     frame_from_axes(bar_centre, n, y=to_handle), hd["albedo"], origin=at,
                     extra=friction),
        ]
        edge_dir = np.cross(n, to_handle)  # the bar runs parallel to the hinge
        for k, sign in enumerate((-1.0, 1.0)):
            c = on_face + n * (standoff / 2) + edge_dir * sign * (length / 2 - post / 2)
            door_geoms.append(geom_xml(f"door_handle_post_{k}", "box",
                                       (standoff / 2, post / 2, post / 2),
                                       frame_from_axes(c, n, y=to_handle), hd["albedo"],
                                       origin=at, extra=friction))
        hinge = phys["hinge"]
        upper = float(np.deg2rad(hinge["range_deg"]))
        stay = ' gravcomp="1"' if phys.get("stay", True) else ""
        worldbody = "\n".join([
            '<body name="door_cabinet">', *fixed, "</body>",
            f'<body name="door_door" pos="{mjcf_numbers(at)}"{stay}>',
            f'<joint name="door_hinge" type="hinge" pos="0 0 0" axis="{mjcf_numbers(axis_dir)}" '
            f'range="0 {upper:.9g}" damping="{hinge["damping"]}" '
            f'frictionloss="{hinge["frictionloss"]}" armature="{hinge["armature"]}"/>',
            *door_geoms,
            _plate_inertial(float(phys["mass"]), panel_size, panel, at),
            "</body>",
        ])
        fragment = MjcfFragment(
            "door", worldbody=worldbody,
            contact='<exclude name="door_in_cabinet" body1="door_cabinet" body2="door_door"/>')
        moving = ("door_panel", "door_handle_bar", "door_handle_post_0", "door_handle_post_1")
        truth = DoorTruth(task="door", fixed_geoms=tuple(fixed_names), moving_geoms=moving,
                          scene=scene, axis_point=axis_point.copy(), axis_dir=axis_dir.copy(),
                          handle_point=scene.interaction_point.copy(), normal=n, range=upper)
        super().__init__(fragment, truth, bodies=("door_door",), joints=("door_hinge",))


def _plate_inertial(mass: float, size: np.ndarray, T: np.ndarray, origin: np.ndarray) -> str:
    """The ``<inertial>`` of a uniform box of ``size`` at pose ``T``, in a body at ``origin``
    with base_link's orientation (the door's mass is its panel's).
    """
    a2 = np.asarray(size, dtype=float) ** 2
    local = mass / 12.0 * np.diag([a2[1] + a2[2], a2[0] + a2[2], a2[0] + a2[1]])
    inertia = T[:3, :3] @ local @ T[:3, :3].T
    full = [inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2],
            inertia[1, 2]]
    return (f'<inertial pos="{mjcf_numbers(T[:3, 3] - origin)}" mass="{mass:.9g}" '
            f'fullinertia="{mjcf_numbers(full)}"/>')
