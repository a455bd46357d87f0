"""Task benchmark (issue 6): the whole chain over every variation of the three tasks.

Runs :mod:`tref6_ros.pipeline.chain` in process for every variation of peg-in-hole, door and
wiping under each *row*: ``tref6`` (the full method, depth noise on, fixed camera, the
default goal scaling of ``config/dmp.yaml``), ``baseline`` (the paper's privileged DMP), and
the ablations ``paper influence`` (Algorithm 1 as published), one row per other goal-scaling
rule of :data:`tref6_ros.dmp.params.GOAL_SCALINGS` (``no goal scaling`` for ``"none"``),
``no depth noise`` (the perception upper bound) and ``wrist camera``. Each demonstration is
learnt once per (task, camera, estimator, noise, seed) and shared by the variations and rows.

Writes under ``--out`` (default ``bench/results/tasks``): ``<task>.md`` (the paper's appendix
table beside ours, every variation's outcome and failure reason, the success criterion),
``<task>.png`` (demonstration and generalised motions in 3D), ``summary.md`` (overall rates
and wall time) and ``tasks.json`` (every outcome). Every plan passes dmp_node's collision
check (the validator's ``collision`` rule against the table and the scene's points), as in
dmp_node; a plan it refuses fails with the reason ``collision``.

``--world mujoco`` (:mod:`tref6_ros.benchmarks.tasks_physics`) executes every plan in the
physical world instead and lets physics judge it (the hinge angle, the peg at rest on its rod,
the wiping force and the swept stain), over the paper's variations and ``--family`` randomised
ones per split (tuning, held-out); results in ``bench/results/tasks_mujoco``.
"""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tqdm import tqdm

from tref6_ros.benchmarks.tasks_report import (
    CHAIN_ERROR,
    LEARN_FAILED,
    PAPER,
    TARGET_RATE,
    summary_markdown,
    task_markdown,
    write_json,
)
from tref6_ros.dmp import params as dmp_params
from tref6_ros.pipeline.chain import Learnt, Outcome, learn_demo, run_variation, scene_layout
from tref6_ros.robot import Gen3
from tref6_ros.robot.collision import CollisionModel
from tref6_ros.sim.scenes import list_variations

TASKS = ("peg", "door", "wiping")
DEFAULT_OUT = Path(__file__).resolve().parents[2] / "bench" / "results" / "tasks"
#: Where the worlds write by default: the kinematic judge's and physics' (MuJoCo).
WORLD_OUT = {"kinematic": DEFAULT_OUT, "mujoco": DEFAULT_OUT.with_name("tasks_mujoco")}


@dataclass(frozen=True)
class Row:
    """One configuration of the chain: how the demonstration is learnt and the variation run."""

    name: str
    note: str
    camera: str = "fixed"
    estimator: str = "tref6"
    noise: bool = True
    mode: str = "tref6"
    goal_scaling: str | None = None


@dataclass(eq=False)
class Record:
    """One run of one row on one variation with one seed (``outcome`` is not serialised).

    Compared and hashed by identity: two runs are never "the same" record.
    """

    task: str
    row: str
    seed: int
    variation: str
    ok: bool
    reason: str = ""
    detail: str = ""
    frame: dict[str, float] = field(default_factory=dict)
    report: dict[str, Any] = field(default_factory=dict)
    seconds: dict[str, float] = field(default_factory=dict)
    outcome: Outcome | None = None

    @classmethod
    def from_outcome(cls, row: str, seed: int, out: Outcome) -> Record:
        """Wrap a chain :class:`Outcome`."""
        return cls(out.task, row, seed, out.variation, bool(out.ok), out.reason, out.detail,
                   dict(out.frame), dict(out.report), dict(out.seconds), out)

    def to_dict(self) -> dict[str, Any]:
        """Everything but the motion, as plain data."""
        keys = ("task", "row", "seed", "variation", "ok", "reason", "detail", "frame", "report",
                "seconds")
        return {k: getattr(self, k) for k in keys}


def scaling_row_name(rule: str) -> str:
    """Row name of a goal-scaling ablation: ``"none"`` is ``no goal scaling``."""
    return "no goal scaling" if rule == "none" else f"{rule} goal scaling"


def make_rows() -> dict[str, Row]:
    """Every row, in table order; the goal-scaling ablations follow ``GOAL_SCALINGS`` now."""
    default = dmp_params.skill_params().goal_scaling
    rows = [
        Row("tref6", "the full method: estimator tref6, grounding, depth noise on, fixed "
            f"camera, default goal scaling ({default!r}, config/dmp.yaml)"),
        Row("baseline", "the paper's privileged DMP: objects at the demonstration's places "
            "(peg, wiping), the true interaction point given, no re-orientation",
            mode="baseline"),
        Row("paper influence", "influence point by Algorithm 1 as published "
            "(estimator 'paper')", estimator="paper"),
    ]
    rows += [Row(scaling_row_name(rule), f"goal_scaling={rule!r} instead of the default "
                 f"{default!r}", goal_scaling=rule)
             for rule in dmp_params.GOAL_SCALINGS if rule != default]
    rows += [
        Row("no depth noise", "exact depth in the demonstration and the new scenes (the "
            "perception upper bound)", noise=False),
        Row("wrist camera", "demonstration and new scenes seen by the wrist camera from the "
            "task's observation pose", camera="wrist"),
    ]
    return {r.name: r for r in rows}


class LearntCache:
    """One :func:`learn_demo` per (task, camera, estimator, noise, seed); failures kept too."""

    def __init__(self) -> None:
        self._store: dict[tuple, Learnt | str] = {}
        self.seconds = 0.0

    def get(self, task: str, row: Row, seed: int) -> Learnt | str:
        """The learnt skill, or the reason it could not be learnt."""
        key = (task, row.camera, row.estimator, row.noise, seed)
        if key not in self._store:
            t0 = time.perf_counter()
            try:
                self._store[key] = learn_demo(task, camera=row.camera, estimator=row.estimator,
                                              noise=row.noise, seed=seed)
            except ValueError as exc:
                self._store[key] = str(exc)
            self.seconds += time.perf_counter() - t0
        return self._store[key]

    def __len__(self) -> int:
        return len(self._store)


def run_one(learnt: Learnt | str, task: str, variation: str, row: Row, seed: int,
            model: Gen3, collision: CollisionModel | None = None) -> Record:
    """One variation under one row; never raises (a chain exception becomes a record).

    With ``collision`` the plan passes dmp_node's collision check too (the scene's points).
    """
    if isinstance(learnt, str):
        return Record(task, row.name, seed, variation, False, LEARN_FAILED, learnt)
    try:
        out = run_variation(learnt, variation, mode=row.mode, goal_scaling=row.goal_scaling,
                            noise=row.noise, seed=seed, model=model, collision=collision)
    except Exception as exc:  # noqa: BLE001 - one bug must not lose a 10-minute table
        return Record(task, row.name, seed, variation, False, CHAIN_ERROR,
                      f"{type(exc).__name__}: {exc}")
    return Record.from_outcome(row.name, seed, out)


def run_benchmark(tasks: list[str], rows: list[Row], seeds: list[int],
                  variations: list[str] | None = None, progress: bool = True
                  ) -> tuple[list[Record], LearntCache]:
    """Every (task, row, seed, variation) run, with a progress bar over all of them."""
    jobs = [(t, r, s, v) for t in tasks for s in seeds for r in rows
            for v in list_variations(t) if variations is None or v in variations]
    cache, model, records = LearntCache(), Gen3(), []
    collision = CollisionModel(model)  # dmp_node's collision check, as every plan gets it
    bar = tqdm(jobs, desc="tasks", unit="run", disable=not progress)
    for task, row, seed, variation in bar:
        bar.set_postfix_str(f"{task} {row.name} s{seed}", refresh=False)
        records.append(run_one(cache.get(task, row, seed), task, variation, row, seed, model,
                               collision))
    return records, cache


def draw_task(task: str, records: list[Record], rows: list[Row], seed: int, cache: LearntCache,
              path: Path) -> Path:
    """The task's figure for its first non-baseline row (the baseline if that is all)."""
    from tref6_ros.benchmarks.tasks_figures import task_figure

    row = next((r for r in rows if r.mode != "baseline"), rows[0])
    learnt = cache.get(task, row, seed)
    # The baseline runs peg and wiping at the demonstration's places (chain.run_variation).
    layout = scene_layout(task, row.mode)
    chosen = [r for r in records if r.task == task and r.row == row.name and r.seed == seed]
    return task_figure(task, None if isinstance(learnt, str) else learnt, chosen, row.name,
                       path, layout)


def _pick(names: list[str], known: list[str], what: str) -> list[str]:
    norm = {k.replace("_", " ").replace("-", " ").lower(): k for k in known}
    chosen = []
    for name in names:
        key = name.replace("_", " ").replace("-", " ").lower()
        if key not in norm:
            raise ValueError(f"unknown {what} {name!r}; known: {known}")
        chosen.append(norm[key])
    return chosen


def parse_args(argv: list[str]) -> argparse.Namespace:
    """Command-line options."""
    parser = argparse.ArgumentParser(prog="tref6-bench tasks", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, default=1, help="noise seeds 0..N-1 (default 1)")
    parser.add_argument("--tasks", nargs="+", default=list(TASKS), help="tasks to run")
    parser.add_argument("--rows", nargs="+", default=None,
                        help="rows to run (default all; e.g. tref6 baseline 'no depth noise')")
    parser.add_argument("--variations", nargs="+", default=None,
                        help="only these variation names (default all)")
    parser.add_argument("--world", choices=sorted(WORLD_OUT), default="kinematic",
                        help="who judges: the planned path's geometry (kinematic, default) or "
                        "the motion executed in MuJoCo (mujoco: also the randomised family)")
    parser.add_argument("--family", type=int, default=10,
                        help="mujoco: randomised variations per task and split (tuning, "
                        "held-out; default 10)")
    parser.add_argument("--out", type=Path, default=None,
                        help="results directory (default bench/results/tasks or tasks_mujoco)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    if args.seeds < 1:
        parser.error(f"--seeds must be >= 1, got {args.seeds}")
    if args.family < 0:
        parser.error(f"--family must be >= 0, got {args.family}")
    args.out = args.out or WORLD_OUT[args.world]
    return args


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; 0 when ``tref6`` meets the target on every task run and nothing
    raised, 1 otherwise.
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parse_args(argv)
    all_rows = make_rows()
    try:
        tasks = _pick(args.tasks, list(TASKS), "task")
        names = _pick(args.rows, list(all_rows), "row") if args.rows else list(all_rows)
    except ValueError as exc:
        print(f"tref6-bench tasks: {exc}", file=sys.stderr)
        return 2
    rows, seeds = [all_rows[n] for n in names], list(range(args.seeds))
    command = " ".join([".venv/bin/tref6-bench", "tasks", *map(shlex.quote, argv)])
    if args.world == "mujoco":
        return main_physics(args, tasks, rows, seeds, command)
    t0 = time.perf_counter()
    records, cache = run_benchmark(tasks, rows, seeds, args.variations,
                                   progress=not args.no_progress)
    if not records:
        print("tref6-bench tasks: the selection has no runs", file=sys.stderr)
        return 2
    run_s = time.perf_counter() - t0
    args.out.mkdir(parents=True, exist_ok=True)
    notes = {r.name: r.note for r in rows}
    for task in tasks:
        figure = draw_task(task, records, rows, seeds[0], cache, args.out / f"{task}.png")
        text = task_markdown(records, task, names, seeds, command, notes, figure.name)
        (args.out / f"{task}.md").write_text(text)
    wall_s = time.perf_counter() - t0
    timing = [f"Runs {run_s:.0f} s (of which {len(cache)} demonstrations learnt in "
              f"{cache.seconds:.0f} s), figures and files {wall_s - run_s:.0f} s."]
    meta = {"command": command, "seeds": seeds, "tasks": tasks, "rows": names,
            "row_notes": notes, "default_goal_scaling": dmp_params.skill_params().goal_scaling,
            "paper_overall": {t: {"baseline": PAPER[t].overall[0], "tref6": PAPER[t].overall[1]}
                              for t in tasks},
            "wall_s": wall_s}
    write_json(args.out / "tasks.json", records, meta)
    summary = summary_markdown(records, tasks, names, seeds, command, wall_s, timing)
    (args.out / "summary.md").write_text(summary)
    print(summary)
    print(f"wall time {wall_s:.1f} s; results in {args.out}")
    errors = sum(r.reason == CHAIN_ERROR for r in records)
    met = all(sum(r.ok for r in records if r.task == t and r.row == "tref6")
              >= TARGET_RATE * sum(r.task == t and r.row == "tref6" for r in records)
              for t in tasks)
    return 0 if met and not errors else 1


def main_physics(args: argparse.Namespace, tasks: list[str], rows: list[Row], seeds: list[int],
                 command: str) -> int:
    """``--world mujoco``: every plan executed and judged in physics
    (:mod:`tref6_ros.benchmarks.tasks_physics`); 0 when tref6 meets the issue's targets
    (90 % on the paper's variations, 80 % on the randomised ones) on every task.
    """
    from tref6_ros.benchmarks import tasks_physics as physics

    t0 = time.perf_counter()
    cache = LearntCache()
    records = physics.run_benchmark(tasks, rows, seeds, args.family, args.variations, cache,
                                    Record, progress=not args.no_progress)
    if not records:
        print("tref6-bench tasks: the selection has no runs", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    names = [r.name for r in rows]
    for task in tasks:
        figure = physics.task_figure(records, task, names, args.out / f"{task}.png")
        text = physics.task_markdown(records, task, names, seeds, command, figure.name)
        (args.out / f"{task}.md").write_text(text)
    wall_s = time.perf_counter() - t0
    meta = {"command": command, "world": "mujoco", "seeds": seeds, "tasks": tasks,
            "rows": names, "family": args.family, "wall_s": wall_s}
    write_json(args.out / "tasks.json", records, meta)
    summary = physics.summary_markdown(records, tasks, names, seeds, command, wall_s)
    (args.out / "summary.md").write_text(summary)
    print(summary)
    print(f"wall time {wall_s:.1f} s; results in {args.out}")

    def met(task: str, sets: tuple[str, ...], target: float) -> bool:
        chosen = [r for r in records if r.task == task and r.row == "tref6"
                  and r.report.get("set") in sets]
        return sum(r.ok for r in chosen) >= target * len(chosen)

    ok = all(met(t, ("paper",), TARGET_RATE) and met(t, ("tuning", "held-out"), 0.8)
             for t in tasks)
    return 0 if ok and not any(r.reason == CHAIN_ERROR for r in records) else 1


if __name__ == "__main__":
    sys.exit(main())
