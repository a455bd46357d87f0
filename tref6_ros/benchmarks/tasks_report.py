"""Tables of the task benchmark (``tref6-bench tasks``): the paper's numbers beside ours.

:data:`PAPER` transcribes the appendix tables of the paper's real-world experiments
(peg-in-hole dropping, cabinet door opening, surface wiping): the overall, grasping and
execution rates of the baseline DMP and of TReF-6, and every per-group cell (by object and by
rod, by orientation and by hinge, by stain and by tilt). The writers here turn the
benchmark's records (:class:`tref6_ros.benchmarks.tasks.Record`) into one markdown file per
task, a ``summary.md`` and a JSON of every outcome.
"""

from __future__ import annotations

import json
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from tref6_ros.pipeline import success
from tref6_ros.pipeline.chain import REASONS
from tref6_ros.pipeline.success import load_criteria, report_line

#: Failures of the benchmark itself, beside the chain's own reasons.
LEARN_FAILED = "demonstration not learnt"
CHAIN_ERROR = "chain error"
ALL_REASONS = REASONS | {
    LEARN_FAILED: "learn_demo raised: the demonstration's grounding or learning failed, so "
    "every variation of the row fails",
    CHAIN_ERROR: "run_variation raised instead of returning an Outcome (a bug: see detail)",
}
#: The success target of issue 6 for the full method.
TARGET_RATE = 0.9


@dataclass(frozen=True)
class PaperGroup:
    """One "Success Rate by ..." block of an appendix table.

    ``position`` is the index of the group's part in a variation name
    (``"<part0>-<part1>"``); ``cells`` maps the part to its label in the paper and the
    (successes, trials) of the baseline DMP and of TReF-6.
    """

    title: str
    position: int
    cells: dict[str, tuple[str, tuple[int, int], tuple[int, int]]]


@dataclass(frozen=True)
class PaperTable:
    """One task's appendix table: rates in percent, then the group blocks in the paper's order."""

    name: str
    variations: int
    overall: tuple[float, float]
    grasping: tuple[float, float]
    execution: tuple[float, float]
    groups: tuple[PaperGroup, ...]


#: The appendix tables as published: (baseline DMP, TReF-6) everywhere.
PAPER: dict[str, PaperTable] = {
    "peg": PaperTable(
        "Peg-in-hole Dropping", 15, (20.0, 53.3), (80.0, 86.7), (25.0, 61.5),
        (
            PaperGroup("Success Rate by Object", 0, {
                "red_cube": ("Red Cube", (1, 5), (4, 5)),
                "blue_cap": ("Blue Cap", (1, 5), (2, 5)),
                "green_ring": ("Green Ring", (1, 5), (2, 5)),
            }),
            PaperGroup("Success Rate by Rod", 1, {
                "red_rod": ("Red Rod", (3, 3), (3, 3)),
                "blue_rod": ("Blue Rod", (0, 3), (1, 3)),
                "yellow_rod": ("Yellow Rod", (0, 3), (3, 3)),
                "purple_rod": ("Purple Rod", (0, 3), (0, 3)),
                "green_rod": ("Green Rod", (0, 3), (1, 3)),
            }),
        ),
    ),
    "door": PaperTable(
        "Cabinet Door Opening", 12, (8.3, 66.7), (16.7, 75.0), (50.0, 88.9),
        (
            PaperGroup("Success Rate by Orientation", 1, {
                "frontal": ("Frontal", (1, 4), (3, 4)),
                "left_angled": ("Left Angled", (0, 4), (3, 4)),
                "right_angled": ("Right Angled", (0, 4), (2, 4)),
            }),
            PaperGroup("Success Rate by Hinge Position", 0, {
                "hinge_right": ("Hinge at Right", (1, 3), (3, 3)),
                "hinge_left": ("Hinge at Left", (0, 3), (2, 3)),
                "hinge_bottom": ("Hinge at Bottom", (0, 3), (3, 3)),
                "hinge_top": ("Hinge at Top", (0, 3), (0, 3)),
            }),
        ),
    ),
    "wiping": PaperTable(
        "Surface Wiping", 9, (33.3, 66.7), (100.0, 77.8), (33.3, 85.7),
        (
            PaperGroup("Success Rate by Stain Color", 0, {
                "blue_stain": ("Blue", (1, 3), (2, 3)),
                "black_stain": ("Black", (1, 3), (2, 3)),
                "red_stain": ("Red", (1, 3), (2, 3)),
            }),
            PaperGroup("Success Rate by Surface Tilted Angle", 1, {
                "tilt_45": ("45°", (3, 3), (2, 3)),
                "tilt_90": ("90°", (0, 3), (3, 3)),
                "tilt_30": ("30°", (0, 3), (1, 3)),
            }),
        ),
    ),
}


def part(variation: str, position: int) -> str:
    """The ``position``-th part of a variation name (``"red_cube-blue_rod"``, 1 -> ``blue_rod``)."""
    parts = variation.split("-")
    if position >= len(parts):
        raise ValueError(f"variation {variation!r} has no part {position}")
    return parts[position]


def successes_per_seed(records: list, task: str, row: str, seeds: list[int],
                       part_key: tuple[int, str] | None = None) -> tuple[list[int], int]:
    """Successes of one (task, row) for each seed, and the trials per seed.

    ``part_key = (position, part)`` keeps only the variations with that part (a group cell).
    """
    chosen = [r for r in records if r.task == task and r.row == row
              and (part_key is None or part(r.variation, part_key[0]) == part_key[1])]
    counts = [sum(r.ok for r in chosen if r.seed == s) for s in seeds]
    trials = {sum(1 for r in chosen if r.seed == s) for s in seeds}
    if len(trials) > 1:
        raise ValueError(f"{task}/{row}: the seeds ran different numbers of variations {trials}")
    return counts, trials.pop() if trials else 0


def rate_cell(counts: list[int], trials: int) -> str:
    """A success rate in percent; with several seeds, the mean and the min..max over seeds."""
    if trials == 0:
        return "-"
    rates = 100.0 * np.asarray(counts, dtype=float) / trials
    if len(rates) == 1:
        return f"{rates[0]:.1f} %"
    return f"{rates.mean():.1f} % ({rates.min():.1f}..{rates.max():.1f})"


def count_cell(counts: list[int], trials: int) -> str:
    """Successes out of trials; with several seeds, the mean and the min..max over seeds."""
    if trials == 0:
        return "-"
    if len(counts) == 1:
        return f"{counts[0]}/{trials}"
    return f"{np.mean(counts):.1f}/{trials} ({min(counts)}..{max(counts)})"


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    esc = [[str(c).replace("|", "\\|") for c in row] for row in rows]
    return ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)] + [
        "| " + " | ".join(row) + " |" for row in esc]


def paper_vs_ours(records: list, task: str, rows: list[str], seeds: list[int]) -> list[str]:
    """The appendix table's shape: the paper's two columns, then one column per row of ours."""
    paper = PAPER[task]
    header = ["metric", "paper: baseline DMP", "paper: TReF-6"] + [f"ours: {r}" for r in rows]
    body = [["Overall Success Rate", f"{paper.overall[0]:.1f} %", f"{paper.overall[1]:.1f} %"]
            + [rate_cell(*successes_per_seed(records, task, r, seeds)) for r in rows]]
    no_grasp = ["n/a"] * len(rows)
    body.append(["Grasping Success Rate", f"{paper.grasping[0]:.1f} %",
                 f"{paper.grasping[1]:.1f} %"] + no_grasp)
    body.append(["Execution Success (Given Grasp)", f"{paper.execution[0]:.1f} %",
                 f"{paper.execution[1]:.1f} %"] + no_grasp)
    for group in paper.groups:
        body.append([f"**{group.title}:**", "", ""] + [""] * len(rows))
        for key, (label, base, ours) in group.cells.items():
            body.append([f"{label} (`{key}`)", f"{base[0]}/{base[1]}", f"{ours[0]}/{ours[1]}"]
                        + [count_cell(*successes_per_seed(records, task, r, seeds,
                                                          (group.position, key)))
                           for r in rows])
    return _table(header, body)


def _outcome_cell(chosen: list) -> str:
    if len(chosen) == 1:
        return "ok" if chosen[0].ok else chosen[0].reason
    ok = sum(r.ok for r in chosen)
    failures = Counter(r.reason for r in chosen if not r.ok)
    worst = f", mostly {failures.most_common(1)[0][0]}" if failures else ""
    return f"{ok}/{len(chosen)} ok{worst}"


def per_variation(records: list, task: str, rows: list[str]) -> list[str]:
    """Outcome of every variation under every row (a reason where it failed)."""
    variations = list(dict.fromkeys(r.variation for r in records if r.task == task))
    body = [[v] + [_outcome_cell([r for r in records if r.task == task and r.row == row
                                  and r.variation == v]) or "-" for row in rows]
            for v in variations]
    return _table(["variation"] + rows, body)


def details(records: list, task: str) -> list[str]:
    """Every run: outcome, reason, the criterion's numbers or the failure's detail, frame errors."""
    body = []
    for r in records:
        if r.task != task:
            continue
        numbers = report_line(task, r.report) if r.report else ""
        text = r.detail if not r.ok else numbers
        if not r.ok and numbers and numbers not in text:
            text = f"{text}; {numbers}" if text else numbers
        frame = (f"{r.frame['origin_m'] * 1000:.0f} mm, {r.frame['z_angle_deg']:.1f} deg"
                 if "origin_m" in r.frame else "")
        body.append([r.row, r.variation, str(r.seed), "ok" if r.ok else "FAIL", r.reason or "",
                     frame, " ".join(text.split())[:220]])
    return _table(["row", "variation", "seed", "outcome", "reason", "frame error (origin, z)",
                   "criterion numbers / detail"], body)


def reason_counts(records: list, task: str, rows: list[str]) -> list[str]:
    """How often each failure reason occurred, per row (all seeds)."""
    seen = [k for k in ALL_REASONS if any(r.task == task and r.reason == k for r in records)]
    body = [[k, ALL_REASONS[k]] + [str(sum(r.task == task and r.row == row and r.reason == k
                                           for r in records)) for row in rows] for k in seen]
    return _table(["reason", "meaning"] + rows, body) if body else ["No failures."]


def criteria_text(task: str) -> list[str]:
    """The success criterion in words (``tref6_ros.pipeline.success``) and its thresholds."""
    doc = success.__doc__ or ""
    key = {"door": "- door", "peg": "- peg-in-hole", "wiping": "- wiping"}[task]
    lines, keep = [], False
    for line in doc.splitlines():
        if line.startswith("- "):
            keep = line.startswith(key)
        elif not line.startswith("  "):
            keep = False
        if keep:
            lines.append(line.strip())
    prefix = {"door": "door_", "peg": "peg_", "wiping": "wiping_"}[task]
    values = [[k, json.dumps(v)] for k, v in load_criteria().items() if k.startswith(prefix)]
    text = " ".join(lines).replace(":func:", "")
    return [text, "", "Thresholds (`config/success.yaml`):", ""] + _table(
        ["key", "value (SI)"], values)


def task_markdown(records: list, task: str, rows: list[str], seeds: list[int], command: str,
                  row_notes: dict[str, str], figure: str | None) -> str:
    """The whole markdown file of one task; the command that produced it on the first line."""
    paper = PAPER[task]
    n_var = len({r.variation for r in records if r.task == task})
    lines = [
        f"Command: `{command}`", "",
        f"# Task benchmark: {paper.name} ({task}), {n_var} variations, seeds {seeds}", "",
        "The whole TReF-6 chain in one process on the synthetic scenes "
        "(`tref6_ros.pipeline.chain`): demonstration, influence inference, grounding, skill, "
        "then for every variation grounding, generalisation, IK, timing, validator and the "
        "task's success criterion on the planned motion. The paper's numbers are its real-robot "
        f"appendix table ({paper.variations} variations).", "",
        "## Overall and per-group success", "",
    ]
    lines += paper_vs_ours(records, task, rows, seeds)
    lines += ["", "With several seeds: mean over seeds (min..max). Grasping and execution given "
              "grasp are n/a for ours: the synthetic chain simulates no grasp (the planned "
              "motion is judged as if the object were held).", "", "Rows:", ""]
    lines += [f"- `{r}`: {row_notes[r]}" for r in rows]
    lines += ["", "## Success criterion", ""] + criteria_text(task)
    lines += ["", "## Failure reasons", ""] + reason_counts(records, task, rows)
    lines += ["", "## Per variation", ""] + per_variation(records, task, rows)
    lines += ["", "## Every run", ""] + details(records, task)
    if figure:
        lines += ["", "## Figure", "", f"![demonstration and generalised motions]({figure})",
                  "", f"`{figure}`: the demonstration and a few generalised motions in 3D, "
                  "with each scene's truth.", ""]
    return "\n".join(lines) + "\n"


def summary_markdown(records: list, tasks: list[str], rows: list[str], seeds: list[int],
                     command: str, wall_s: float, notes: list[str]) -> str:
    """Overall rate of every row per task, the paper's two columns and the wall time."""
    header = ["row"] + [f"{t} (paper: TReF-6 {PAPER[t].overall[1]:.1f} %, baseline "
                        f"{PAPER[t].overall[0]:.1f} %)" for t in tasks]
    body = [[r] + [rate_cell(*successes_per_seed(records, t, r, seeds)) for t in tasks]
            for r in rows]
    lines = [f"Command: `{command}`", "", "# Task benchmark summary: overall success rates", "",
             f"Seeds {seeds}; {len(records)} runs; wall time {wall_s:.0f} s "
             f"({wall_s / 60:.1f} min) on a shared 2-core machine.", ""]
    lines += _table(header, body)
    if "tref6" in rows:
        verdict = ["PASS" if _mean_rate(records, t, "tref6", seeds) >= TARGET_RATE else "FAIL"
                   for t in tasks]
        lines += ["", f"Target (issue 6): `tref6` >= {TARGET_RATE * 100:.0f} % on every task: "
                  + ", ".join(f"{t} {v}" for t, v in zip(tasks, verdict, strict=True)) + "."]
    lines += ["", *notes, "", "Per task: " + ", ".join(f"`{t}.md`, `{t}.png`" for t in tasks)
              + "; every outcome: `tasks.json`.", ""]
    return "\n".join(lines)


def _mean_rate(records: list, task: str, row: str, seeds: list[int]) -> float:
    counts, trials = successes_per_seed(records, task, row, seeds)
    return float(np.mean(counts) / trials) if trials else 0.0


def write_json(path: Path, records: list, meta: dict[str, Any]) -> None:
    """All outcomes as plain JSON (numbers as floats, NaN as null), for later comparison."""
    data = {**meta, "outcomes": [r.to_dict() for r in records]}
    path.write_text(json.dumps(_plain(data), indent=1) + "\n")


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, (np.integer, int)):
        return int(value)
    if isinstance(value, (np.floating, float)):
        return float(value) if np.isfinite(value) else None
    return value
