"""Wiping in the physical world: a tilted board (fixed) with a stain, and a brush with a felt.

Built from the open3d scene's truth (:func:`tref6_ros.sim.scenes.tasks.wiping.build`) and
``config/scenes.yaml``'s sizes:

- ``wiping_board`` (fixed): the board ``wiping_board_box`` and the stain ``wiping_stain``, a
  visual disc on its writing surface (no collisions: the felt touches the board under it);
- ``wiping_brush`` (a free body; the gripper holds it, or the robot side welds it): its
  block ``wiping_brush_block`` and, on the slide joint ``wiping_felt_press`` along the brush's
  axis, the felt pad ``wiping_brush_felt`` (body ``wiping_felt``): a spring
  (``felt_stiffness``, ``felt_damping``, at most ``felt_travel``; ``config/task_physics.yaml``)
  that the board compresses, the sponge's give. The brush body's origin is the uncompressed
  felt's bottom centre, its z the axis up through the brush. A touch sensor ``wiping_touch``
  on the site ``wiping_felt_site`` senses the felt's normal force.

:meth:`WipingTask.state` reports ``forces["wiping_contact"]``, the board's force on the brush
(N, base_link, summed over their contacts), and ``forces["wiping_touch"]``, the touch
sensor's reading (a 1-vector; the site covers the felt and as much again below it), and
``joints["wiping_felt_press"]``, the felt's compression (m).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tref6_ros.sim.physics.fragment import MjcfFragment
from tref6_ros.sim.physics.tasks.base import PhysicsTask, TaskTruth, geom_xml, load_physics
from tref6_ros.sim.scenes.layout import vec
from tref6_ros.sim.scenes.mujoco_render import mjcf_numbers, mjcf_pose
from tref6_ros.sim.scenes.primitives import frame_from_axes, translation
from tref6_ros.sim.scenes.tasks import wiping as scene_wiping

__all__ = ["STAIN_VERTICES", "WipingTask", "WipingTruth"]

UP = np.array([0.0, 0.0, 1.0])
#: Vertices of the stain's polygon (a regular polygon inscribed in its disc).
STAIN_VERTICES = 64


@dataclass(frozen=True, eq=False)
class WipingTruth(TaskTruth):
    """The board, the stain on it and the brush's felt (base_link).

    ``stain_centre``: the stain's centre on the writing surface; ``board_axes``: (3, 3) rows
    up-slope ``u``, across ``w`` and the writing surface's normal ``n``; ``stain_polygon``:
    (K, 2) vertices in (u, w) about ``stain_centre`` (m); ``stain_area`` (m^2, the
    polygon's); ``felt_size``: the felt's (length, width, thickness) along the brush body's
    x, y, z.
    """

    stain_centre: np.ndarray
    board_axes: np.ndarray
    stain_polygon: np.ndarray
    stain_area: float
    felt_size: tuple[float, float, float]

    def stain_points(self) -> np.ndarray:
        """The stain polygon's vertices in base_link (K, 3), on the writing surface."""
        u, w, _ = self.board_axes
        return self.stain_centre + self.stain_polygon[:, :1] * u + self.stain_polygon[:, 1:] * w


def _polygon_area(xy: np.ndarray) -> float:
    x, y = xy[:, 0], xy[:, 1]
    return float(0.5 * abs(x @ np.roll(y, -1) - y @ np.roll(x, -1)))


class WipingTask(PhysicsTask):
    """One wiping variation as MJCF (see the module docstring).

    Parameters
    ----------
    cfg, variation, rng, layout, jitter
        As :func:`tref6_ros.sim.scenes.tasks.wiping.build`.
    physics
        ``config/task_physics.yaml``'s content; read when None.
    """

    def __init__(self, cfg: dict, variation: str, rng: np.random.Generator, *,
                 layout: str = "variation", jitter: float = 0.0,
                 physics: dict | None = None) -> None:
        physics = physics or load_physics()
        phys = physics["wiping"]
        _, scene = scene_wiping.build(cfg, variation, rng, layout=layout, jitter=jitter)
        task, p = cfg["wiping"], scene.params
        bd, st, br = task["board"], task["stain"], task["brush"]
        L, W, T = float(bd["length"]), float(bd["width"]), float(bd["thickness"])
        u = np.asarray(p["board_up"], dtype=float)
        w = np.array([0.0, 1.0, 0.0])
        n = np.cross(u, w)
        bottom = np.array([*p["board_xy"], 0.0])
        s_thick, radius = float(st["thickness"]), float(st["radius"])
        on_board = scene.constraint.point  # the stain's centre on the writing surface
        board_friction = f'friction="{mjcf_numbers(phys["board_friction"])}"'
        board = [
            geom_xml("wiping_board_box", "box", (L / 2, W / 2, T / 2),
                     frame_from_axes(bottom + u * L / 2 - n * T / 2, u, y=w), bd["albedo"],
                     extra=board_friction),
            geom_xml("wiping_stain", "cylinder", (radius, s_thick / 2),
                     frame_from_axes(on_board + n * s_thick / 2, u, y=w),
                     task["stains"][p["stain"]]["albedo"], collide=False),
        ]

        (lx, ly, lz), felt = vec(br["size"], 3, "wiping.brush.size"), float(br["felt"])
        yaw = np.deg2rad(float(br.get("yaw", 0.0)))
        heading = np.array([np.cos(yaw), np.sin(yaw), 0.0])
        frame = frame_from_axes(np.array([*p["brush_xy"], 0.0]), heading, z=UP)
        felt_friction = f'friction="{mjcf_numbers(phys["felt_friction"])}"'
        gap = float(physics["judges"]["wiping"]["contact_gap"])
        felt_body = "\n".join([  # the felt gives way along the brush's z, on a spring
            '<body name="wiping_felt">',
            f'<joint name="wiping_felt_press" type="slide" axis="0 0 1" '
            f'range="0 {float(phys["felt_travel"]):.9g}" stiffness="{phys["felt_stiffness"]}" '
            f'damping="{phys["felt_damping"]}" armature="{phys["felt_armature"]}"/>',
            geom_xml("wiping_brush_felt", "box", (lx / 2, ly / 2, felt / 2),
                     translation((0.0, 0.0, felt / 2)), br["felt_albedo"],
                     extra=f'{felt_friction} mass="{float(phys["felt_mass"]):.9g}"'),
            f'<site name="wiping_felt_site" type="box" '
            f'size="{mjcf_numbers([lx / 2 + gap, ly / 2 + gap, felt])}" pos="0 0 0"/>',
            "</body>",
        ])
        brush = [  # in the body's frame: the felt's bottom centre, z up through the brush
            geom_xml("wiping_brush_block", "box", (lx / 2, ly / 2, lz / 2),
                     translation((0.0, 0.0, felt + lz / 2)), br["albedo"],
                     extra=f'mass="{float(phys["brush_mass"]):.9g}"'),
            felt_body,
        ]
        worldbody = "\n".join([
            '<body name="wiping_board">', *board, "</body>",
            f'<body name="wiping_brush" {mjcf_pose(frame)}>', "<freejoint/>", *brush, "</body>",
        ])
        angles = np.linspace(0.0, 2 * np.pi, STAIN_VERTICES, endpoint=False)
        polygon = radius * np.column_stack([np.cos(angles), np.sin(angles)])
        truth = WipingTruth(
            task="wiping", fixed_geoms=("wiping_board_box",),
            moving_geoms=("wiping_brush_block", "wiping_brush_felt"), scene=scene,
            stain_centre=on_board.copy(), board_axes=np.vstack([u, w, n]),
            stain_polygon=polygon, stain_area=_polygon_area(polygon),
            felt_size=(lx, ly, felt))
        fragment = MjcfFragment(
            "wiping", worldbody=worldbody,
            sensor='<touch name="wiping_touch" site="wiping_felt_site"/>')
        super().__init__(fragment, truth, bodies=("wiping_brush",),
                         joints=("wiping_felt_press",))

    def forces(self, model, data) -> dict[str, np.ndarray]:
        """The board's force on the brush (base_link, N) and the felt's touch reading."""
        import mujoco

        total, wrench = np.zeros(3), np.zeros(6)
        brush = {model.geom("wiping_brush_block").id, model.geom("wiping_brush_felt").id}
        board = model.geom("wiping_board_box").id
        for i in range(data.ncon):
            c = data.contact[i]
            g1, g2 = (int(g) for g in c.geom)
            if {g1, g2} & brush and board in (g1, g2):
                mujoco.mj_contactForce(model, data, i, wrench)
                f = c.frame.reshape(3, 3).T @ wrench[:3]  # geom1's force on geom2
                total += f if g2 in brush else -f
        touch = data.sensor("wiping_touch").data.copy()
        return {"wiping_contact": total, "wiping_touch": touch}
