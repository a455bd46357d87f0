"""The randomised family of the physical tasks: drawn places, sizes and colours.

A :class:`Variant` is the scenes configuration (``config/scenes.yaml``) with one variation's
values drawn, and that variation's name in it: the open3d scene
(:meth:`Variant.scene_parts`) and the physical task (:meth:`Variant.physics_task`) are both
built from it, so they match as the paper's variations do. What is drawn (uniform, ranges in
``config/task_physics.yaml``'s ``family``, :func:`family_ranges`):

- door: hinge side, the cabinet's yaw, place, width and height (a bottom-hinged cabinet on a
  plinth), the handle's length, the tape's, the door's and the cabinet's colours;
- peg: the object (cube, cap, ring) and its size, the rod's place, height, radius and colour,
  the object's place (it keeps its named colour, jittered);
- wiping: the board's tilt and place, the stain's place on it, radius and colour.

Splits and their seed streams are :data:`tref6_ros.sim.scenes.randomised.SPLITS`'s:
``tuning`` and ``held-out`` draw from the same ranges with other seeds, ``held-out-wide``
from wider ones. The places stay within the arm's workspace as the paper's variations'
(reachability is not checked here).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field

import numpy as np

from tref6_ros.sim.physics.tasks import make_task
from tref6_ros.sim.physics.tasks.base import PhysicsTask, load_physics
from tref6_ros.sim.scenes.layout import environment_parts, load_config
from tref6_ros.sim.scenes.primitives import Part
from tref6_ros.sim.scenes.randomised import (
    COLOURS,
    FEATURE_COLOURS,
    SPLITS,
    SURFACE_ALBEDOS,
    _jitter_albedo,
    _u,
)
from tref6_ros.sim.scenes.scene import SceneTruth
from tref6_ros.sim.scenes.tasks import TASKS as SCENE_TASKS

__all__ = ["FAMILY_SPLITS", "Variant", "family_ranges", "randomised_variant",
           "randomised_variants"]

TASK_ORDER = ("door", "wiping", "peg")


#: Split name -> its seed stream (the randomised scenes' own) and whether it is wide.
FAMILY_SPLITS: dict[str, tuple[int, bool]] = {
    "tuning": (SPLITS["tuning"][0], False),
    "held-out": (SPLITS["held-out"][0], False),
    "held-out-wide": (SPLITS["held-out-wide"][0], True),
}


def family_ranges(split: str, physics: dict | None = None) -> dict[str, tuple[float, float]]:
    """The ranges a split draws from (``config/task_physics.yaml``'s ``family``)."""
    if split not in FAMILY_SPLITS:
        raise ValueError(f"split must be one of {sorted(FAMILY_SPLITS)}, got {split!r}")
    family = (physics or load_physics())["family"]
    ranges = {**family["ranges"], **(family["wide"] if FAMILY_SPLITS[split][1] else {})}
    return {k: (float(lo), float(hi)) for k, (lo, hi) in ranges.items()}


@dataclass(eq=False)
class Variant:
    """One drawn variation: its configuration and its name in it.

    Attributes
    ----------
    task, split, seed
        The task, and the split and seed it was drawn for.
    cfg
        A copy of the scenes configuration holding the drawn values.
    variation
        The variation's name in ``cfg`` (as the task's ``build`` parses it).
    params
        The drawn values, by name.
    """

    task: str
    split: str
    seed: int
    cfg: dict
    variation: str
    params: dict = field(default_factory=dict)

    @property
    def name(self) -> str:
        """``"<task>/<split>/<seed>"``."""
        return f"{self.task}/{self.split}/{self.seed}"

    def scene_parts(self) -> tuple[list[Part], SceneTruth]:
        """The open3d scene's parts (with the table and the wall) and truth."""
        parts, truth = SCENE_TASKS[self.task].build(self.cfg, self.variation,
                                                    np.random.default_rng(0))
        return environment_parts(self.cfg) + parts, truth

    def physics_task(self, physics: dict | None = None) -> PhysicsTask:
        """The variant in the physical world."""
        return make_task(self.task, self.variation, cfg=self.cfg, physics=physics)


def _colour(rng: np.random.Generator, names, avoid: tuple[str, ...] = ()) -> tuple[str, list]:
    name = str(rng.choice([c for c in names if c not in avoid]))
    return name, list(_jitter_albedo(rng, COLOURS[name][0]))


def _door(rng, cfg: dict, r: dict) -> tuple[str, dict]:
    task = cfg["door"]
    hinge = str(rng.choice(["right", "left", "bottom", "top"]))
    yaw = _u(rng, r["door_yaw_deg"])
    place = [_u(rng, r["door_x_m"]), _u(rng, r["door_y_m"])]
    if hinge == "bottom":
        place.append(_u(rng, r["plinth_m"]))
    width, height = _u(rng, r["cabinet_size_m"]), _u(rng, r["cabinet_size_m"])
    tape, tape_albedo = _colour(rng, FEATURE_COLOURS["door"])
    task["orientations"] = {"randomised": yaw}
    task["placements"] = {"randomised": {hinge: place}}
    task["cabinet"].update(width=width, height=height, albedo=list(_jitter_albedo(
        rng, SURFACE_ALBEDOS[rng.integers(len(SURFACE_ALBEDOS))])))
    task["door"]["albedo"] = list(_jitter_albedo(rng, SURFACE_ALBEDOS[
        rng.integers(len(SURFACE_ALBEDOS))]))
    task["seam"]["albedo"] = tape_albedo
    task["handle"]["length"] = _u(rng, r["handle_length_m"])
    params = {"hinge": hinge, "yaw_deg": yaw, "place": place, "cabinet": [width, height],
              "tape": tape, "handle_length_m": task["handle"]["length"]}
    return f"hinge_{hinge}-randomised", params


def _peg(rng, cfg: dict, r: dict) -> tuple[str, dict]:
    task = cfg["peg"]
    obj = str(rng.choice(sorted(task["objects"])))
    spec = dict(task["objects"][obj])
    scale = _u(rng, r["object_scale"])
    for key in ("size", "radius", "height", "tube"):
        if key in spec:
            spec[key] = float(spec[key]) * scale
    rod, rod_albedo = _colour(rng, FEATURE_COLOURS["peg"])
    # The object keeps the colour its name says ("red cube"), its albedo jittered.
    spec.update(xy=[_u(rng, r["object_x_m"]), _u(rng, r["object_y_m"])],
                albedo=list(_jitter_albedo(rng, spec["albedo"])))
    rod_spec = {"xy": [_u(rng, r["rod_x_m"]), _u(rng, r["rod_y_m"])],
                "height": _u(rng, r["rod_height_m"]), "albedo": rod_albedo}
    task["objects"] = {obj: spec}
    task["rods"] = {rod: rod_spec}
    task["rod"]["radius"] = _u(rng, r["rod_radius_m"])
    params = {"object": obj, "scale": scale, "rod": rod,
              "rod_xy": rod_spec["xy"], "rod_height_m": rod_spec["height"],
              "rod_radius_m": task["rod"]["radius"], "object_xy": spec["xy"]}
    return f"{obj}-{rod}_rod", params


def _wiping(rng, cfg: dict, r: dict) -> tuple[str, dict]:
    task = cfg["wiping"]
    tilt = int(round(_u(rng, r["tilt_deg"])))
    known = sorted((int(k), v["xy"]) for k, v in task["tilts"].items())
    x = float(np.interp(tilt, [k for k, _ in known], [xy[0] for _, xy in known]))
    xy = [x + _u(rng, r["board_x_jitter_m"]), _u(rng, r["board_y_m"])]
    colour, albedo = _colour(rng, FEATURE_COLOURS["wiping"])
    task["tilts"] = {tilt: {"xy": xy}}
    task["stains"] = {colour: {"albedo": albedo, "description": f"{colour} marker stain"}}
    task["stain"].update(radius=_u(rng, r["stain_radius_m"]), along=_u(rng, r["stain_along"]),
                         across=_u(rng, r["stain_across_m"]))
    params = {"tilt_deg": tilt, "board_xy": xy, "stain": colour, **task["stain"]}
    return f"{colour}_stain-tilt_{tilt}", params


_DRAW = {"door": _door, "peg": _peg, "wiping": _wiping}


def randomised_variant(task: str, seed: int, split: str = "tuning",
                       cfg: dict | None = None) -> Variant:
    """Draw one variant (deterministic given ``task``, ``seed`` and ``split``)."""
    if task not in _DRAW:
        raise ValueError(f"task must be one of {sorted(_DRAW)}, got {task!r}")
    if not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    ranges = family_ranges(split)
    stream = FAMILY_SPLITS[split][0]
    rng = np.random.default_rng([int(seed), stream, TASK_ORDER.index(task), 15])
    drawn = copy.deepcopy(cfg if cfg is not None else load_config())
    variation, params = _DRAW[task](rng, drawn, ranges)
    return Variant(task, split, int(seed), drawn, variation, params)


def randomised_variants(task: str, count: int, split: str = "tuning",
                        first_seed: int = 0) -> list[Variant]:
    """``count`` variants of seeds ``first_seed``, ``first_seed + 1``, ..."""
    return [randomised_variant(task, s, split) for s in range(first_seed, first_seed + count)]

