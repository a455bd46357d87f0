"""``tref6-bench NAME [options]``: run one benchmark, or ``all`` of them in turn."""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

import tref6_ros.benchmarks as _pkg

#: Modules of this package that serve a benchmark and are not one (no ``main``).
HELPERS = frozenset({"tasks_report", "tasks_figures", "tasks_physics", "perception_randomised",
                     "safety_cases"})


def available() -> list[str]:
    """Names of the benchmark modules in this package."""
    return sorted(m.name for m in pkgutil.iter_modules(_pkg.__path__)
                  if not m.name.startswith("_") and m.name not in HELPERS)


def main(argv: list[str] | None = None) -> int:
    """Dispatch to ``tref6_ros.benchmarks.<name>.main`` with the remaining arguments."""
    argv = sys.argv[1:] if argv is None else argv
    names = available()
    parser = argparse.ArgumentParser(
        prog="tref6-bench", description=__doc__, add_help=not argv or argv[0].startswith("-")
    )
    parser.add_argument("name", choices=names + ["all"], help="benchmark to run")
    args, rest = parser.parse_known_args(argv)
    status = 0
    for name in names if args.name == "all" else [args.name]:
        print(f"== tref6-bench {name} {' '.join(rest)}".rstrip(), flush=True)
        module = importlib.import_module(f"tref6_ros.benchmarks.{name}")
        status |= int(module.main(rest) or 0)
    return status


if __name__ == "__main__":
    sys.exit(main())
