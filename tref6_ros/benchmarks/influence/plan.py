"""What one run of the influence benchmark computes: the full protocol or the quick subset."""

from __future__ import annotations

import argparse
from dataclasses import dataclass


@dataclass(frozen=True)
class Plan:
    """What one run computes."""

    seeds: int
    partial_seeds: int
    partial_lengths: tuple[int, ...]
    seq_seeds: int
    recording_seeds: int
    timing: dict[int, int]
    quick: bool
    demo_seeds: int = 10


def make_plan(args: argparse.Namespace) -> Plan:
    """The full protocol, or the quick subset used by ``make demo``."""
    if args.quick:
        seeds = args.seeds or 5
        return Plan(
            seeds,
            min(seeds, 3),
            (2, 3, 5, 10, 20, 40, 70, 100),
            min(seeds, 3),
            0,
            {100: 10, 1000: 3},
            True,
            1,
        )
    seeds = args.seeds or 50
    return Plan(
        seeds,
        seeds,
        tuple(range(1, 101)),
        seeds,
        min(seeds, 20),
        {100: 20, 1000: 10, 10000: 5},
        False,
        10,
    )
