"""``tref6-bench system``: the whole ROS system per task, its memory and stage times.

The measurement runs ROS (every node a process over DDS), so it lives with the nodes, in
:mod:`tref6_ros.nodes.system_bench`; this module only makes it a benchmark name.
"""

from __future__ import annotations

from collections.abc import Sequence


def main(argv: Sequence[str] | None = None) -> int:
    """Run :func:`tref6_ros.nodes.system_bench.main` with ``argv``."""
    from tref6_ros.nodes.system_bench import main as run

    return run(argv)
