"""The physical world's environment: the table the arm and the task objects stand on, the wall.

The same boxes as the open3d scenes' (:func:`tref6_ros.sim.scenes.layout.environment_parts`,
``config/scenes.yaml``'s ``environment``): the table's top at z = 0, the wall behind the work
area. Their geoms are named ``env_table`` and ``env_wall`` (:data:`PREFIX`).
"""

from __future__ import annotations

import numpy as np

from tref6_ros.sim.physics.fragment import MjcfFragment
from tref6_ros.sim.physics.tasks.base import geom_xml
from tref6_ros.sim.scenes.layout import vec
from tref6_ros.sim.scenes.primitives import translation

__all__ = ["PREFIX", "environment_fragment"]

#: Prefix of the environment's names.
PREFIX = "env_"


def environment_fragment(cfg: dict, *, friction: tuple[float, float, float] = (0.8, 0.005, 1e-4)
                         ) -> MjcfFragment:
    """The table and the wall (fixed, colliding) of the scenes configuration ``cfg``."""
    env = cfg["environment"]
    t = env["table"]
    cx, cy = vec(t["center"], 2, "table.center")
    sx, sy = vec(t["size"], 2, "table.size")
    th = float(t["thickness"])
    w = env["wall"]
    wh, wt = float(w["height"]), float(w["thickness"])
    extra = f'friction="{" ".join(f"{f:.9g}" for f in friction)}"'
    geoms = [
        geom_xml("env_table", "box", np.array([sx, sy, th]) / 2,
                 translation((cx, cy, -th / 2)), t["albedo"], extra=extra),
        geom_xml("env_wall", "box", np.array([wt, sy, wh]) / 2,
                 translation((float(w["x"]) + wt / 2, cy, wh / 2)), w["albedo"], extra=extra),
    ]
    return MjcfFragment("environment", worldbody="\n".join(geoms))
