"""Defaults of the DMPs and skills, read from ``config/dmp.yaml``.

The YAML file is the one place the numbers live; :class:`DMPParams` and :class:`SkillParams`
give them names and types, and ``None`` for a parameter anywhere in :mod:`tref6_ros.dmp` or
:mod:`tref6_ros.skill` means "the value from this file".
"""

from __future__ import annotations

import math
import os
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path
from typing import Any

from tref6_ros.config import config_file, load_yaml

CONFIG_NAME = "dmp.yaml"
#: Deployment rules of a skill's task phase (:meth:`tref6_ros.skill.Skill.generalize`):
#: "anchored" keeps the demonstrated goal and the part near the influence point in the task
#: frame (this project's rule), "paper" is the published goal scaling, "none" the plain
#: relative DMP.
GOAL_SCALINGS = ("anchored", "paper", "none")


@dataclass(frozen=True)
class DMPParams:
    """Gains and basis of the transformation system (see ``config/dmp.yaml``)."""

    n_basis: int
    alpha_z: float
    beta_z: float
    final_phase: float
    basis_overlap: float
    regularization: float

    def __post_init__(self) -> None:
        if int(self.n_basis) != self.n_basis or self.n_basis < 2:
            raise ValueError(f"n_basis must be an integer >= 2, got {self.n_basis}")
        for name in ("alpha_z", "beta_z"):
            value = getattr(self, name)
            if not math.isfinite(value) or value <= 0.0:
                raise ValueError(f"{name} must be positive and finite, got {value}")
        if not 0.0 < self.final_phase < 1.0:
            raise ValueError(f"final_phase must be in (0, 1), got {self.final_phase}")
        if not 0.0 < self.basis_overlap < 1.0:
            raise ValueError(f"basis_overlap must be in (0, 1), got {self.basis_overlap}")
        if not math.isfinite(self.regularization) or self.regularization < 0.0:
            raise ValueError(f"regularization must be >= 0, got {self.regularization}")

    @property
    def alpha_s(self) -> float:
        """Canonical-system gain: ``s(tau) = final_phase``."""
        return -math.log(self.final_phase)

    def updated(self, **changes: Any) -> DMPParams:
        """Copy with the given fields replaced (``None`` values are ignored)."""
        return replace(self, **{k: v for k, v in changes.items() if v is not None})

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python description (for YAML/JSON)."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> DMPParams:
        """Build from a mapping with exactly the dataclass fields."""
        return cls(**_typed(cls, data))


@dataclass(frozen=True)
class SkillParams:
    """Phase split, deployment rule and rollout rate of skills (see ``config/dmp.yaml``)."""

    goal_scaling: str
    gripper_closed_threshold: float
    rollout_dt: float
    reach_speed: float
    reach_min_duration: float
    anchor_fraction: float
    rest_speed_fraction: float

    def __post_init__(self) -> None:
        if self.goal_scaling not in GOAL_SCALINGS:
            raise ValueError(f"goal_scaling must be one of {GOAL_SCALINGS}, "
                             f"got {self.goal_scaling!r}")
        for name in ("rollout_dt", "reach_speed", "reach_min_duration"):
            value = getattr(self, name)
            if not math.isfinite(value) or value <= 0.0:
                raise ValueError(f"{name} must be positive and finite, got {value}")
        for name in ("gripper_closed_threshold", "anchor_fraction", "rest_speed_fraction"):
            value = getattr(self, name)
            if not 0.0 < value < 1.0:
                raise ValueError(f"{name} must be in (0, 1), got {value}")

    def updated(self, **changes: Any) -> SkillParams:
        """Copy with the given fields replaced (``None`` values are ignored)."""
        return replace(self, **{k: v for k, v in changes.items() if v is not None})

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python description (for YAML/JSON)."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> SkillParams:
        """Build from a mapping with exactly the dataclass fields."""
        return cls(**_typed(cls, data))


def _typed(cls: type, data: dict[str, Any]) -> dict[str, Any]:
    names = {f.name: f.type for f in fields(cls)}
    if not isinstance(data, dict) or set(data) != set(names):
        got = sorted(data) if isinstance(data, dict) else type(data).__name__
        raise ValueError(f"{cls.__name__} needs exactly the keys {sorted(names)}, got {got}")
    casts = {"int": int, "float": float, "str": str}
    try:
        return {k: casts[names[k]](v) for k, v in data.items()}
    except (TypeError, ValueError) as exc:
        raise ValueError(f"bad value in {cls.__name__}: {exc}") from exc


def config_path() -> Path:
    """Locate ``dmp.yaml`` (the package-wide lookup of :mod:`tref6_ros.config`)."""
    return config_file(CONFIG_NAME)


def load_params(path: str | os.PathLike | None = None) -> tuple[DMPParams, SkillParams]:
    """The (DMP, skill) parameters from ``path`` or the package's ``config/dmp.yaml``."""
    source = Path(path) if path is not None else config_path()
    data = load_yaml(source)
    if "dmp" not in data or "skill" not in data:
        raise ValueError(f"{source}: needs the sections 'dmp' and 'skill'")
    return DMPParams.from_dict(data["dmp"]), SkillParams.from_dict(data["skill"])


def dmp_params(**overrides: Any) -> DMPParams:
    """Default :class:`DMPParams`, with any non-``None`` keyword replaced."""
    return load_params()[0].updated(**overrides)


def skill_params(**overrides: Any) -> SkillParams:
    """Default :class:`SkillParams`, with any non-``None`` keyword replaced."""
    return load_params()[1].updated(**overrides)
