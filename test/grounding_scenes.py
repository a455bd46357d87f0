"""Small RGB-D scenes built outside the project's task scenes, for the grounding tests.

Each builder returns a :class:`Built`: the images, the camera, the true influence point,
surface normal and interaction point, and the ids of the parts (segmentation truth). They use
the scene primitives and the open3d raycaster with the default depth-noise model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tref6_ros.perception.camera import REALSENSE_D435, PinholeCamera
from tref6_ros.perception.mounting import look_at
from tref6_ros.sim.scenes import noise_model
from tref6_ros.sim.scenes.noise import apply_depth_noise, apply_rgb_noise
from tref6_ros.sim.scenes.primitives import Part, box, cylinder, frame_from_axes
from tref6_ros.sim.scenes.render import render

BLUE, ORANGE, GREY, WHITE, RED = (
    (0.1, 0.25, 0.85), (0.95, 0.5, 0.1), (0.6, 0.6, 0.62), (0.92, 0.92, 0.9), (0.85, 0.1, 0.1)
)
WOOD = (0.75, 0.6, 0.42)


@dataclass
class Built:
    rgb: np.ndarray
    depth: np.ndarray
    camera: PinholeCamera
    influence_point: np.ndarray
    normal: np.ndarray
    interaction_point: np.ndarray
    ids: np.ndarray
    names: list[str]

    def mask(self, name: str) -> np.ndarray:
        return self.ids == 1 + self.names.index(name)


def _shoot(parts: list[Part], eye, target, up=(0.0, 0.0, 1.0), seed=0, **truth) -> Built:
    camera = PinholeCamera(REALSENSE_D435.K, REALSENSE_D435.width, REALSENSE_D435.height,
                           look_at(eye, target, up))
    out = render(parts, camera)
    rng = np.random.default_rng(seed)
    noise = noise_model()
    depth = apply_depth_noise(out.depth, out.cos_incidence, rng, noise)
    rgb = apply_rgb_noise(out.rgb, rng, noise.rgb_sigma)
    return Built(rgb, depth, camera, ids=out.ids, names=[p.name for p in parts], **truth)


def _bar_handle(grip, along, n, across, standoff: float, albedo) -> list[Part]:
    """A bar 14 cm long (radius 9 mm) along ``along``, its axis ``standoff`` off the face at
    ``grip``, on two feet of that length."""
    parts = [Part("handle", cylinder(0.009, 0.14, frame_from_axes(
        grip + standoff * n, np.cross(along, n), z=along)), albedo)]
    for end in (-0.055, 0.055):
        parts.append(Part("foot", cylinder(0.006, standoff, frame_from_axes(
            grip + end * along + 0.5 * standoff * n, across, z=n)), albedo))
    return parts


def door(yaw_deg: float = 0.0, proud_m: float = 0.004, handle: str = "horizontal",
         seed: int = 0) -> Built:
    """A wood door (0.45 x 0.7 m) in a white wall, a blue seam along its hinge edge standing
    ``proud_m`` out of the face, a grey handle (``horizontal`` / ``vertical`` bar on two feet,
    a ``plain`` flat bar on the face, or a ``knob``), seen from below the handle, looking up.
    """
    yaw = np.deg2rad(yaw_deg)
    n = np.array([-np.cos(yaw), -np.sin(yaw), 0.0])  # door face normal, towards the robot
    across = np.array([-np.sin(yaw), np.cos(yaw), 0.0])  # along the face, horizontal
    up = np.array([0.0, 0.0, 1.0])
    centre = np.array([0.9, 0.0, 0.6])
    T = frame_from_axes(centre, across, z=n)
    parts = [
        Part("wall", box((1.6, 1.4, 0.02), frame_from_axes(centre - 0.03 * n, across, z=n)),
             WHITE),
        Part("door", box((0.45, 0.7, 0.02), T), WOOD),
    ]
    face = centre + 0.01 * n
    seam_at = face - 0.21 * across
    parts.append(Part("seam", box((0.012, 0.66, proud_m),
                                  frame_from_axes(seam_at + 0.5 * proud_m * n, across, z=n)),
                      BLUE))
    grip = face + 0.16 * across
    if handle == "plain":  # a flat vertical bar on the face, no standoffs
        centre_h = grip + 0.006 * n
        parts.append(Part("handle", box((0.02, 0.16, 0.012), frame_from_axes(
            grip + 0.006 * n, across, z=n)), GREY))
    elif handle == "knob":
        centre_h = grip + 0.03 * n
        parts.append(Part("handle", cylinder(0.022, 0.025, frame_from_axes(centre_h, across, z=n)),
                          GREY))
    else:
        along = across if handle == "horizontal" else up
        centre_h = grip + 0.04 * n
        parts += _bar_handle(grip, along, n, across, 0.04, GREY)
    eye = centre + 0.75 * n - 0.25 * up + 0.1 * across
    influence = seam_at + proud_m * n
    influence[2] = centre_h[2]
    return _shoot(parts, eye, centre_h - 0.05 * across, seed=seed, influence_point=influence,
                  normal=n, interaction_point=centre_h)


def _board_on_table(tilt_deg: float):
    """A white board (0.4 x 0.5 m) on the table tilted ``tilt_deg`` about y, facing the robot
    (-x) as it tilts: (normal, up-slope axis, centre, [table, board])."""
    tilt = np.deg2rad(tilt_deg)
    n = np.array([-np.sin(tilt), 0.0, np.cos(tilt)])
    along = np.array([np.cos(tilt), 0.0, np.sin(tilt)])
    centre = np.array([0.6, 0.0, 0.05 + 0.2 * np.sin(tilt)])
    parts = [
        Part("table", box((1.2, 1.2, 0.04), frame_from_axes([0.6, 0.0, -0.02], [1, 0, 0],
                                                            z=[0, 0, 1])), (0.45, 0.45, 0.47)),
        Part("board", box((0.4, 0.5, 0.012), frame_from_axes(centre, along, z=n)), WHITE),
    ]
    return n, along, centre, parts


def tilted_board(tilt_deg: float = 75.0, stain: str = "blue", distractor: str | None = "orange",
                 seed: int = 0, far_same: bool = False) -> Built:
    """A white board on the table tilted ``tilt_deg`` about y (0 = flat), a stain disc on it
    (``stain`` colour), a distractor stain of ``distractor`` colour, with ``far_same`` a
    second stain of the stain's colour 18 cm away, a red cube beside it (the interaction); the
    camera looks down from above, so a steep board is foreshortened."""
    n, along, centre, parts = _board_on_table(tilt_deg)
    side = np.array([0.0, 1.0, 0.0])
    face = centre + 0.006 * n
    at = face - 0.05 * side
    colours = {"blue": BLUE, "orange": ORANGE, "red": RED}
    parts.append(Part("stain", cylinder(0.025, 0.0008, frame_from_axes(at, along, z=n)),
                      colours[stain]))
    if distractor is not None:
        other = face + 0.15 * side + 0.08 * along
        parts.append(Part("distractor", cylinder(0.025, 0.0008, frame_from_axes(
            other, along, z=n)), colours[distractor]))
    if far_same:
        parts.append(Part("same", cylinder(0.025, 0.0008, frame_from_axes(
            face + 0.17 * side - 0.1 * along, along, z=n)), colours[stain]))
    cube_at = np.array([0.45, -0.25, 0.025])
    parts.append(Part("cube", box((0.05, 0.05, 0.05), frame_from_axes(cube_at, [1, 0, 0],
                                                                      z=[0, 0, 1])), RED))
    eye = centre + np.array([-0.2, -0.05, 0.7])  # from above: a tilted board foreshortens
    return _shoot(parts, eye, centre, seed=seed, influence_point=at + 0.0004 * n, normal=n,
                  interaction_point=cube_at)


def cabinet_door(handle: str = "vertical", seam_m: float = 0.0005, door_albedo=GREY,
                 handle_albedo=GREY, yaw_deg: float = 20.0, distance: float = 0.8,
                 seed: int = 0) -> Built:
    """A cabinet door (0.45 x 0.6 m, ``door_albedo``) 2 cm proud of its cabinet body, whose
    rim shows 1.5 cm around it; a blue seam 15 mm wide taped ``seam_m`` thick along the hinge
    edge, 3 mm from it; a bar handle (``vertical`` or ``horizontal``, on two feet, 3 cm off
    the face) of ``handle_albedo`` 5.5 cm from the free edge; seen obliquely from below,
    ``distance`` in front of the door.
    """
    yaw = np.deg2rad(yaw_deg)
    n = np.array([-np.cos(yaw), -np.sin(yaw), 0.0])
    across = np.array([-np.sin(yaw), np.cos(yaw), 0.0])
    up = np.array([0.0, 0.0, 1.0])
    centre = np.array([0.9, 0.0, 0.6])
    parts = [
        Part("cabinet", box((0.48, 0.63, 0.3), frame_from_axes(centre - 0.16 * n, across, z=n)),
             WHITE),
        Part("door", box((0.45, 0.6, 0.02), frame_from_axes(centre, across, z=n)), door_albedo),
    ]
    face = centre + 0.01 * n
    seam_at = face - (0.225 - 0.003 - 0.0075) * across
    parts.append(Part("seam", box((0.015, 0.58, seam_m), frame_from_axes(
        seam_at + 0.5 * seam_m * n, across, z=n)), BLUE))
    grip = face + 0.17 * across
    along = up if handle == "vertical" else across
    centre_h = grip + 0.039 * n
    parts += _bar_handle(grip, along, n, across, 0.039, handle_albedo)
    eye = centre + distance * (n - 0.25 * up + 0.3 * across)
    influence = seam_at + seam_m * n
    influence[2] = centre_h[2]
    return _shoot(parts, eye, centre, seed=seed, influence_point=influence, normal=n,
                  interaction_point=centre_h)


def rod_on_board(radius: float = 0.015, height: float = 0.12, base: bool = True,
                 tilt_deg: float = 20.0, seed: int = 0) -> Built:
    """A red rod (``radius``, ``height``) standing square on a white board tilted
    ``tilt_deg`` about y, on a grey base disc 1 cm tall when ``base``; a blue cube beside it;
    seen obliquely from above. The influence point is the rod's top centre, the normal its
    axis (the board's normal)."""
    n, along, centre, parts = _board_on_table(tilt_deg)
    foot = centre + 0.006 * n
    base_h = 0.01 if base else 0.0
    if base:
        parts.append(Part("base", cylinder(2.5 * radius + 0.015, base_h, frame_from_axes(
            foot + 0.5 * base_h * n, along, z=n)), GREY))
    parts.append(Part("rod", cylinder(radius, height, frame_from_axes(
        foot + (base_h + 0.5 * height) * n, along, z=n)), RED))
    cube_at = foot + 0.12 * np.array([0.0, 1.0, 0.0]) + 0.025 * n
    parts.append(Part("cube", box((0.05, 0.05, 0.05), frame_from_axes(cube_at, along, z=n)),
                      BLUE))
    top = foot + (base_h + height) * n
    eye = centre + np.array([-0.45, -0.25, 0.55])
    return _shoot(parts, eye, top, seed=seed, influence_point=top, normal=n,
                  interaction_point=cube_at)
