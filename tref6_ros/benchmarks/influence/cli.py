"""``tref6-bench influence``: the paper's simulation tables, recomputed, beside ``tref6``.

Writes under ``bench/results/influence/`` (``.../quick/`` with ``--quick``), each file
opening with the command that made it:

* ``table_3d.md``, ``table_2d.md`` -- MEDE +- std over seeds 0-49 at 0/10/30/50/80 % noise
  for every method, the paper's published cell beside each measured one, the directional
  Cramer-Rao bound, and ``noise_curves.png``;
* ``partial.md`` / ``partial.png`` -- MEDE +- 1 std against the first T = 1 ... 100 samples;
* ``sequential.md`` -- two points, switch at 30/70, 50/50, 70/30, with known switches and
  with ``detect_switches``: on the authors' public 2-D sequential script, then on the
  project's 3-D variant;
* ``timing.md`` -- median wall time per call of ``tref6`` and ``paper`` on the same paths
  in the same run, T = 100, 1000, 10000;
* ``differentiation.md`` -- how positions are differentiated, on the protocol and on
  sensor-like recordings (40-1000 Hz, jitter, position noise), and the magnitude law;
* ``demonstrations.md`` -- tref6 and paper on the task phase of the shipped
  demonstrations (``tref6_ros.sim.demos``), both parameterisations;
* ``summary.md`` -- the headline numbers against the targets.

``--robustness`` runs only the real-like recordings instead (``robustness.md`` and
``robustness.png``: :mod:`tref6_ros.benchmarks.influence.robustness`).

Every ``paper`` / ``random_init`` / ``cosine`` / ``quadratic`` fit draws from the
simulation's own generator right after its draws, as the reference code does.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

from tref6_ros.benchmarks.influence.demonstrations import DEMO_TASKS, demo_task
from tref6_ros.benchmarks.influence.experiments import (
    FORCE_LAWS,
    NOISE,
    RECORDING_NOISE,
    RECORDING_RATES,
    force_law_task,
    partial_task,
    recording_task,
    table_task,
)
from tref6_ros.benchmarks.influence.figures import noise_figure, partial_figure
from tref6_ros.benchmarks.influence.plan import make_plan
from tref6_ros.benchmarks.influence.report import (
    SEQ_SIMULATORS,
    demo_summary_lines,
    demonstrations_markdown,
    differentiation_markdown,
    header,
    partial_markdown,
    sequential_markdown,
    summary_lines,
    table_markdown,
    timing_lines,
    timing_markdown,
)
from tref6_ros.benchmarks.influence.running import run_tasks, time_calls, time_recording
from tref6_ros.benchmarks.influence.sequential import SEQ_FRACTIONS, SEQ_NOISE, sequential_task

RESULTS = Path("bench/results/influence")


def parse_args(argv: list[str]) -> argparse.Namespace:
    """Command-line options."""
    parser = argparse.ArgumentParser(
        prog="tref6-bench influence",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help="a few seeds and a coarse T grid (make demo); writes to .../quick/",
    )
    parser.add_argument(
        "--seeds", type=int, default=None, help="number of seeds, 0 ... N-1 (default 50; quick 5)"
    )
    parser.add_argument(
        "--jobs",
        type=int,
        default=min(2, os.cpu_count() or 1),
        help="worker processes (default: 2)",
    )
    parser.add_argument("--out", type=Path, default=None, help="output folder")
    parser.add_argument(
        "--timing-only",
        action="store_true",
        help="run only the timing section and write only timing.md (the tables are kept)",
    )
    parser.add_argument("--demos-only", action="store_true",
                        help="run only the demonstrations (demonstrations.md, summary line)")
    robust = parser.add_argument_group("robustness (real-like recordings)")
    robust.add_argument("--robustness", action="store_true",
                        help="run only the robustness benchmark (robustness.md, robustness.png)")
    robust.add_argument("--draws", type=int, default=None,
                        help="draws per robustness cell (default 50; quick 5)")
    robust.add_argument("--subset", choices=("both", "tuning", "held-out"), default="both",
                        help="robustness seeds to run (choose defaults on 'tuning' only)")
    return parser.parse_args(argv)


def run_robustness(args: argparse.Namespace, out: Path, command: str) -> int:
    """The robustness benchmark: every cell on tuning and held-out seeds, table and figure."""
    from tref6_ros.benchmarks.influence import robustness

    started = time.perf_counter()
    draws = args.draws or (5 if args.quick else 50)
    seeds = sorted({s for group in robustness.DEMO_SEEDS.values() for s in group})
    for seed, motion in run_tasks(robustness.load_demos, seeds, args.jobs, "demonstrations"):
        robustness._DEMOS[seed] = motion
    subsets = tuple(robustness.SETS) if args.subset == "both" else (args.subset,)
    results = run_tasks(robustness.robustness_task, robustness.tasks(draws, subsets), args.jobs,
                        "robustness")
    (out / "robustness.md").write_text(robustness.markdown(results, command, draws))
    robustness.write_figure(results, out / "robustness.png")
    print(f"wrote {out / 'robustness.md'} and robustness.png in "
          f"{time.perf_counter() - started:.0f} s")
    return 0


def main(argv: list[str] | None = None) -> int:
    """Run the influence benchmark; returns 0."""
    argv = [] if argv is None else list(argv)
    args = parse_args(argv)
    plan = make_plan(args)
    out = args.out or (RESULTS / "quick" if plan.quick else RESULTS)
    out.mkdir(parents=True, exist_ok=True)
    command = " ".join(["tref6-bench influence", *argv])
    started = time.perf_counter()
    if args.robustness:
        return run_robustness(args, out, command)
    if args.demos_only:
        demos = run_tasks(
            demo_task,
            [(task, seed) for task in DEMO_TASKS for seed in range(plan.demo_seeds)],
            args.jobs,
            "demonstrations",
        )
        (out / "demonstrations.md").write_text(demonstrations_markdown(demos, plan, command))
        summary = out / "summary.md"
        if summary.exists():
            line = demo_summary_lines(demos)[-1]
            kept = [line if old.startswith("Demonstrations,") else old
                    for old in summary.read_text().splitlines()]
            summary.write_text("\n".join(kept) + "\n")
        print("\n".join(demo_summary_lines(demos)))
        return 0
    if args.timing_only:
        timing = time_calls(plan.timing)
        recording = time_recording()
        (out / "timing.md").write_text(timing_markdown(timing, command, recording))
        print("\n".join(timing_lines(timing)))
        print(f"10 s recording at 1 kHz: {recording['median'] * 1e3:.1f} ms median")
        print(f"\nwrote {out / 'timing.md'} in {time.perf_counter() - started:.0f} s")
        return 0

    table_tasks = [(dim, s, seed) for dim in (3, 2) for s in NOISE for seed in range(plan.seeds)]
    tables = run_tasks(table_task, table_tasks, args.jobs, "tables 3D/2D")
    partial = run_tasks(
        partial_task,
        [(s, seed, plan.partial_lengths) for s in NOISE for seed in range(plan.partial_seeds)],
        args.jobs,
        "partial trajectories",
    )
    sequential = run_tasks(
        sequential_task,
        [
            (sim, s, f, seed)
            for sim in SEQ_SIMULATORS
            for s in SEQ_NOISE
            for f in SEQ_FRACTIONS
            for seed in range(plan.seq_seeds)
        ],
        args.jobs,
        "sequential",
    )
    recordings, laws = [], []
    if not plan.quick:
        recordings = run_tasks(
            recording_task,
            [
                (rate, noise, seed)
                for rate in RECORDING_RATES
                for noise in RECORDING_NOISE
                for seed in range(plan.recording_seeds)
            ],
            args.jobs,
            "recordings",
        )
        laws = run_tasks(
            force_law_task,
            [(law, s, seed) for law in FORCE_LAWS for s in NOISE for seed in range(plan.seeds)],
            args.jobs,
            "force laws",
        )
    demos = run_tasks(
        demo_task,
        [(task, seed) for task in DEMO_TASKS for seed in range(plan.demo_seeds)],
        args.jobs,
        "demonstrations",
    )
    timing = time_calls(plan.timing)
    recording = None if plan.quick else time_recording()

    files = {
        "table_3d.md": table_markdown(tables, 3, plan, command),
        "table_2d.md": table_markdown(tables, 2, plan, command),
        "partial.md": partial_markdown(partial, plan, command),
        "sequential.md": sequential_markdown(sequential, plan, command),
        "timing.md": timing_markdown(timing, command, recording),
        "differentiation.md": differentiation_markdown(tables, recordings, laws, plan, command),
        "demonstrations.md": demonstrations_markdown(demos, plan, command),
    }
    summary = summary_lines(tables, timing) + demo_summary_lines(demos)
    files["summary.md"] = (
        "\n".join(
            header(command, "Influence benchmark: summary")
            + summary
            + ["", "Details: " + ", ".join(sorted(files))]
        )
        + "\n"
    )
    for name, text in files.items():
        (out / name).write_text(text)
    noise_figure(tables, out / "noise_curves.png")
    partial_figure(partial, plan, out / "partial.png")

    print("\n".join(summary))
    print(
        f"\nwrote {len(files)} tables and 2 figures to {out} "
        f"in {time.perf_counter() - started:.0f} s"
    )
    return 0
