"""Benchmarks behind ``make bench``: each module ``tref6_ros.benchmarks.<name>`` has ``main(argv)``.

Results go to ``bench/results/`` (markdown tables and PNG figures, each with the command that
made it).
"""

from pathlib import Path


def default_out_dir() -> Path:
    """``bench/results`` of the source checkout: where every benchmark writes by default."""
    return Path(__file__).resolve().parents[2] / "bench" / "results"
