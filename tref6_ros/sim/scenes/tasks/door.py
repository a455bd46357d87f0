"""Cabinet door opening: a cabinet with a flush door, blue tape over the hinge seam, a handle.

Variations (the paper's Table "door"): hinge at the right, left, bottom or top of the door
(as seen from the front) x cabinet orientation frontal, left-angled or right-angled, each at
its own place; named ``"hinge_<side>-<orientation>"``, e.g. ``"hinge_top-left_angled"``;
plus ``"demo"`` (frontal, hinge at the right: the door opens left to right).

Geometry: the door's front is ``proud`` in front of the cabinet's front face; the tape
covers the seam along the hinge edge; the hinge axis runs along the tape's centre line on
its surface. The handle is a metal bar on two posts, parallel to the hinge, ``inset`` from
the free edge and centred along it.

Truth: the influence point is the hinge-axis point at the handle's height (its projection
on the axis), the normal is the door's outward normal, the interaction point is the front
of the handle bar, the constraint is the hinge axis, its direction chosen so that a positive
(right-handed) rotation opens the door. ``door_angle`` renders the door opened by that much.
"""

from __future__ import annotations

import numpy as np

from tref6_ros.sim.scenes.layout import jittered, rotation_about, vec
from tref6_ros.sim.scenes.primitives import Part, box, frame_from_axes, merge
from tref6_ros.sim.scenes.scene import Constraint, SceneTruth

__all__ = ["HINGES", "OPTIONS", "build", "variations"]

HINGES = ("right", "left", "bottom", "top")
#: Task-specific keyword options of :func:`build` (besides layout and jitter).
OPTIONS = ("door_angle",)


def variations(cfg: dict) -> list[str]:
    """Variation names, hinge major, orientation minor."""
    return [f"hinge_{h}-{o}" for h in HINGES for o in cfg["door"]["orientations"]]


def _parse(cfg: dict, variation: str) -> tuple[str, str]:
    task = cfg["door"]
    if variation == "demo":
        return task["demo"]["hinge"], task["demo"]["orientation"]
    hinge, sep, orient = variation.partition("-")
    hinge = hinge.removeprefix("hinge_")
    if not sep or hinge not in HINGES or orient not in task["orientations"]:
        raise ValueError(f"unknown door variation {variation!r}; known: demo, {variations(cfg)}")
    return hinge, orient


def _placement(task: dict, orient: str, hinge: str, bottom_z: float) -> tuple[np.ndarray, float]:
    """Front-face centre (x, y) and cabinet bottom height of a variation.

    A placement is ``[x, y]`` (the cabinet on the table at ``cabinet.bottom_z``) or
    ``[x, y, bottom_z]`` (the cabinet raised on a plinth to that height).
    """
    name = f"door.placements.{orient}.{hinge}"
    values = task["placements"][orient][hinge]
    if len(values) == 3:
        x, y, bottom_z = vec(values, 3, name)
        if bottom_z < 0:
            raise ValueError(f"scene config {name!r}: bottom_z must be >= 0 m, got {bottom_z}")
        return np.array([x, y]), float(bottom_z)
    return vec(values, 2, name), bottom_z


def build(
    cfg: dict,
    variation: str,
    rng: np.random.Generator,
    *,
    layout: str = "variation",
    jitter: float = 0.0,
    door_angle: float = 0.0,
) -> tuple[list[Part], SceneTruth]:
    """Parts and truth of one door variation.

    Parameters
    ----------
    cfg
        The scenes configuration.
    variation
        See the module docstring.
    rng
        Generator for the placement jitter.
    layout
        ``"variation"`` or ``"demo"`` (the cabinet at the demonstration's place, keeping
        the variation's hinge and orientation).
    jitter
        Uniform noise (m) on the cabinet's place.
    door_angle
        Opening angle of the door (rad), 0 = closed; must be in [0, pi/2 + 0.3].
    """
    task = cfg["door"]
    hinge, orient = _parse(cfg, variation)
    if not 0.0 <= door_angle <= np.pi / 2 + 0.3:
        raise ValueError(f"door_angle must be in [0, {np.pi / 2 + 0.3:.2f}] rad, got {door_angle}")
    cab, dr, seam, hd = task["cabinet"], task["door"], task["seam"], task["handle"]
    bottom_z = float(cab["bottom_z"])
    if variation == "demo" or layout == "demo":
        xy = vec(task["demo"]["xy"], 2, "door.demo.xy")
    elif layout == "variation":
        xy, bottom_z = _placement(task, orient, hinge, bottom_z)
    else:
        raise ValueError(f"layout must be 'variation' or 'demo', got {layout!r}")
    xy = jittered(xy, rng, jitter)
    W, H, D = float(cab["width"]), float(cab["height"]), float(cab["depth"])
    yaw = np.deg2rad(float(task["orientations"][orient]))
    n = np.array([-np.cos(yaw), -np.sin(yaw), 0.0])  # outward normal of the front
    up = np.array([0.0, 0.0, 1.0])
    right = np.cross(-n, up)  # the viewer's right, facing the door
    front = np.array([*xy, bottom_z + H / 2])

    body = Part(
        "cabinet", box((D, W, H), frame_from_axes(front - n * D / 2, -n, z=up)), cab["albedo"]
    )
    # A raised cabinet stands on a plinth of its own footprint down to the table.
    plinth = []
    if bottom_z > 0:
        centre = np.array([*xy, bottom_z / 2]) - n * D / 2
        mesh = box((D, W, bottom_z), frame_from_axes(centre, -n, z=up))
        plinth = [Part("plinth", mesh, cab["albedo"])]

    margin, thick, proud = float(dr["margin"]), float(dr["thickness"]), float(dr["proud"])
    Wd, Hd = W - 2 * margin, H - 2 * margin
    door_front = front + n * proud
    door_mesh = box((thick, Wd, Hd), frame_from_axes(door_front - n * thick / 2, -n, z=up))

    # Hinge edge centre, direction along the edge, direction from hinge to handle, door span.
    edge_centre, edge_dir, to_handle, span = {
        "right": (door_front + right * Wd / 2, up, -right, Wd),
        "left": (door_front - right * Wd / 2, up, right, Wd),
        "bottom": (door_front - up * Hd / 2, right, up, Hd),
        "top": (door_front + up * Hd / 2, right, -up, Hd),
    }[hinge]
    edge_len = Hd if hinge in ("right", "left") else Wd

    st = float(seam["thickness"])
    tape_mesh = box(
        (st, float(seam["width"]), edge_len),
        frame_from_axes(edge_centre + n * st / 2, n, y=to_handle),
    )
    axis_point = edge_centre + n * st
    axis_dir = np.cross(to_handle, n)  # positive rotation swings the handle outwards

    on_face = edge_centre + to_handle * (span - float(hd["inset"]))
    bar, standoff, post, length = (float(hd[k]) for k in ("bar", "standoff", "post", "length"))
    bar_centre = on_face + n * (standoff + bar / 2)
    pose = frame_from_axes(bar_centre, n, y=to_handle)
    handle_meshes = [box((bar, bar, length), pose)]
    for sign in (-1.0, 1.0):
        c = on_face + n * (standoff / 2) + edge_dir * sign * (length / 2 - post / 2)
        handle_meshes.append(box((standoff, post, post), frame_from_axes(c, n, y=to_handle)))
    handle_mesh = merge(*handle_meshes)
    grasp = bar_centre + n * bar / 2

    normal = n
    if door_angle > 0:
        T = rotation_about(axis_point, axis_dir, door_angle)
        for mesh in (door_mesh, tape_mesh, handle_mesh):
            mesh.transform(T)
        grasp = T[:3, :3] @ grasp + T[:3, 3]
        normal = T[:3, :3] @ n

    parts = [
        body,
        *plinth,
        Part("door", door_mesh, dr["albedo"]),
        Part("seam", tape_mesh, seam["albedo"]),
        Part("handle", handle_mesh, hd["albedo"]),
    ]
    influence = axis_point + axis_dir * ((on_face - axis_point) @ axis_dir)
    truth = SceneTruth(
        influence_point=influence,
        surface_normal=normal,
        interaction_point=grasp,
        constraint=Constraint("axis", axis_point, axis_dir),
        task_label=task["task_label"],
        feature="thin blue seam",
        interaction="little metal door handle",
        feature_part="seam",
        interaction_part="handle",
        params={
            "hinge": hinge,
            "orientation": orient,
            "yaw": float(yaw),
            "front_xy": xy.tolist(),
            "bottom_z": bottom_z,
            "door_angle": float(door_angle),
            "closed_normal": n.tolist(),
            "handle_radius": float(Constraint("axis", axis_point, axis_dir).distance(grasp)[0]),
            "layout": layout,
        },
    )
    return parts, truth
