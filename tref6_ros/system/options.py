"""What a ``tref6-demo`` run runs: its options, configuration and bags.

:class:`DemoOptions` (task, camera, new scene, output folder, time limits) are checked before
anything starts; :func:`resolve_bags` finds the demonstration and new-scene bags and checks
that they fit the task and camera; the defaults are in ``config/demo.yaml``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tref6_ros.system.physical import WORLDS
from tref6_ros.system.processes import REPO

PROG = "tref6-demo"
TASKS = ("door", "peg", "wiping")
CAMERAS = ("fixed", "wrist")


# ============================================================================ configuration
def load_demo_config() -> dict:
    """``config/demo.yaml`` as a mapping."""
    from tref6_ros.config import load_yaml

    return load_yaml("demo.yaml")


def bags_dir(configured: str | Path | None = None) -> Path:
    """The shipped bags: ``configured``, else ``bags/`` of the source checkout, else ``./bags``."""
    if configured:
        return Path(configured).expanduser()
    for candidate in (REPO / "bags", Path.cwd() / "bags"):
        if candidate.is_dir():
            return candidate
    return REPO / "bags"


@dataclass
class DemoOptions:
    """What to run: task, camera, new scene, output folder, time limits.

    Attributes
    ----------
    task, camera
        ``door|peg|wiping``, ``fixed|wrist``.
    scene
        New-scene bag name (in ``bags_dir``) or path; None = the configured default.
    out
        Output folder (created).
    timeout
        Seconds for the whole run; None = ``config/demo.yaml``.
    demo_rate
        Replay speed of the demonstration bag; None = the configured one.
    bags
        Folder of the shipped bags; None = the configured / default one.
    domain_id
        ROS_DOMAIN_ID of the run; None = a free one.
    world
        ``kinematic`` (arm_sim_node) or ``mujoco`` (mujoco_sim_node with the new scene's
        task objects: the execution judged by physics, and a video of it).
    """

    task: str = "door"
    camera: str = "fixed"
    scene: str | None = None
    out: Path = Path("out")
    timeout: float | None = None
    demo_rate: float | None = None
    bags: Path | None = None
    domain_id: int | None = None
    world: str = "kinematic"

    def __post_init__(self) -> None:
        if self.world not in WORLDS:
            raise ValueError(f"world must be one of {', '.join(WORLDS)}, got {self.world!r}")
        if self.task not in TASKS:
            raise ValueError(f"task must be one of {', '.join(TASKS)}, got {self.task!r}")
        if self.camera not in CAMERAS:
            raise ValueError(f"camera must be one of {', '.join(CAMERAS)}, got {self.camera!r}")
        for name in ("timeout", "demo_rate"):
            value = getattr(self, name)
            if value is not None and not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number of seconds/factor, got "
                                 f"{value!r}")
        if self.domain_id is not None and not 0 <= int(self.domain_id) <= 232:
            raise ValueError(f"domain_id must be in 0..232, got {self.domain_id}")
        self.out = Path(self.out)


def resolve_bags(options: DemoOptions, cfg: dict) -> tuple[Path, Path]:
    """The demonstration bag and the new-scene bag of a run (both must exist).

    Raises
    ------
    ValueError
        Naming the missing bag and the bags that exist.
    """
    root = bags_dir(options.bags or cfg.get("bags_dir"))
    demo = root / f"{options.task}_demo_{options.camera}"
    name = options.scene or cfg["scenes"][options.camera][options.task]
    scene = Path(name).expanduser()
    if not scene.is_dir():
        scene = root / name
    for bag, what in ((demo, "demonstration"), (scene, "new-scene")):
        if not (bag / "scene.json").is_file():
            have = sorted(p.name for p in root.glob("*") if (p / "scene.json").is_file())
            raise ValueError(f"{what} bag {bag} not found (or it has no scene.json); bags in "
                             f"{root}: {have}")
    truth = json.loads((scene / "scene.json").read_text())
    if truth["bag"].get("task") != options.task:
        raise ValueError(f"new-scene bag {scene.name} is a {truth['bag'].get('task')} scene, "
                         f"not {options.task}")
    if truth["bag"].get("camera") != options.camera:
        raise ValueError(f"new-scene bag {scene.name} was taken with the "
                         f"{truth['bag'].get('camera')} camera, not the {options.camera} one")
    return demo, scene
