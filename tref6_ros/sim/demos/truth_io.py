"""A scene's ground truth as JSON, the form the shipped bags carry it in.

``truth_to_dict`` keeps every field of :class:`tref6_ros.sim.scenes.SceneTruth` except the
per-pixel segmentation (``ids``, ``labels``: regenerate the scene from the bag's task,
variation and seed for those); ``truth_from_dict`` rebuilds the truth from it.
"""

from __future__ import annotations

import numpy as np

from tref6_ros.jsonable import jsonable
from tref6_ros.sim.scenes import Constraint, SceneTruth

__all__ = ["truth_from_dict", "truth_to_dict"]

_VECTORS = ("influence_point", "surface_normal", "interaction_point")
_TEXTS = ("task_label", "feature", "interaction", "feature_part", "interaction_part")


def truth_to_dict(truth: SceneTruth) -> dict:
    """The truth as plain JSON-ready values (metres, ``base_link``)."""
    out = {name: getattr(truth, name).tolist() for name in _VECTORS}
    out["constraint"] = {"kind": truth.constraint.kind, "point": truth.constraint.point.tolist(),
                         "vector": truth.constraint.vector.tolist()}
    out.update({name: getattr(truth, name) for name in _TEXTS})
    out["params"] = jsonable(truth.params)
    return out


def truth_from_dict(data: dict) -> SceneTruth:
    """Rebuild a :class:`SceneTruth` (without segmentation) from :func:`truth_to_dict`'s form.

    Raises
    ------
    ValueError
        Naming the missing or malformed field.
    """
    missing = [k for k in (*_VECTORS, *_TEXTS, "constraint") if k not in data]
    if missing:
        raise ValueError(f"scene truth lacks field(s) {missing}")
    c = data["constraint"]
    try:
        constraint = Constraint(str(c["kind"]), np.asarray(c["point"], dtype=float),
                                np.asarray(c["vector"], dtype=float))
        return SceneTruth(
            **{k: np.asarray(data[k], dtype=float) for k in _VECTORS},
            constraint=constraint,
            **{k: str(data[k]) for k in _TEXTS},
            params=dict(data.get("params", {})),
        )
    except (KeyError, TypeError) as exc:
        raise ValueError(f"malformed scene truth: {exc}") from None
