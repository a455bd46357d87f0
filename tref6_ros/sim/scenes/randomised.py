"""Procedural RGB-D scenes of the three tasks, far from the project's own layouts.

:func:`generate` draws one scene description (a :class:`RandomisedScene`) from a seed and a
split; :func:`render_randomised` renders it with the open3d raycaster or MuJoCo, both from the
same :class:`~tref6_ros.sim.scenes.solids.Solid` shapes, with the depth- and colour-noise
model on. What is drawn (ranges in :class:`Ranges`):

- the supporting surface: a board, a panel (door of a cabinet) or a wall, its size, its tilt
  (angle of its normal from vertical, 0 = flat on the table) and yaw;
- the feature: a stain (ellipse, streak or blob of ellipses) for ``wiping``; a hinge seam
  taped flush or standing proud, and a handle (vertical or horizontal bar, knob, recessed
  grip, D-shaped) for ``door``; a rod on the surface, with or without a base, for ``peg``;
- distractors of other colours near the feature and of the same colour farther away;
- lighting: intensity, direction, colour temperature (and the ambient share), seen through
  the camera's imperfect auto white balance (its estimate within +-15 % of the temperature);
- the camera: image size (424-1280 px wide), fx, fy != fx by up to 1 %, off-centre principal
  point, distance, oblique view angle to the surface normal (rod axis), roll;
- partial occlusion of the feature's surroundings by a gripper between camera and surface.

Each scene carries its truth (influence point, normal, constraint: the project's
conventions, :class:`~tref6_ros.sim.scenes.scene.SceneTruth`), the phrases a user might type
for the feature and the interaction, and the guess: the influence point with an inference
error of ``POINT_ERROR_M`` per axis. Splits: ``tuning`` and ``held-out`` (other seeds, the
same ranges) and ``held-out-wide`` (other seeds, wider ranges).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import open3d as o3d
from scipy.spatial.transform import Rotation

from tref6_ros.perception.camera import PinholeCamera
from tref6_ros.perception.mounting import look_at
from tref6_ros.sim.scenes.noise import apply_depth_noise, apply_rgb_noise
from tref6_ros.sim.scenes.primitives import frame_from_axes, translation
from tref6_ros.sim.scenes.render import Lighting, render
from tref6_ros.sim.scenes.scene import Constraint, Scene, SceneTruth
from tref6_ros.sim.scenes.solids import Solid, to_parts

__all__ = [
    "HANDLES",
    "POINT_ERROR_M",
    "RENDERERS",
    "SPLITS",
    "TASKS",
    "RandomisedScene",
    "Ranges",
    "generate",
    "kelvin_rgb",
    "render_randomised",
]

TASKS = ("door", "wiping", "peg")
RENDERERS = ("open3d", "mujoco")
HANDLES = ("bar_vertical", "bar_horizontal", "knob", "recessed", "d_shaped")
STAINS = ("ellipse", "streak", "blob")
#: Std (m, per axis) of the simulated influence-point inference error of the guess.
POINT_ERROR_M = 0.01
#: Sensor modes (width, height); 640x480 drawn a third of the time (the timing target's size).
MODES = ((424, 240), (480, 270), (640, 360), (848, 480), (960, 540), (1280, 720), (1280, 800))

#: Colour -> (albedo, words a user would type for it).
COLOURS: dict[str, tuple[tuple[float, float, float], tuple[str, ...]]] = {
    "red": ((0.80, 0.08, 0.07), ("red", "bright red", "crimson")),
    "orange": ((0.92, 0.42, 0.06), ("orange",)),
    "yellow": ((0.90, 0.80, 0.08), ("yellow", "golden")),
    "green": ((0.10, 0.60, 0.18), ("green", "dark green")),
    "blue": ((0.10, 0.22, 0.82), ("blue", "dark blue", "navy")),
    "purple": ((0.48, 0.12, 0.66), ("purple", "violet")),
    "black": ((0.07, 0.07, 0.08), ("black",)),
    "grey": ((0.60, 0.61, 0.64), ("metal", "grey", "silver", "steel")),
}
SURFACE_ALBEDOS = ((0.93, 0.93, 0.91), (0.88, 0.86, 0.78), (0.80, 0.80, 0.78), (0.62, 0.76, 0.60))
FEATURE_COLOURS = {
    "wiping": ("red", "blue", "green", "black", "purple", "orange"),
    "peg": ("red", "blue", "yellow", "green", "purple", "orange"),
    "door": ("blue", "red", "green", "yellow", "black"),
}


@dataclass(frozen=True)
class Ranges:
    """What the generator draws from (uniform in each interval)."""

    tilt_deg: tuple[float, float] = (0.0, 80.0)
    yaw_deg: tuple[float, float] = (-35.0, 35.0)
    distance_m: tuple[float, float] = (0.4, 1.5)
    oblique_deg: tuple[float, float] = (0.0, 70.0)
    intensity: tuple[float, float] = (0.4, 1.2)
    kelvin: tuple[float, float] = (2700.0, 6500.0)
    fx_px: tuple[float, float] = (300.0, 900.0)
    hfov_deg: tuple[float, float] = (35.0, 100.0)
    rod_radius_m: tuple[float, float] = (0.003, 0.015)
    rod_height_m: tuple[float, float] = (0.05, 0.25)
    stain_radius_m: tuple[float, float] = (0.015, 0.05)
    other_colour: tuple[int, int] = (1, 4)
    same_colour: tuple[int, int] = (0, 2)
    occlusion: float = 0.3


#: Split name -> (stream id of its seeds, ranges).
SPLITS: dict[str, tuple[int, Ranges]] = {
    "tuning": (0, Ranges()),
    "held-out": (1, Ranges()),
    "held-out-wide": (
        2,
        Ranges(
            tilt_deg=(0.0, 85.0),
            yaw_deg=(-45.0, 45.0),
            distance_m=(0.35, 1.8),
            oblique_deg=(0.0, 75.0),
            intensity=(0.3, 1.4),
            kelvin=(2200.0, 8000.0),
            rod_radius_m=(0.0025, 0.018),
            stain_radius_m=(0.012, 0.06),
            other_colour=(2, 6),
            same_colour=(1, 3),
            occlusion=0.45,
        ),
    ),
}


@dataclass(eq=False)
class RandomisedScene:
    """A drawn scene, before rendering.

    Attributes
    ----------
    seed, split, task
        What was drawn.
    solids
        The shapes (the first two: table and back wall).
    camera, lighting
        Camera model and pose; the light.
    truth
        Ground truth with the phrases (``truth.feature``, ``truth.interaction``).
    guess
        The influence point with its inference error (``base_link``, m).
    params
        The drawn values (surface kind, tilt, handle type, occlusion fraction, ...).
    """

    seed: int
    split: str
    task: str
    solids: list[Solid]
    camera: PinholeCamera
    lighting: Lighting
    truth: SceneTruth
    guess: np.ndarray
    params: dict = field(default_factory=dict)


def kelvin_rgb(kelvin: float) -> np.ndarray:
    """RGB (max 1) of a black body at ``kelvin`` (Tanner Helland's fit, 1000-40000 K)."""
    t = float(np.clip(kelvin, 1000.0, 40000.0)) / 100.0
    r = 255.0 if t <= 66 else 329.698727446 * (t - 60) ** -0.1332047592
    g = 99.4708025861 * np.log(t) - 161.1195681661 if t <= 66 else 288.1221695283 * (
        t - 60
    ) ** -0.0755148492
    b = 255.0 if t >= 66 else (0.0 if t <= 19 else 138.5177312231 * np.log(t - 10) - 305.0447927307)
    rgb = np.clip([r, g, b], 0.0, 255.0)
    return rgb / rgb.max()


def _u(rng: np.random.Generator, interval: tuple[float, float]) -> float:
    return float(rng.uniform(*interval))


def _jitter_albedo(rng: np.random.Generator, albedo) -> tuple[float, float, float]:
    return tuple(np.clip(np.asarray(albedo) + rng.uniform(-0.04, 0.04, 3), 0.02, 0.98))


def _words(rng: np.random.Generator, colour: str) -> str:
    return str(rng.choice(COLOURS[colour][1]))


def _phrase(rng: np.random.Generator, templates: tuple[str, ...], **words: str) -> str:
    return str(rng.choice(templates)).format(**words)


@dataclass
class _Surface:
    """A planar support: front-face centre, in-plane axes (``a`` up-slope, ``u``), normal."""

    kind: str
    centre: np.ndarray
    a: np.ndarray
    u: np.ndarray
    n: np.ndarray
    length: float
    width: float

    def at(self, along: float, across: float, out: float = 0.0) -> np.ndarray:
        return self.centre + self.a * along + self.u * across + self.n * out

    def pose(self, origin: np.ndarray, spin: float = 0.0) -> np.ndarray:
        """Frame at ``origin`` with z = the normal, x turned by ``spin`` in the plane."""
        x = np.cos(spin) * self.a + np.sin(spin) * self.u
        return frame_from_axes(origin, x, z=self.n)


def _surface(rng: np.random.Generator, task: str, r: Ranges) -> tuple[_Surface, list[Solid]]:
    kind = {"door": "panel", "peg": str(rng.choice(["board", "panel"]))}.get(
        task, str(rng.choice(["board", "panel", "wall"]))
    )
    tilt_hi = min(r.tilt_deg[1], 50.0) if task == "peg" else r.tilt_deg[1]
    tilt = np.deg2rad(rng.uniform(r.tilt_deg[0], tilt_hi))
    yaw = np.deg2rad(_u(rng, r.yaw_deg))
    R = Rotation.from_euler("zy", [yaw, -tilt]).as_matrix()
    a, u, n = R[:, 0], R[:, 1], R[:, 2]
    length, width = {
        "board": (rng.uniform(0.25, 0.6), rng.uniform(0.3, 0.7)),
        "panel": (rng.uniform(0.3, 0.7), rng.uniform(0.3, 0.6)),
        "wall": (rng.uniform(0.8, 1.2), rng.uniform(1.0, 1.6)),
    }[kind]
    thick = {"board": 0.012, "panel": 0.02, "wall": 0.05}[kind]
    raised = 0.0 if kind == "board" else rng.uniform(0.0, 0.3)
    centre = np.array(
        [rng.uniform(0.5, 0.8), rng.uniform(-0.2, 0.2), length / 2 * np.sin(tilt) + 0.01 + raised]
    )
    albedo = _jitter_albedo(rng, SURFACE_ALBEDOS[rng.integers(len(SURFACE_ALBEDOS))])
    surf = _Surface(kind, centre, a, u, n, length, width)
    solids = [Solid(kind, "box", (length, width, thick), surf.pose(centre - n * thick / 2), albedo)]
    if kind == "panel":  # the cabinet behind the door
        body = (length + 0.03, width + 0.03, 0.3)
        cab = _jitter_albedo(rng, SURFACE_ALBEDOS[rng.integers(len(SURFACE_ALBEDOS))])
        solids.append(Solid("cabinet", "box", body, surf.pose(centre - n * (thick + 0.15)), cab))
    return surf, solids


def _environment(rng: np.random.Generator) -> list[Solid]:
    table = _jitter_albedo(rng, (0.72, 0.60, 0.45))
    wall = _jitter_albedo(rng, (0.78, 0.78, 0.76))
    return [
        Solid("table", "box", (4.0, 6.0, 0.03), translation((0.6, 0.0, -0.015)), table),
        Solid("wall", "box", (0.05, 6.0, 3.0), translation((2.6, 0.0, 1.5)), wall),
    ]


def _free_spot(rng, surf: _Surface, centre, min_d: float, max_d: float, margin: float):
    """In-plane (along, across) at ``min_d``..``max_d`` from ``centre`` on the surface, or
    None when the surface has no room there.
    """
    for _ in range(30):
        ang, d = rng.uniform(0, 2 * np.pi), rng.uniform(min_d, max_d)
        p = np.asarray(centre) + d * np.array([np.cos(ang), np.sin(ang)])
        if abs(p[0]) <= surf.length / 2 - margin and abs(p[1]) <= surf.width / 2 - margin:
            return p
    return None


def _blob(rng, surf: _Surface, where, colour: str, name: str, radius: float, shape: str):
    """Flat mark solids (thickness 1 mm) and their area centroid (along, across)."""
    albedo = _jitter_albedo(rng, COLOURS[colour][0])
    spin = rng.uniform(0, np.pi)
    if shape == "streak":
        size = (rng.uniform(2.0, 4.0) * radius, rng.uniform(0.35, 0.7) * radius, 0.001)
        T = surf.pose(surf.at(*where, 0.0005), spin)
        return [Solid(name, "box", size, T, albedo)], np.asarray(where, float)
    blobs = [(np.zeros(2), radius, rng.uniform(0.4, 1.0) * radius, spin)]
    if shape == "blob":
        for _ in range(rng.integers(1, 4)):
            off = rng.uniform(-0.5, 0.5, 2) * radius
            r1 = rng.uniform(0.4, 0.7) * radius
            blobs.append((off, r1, rng.uniform(0.5, 1.0) * r1, rng.uniform(0, np.pi)))
    solids = []
    grid = np.mgrid[-2 * radius : 2 * radius : 0.001, -2 * radius : 2 * radius : 0.001]
    g = grid.reshape(2, -1).T
    inside = np.zeros(len(g), bool)
    for k, (off, r1, r2, s) in enumerate(blobs):
        c = np.asarray(where) + off
        T = surf.pose(surf.at(*c, 0.0003 + 0.0001 * k), s)
        solids.append(Solid(name, "ellipsoid", (r1, r2, 0.0005), T, albedo))
        rot = np.array([[np.cos(s), np.sin(s)], [-np.sin(s), np.cos(s)]])
        q = (g - off) @ rot.T
        inside |= (q[:, 0] / r1) ** 2 + (q[:, 1] / r2) ** 2 <= 1.0
    return solids, np.asarray(where) + g[inside].mean(axis=0)


def _truth(influence, normal, grasp, constraint: Constraint, label: str,
           phrases: tuple[str, str], parts: tuple[str, str]) -> SceneTruth:
    """A scene's truth: the feature's and the interaction's phrases and part names."""
    return SceneTruth(influence_point=influence, surface_normal=normal,
                      interaction_point=grasp, constraint=constraint, task_label=label,
                      feature=phrases[0], interaction=phrases[1], feature_part=parts[0],
                      interaction_part=parts[1])


def _wiping(rng, surf: _Surface, r: Ranges):
    colour = str(rng.choice(FEATURE_COLOURS["wiping"]))
    shape = str(rng.choice(STAINS))
    radius = _u(rng, r.stain_radius_m)
    margin = 2.2 * radius
    where = rng.uniform(-1, 1, 2) * np.maximum(
        [surf.length / 2 - margin, surf.width / 2 - margin], 0.0
    ) * 0.6
    solids, centroid = _blob(rng, surf, where, colour, "stain", radius, shape)
    tool_colour = str(rng.choice([c for c in ("yellow", "green", "blue", "orange", "purple")
                                  if c != colour]))
    spot = _free_spot(rng, surf, centroid, 0.10, 0.2, 0.06)
    spot = spot if spot is not None else centroid + np.array([0.0, 0.12])
    size = (rng.uniform(0.08, 0.14), rng.uniform(0.04, 0.07), rng.uniform(0.025, 0.04))
    T = surf.pose(surf.at(*spot, size[2] / 2), rng.uniform(0, np.pi))
    tool = Solid("tool", "box", size, T, _jitter_albedo(rng, COLOURS[tool_colour][0]))
    influence = surf.at(*centroid, 0.0008)
    cw, tw = _words(rng, colour), _words(rng, tool_colour)
    noun = str(rng.choice(["stain", "mark", "smudge", "spot", "scribble", "ink blot", "smear"]))
    feature = _phrase(
        rng,
        ("{c} {n}", "the {c} {n} on the {s}", "{c} marker {n}", "that {c} {n}",
         "big {c} {n}"),
        c=cw, n=noun, s=surf.kind,
    )
    tool_noun = str(rng.choice(["sponge", "brush", "eraser"]))
    interaction = _phrase(rng, ("{c} {n}", "the {c} {n}"), c=tw, n=tool_noun)
    truth = _truth(influence, surf.n, surf.at(*spot, size[2]),
                   Constraint("plane", influence, surf.n), "wipe the stain off the surface",
                   (feature, interaction), ("stain", "tool"))
    params = {"stain_shape": shape, "stain_radius_m": radius, "colour": colour,
              "interaction_colour": tool_colour}
    return [*solids, tool], truth, params, (where, margin)


def _peg(rng, surf: _Surface, r: Ranges):
    colour = str(rng.choice(FEATURE_COLOURS["peg"]))
    radius, height = _u(rng, r.rod_radius_m), _u(rng, r.rod_height_m)
    where = rng.uniform(-0.3, 0.3, 2) * [surf.length / 2, surf.width / 2]
    albedo = _jitter_albedo(rng, COLOURS[colour][0])
    solids = []
    base_h = 0.0
    if rng.random() < 0.6:
        base_h = rng.uniform(0.008, 0.015)
        base = Solid("base", "cylinder", (2.5 * radius + 0.015, base_h),
                     surf.pose(surf.at(*where, base_h / 2)), _jitter_albedo(rng, (0.3, 0.3, 0.32)))
        solids.append(base)
    top = surf.at(*where, base_h + height)
    solids.append(Solid("rod", "cylinder", (radius, height),
                        surf.pose(surf.at(*where, base_h + height / 2)), albedo))
    obj_colour = str(rng.choice([c for c in FEATURE_COLOURS["peg"] if c != colour]))
    spot = _free_spot(rng, surf, where, 0.10, 0.2, 0.04)
    spot = spot if spot is not None else np.asarray(where) + np.array([0.0, 0.12])
    obj_kind = str(rng.choice(["cube", "cap"]))
    s = rng.uniform(0.03, 0.05)
    obj_albedo = _jitter_albedo(rng, COLOURS[obj_colour][0])
    if obj_kind == "cube":
        obj = Solid("object", "box", (s, s, s), surf.pose(surf.at(*spot, s / 2), rng.uniform(0, 1)),
                    obj_albedo)
    else:
        obj = Solid("object", "cylinder", (s / 2, 0.6 * s), surf.pose(surf.at(*spot, 0.3 * s)),
                    obj_albedo)
    cw = _words(rng, colour)
    noun = str(rng.choice(["pin", "rod", "peg", "post", "stick", "dowel", "pole"]))
    feature = _phrase(
        rng,
        ("{c} {n}", "the {c} {n}", "thin {c} {n}", "vertical {c} {n}", "{c} {n} on the {s}",
         "the tall {c} {n}"),
        c=cw, n=noun, s=surf.kind,
    )
    obj_noun = {"cube": ("cube", "block"), "cap": ("cap", "lid")}[obj_kind]
    interaction = _phrase(rng, ("{c} {n}", "the {c} {n}"), c=_words(rng, obj_colour),
                          n=str(rng.choice(obj_noun)))
    truth = _truth(top, surf.n, surf.at(*spot, s), Constraint("axis", top, surf.n),
                   "drop the object onto the rod", (feature, interaction), ("rod", "object"))
    params = {"rod_radius_m": radius, "rod_height_m": height, "base": base_h > 0,
              "colour": colour, "interaction_colour": obj_colour}
    return [*solids, obj], truth, params, (where, 2.5 * radius + 0.02)


def _handle(rng, surf: _Surface, at, kind: str, albedo) -> tuple[list[Solid], float]:
    """Handle solids at in-plane ``at`` and the height of its front above the door face."""
    standoff = rng.uniform(0.02, 0.04)
    if kind == "knob":
        head = (rng.uniform(0.015, 0.025),) * 2 + (rng.uniform(0.008, 0.012),)
        stem = Solid("handle", "cylinder", (0.006, standoff), surf.pose(surf.at(*at, standoff / 2)),
                     albedo)
        return [stem, Solid("handle", "ellipsoid", head, surf.pose(surf.at(*at, standoff)),
                            albedo)], standoff + head[2]
    if kind == "recessed":  # a dark grip plate inside a 4 mm bezel (solids have no holes)
        w, h, rim = rng.uniform(0.06, 0.12), rng.uniform(0.03, 0.05), 0.008
        out = [Solid("handle", "box", (h, w, 0.001), surf.pose(surf.at(*at, 0.0005)),
                     tuple(0.5 * np.asarray(albedo)))]
        for along, across, size in (((h + rim) / 2, 0.0, (rim, w + 2 * rim, 0.004)),
                                    (-(h + rim) / 2, 0.0, (rim, w + 2 * rim, 0.004)),
                                    (0.0, (w + rim) / 2, (h, rim, 0.004)),
                                    (0.0, -(w + rim) / 2, (h, rim, 0.004))):
            p = np.asarray(at) + [along, across]
            out.append(Solid("handle", "box", size, surf.pose(surf.at(*p, 0.002)), albedo))
        return out, 0.004
    length = rng.uniform(0.06, 0.2)
    bar = rng.uniform(0.01, 0.02)
    spin = 0.0 if kind in ("bar_vertical", "d_shaped") else np.pi / 2
    if kind == "d_shaped" and rng.random() < 0.5:
        spin = np.pi / 2
    direction = np.cos(spin) * np.array([1.0, 0.0]) + np.sin(spin) * np.array([0.0, 1.0])
    x = np.cos(spin) * surf.a + np.sin(spin) * surf.u
    centre = surf.at(*at, standoff + bar / 2)
    T = frame_from_axes(centre, surf.n, z=x)  # bar along z = its length
    out = []
    if kind == "d_shaped":
        out.append(Solid("handle", "capsule", (bar / 2, length), T, albedo))
    else:
        out.append(Solid("handle", "box", (bar, bar, length), T, albedo))
    for sign in (-1.0, 1.0):
        p = np.asarray(at) + direction * sign * (length / 2 - 0.006)
        out.append(Solid("handle", "cylinder", (0.005, standoff),
                         surf.pose(surf.at(*p, standoff / 2)), albedo))
    return out, standoff + bar


def _door(rng, surf: _Surface, r: Ranges):
    colour = str(rng.choice(FEATURE_COLOURS["door"]))
    hinge = str(rng.choice(["left", "right", "top", "bottom"]))
    half = {"left": (0, -1), "right": (0, 1), "top": (1, 1), "bottom": (1, -1)}[hinge]
    span_l = surf.width if half[0] == 0 else surf.length
    edge_l = surf.length if half[0] == 0 else surf.width
    along_edge = np.array([1.0, 0.0]) if half[0] == 0 else np.array([0.0, 1.0])
    to_free = -half[1] * (np.array([0.0, 1.0]) if half[0] == 0 else np.array([1.0, 0.0]))
    seam_w = rng.uniform(0.01, 0.025)
    proud = bool(rng.random() < 0.5)
    seam_t = rng.uniform(0.002, 0.006) if proud else 0.0005
    edge_c = -to_free * (span_l / 2 - seam_w / 2 - 0.003)
    size = (edge_l - 0.01, seam_w, seam_t) if half[0] == 0 else (seam_w, edge_l - 0.01, seam_t)
    seam = Solid("seam", "box", size, surf.pose(surf.at(*edge_c, seam_t / 2)),
                 _jitter_albedo(rng, COLOURS[colour][0]))
    kind = str(rng.choice(HANDLES))
    h_colour = str(rng.choice(["grey", "black"]))
    inset = rng.uniform(0.04, 0.08)
    at = to_free * (span_l / 2 - inset) + along_edge * rng.uniform(-0.25, 0.25) * edge_l
    handle, front = _handle(rng, surf, at, kind, _jitter_albedo(rng, COLOURS[h_colour][0]))
    axis_dir = surf.a if half[0] == 0 else surf.u
    foot = edge_c + along_edge * (np.asarray(at) @ along_edge)
    influence = surf.at(*foot, seam_t)
    feature = _phrase(
        rng,
        ("{c} tape on the hinge", "{c} seam", "the {c} strip along the hinge", "{c} tape",
         "hinge line taped in {c}", "the {c} seam of the door"),
        c=_words(rng, colour),
    )
    hw = _words(rng, h_colour)
    handle_words = {
        "bar_vertical": ("{c} bar handle", "little {c} door handle", "the {c} handle"),
        "bar_horizontal": ("horizontal {c} handle", "{c} door handle", "the {c} pull"),
        "knob": ("{c} knob", "the round {c} knob", "{c} door knob"),
        "recessed": ("recessed {c} grip", "the {c} handle", "{c} finger pull"),
        "d_shaped": ("{c} D handle", "curved {c} handle", "{c} door handle"),
    }[kind]
    interaction = _phrase(rng, handle_words, c=hw)
    truth = _truth(influence, surf.n, surf.at(*at, front),
                   Constraint("axis", influence, axis_dir), "open the door",
                   (feature, interaction), ("seam", "handle"))
    params = {"hinge": hinge, "handle": kind, "seam": "proud" if proud else "flush",
              "seam_thickness_m": seam_t, "colour": colour, "interaction_colour": h_colour}
    return [seam, *handle], truth, params, (foot, 0.05)


def _distractors(rng, surf: _Surface, r: Ranges, params: dict, feature_at, keep: float):
    """Other-colour things near the feature, same-colour ones at least 0.18 m from it.

    None has the interaction's colour: its phrase is grounded without a point, so it must
    name one thing in the scene.
    """
    out = []
    colour = params["colour"]
    n_other = int(rng.integers(r.other_colour[0], r.other_colour[1] + 1))
    n_same = int(rng.integers(r.same_colour[0], r.same_colour[1] + 1))
    avoid = (colour, params["interaction_colour"], "grey", "black")
    others = [c for c in COLOURS if c not in avoid]
    for k in range(n_other + n_same):
        same = k >= n_other
        c = colour if same else str(rng.choice(others))
        lo = 0.18 if same else keep + 0.04
        spot = _free_spot(rng, surf, feature_at, lo, lo + 0.25, 0.03)
        if spot is None:
            continue
        albedo = _jitter_albedo(rng, COLOURS[c][0])
        if rng.random() < 0.5:
            solids, _ = _blob(rng, surf, spot, c, "distractor", rng.uniform(0.01, 0.03), "ellipse")
            out += solids
        else:
            s = rng.uniform(0.02, 0.05)
            out.append(Solid("distractor", "box", (s, s, s),
                             surf.pose(surf.at(*spot, s / 2), rng.uniform(0, 1)), albedo))
    return out, n_other, n_same


def _camera(rng, r: Ranges, target: np.ndarray, n: np.ndarray) -> tuple[PinholeCamera, dict]:
    w, h = MODES[rng.integers(len(MODES))] if rng.random() > 1 / 3 else (640, 480)
    while True:
        fx = _u(rng, r.fx_px)
        hfov = np.degrees(2 * np.arctan(w / (2 * fx)))
        if r.hfov_deg[0] <= hfov <= r.hfov_deg[1]:
            break
    fy = fx * (1 + rng.uniform(-0.01, 0.01))
    cx = (w - 1) / 2 + rng.uniform(-0.03, 0.03) * w
    cy = (h - 1) / 2 + rng.uniform(-0.03, 0.03) * h
    for _ in range(100):
        theta = np.deg2rad(_u(rng, r.oblique_deg))
        axis = np.cross(n, rng.normal(size=3))
        view = Rotation.from_rotvec(axis / np.linalg.norm(axis) * theta).apply(n)
        d = _u(rng, r.distance_m)
        eye = target + d * view
        if eye[2] > 0.08:
            break
    half = d * np.tan(np.deg2rad(min(hfov, 2 * np.degrees(np.arctan(h / (2 * fy))))) / 2)
    aim = target + rng.uniform(-0.3, 0.3, 3) * half
    up = np.array([0.0, 0.0, 1.0]) if abs(view[2]) < 0.97 else np.cross(view, [0.0, 1.0, 0.0])
    T = look_at(eye, aim, up)
    roll = Rotation.from_rotvec(T[:3, 2] * np.deg2rad(rng.uniform(-10, 10))).as_matrix()
    T[:3, :3] = roll @ T[:3, :3]
    cam = PinholeCamera([[fx, 0, cx], [0, fy, cy], [0, 0, 1]], w, h, T)
    return cam, {"width": w, "height": h, "fx": fx, "fy": fy, "distance_m": d,
                 "oblique_deg": float(np.degrees(theta)), "hfov_deg": hfov}


def _gripper(rng, cam: PinholeCamera, point: np.ndarray, surf_n: np.ndarray, scale: float):
    """A two-finger gripper on the line of sight to a point beside ``point``."""
    side = np.cross(surf_n, rng.normal(size=3))
    beside = point + side / np.linalg.norm(side) * (0.05 + rng.uniform(0.3, 1.5) * scale)
    ray = beside - cam.position
    at = cam.position + ray * rng.uniform(0.55, 0.8)
    T = frame_from_axes(at, np.cross(ray, [0.0, 0.0, 1.0]) + 1e-6 * side, z=-ray)
    dark = _jitter_albedo(rng, (0.15, 0.15, 0.17))
    out = [Solid("gripper", "box", (0.09, 0.06, 0.05), T @ translation((0, 0, -0.04)), dark)]
    for sign in (-1.0, 1.0):
        out.append(Solid("gripper", "box", (0.012, 0.02, 0.05),
                         T @ translation((sign * 0.03, 0.0, 0.01)), dark))
    return out


def _visible(solids: list[Solid], cam: PinholeCamera, names: tuple[str, ...]) -> dict[str, int]:
    """Pixels of each named part at quarter resolution (the exact raycaster)."""
    small = cam.resized(max(cam.width // 4, 32), max(cam.height // 4, 24))
    ids = render(to_parts(solids), small).ids
    return {name: int(np.isin(ids, [i + 1 for i, s in enumerate(solids)
                                    if s.name == name]).sum()) for name in names}


def _visible_at(solids: list[Solid], cam: PinholeCamera, point: np.ndarray) -> bool:
    """Whether the ray to ``point`` reaches it (no solid more than 5 mm in front of it)."""
    origin = cam.position
    ray = np.asarray(point) - origin
    dist = float(np.linalg.norm(ray))
    scene = o3d.t.geometry.RaycastingScene()
    for part in to_parts(solids):
        scene.add_triangles(o3d.t.geometry.TriangleMesh.from_legacy(part.mesh))
    rays = np.concatenate([origin, ray / dist])[None].astype(np.float32)
    t = float(scene.cast_rays(o3d.core.Tensor(rays))["t_hit"].numpy()[0])
    return t > dist - 0.005


def generate(seed: int, split: str = "tuning", task: str | None = None) -> RandomisedScene:
    """Draw one scene (deterministic given ``seed``, ``split`` and ``task``).

    ``task`` defaults to ``TASKS[seed % 3]``.
    """
    if split not in SPLITS:
        raise ValueError(f"split must be one of {sorted(SPLITS)}, got {split!r}")
    if not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    task = TASKS[int(seed) % len(TASKS)] if task is None else task
    if task not in TASKS:
        raise ValueError(f"task must be one of {TASKS}, got {task!r}")
    stream, r = SPLITS[split]
    rng = np.random.default_rng([int(seed), stream, TASKS.index(task)])
    for _attempt in range(20):
        surf, support = _surface(rng, task, r)
        build = {"door": _door, "wiping": _wiping, "peg": _peg}[task]
        feature_solids, truth, params, (feature_at, keep) = build(rng, surf, r)
        distract, n_other, n_same = _distractors(rng, surf, r, params, feature_at, keep)
        solids = _environment(rng) + support + feature_solids + distract
        cam, cam_params = _camera(rng, r, truth.influence_point, surf.n)
        names = (truth.feature_part, truth.interaction_part)
        seen = _visible(solids, cam, names)
        uv, ok = cam.project(truth.influence_point[None])
        if min(seen.values()) < 3 or not (ok[0] and cam.in_image(uv, 8.0)[0]):
            continue
        occluded = 0.0
        if rng.random() < r.occlusion:
            scale = 0.03 if task != "peg" else params["rod_height_m"] / 2
            gripper = _gripper(rng, cam, truth.influence_point, surf.n, scale)
            with_gripper = _visible(solids + gripper, cam, names)
            occluded = 1.0 - with_gripper[names[0]] / seen[names[0]]
            point_seen = _visible_at(solids + gripper, cam, truth.influence_point)
            if occluded <= 0.5 and with_gripper[names[1]] >= 3 and point_seen:
                solids += gripper
            else:
                occluded = 0.0
        break
    else:
        raise ValueError(f"no visible scene drawn for seed {seed} ({split}, {task})")
    kelvin = _u(rng, r.kelvin)
    # The camera's auto white balance estimates the light within +-15 % of its temperature:
    # what remains in the image is the light's colour over the estimate's.
    balance = kelvin_rgb(kelvin) / kelvin_rgb(kelvin * rng.uniform(0.85, 1.15))
    tint = balance / balance.max() * _u(rng, r.intensity)
    elevation, azimuth = rng.uniform(np.deg2rad(20), np.pi / 2), rng.uniform(0, 2 * np.pi)
    towards = (np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth),
               np.sin(elevation))
    ambient = rng.uniform(0.25, 0.5)
    lighting = Lighting(direction=tuple(towards), ambient=ambient, diffuse=1.0 - ambient,
                        colour=tuple(float(c) for c in tint))
    truth.params = {**params, **cam_params, "surface": surf.kind,
                    "tilt_deg": float(np.degrees(np.arccos(np.clip(surf.n[2], -1, 1)))),
                    "intensity": float(tint.max()), "kelvin": kelvin, "occluded": occluded,
                    "other_colour": n_other, "same_colour": n_same}
    guess_rng = np.random.default_rng([int(seed), stream, 99])
    guess = truth.influence_point + guess_rng.normal(0.0, POINT_ERROR_M, 3)
    return RandomisedScene(int(seed), split, task, solids, cam, lighting, truth, guess,
                           dict(truth.params))


def render_randomised(spec: RandomisedScene, renderer: str = "open3d",
                      noise: bool = True) -> Scene:
    """Render a drawn scene with ``"open3d"`` (raycaster) or ``"mujoco"``, noise model on.

    The noise draws are seeded by the scene alone, so both renderers get the same noise.
    """
    if renderer == "open3d":
        result = render(to_parts(spec.solids), spec.camera, spec.lighting)
    elif renderer == "mujoco":
        from tref6_ros.sim.scenes.mujoco_render import render_mujoco

        result = render_mujoco(spec.solids, spec.camera, spec.lighting)
    else:
        raise ValueError(f"renderer must be one of {RENDERERS}, got {renderer!r}")
    rgb, depth = result.rgb, result.depth
    if noise:
        from tref6_ros.sim.scenes import noise_model

        rng = np.random.default_rng([spec.seed, SPLITS[spec.split][0], 1])
        model = noise_model()
        depth = apply_depth_noise(result.depth, result.cos_incidence, rng, model)
        rgb = apply_rgb_noise(result.rgb, rng, model.rgb_sigma)
    truth = replace(spec.truth, ids=result.ids,
                    labels={i + 1: s.name for i, s in enumerate(spec.solids)})
    return Scene(task=spec.task, variation=f"{spec.split}/{renderer}", seed=spec.seed, rgb=rgb,
                 depth=depth, camera=spec.camera, truth=truth, parts=[], exact_depth=result.depth)
