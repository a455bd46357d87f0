"""``tref6-bench system``: the whole ROS system (``tref6-demo``) per task, its memory and times.

Runs :func:`~tref6_ros.system.demo.run_demo` (every node a separate process over DDS,
the shipped bags, the stand-in arm) once per task on its configured new scene, and writes
``bench/results/system.md``: the outcome and criterion line, wall time per stage, and each
node's peak resident memory (VmHWM) beside its private part (RssAnon), against issue 5's
targets (each node under 400 MB, the whole system under 2 GB). Resident memory counts pages
of the shared libraries, and more of them right after an install (fresh files in the page
cache), so both columns are reported.
"""

from __future__ import annotations

import argparse
import shlex
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

from tref6_ros.system.demo import run_demo
from tref6_ros.system.options import TASKS, DemoOptions

NODE_TARGET_MB = 400.0
TOTAL_TARGET_MB = 2048.0


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="tref6-bench system", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--tasks", nargs="+", choices=TASKS, default=list(TASKS))
    parser.add_argument("--out", type=Path, default=Path("bench/results"),
                        help="folder of system.md (default bench/results)")
    parser.add_argument("--where", default="",
                        help="a line on where it ran (e.g. a fresh clone right after make)")
    return parser


def _table(summaries: dict[str, dict]) -> list[str]:
    nodes = sorted({n for s in summaries.values() for n in s["memory_mb"]["peak_rss_per_process"]})
    tasks = list(summaries)
    lines = ["| node | " + " | ".join(f"{t}: resident / private (MB)" for t in tasks) + " |",
             "|---|" + "---|" * len(tasks)]
    for node in nodes:
        cells = []
        for t in tasks:
            m = summaries[t]["memory_mb"]
            cells.append(f"{m['peak_rss_per_process'].get(node, 0):.0f} / "
                         f"{m['peak_private_per_process'].get(node, 0):.0f}")
        lines.append(f"| {node} | " + " | ".join(cells) + " |")
    lines.append("| all at once | " + " | ".join(
        f"{summaries[t]['memory_mb']['peak_simultaneous_total']:.0f}" for t in tasks) + " |")
    return lines


def report(summaries: dict[str, dict], command: str, where: str = "") -> str:
    """The markdown of ``system.md`` from each task's ``summary.json`` content."""
    lines = [f"Command: `{command}`", "", "# The whole ROS system: tref6-demo per task", ""]
    if where:
        lines += [f"Where: {where}", ""]
    lines += ["| task | new scene | outcome | criterion | wall time (s) |", "|---|---|---|---|---|"]
    for task, s in summaries.items():
        c = s.get("constraint", {})
        verdict = "validated, executed" if s["ok"] else f"FAILED at {s['failed_stage']}"
        met = ("met: " if c.get("ok") else "NOT met: ") + c.get("criteria", "") if c else ""
        lines.append(f"| {task} | {Path(s['scene_bag']).name} | {verdict} | {met} | "
                     f"{s['wall_time_s']:.0f} |")
    lines += ["", "## Stage wall times (s)", ""]
    stages = [st["name"] for st in next(iter(summaries.values()))["stages"]]
    lines += ["| task | " + " | ".join(stages) + " |", "|---|" + "---|" * len(stages)]
    for task, s in summaries.items():
        by_name = {st["name"]: st["seconds"] for st in s["stages"]}
        lines.append(f"| {task} | " + " | ".join(
            f"{by_name[n]:.1f}" if n in by_name else "-" for n in stages) + " |")
    worst = max(max(s["memory_mb"]["peak_rss_per_process"].values()) for s in summaries.values())
    worst_private = max(max(s["memory_mb"]["peak_private_per_process"].values())
                        for s in summaries.values())
    total = max(s["memory_mb"]["peak_simultaneous_total"] for s in summaries.values())
    lines += ["", "## Memory", "", *_table(summaries), "",
              f"Largest node: {worst:.0f} MB resident, {worst_private:.0f} MB private "
              f"(target {NODE_TARGET_MB:.0f} MB per node: "
              f"{'PASS' if worst < NODE_TARGET_MB else 'NOT met'} resident, "
              f"{'PASS' if worst_private < NODE_TARGET_MB else 'NOT met'} private); all at "
              f"once {total:.0f} MB (target {TOTAL_TARGET_MB:.0f} MB: "
              f"{'PASS' if total < TOTAL_TARGET_MB else 'NOT met'}).", "",
              "Resident = VmHWM of /proc/<pid>/status, private = peak RssAnon, both sampled every "
              "0.5 s. The difference is mostly pages of shared libraries (open3d, OpenCV, Fast "
              "DDS, numpy), shared between the nodes; right after an install more of them are "
              "resident (the files are fresh in the page cache), so the resident column is "
              "higher on a fresh machine than on one that has been running."]
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    """Run the system per task and write ``system.md``; 0 when every run succeeded."""
    args = _parser().parse_args(argv)
    command = "tref6-bench system" + "".join(f" {shlex.quote(a)}" for a in (argv or []))
    summaries = {}
    with tempfile.TemporaryDirectory(prefix="tref6-system-") as tmp:
        for task in args.tasks:
            print(f"[system] {task} ...", flush=True)
            result = run_demo(DemoOptions(task=task, out=Path(tmp) / task),
                              log=lambda line: print(f"  {line}", flush=True))
            summaries[task] = result.summary
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "system.md"
    path.write_text(report(summaries, command, args.where))
    print(path.read_text())
    return 0 if all(s["ok"] for s in summaries.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
