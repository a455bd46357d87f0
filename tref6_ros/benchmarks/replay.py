"""``tref6-bench replay``: does replay_node keep up with real time on the shipped bags?

The measurement runs ROS (replay_node and a subscriber process over DDS), so it lives with the
nodes, in :mod:`tref6_ros.nodes.replay_bench`; this module only makes it a benchmark name.
"""

from __future__ import annotations

from collections.abc import Sequence


def main(argv: Sequence[str] | None = None) -> int:
    """Run :func:`tref6_ros.nodes.replay_bench.main` with ``argv``."""
    from tref6_ros.nodes.replay_bench import main as run

    return run(argv)
