"""Builders of the paper's three real-world tasks: parts and ground truth per variation."""

from tref6_ros.sim.scenes.tasks import door, peg, wiping

#: Task name -> builder module (each with ``variations(cfg)``, ``build(...)``, ``OPTIONS``).
TASKS = {"peg": peg, "door": door, "wiping": wiping}

__all__ = ["TASKS"]
