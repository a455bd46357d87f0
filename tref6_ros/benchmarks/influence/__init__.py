"""``tref6-bench influence``: the paper's simulation tables, recomputed, beside ``tref6``.

Modules: ``experiments`` (the single-point simulations), ``sequential`` (two points and
switches), ``demonstrations`` (the shipped demonstrations), ``running`` (worker processes
and timing), ``plan`` (what a run computes), ``published`` (the paper's tables),
``report`` (the markdown files), ``figures`` (the PNG files) and ``cli`` (options and
:func:`main`, which writes everything under ``bench/results/influence/``).
"""

from tref6_ros.benchmarks.influence.cli import main

__all__ = ["main"]
