"""The task benchmark judged by physics (``tref6-bench tasks --world mujoco``).

Every run is the kinematic benchmark's chain (:func:`tref6_ros.pipeline.chain.run_variation`:
grounding on the open3d scene, frame, DMP, IK, the validated plan) and then the plan executed
in the physical world (:func:`tref6_ros.sim.physics.episode.run_episode`, the task objects of
the same variation and seed) and judged there. The variations: the paper's 36 (set
``paper``) and the randomised family's (:mod:`tref6_ros.sim.physics.tasks.family`, sets
``tuning`` and ``held-out``). A refusal before any motion is ``perception`` (grounding) or
``unreachable`` (IK, timing, the validator); the physics run adds ``controller``,
``collision``, ``slip`` and ``not_achieved`` (:data:`~tref6_ros.sim.physics.judges.FAILURES`).
Writes ``<task>.md`` (per set and row, the failure table, every run), ``<task>.png`` (success
per set and the failures), ``summary.md`` and ``tasks.json``.
"""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

from tqdm import tqdm

from tref6_ros.benchmarks.tasks_report import CHAIN_ERROR, LEARN_FAILED
from tref6_ros.pipeline.chain import run_variation, scene_layout
from tref6_ros.robot import Gen3
from tref6_ros.robot.collision import CollisionModel
from tref6_ros.sim.physics.episode import refusal_failure, run_episode
from tref6_ros.sim.physics.judges import FAILURES
from tref6_ros.sim.physics.tasks import make_task
from tref6_ros.sim.physics.tasks.family import randomised_variant
from tref6_ros.sim.scenes import list_variations

#: The sets of variations, in table order.
SETS = ("paper", "tuning", "held-out")
#: Failure reasons the table explains, beyond the judges'.
EXPLAINED = {
    "perception": "grounding refused (no segment) or grounded > 3 cm / 10 deg off the truth",
    "unreachable": "the pipeline refused the plan: IK, time parameterisation, the validator",
    "controller": "the controller (JTC acceptance rules) refused the trajectory",
    "collision": "an arm or gripper geom pressed on the table, the wall or a fixed task part",
    "slip": "the held object left the grasp before the release",
    "not_achieved": "the motion ran; the physics criterion failed (angle, rest, force/sweep)",
    LEARN_FAILED: "the demonstration could not be learnt",
    CHAIN_ERROR: "the chain or the physics raised (a bug: see detail)",
}


@dataclass(frozen=True)
class Job:
    """One variation to run: its task, set, name and the configuration that names it."""

    task: str
    set: str
    variation: str
    cfg: dict | None = None


def jobs(tasks: list[str], family: int, variations: list[str] | None = None) -> list[Job]:
    """The paper's variations and ``family`` randomised ones per split and task."""
    out = [Job(t, "paper", v) for t in tasks for v in list_variations(t)
           if variations is None or v in variations]
    for split in SETS[1:]:
        for t in tasks:
            for seed in range(family):
                v = randomised_variant(t, seed, split)
                out.append(Job(t, split, f"{v.variation}#{seed}", v.cfg))
    return out


def run_physics(job: Job, learnt, row, seed: int, model: Gen3,
                collision: CollisionModel, record_type):
    """One job under one row: planned by the chain, executed and judged in physics."""
    name = job.variation.split("#")[0]
    base = {"set": job.set}
    if isinstance(learnt, str):
        return record_type(job.task, row.name, seed, job.variation, False, LEARN_FAILED,
                           learnt, report=base)
    t0 = time.perf_counter()
    try:
        out = run_variation(learnt, name, mode=row.mode, goal_scaling=row.goal_scaling,
                            noise=row.noise, seed=seed, model=model, collision=collision,
                            cfg=job.cfg)
        plan_s = time.perf_counter() - t0
        report = {**base, "kinematic_ok": bool(out.ok), "kinematic_reason": out.reason,
                  "frame": dict(out.frame)}
        if out.motion is None:
            return record_type(job.task, row.name, seed, job.variation, False,
                               refusal_failure(out.reason), out.detail, dict(out.frame),
                               report, {"plan": plan_s})
        task = make_task(job.task, name, seed, cfg=job.cfg, layout=scene_layout(job.task,
                                                                               row.mode))
        t1 = time.perf_counter()
        episode = run_episode(task, out.motion.plan.plan, out.motion.gripper_events)
        report["physics"] = episode.measures
    except Exception as exc:  # noqa: BLE001 - one bug must not lose the table
        return record_type(job.task, row.name, seed, job.variation, False, CHAIN_ERROR,
                           f"{type(exc).__name__}: {exc}", report=base)
    failure = episode.failure or ""
    if failure == "not_achieved" and out.reason.startswith("perception"):
        failure = "perception"  # the motion missed because the frame was grounded off
    return record_type(job.task, row.name, seed, job.variation, episode.success,
                       failure, episode.reason, dict(out.frame), report,
                       {"plan": plan_s, "physics": time.perf_counter() - t1})


def run_benchmark(tasks: list[str], rows: list, seeds: list[int], family: int,
                  variations: list[str] | None, cache, record_type, progress: bool = True
                  ) -> list:
    """Every (job, row, seed), with a progress bar; ``cache`` learns each demonstration once."""
    model = Gen3()
    collision = CollisionModel(model)
    runs = [(j, r, s) for r in rows for s in seeds for j in jobs(tasks, family, variations)]
    records = []
    bar = tqdm(runs, desc="tasks (mujoco)", unit="run", disable=not progress)
    for job, row, seed in bar:
        bar.set_postfix_str(f"{job.task} {job.set} {row.name} s{seed}", refresh=False)
        records.append(run_physics(job, cache.get(job.task, row, seed), row, seed, model,
                                   collision, record_type))
    return records


def _rate(chosen: list) -> str:
    if not chosen:
        return "-"
    ok = sum(r.ok for r in chosen)
    return f"{100 * ok / len(chosen):.0f} % ({ok}/{len(chosen)})"


def rate_table(records: list, task: str, rows: list[str]) -> list[str]:
    """Success per row and set (all seeds pooled)."""
    lines = ["| row | " + " | ".join(SETS) + " |", "|---|" + "---|" * len(SETS)]
    for row in rows:
        cells = [_rate([r for r in records if r.task == task and r.row == row
                        and r.report.get("set") == s]) for s in SETS]
        lines.append(f"| {row} | " + " | ".join(cells) + " |")
    return lines


def failure_table(records: list, task: str, rows: list[str]) -> list[str]:
    """Failed runs per reason, per row and set."""
    reasons = [f for f in (*FAILURES, LEARN_FAILED, CHAIN_ERROR)
               if any(r.reason == f for r in records if r.task == task and not r.ok)]
    if not reasons:
        return ["No run failed."]
    lines = ["| row | set | " + " | ".join(reasons) + " |",
             "|---|---|" + "---|" * len(reasons)]
    for row in rows:
        for s in SETS:
            count = Counter(r.reason for r in records if r.task == task and r.row == row
                            and r.report.get("set") == s and not r.ok)
            if count:
                lines.append(f"| {row} | {s} | " + " | ".join(str(count[f]) for f in reasons)
                             + " |")
    lines += ["", *(f"- **{f}**: {EXPLAINED[f]}" for f in reasons)]
    return lines


def _measure(r) -> str:
    m = r.report.get("physics", {})
    keys = [k for k in ("max_angle_deg", "off_axis_m", "force_fraction", "swept_fraction")
            if k in m]
    return ", ".join(f"{k} {m[k]:.3g}" for k in keys)


def task_markdown(records: list, task: str, rows: list[str], seeds: list[int], command: str,
                  figure: str) -> str:
    """One task's physics results."""
    mine = [r for r in records if r.task == task]
    kin = [r for r in mine if r.report.get("kinematic_ok")]
    lines = [f"# {task}: judged by physics (MuJoCo)", "", f"Command: `{command}`", "",
             f"Seeds {seeds}. The kinematic judge passed {len(kin)} of {len(mine)} runs' plans; "
             "physics judged the executed motion:", "", *rate_table(records, task, rows), "",
             "## Failure reasons", "", *failure_table(records, task, rows), "",
             f"![{task}]({figure})", "", "## Every run", "",
             "| row | set | seed | variation | ok | failure | physics | detail |",
             "|---|---|---|---|---|---|---|---|"]
    for r in mine:
        detail = r.detail.replace("|", "/")[:160]
        lines.append(f"| {r.row} | {r.report.get('set')} | {r.seed} | {r.variation} | "
                     f"{'yes' if r.ok else 'no'} | {r.reason} | {_measure(r)} | {detail} |")
    return "\n".join(lines) + "\n"


def summary_markdown(records: list, tasks: list[str], rows: list[str], seeds: list[int],
                     command: str, wall_s: float) -> str:
    """Every task's success per row and set."""
    lines = ["# Task benchmark judged by physics (MuJoCo)", "", f"Command: `{command}`", "",
             f"Seeds {seeds}; wall time {wall_s:.0f} s.", ""]
    for task in tasks:
        lines += [f"## {task}", "", *rate_table(records, task, rows), "",
                  *failure_table(records, task, rows), ""]
    return "\n".join(lines)


def task_figure(records: list, task: str, rows: list[str], path: Path) -> Path:
    """Success per set and the failures' reasons of one task, one panel per row (bars)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    reasons = [f for f in (*FAILURES, LEARN_FAILED, CHAIN_ERROR)
               if any(r.reason == f for r in records if r.task == task and not r.ok)]
    palette = [c for i, c in enumerate(plt.get_cmap("tab10").colors) if i != 2]  # no green
    colours = dict(zip(reasons, palette, strict=False))
    fig, axes = plt.subplots(1, len(rows), figsize=(3.2 * len(rows) + 2.2, 4), squeeze=False,
                             sharey=True)
    x = np.arange(len(SETS))
    for ax, row in zip(axes[0], rows, strict=True):
        mine = [r for r in records if r.task == task and r.row == row]
        totals = np.array([sum(r.report.get("set") == s for r in mine) for s in SETS])
        bottom = np.zeros(len(SETS))
        for label in ("success", *reasons):
            hits = np.array([sum((r.ok if label == "success" else (not r.ok and r.reason == label))
                                 for r in mine if r.report.get("set") == s) for s in SETS])
            share = 100 * hits / np.maximum(totals, 1)
            ax.bar(x, share, bottom=bottom, label=label,
                   color="tab:green" if label == "success" else colours[label])
            bottom += share
        ax.set_xticks(x, [f"{s}\n({t} runs)" for s, t in zip(SETS, totals, strict=True)])
        ax.set_title(row)
        ax.set_ylim(0, 105)
    axes[0][0].set_ylabel("runs (%)")
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="center right", fontsize=8)
    fig.suptitle(f"{task} judged by physics (MuJoCo): success and failure reasons per set")
    fig.tight_layout(rect=(0, 0, 1 - 1.6 / (3.2 * len(rows) + 2.2), 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
