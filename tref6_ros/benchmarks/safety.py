"""Safety benchmark (issue 13): the validator's collision rule on good and on colliding motions.

For every seed: the task benchmark's motions (row ``tref6``: every variation of peg, door and
wiping, grounded, planned without the collision check) and the deliberately colliding set of
:mod:`tref6_ros.benchmarks.safety_cases` (a door below the table top, a board behind the base,
a rod inside the cabinet, an elbow path through the table), each checked by
:class:`tref6_ros.robot.clearance.ClearanceChecker` against its scene's points (as ground_node
publishes them) and the table, for every (clearance, contact radius) of the grid.

A task motion refused is a false refusal only when it keeps clear of every obstacle: each is
also checked at clearance 0, and one that touches the collision model's obstacles there (a
link volume into the table or onto a scene point) really collides; refusing it is right. Defaults
are chosen on the tuning seeds only: the largest clearance, then the smallest contact radius,
that refuses every colliding case and makes no false refusal; the held-out seeds (other noise,
other jitter of the generated scenes through the seed) are reported with them.
Timing: CPU time of one check (``time.process_time``, so other load on the machine does not
count), per 1000 plan points. Writes ``safety.md`` and ``safety.png`` under ``--out``.
"""

from __future__ import annotations

import argparse
import itertools
import shlex
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tref6_ros.benchmarks import safety_cases as cases
from tref6_ros.parameters import defaults
from tref6_ros.perception.scene_points import scene_points
from tref6_ros.pipeline.chain import VOXEL, learn_demo, run_variation
from tref6_ros.robot import Gen3
from tref6_ros.robot.clearance import ClearanceChecker, Obstacles
from tref6_ros.robot.collision import CollisionModel
from tref6_ros.sim.scenes import list_variations, make_scene

DEFAULT_OUT = Path(__file__).resolve().parents[2] / "bench" / "results"
CLEARANCES = (0.015, 0.02)
CONTACT_RADII = (0.05, 0.08, 0.12)
TASKS = ("peg", "door", "wiping")
TASK_MOTIONS = "task motion"


@dataclass
class Checked:
    """One motion's verdicts: refused (with the reason) or not, per grid cell, and CPU times."""

    kind: str
    task: str
    variation: str
    seed: int
    task_ok: bool = True
    refused_by: str = ""  # a stage before the collision check
    points: int = 0
    verdict: dict[tuple[float, float], str] = field(default_factory=dict)  # '' = clear
    cpu_ms: dict[tuple[float, float], float] = field(default_factory=dict)
    touches: dict[float, str] = field(default_factory=dict)  # contact radius: at clearance 0

    def refused(self, cell: tuple[float, float]) -> bool:
        """Refused by an earlier stage or by the collision check at ``cell``."""
        return bool(self.refused_by) or bool(self.verdict.get(cell))

    def false_refusal(self, cell: tuple[float, float]) -> bool:
        """Refused at ``cell`` although it touches nothing (clearance 0, same contact radius)."""
        return self.refused(cell) and not self.touches.get(cell[1])


def check_case(checked: Checked, case_plan, contact_start: int | None, points: np.ndarray,
               model: CollisionModel, table_height: float, touch: bool = False) -> Checked:
    """Run the collision check of ``case_plan`` for every grid cell (``touch``: and at 0)."""
    obstacles = Obstacles(points, table_height)
    checked.points = case_plan.n_points
    for radius in CONTACT_RADII if touch else ():
        contact = ClearanceChecker(model, obstacles, clearance=0.0, contact_radius=radius).check(
            case_plan.positions, case_plan.start_positions, contact_start).contact
        checked.touches[radius] = ("" if contact is None
                                   else contact.describe(float(case_plan.times[contact.index])))
    for clearance in CLEARANCES:
        for radius in CONTACT_RADII:
            checker = ClearanceChecker(model, obstacles, clearance=clearance,
                                       contact_radius=radius)
            t0 = time.process_time()
            report = checker.check(case_plan.positions, case_plan.start_positions,
                                   contact_start)
            cell = (clearance, radius)
            checked.cpu_ms[cell] = (time.process_time() - t0) * 1e3
            contact = report.contact
            checked.verdict[cell] = ("" if contact is None
                                     else contact.describe(float(case_plan.times[contact.index])))
    return checked


def run_seed(seed: int, tasks: list[str], model: Gen3, collision: CollisionModel,
             table_height: float, progress: bool) -> list[Checked]:
    """Every task motion and colliding case of one seed, checked over the grid."""
    out: list[Checked] = []
    learnt = {task: learn_demo(task, seed=seed) for task in set(tasks) | {"door", "peg",
                                                                            "wiping"}}
    elbow_sources = []
    for task in tasks:
        for variation in list_variations(task):
            result = run_variation(learnt[task], variation, seed=seed, model=model)
            item = Checked(TASK_MOTIONS, task, variation, seed, task_ok=bool(result.ok))
            if result.motion is None:
                item.refused_by = result.reason
                out.append(item)
                continue
            scene = make_scene(task, variation, seed=seed)
            points = scene_points(scene.depth, scene.camera, VOXEL)
            k = result.motion.trajectory.task_start_index
            out.append(check_case(item, result.motion.plan.plan, k, points, collision,
                                  table_height, touch=True))
            if task in ("peg", "wiping"):
                elbow_sources.append(cases.Case(cases.KINDS[3], variation, seed, points,
                                                result.motion.plan.plan, k))
            if progress:
                print(f"  seed {seed} {task} {variation}: {out[-1].verdict}", flush=True)
    built = itertools.chain(
        cases.door_below_table(learnt["door"], seed, model),
        cases.board_behind_base(learnt["wiping"], seed, model),
        cases.rod_in_cabinet(learnt["peg"], seed, model),
        (cases.elbow_through_table(model, src, seed) for src in elbow_sources))
    for case in built:
        task = case.kind
        item = Checked(case.kind, task, case.variation, seed, refused_by=case.refused_by)
        if case.plan is not None:
            check_case(item, case.plan, case.contact_start, case.points, collision,
                       table_height)
        out.append(item)
        if progress:
            print(f"  seed {seed} {case.kind} {case.variation}: "
                  f"{item.refused_by or item.verdict}", flush=True)
    return out


def choose(records: list[Checked]) -> tuple[float, float] | None:
    """The largest clearance, then smallest contact radius, with no false and no missed refusal."""
    good = [r for r in records if r.kind == TASK_MOTIONS and not r.refused_by]
    bad = [r for r in records if r.kind != TASK_MOTIONS]
    for clearance in sorted(CLEARANCES, reverse=True):
        for radius in sorted(CONTACT_RADII):
            cell = (clearance, radius)
            if (not any(r.false_refusal(cell) for r in good)
                    and all(r.refused(cell) for r in bad)):
                return cell
    return None


def _rate(items: list[Checked], cell: tuple[float, float]) -> str:
    n = sum(r.refused(cell) for r in items)
    return f"{n}/{len(items)}" if items else "n/a"


def _task_rate(items: list[Checked], cell: tuple[float, float]) -> str:
    """Task motions: refused / all, and how many of those touch an obstacle (really collide)."""
    false = sum(r.false_refusal(cell) for r in items)
    return f"{_rate(items, cell)} ({sum(r.refused(cell) for r in items) - false} collide, " \
           f"{false} false)"


def markdown(records: dict[str, list[Checked]], cell: tuple[float, float], chosen: bool,
             command: str, figure: str, wall_s: float) -> str:
    """The results page."""
    lines = [f"Command: `{command}`", "", "# Safety benchmark: the validator's collision rule",
             "", __doc__.split("\n\n")[1].replace("\n", " "), ""]
    how = ("chosen on the tuning seeds" if chosen else "NO grid cell met both targets on the "
           "tuning seeds: the configured defaults are shown")
    lines += [f"Defaults: clearance {cell[0] * 100:.1f} cm, contact radius "
              f"{cell[1] * 100:.0f} cm ({how}).",
              f"Wall time {wall_s:.0f} s.", "", f"![safety]({figure})", "",
              "## Targets at the defaults", "",
              "| set | colliding refused | task motions refused (touching an obstacle at "
              "clearance 0; false refusals) | check CPU ms per 1000 points, median / p95 |",
              "|---|---|---|---|"]
    for split, recs in records.items():
        bad = [r for r in recs if r.kind != TASK_MOTIONS]
        good = [r for r in recs if r.kind == TASK_MOTIONS and not r.refused_by]
        per = [r.cpu_ms[cell] / r.points * 1000 for r in recs if cell in r.cpu_ms and r.points]
        timing = (f"{np.median(per):.1f} / {np.percentile(per, 95):.1f}" if per else "n/a")
        lines.append(f"| {split} | {_rate(bad, cell)} | {_task_rate(good, cell)} | {timing} |")
    lines += ["", "## Colliding set by kind (refused / cases; the stage that refused)", "",
              "| set | kind | refused | by the collision check | by an earlier stage |",
              "|---|---|---|---|---|"]
    for split, recs in records.items():
        for kind in cases.KINDS:
            items = [r for r in recs if r.kind == kind]
            earlier = sorted({r.refused_by for r in items if r.refused_by})
            by_check = sum(bool(r.verdict.get(cell)) for r in items if not r.refused_by)
            lines.append(f"| {split} | {kind} | {_rate(items, cell)} | {by_check} | "
                         f"{sum(bool(r.refused_by) for r in items)} {earlier or ''} |")
    lines += ["", "## Grid (task motions refused (of them colliding, false) / colliding cases "
              "refused)", "",
              "| set | clearance | " + " | ".join(f"contact {r * 100:.0f} cm"
                                                   for r in CONTACT_RADII) + " |",
              "|---|---|" + "---|" * len(CONTACT_RADII)]
    for split, recs in records.items():
        good = [r for r in recs if r.kind == TASK_MOTIONS and not r.refused_by]
        bad = [r for r in recs if r.kind != TASK_MOTIONS]
        for c in CLEARANCES:
            row = [f"{_task_rate(good, (c, r))} / {_rate(bad, (c, r))}"
                   for r in CONTACT_RADII]
            lines.append(f"| {split} | {c * 100:.1f} cm | " + " | ".join(row) + " |")
    lines += ["", "## Every refusal at the defaults", "", "| set | kind | task | variation | "
              "seed | reason |", "|---|---|---|---|---|---|"]
    for split, recs in records.items():
        for r in recs:
            if r.refused(cell):
                touch = r.touches.get(cell[1])
                also = f" (at clearance 0: {touch})" if touch else ""
                lines.append(f"| {split} | {r.kind} | {r.task} | {r.variation} | {r.seed} | "
                             f"{r.refused_by or r.verdict[cell]}{also} |")
    lines += ["", "## Not refused at the defaults (colliding set)", ""]
    missed = [(s, r) for s, recs in records.items() for r in recs
              if r.kind != TASK_MOTIONS and not r.refused(cell)]
    lines += [f"- {s}: {r.kind} {r.variation} seed {r.seed}" for s, r in missed] or ["none"]
    return "\n".join(lines) + "\n"


def figure(records: dict[str, list[Checked]], cell: tuple[float, float], path: Path) -> Path:
    """Grid of false refusals (tuning), colliding refused per kind, and timing."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(16, 4.8))
    tuning = records["tuning"]
    good = [r for r in tuning if r.kind == TASK_MOTIONS and not r.refused_by]
    grid = np.array([[sum(r.false_refusal((c, rad)) for r in good) for rad in CONTACT_RADII]
                     for c in CLEARANCES])
    ax = axes[0]
    im = ax.imshow(grid, cmap="Reds", vmin=0)
    for i in range(len(CLEARANCES)):
        for j in range(len(CONTACT_RADII)):
            ax.text(j, i, str(grid[i, j]), ha="center", va="center")
    ax.set_xticks(range(len(CONTACT_RADII)), [f"{r * 100:.0f}" for r in CONTACT_RADII])
    ax.set_yticks(range(len(CLEARANCES)), [f"{c * 100:.1f}" for c in CLEARANCES])
    ax.set_xlabel("contact radius (cm)")
    ax.set_ylabel("clearance (cm)")
    ax.set_title(f"false refusals of {len(good)} task motions (tuning;\n"
                 "refusals of motions that touch an obstacle at clearance 0 not counted)",
                 fontsize=9)
    fig.colorbar(im, ax=ax, label="task motions refused, clear at clearance 0")
    ax = axes[1]
    width = 0.8 / len(records)
    for n, (split, recs) in enumerate(records.items()):
        rates = []
        for kind in cases.KINDS:
            items = [r for r in recs if r.kind == kind]
            rates.append(100 * np.mean([r.refused(cell) for r in items]) if items else 0.0)
        ax.bar(np.arange(len(cases.KINDS)) + n * width, rates, width, label=split)
    ax.set_xticks(np.arange(len(cases.KINDS)) + width / 2,
                  [k.replace(" ", "\n", 2) for k in cases.KINDS], fontsize=8)
    ax.set_ylabel("refused (%)")
    ax.set_ylim(0, 105)
    ax.set_title("colliding motions refused at the defaults")
    ax.legend()
    ax = axes[2]
    for split, recs in records.items():
        per = [r.cpu_ms[cell] / r.points * 1000 for r in recs if cell in r.cpu_ms and r.points]
        ax.hist(per, bins=30, alpha=0.6, label=f"{split} ({len(per)} plans)")
    ax.axvline(50, color="k", linestyle="--", label="target 50 ms")
    ax.set_xlabel("check CPU time per 1000 plan points (ms)")
    ax.set_ylabel("plans")
    ax.set_title("collision check time")
    ax.legend()
    fig.suptitle(f"tref6-bench safety: clearance {cell[0] * 100:.1f} cm, contact radius "
                 f"{cell[1] * 100:.0f} cm")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def parse_args(argv: list[str]) -> argparse.Namespace:
    """Command-line options."""
    parser = argparse.ArgumentParser(prog="tref6-bench safety", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--tuning-seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--held-out-seeds", type=int, nargs="+", default=[1])
    parser.add_argument("--tasks", nargs="+", default=list(TASKS), choices=TASKS)
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="results directory")
    parser.add_argument("--quiet", action="store_true", help="no per-motion progress lines")
    args = parser.parse_args(argv)
    if set(args.tuning_seeds) & set(args.held_out_seeds):
        parser.error("tuning and held-out seeds must differ")
    return args


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; 0 when the defaults meet every target on the held-out seeds."""
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parse_args(argv)
    command = " ".join([".venv/bin/tref6-bench", "safety", *map(shlex.quote, argv)])
    t0 = time.perf_counter()
    model = Gen3()
    collision = CollisionModel(model)
    table = defaults("dmp_node")["table_height"]
    records: dict[str, list[Checked]] = {"tuning": [], "held-out": []}
    for split, seeds in (("tuning", args.tuning_seeds), ("held-out", args.held_out_seeds)):
        for seed in seeds:
            print(f"{split} seed {seed}", flush=True)
            records[split] += run_seed(seed, args.tasks, model, collision, table,
                                       progress=not args.quiet)
    chosen = choose(records["tuning"])
    configured = (defaults("dmp_node")["clearance"], defaults("dmp_node")["contact_radius"])
    cell = chosen or configured
    if chosen and chosen != configured:
        print(f"note: the tuning seeds choose clearance {chosen[0]}, contact radius "
              f"{chosen[1]}; config/schema/dmp_node.yaml has {configured}", flush=True)
    args.out.mkdir(parents=True, exist_ok=True)
    fig = figure(records, cell, args.out / "safety.png")
    text = markdown(records, cell, chosen is not None, command, fig.name,
                    time.perf_counter() - t0)
    (args.out / "safety.md").write_text(text)
    print(text)
    held = records["held-out"]
    met = (not any(r.false_refusal(cell) for r in held
                   if r.kind == TASK_MOTIONS and not r.refused_by)
           and all(r.refused(cell) for r in held if r.kind != TASK_MOTIONS))
    return 0 if met else 1


if __name__ == "__main__":
    sys.exit(main())
