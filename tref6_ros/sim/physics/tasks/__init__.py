"""The task objects of the physical world: the paper's three tasks as MJCF fragments.

``make_task(task, variation, seed)`` builds the same variation as
:func:`tref6_ros.sim.scenes.make_scene` (the same configuration, the same placement jitter
for the same seed) as a :class:`~tref6_ros.sim.physics.tasks.base.PhysicsTask`: its
``.fragment`` (compose it with the arm's and :func:`~tref6_ros.sim.physics.environment.
environment_fragment`), ``.truth`` (what the judges need) and ``.state(model, data)``.
:mod:`tref6_ros.sim.physics.tasks.family` draws the randomised variations.
"""

from __future__ import annotations

import numpy as np

from tref6_ros.sim.physics.tasks.base import PhysicsTask, TaskTruth
from tref6_ros.sim.physics.tasks.door import DoorTask, DoorTruth
from tref6_ros.sim.physics.tasks.peg import PegTask, PegTruth
from tref6_ros.sim.physics.tasks.wiping import WipingTask, WipingTruth
from tref6_ros.sim.scenes.layout import load_config

__all__ = ["TASKS", "DoorTask", "DoorTruth", "PegTask", "PegTruth", "PhysicsTask", "TaskTruth",
           "WipingTask", "WipingTruth", "make_task"]

#: Task name -> its physical task class.
TASKS: dict[str, type[PhysicsTask]] = {"door": DoorTask, "peg": PegTask, "wiping": WipingTask}


def make_task(task: str, variation: str = "demo", seed: int = 0, *, cfg: dict | None = None,
              layout: str = "variation", jitter: float = 0.0, physics: dict | None = None,
              **options: object) -> PhysicsTask:
    """One variation of a task in the physical world.

    Parameters
    ----------
    task
        ``"door"``, ``"peg"`` or ``"wiping"``.
    variation
        As :func:`tref6_ros.sim.scenes.list_variations`, or ``"demo"``.
    seed
        Seeds the placement jitter exactly as :func:`~tref6_ros.sim.scenes.make_scene`'s.
    cfg
        The scenes configuration (a randomised variant's); ``config/scenes.yaml`` when None.
    layout, jitter
        As :func:`~tref6_ros.sim.scenes.make_scene`.
    physics
        ``config/task_physics.yaml``'s content; read when None.
    **options
        ``distractors`` (peg: the other rods too).
    """
    if task not in TASKS:
        raise ValueError(f"unknown task {task!r}; tasks: {sorted(TASKS)}")
    if not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    unknown = set(options) - ({"distractors"} if task == "peg" else set())
    if unknown:
        raise ValueError(f"options {sorted(unknown)} do not apply to the physical {task!r}")
    rng = np.random.default_rng([int(seed), 0])  # make_scene's layout generator
    return TASKS[task](cfg if cfg is not None else load_config(), variation, rng, layout=layout,
                       jitter=jitter, physics=physics, **options)
