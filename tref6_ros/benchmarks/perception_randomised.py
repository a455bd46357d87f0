"""``tref6-bench perception --randomised``: grounding on procedurally drawn scenes, two renderers.

Scenes come from :mod:`tref6_ros.sim.scenes.randomised` (tuning seeds, held-out seeds with the
same ranges, held-out seeds with wider ranges), each rendered by the open3d raycaster and by
MuJoCo with the depth- and colour-noise model on. ``extract_task_frame`` gets the scene's
guess (influence point with its inference error) and the user-style phrases. Outcomes:

- ``ok``: origin within 1 cm and z axis within 3 deg of the truth;
- ``wrong frame``: a frame returned more than 3 cm or 10 deg off (worse than none);
- ``refused``: ``extract_task_frame`` raised ``ValueError`` (counted apart, not wrong);
- ``inaccurate``: neither (a frame between the two bounds).

Time: ``extract_task_frame`` alone, reported on the 640x480 frames (a third of the scenes).
The segmentation backend of every row is named; the Grounded-SAM backend runs only where its
weights are configured (grounding.yaml ``segmentation.grounded_sam``), not on this machine.
"""

from __future__ import annotations

import csv
import os
import platform
import shlex
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tref6_ros.sim.scenes.randomised import RENDERERS, TASKS, generate, render_randomised

ORIGIN_OK_M, ANGLE_OK_DEG = 0.01, 3.0
ORIGIN_WRONG_M, ANGLE_WRONG_DEG = 0.03, 10.0
SUCCESS_TARGET, WRONG_TARGET, TIME_TARGET_S = 0.95, 0.01, 0.100
#: Share of the scenes per split (in seed order).
SPLIT_SHARES = {"tuning": 0.3, "held-out": 0.5, "held-out-wide": 0.2}
TASK_NAMES = {"door": "door / handle", "wiping": "wiping / stain", "peg": "peg / rod"}


@dataclass
class Row:
    """One extraction on one rendered scene."""

    split: str
    seed: int
    task: str
    renderer: str
    backend: str
    size: tuple[int, int]
    feature: str
    interaction: str
    outcome: str = "refused"
    origin_mm: float = float("nan")
    angle_deg: float = float("nan")
    seconds: float = float("nan")
    cpu_s: float = float("nan")
    render_s: float = float("nan")
    reason: str = ""
    params: dict = field(default_factory=dict)
    overlay: dict | None = None


def _outcome(origin_m: float, angle_deg: float) -> str:
    if origin_m <= ORIGIN_OK_M and angle_deg <= ANGLE_OK_DEG:
        return "ok"
    if origin_m > ORIGIN_WRONG_M or angle_deg > ANGLE_WRONG_DEG:
        return "wrong frame"
    return "inaccurate"


def run_scene(job: tuple[str, int, tuple[str, ...], str]) -> list[Row]:
    """Draw one scene, render it with each renderer and ground it; one row per renderer."""
    from tref6_ros.perception.grounding import extract_task_frame

    split, seed, renderers, backend = job
    spec = generate(seed, split)
    rows = []
    for renderer in renderers:
        t0 = time.perf_counter()
        scene = render_randomised(spec, renderer)
        render_s = time.perf_counter() - t0
        truth = scene.truth
        row = Row(split, seed, spec.task, renderer, backend,
                  (scene.camera.width, scene.camera.height), truth.feature, truth.interaction,
                  render_s=render_s, params=dict(spec.params))
        origin = None
        t0, c0 = time.perf_counter(), time.process_time()
        try:
            result = extract_task_frame(scene.rgb, scene.depth, scene.camera, spec.guess,
                                        truth.feature, truth.interaction, segmenter=backend)
        except ValueError as err:
            row.seconds, row.cpu_s = time.perf_counter() - t0, time.process_time() - c0
            row.reason = f"{type(err).__name__}: {err}"
        else:
            row.seconds, row.cpu_s = time.perf_counter() - t0, time.process_time() - c0
            origin = result.frame.origin
            row.origin_mm = 1e3 * float(np.linalg.norm(origin - truth.influence_point))
            cos = float(np.clip(result.frame.rotation[:, 2] @ truth.surface_normal, -1.0, 1.0))
            row.angle_deg = float(np.degrees(np.arccos(cos)))
            row.outcome = _outcome(row.origin_mm / 1e3, row.angle_deg)
            if row.outcome != "ok":
                row.reason = (f"origin {row.origin_mm:.1f} mm, z {row.angle_deg:.1f} deg "
                              f"({result.feature_shape})")
        if row.outcome != "ok":
            cam = scene.camera
            pts = {"truth": truth.influence_point, "guess": spec.guess}
            if origin is not None:
                pts["returned"] = origin
            uv = {k: cam.project(np.asarray(p)[None])[0][0] for k, p in pts.items()}
            row.overlay = {"rgb": scene.rgb, "uv": uv}
        rows.append(row)
    return rows


def jobs(scenes: int) -> list[tuple[str, int]]:
    """(split, seed) of each scene: the splits' shares of ``scenes``, seeds 0.. within each."""
    out = []
    for split, share in SPLIT_SHARES.items():
        out += [(split, seed) for seed in range(max(1, round(scenes * share)))]
    return out


def _rate(rows: list[Row], outcome: str) -> float:
    return float(np.mean([r.outcome == outcome for r in rows])) if rows else float("nan")


def _time_cols(rows: list[Row]) -> tuple[str, str, str]:
    """Wall-clock median and p95, CPU-time median (ms) of the 640x480 extractions."""
    sel = [r for r in rows if r.size == (640, 480) and np.isfinite(r.seconds)]
    if not sel:
        return "-", "-", "-"
    t = np.array([r.seconds for r in sel])
    cpu = np.array([r.cpu_s for r in sel])
    return (f"{1e3 * np.median(t):.0f}", f"{1e3 * np.percentile(t, 95):.0f}",
            f"{1e3 * np.median(cpu):.0f}")


def _table(rows: list[Row], targets: bool) -> list[str]:
    lines = [
        "| task | renderer | backend | scenes | within 1 cm / 3 deg | wrong frame | refused "
        "| inaccurate | ms / 640x480 median | p95 | CPU ms median | verdict |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for task in TASKS:
        for renderer in sorted({r.renderer for r in rows}, key=RENDERERS.index):
            sel = [r for r in rows if r.task == task and r.renderer == renderer]
            if not sel:
                continue
            ok, wrong = _rate(sel, "ok"), _rate(sel, "wrong frame")
            med, p95, cpu = _time_cols(sel)
            verdict = "-"
            if targets:
                t_ok = med == "-" or float(med) <= 1e3 * TIME_TARGET_S
                passed = ok >= SUCCESS_TARGET and wrong <= WRONG_TARGET and t_ok
                verdict = "PASS" if passed else "FAIL"
            lines.append(
                f"| {TASK_NAMES[task]} | {renderer} | {sel[0].backend} | {len(sel)} "
                f"| {100 * ok:.1f} % | {100 * wrong:.1f} % | {100 * _rate(sel, 'refused'):.1f} % "
                f"| {100 * _rate(sel, 'inaccurate'):.1f} % | {med} | {p95} | {cpu} | {verdict} |"
            )
    return lines


def _breakdown(rows: list[Row], key: str) -> list[str]:
    values = sorted({str(r.params.get(key)) for r in rows if key in r.params})
    lines = [f"| {key} | scenes | ok | wrong frame | refused |", "|---|---|---|---|---|"]
    for v in values:
        sel = [r for r in rows if str(r.params.get(key)) == v]
        lines.append(f"| {v} | {len(sel)} | {100 * _rate(sel, 'ok'):.1f} % "
                     f"| {100 * _rate(sel, 'wrong frame'):.1f} % "
                     f"| {100 * _rate(sel, 'refused'):.1f} % |")
    return lines


def _figures(rows: list[Row], out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(SPLIT_SHARES), figsize=(5.5 * len(SPLIT_SHARES), 4.6),
                             sharey=True)
    outcomes = (("ok", "tab:green"), ("inaccurate", "tab:orange"), ("refused", "tab:grey"),
                ("wrong frame", "tab:red"))
    for ax, split in zip(np.atleast_1d(axes), SPLIT_SHARES, strict=True):
        groups = [(t, r) for t in TASKS for r in RENDERERS]
        bottom = np.zeros(len(groups))
        for outcome, colour in outcomes:
            vals = np.array([100 * _rate([x for x in rows if x.split == split and x.task == t
                                          and x.renderer == r], outcome) for t, r in groups])
            vals = np.nan_to_num(vals)
            ax.bar(range(len(groups)), vals, bottom=bottom, color=colour, label=outcome)
            bottom += vals
        ax.axhline(100 * SUCCESS_TARGET, color="k", ls="--", lw=1, label="95 % target")
        ax.set_xticks(range(len(groups)), [f"{t}\n{r}" for t, r in groups], fontsize=8)
        ax.set(title=f"{split}", ylabel="share of scenes (%)", ylim=(0, 100))
    handles, labels = np.atleast_1d(axes)[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="center right", fontsize=8)
    fig.suptitle("Grounding on randomised scenes: outcome per task and renderer "
                 "(ok = within 1 cm / 3 deg; wrong = > 3 cm or > 10 deg)")
    fig.tight_layout(rect=(0.0, 0.0, 0.9, 1.0))
    fig.savefig(out / "perception_randomised.png", dpi=80)
    plt.close(fig)

    failures = [r for r in rows if r.overlay is not None and r.split != "tuning"]
    failures = (failures or [r for r in rows if r.overlay is not None])[:12]
    if not failures:
        return
    cols = 4
    nrows = int(np.ceil(len(failures) / cols))
    fig, axes = plt.subplots(nrows, cols, figsize=(4.4 * cols, 3.9 * nrows), squeeze=False)
    markers = {"truth": ("lime", "o"), "guess": ("yellow", "x"), "returned": ("red", "+")}
    for ax, r in zip(axes.ravel(), failures, strict=False):
        ax.imshow(r.overlay["rgb"])
        h, w = r.overlay["rgb"].shape[:2]
        cu, cv = np.clip(r.overlay["uv"]["truth"], 0, [w - 1, h - 1])
        half = 0.3 * w  # zoom on the truth, a window of 60 % of the image width
        ax.set_xlim(max(0, cu - half), min(w, cu + half))
        ax.set_ylim(min(h, cv + 0.75 * half), max(0, cv - 0.75 * half))
        for name, uv in r.overlay["uv"].items():
            colour, marker = markers[name]
            ax.scatter([uv[0]], [uv[1]], s=90, c=colour, marker=marker, label=name)
        ax.set_title(f"{r.split} {r.seed} {r.task} ({r.renderer}): {r.outcome}\n"
                     f"'{r.feature}' / '{r.interaction}'\n{r.reason[:70]}", fontsize=7)
        ax.set_xlabel("u (px)", fontsize=7)
        ax.set_ylabel("v (px)", fontsize=7)
        ax.legend(fontsize=6, loc="lower right")
    for ax in axes.ravel()[len(failures):]:
        ax.axis("off")
    fig.suptitle("Failures (held-out first): truth (green o), guess (yellow x), returned "
                 "origin (red +)")
    fig.tight_layout()
    fig.savefig(out / "perception_randomised_failures.png", dpi=70)
    plt.close(fig)


def _report(rows: list[Row], command: str, elapsed: float, workers: int, backend: str) -> str:
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    n_scenes = len({(r.split, r.seed) for r in rows})
    lines = [
        "# Perception on randomised scenes (two renderers)",
        "",
        f"Command: `.venv/bin/{command}`",
        "",
        f"Machine: {platform.machine()}, {os.cpu_count()} cores shared with other jobs (load "
        f"average {load}), {workers} worker processes, {elapsed / 60:.1f} min in all: times "
        "are pessimistic.",
        "",
        f"{n_scenes} drawn scenes, each rendered by {len({r.renderer for r in rows})} "
        f"renderers ({len(rows)} RGB-D frames, noise model on). Segmentation backend: "
        f"`{backend}` on every row. Grounded-SAM: not run (no GroundingDINO/SAM weights on "
        "this machine; `--segmenter grounded_sam` runs the same suite where "
        "grounding.yaml's `segmentation.grounded_sam` paths are set).",
        "",
        f"ok: origin <= {1e3 * ORIGIN_OK_M:.0f} mm and z <= {ANGLE_OK_DEG:.0f} deg; wrong frame: "
        f"a frame returned > {1e3 * ORIGIN_WRONG_M:.0f} mm or > {ANGLE_WRONG_DEG:.0f} deg off; "
        "refused: ValueError (counted apart); inaccurate: a frame between the two. Targets "
        f"(held-out): ok >= {100 * SUCCESS_TARGET:.0f} %, wrong <= {100 * WRONG_TARGET:.0f} %, "
        f"median <= {1e3 * TIME_TARGET_S:.0f} ms per 640x480 frame (extract_task_frame alone, "
        "wall clock; the CPU time beside it is less sensitive to the machine's load).",
        "",
    ]
    for split in SPLIT_SHARES:
        sel = [r for r in rows if r.split == split]
        lines += [f"## {split}", "", *_table(sel, targets=split == "held-out"), ""]
    held = [r for r in rows if r.split != "tuning"]
    for key in ("surface", "handle", "seam", "stain_shape", "base"):
        lines += [f"### Held-out (both) by {key}", "", *_breakdown(held, key), ""]
    lines += ["## Rendering time per 640x480 frame (scene build, colour, depth, ids, noise)", "",
              "| renderer | frames | median (ms) | p95 (ms) |", "|---|---|---|---|"]
    for renderer in sorted({r.renderer for r in rows}, key=RENDERERS.index):
        t = np.array([r.render_s for r in rows if r.renderer == renderer
                      and r.size == (640, 480)])
        if t.size:
            lines.append(f"| {renderer} | {t.size} | {1e3 * np.median(t):.0f} "
                         f"| {1e3 * np.percentile(t, 95):.0f} |")
    lines.append("")
    fails = [r for r in rows if r.outcome != "ok" and r.split != "tuning"]
    lines += ["## Held-out failures", ""]
    if fails:
        lines += ["| split | seed | task | renderer | outcome | feature / interaction | reason |",
                  "|---|---|---|---|---|---|---|"]
        lines += [f"| {r.split} | {r.seed} | {r.task} | {r.renderer} | {r.outcome} "
                  f"| {r.feature} / {r.interaction} | {r.reason.replace('|', '/')[:200]} |"
                  for r in fails]
    else:
        lines.append("None.")
    lines += ["", "Figures: `perception_randomised.png` (outcomes), "
              "`perception_randomised_failures.png` (overlays of held-out failures); every "
              "extraction: `perception_randomised.csv`.", ""]
    return "\n".join(lines)


def _write_rows(rows: list[Row], path: Path) -> None:
    """Every extraction as a CSV row (scene, renderer, outcome, errors, times, reason)."""
    keys = ("split", "seed", "task", "renderer", "backend", "outcome", "origin_mm", "angle_deg",
            "seconds", "cpu_s", "render_s", "feature", "interaction", "reason")
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow([*keys, "width", "height"])
        for r in rows:
            writer.writerow([getattr(r, k) for k in keys] + list(r.size))


def main(argv: list[str], out: Path, scenes: int, workers: int, renderers: list[str],
         backend: str) -> int:
    """Run the suite (called by ``tref6-bench perception --randomised``).

    Returns 0 when the held-out targets are met, 1 when not, 2 when the backend cannot run
    here (Grounded-SAM without weights).
    """
    if set(renderers) - set(RENDERERS) or not renderers:
        raise ValueError(f"renderers must be among {RENDERERS}, got {renderers}")
    if backend != "offline":
        from tref6_ros.perception.grounding import make_segmenter

        try:
            make_segmenter(backend)
        except (ValueError, ImportError) as err:
            print(f"{backend} not run: {err} (set its weights in grounding.yaml)", flush=True)
            return 2
    out.mkdir(parents=True, exist_ok=True)
    command = " ".join(["tref6-bench", "perception", *map(shlex.quote, argv)])
    todo = [(split, seed, tuple(renderers), backend) for split, seed in jobs(scenes)]
    rows: list[Row] = []
    start = time.perf_counter()
    print(f"randomised perception: {len(todo)} scenes x {len(renderers)} renderers, "
          f"{workers} workers", flush=True)
    if workers > 1:
        with ProcessPoolExecutor(workers) as pool:
            results = pool.map(run_scene, todo, chunksize=2)
            for i, scene_rows in enumerate(results, 1):
                rows += scene_rows
                _progress(i, len(todo), rows, start)
    else:
        for i, job in enumerate(todo, 1):
            rows += run_scene(job)
            _progress(i, len(todo), rows, start)
    elapsed = time.perf_counter() - start
    _figures(rows, out)
    text = _report(rows, command, elapsed, workers, backend)
    (out / "perception_randomised.md").write_text(text)
    _write_rows(rows, out / "perception_randomised.csv")
    held = [r for r in rows if r.split == "held-out"]
    print("\n".join(text.splitlines()[:30]), flush=True)
    passed = all(
        _rate(sel, "ok") >= SUCCESS_TARGET and _rate(sel, "wrong frame") <= WRONG_TARGET
        for t in TASKS for ren in renderers
        if (sel := [r for r in held if r.task == t and r.renderer == ren])
    )
    return 0 if passed else 1


def _progress(i: int, total: int, rows: list[Row], start: float) -> None:
    if i % 10 and i != total:
        return
    ok = _rate(rows, "ok")
    print(f"  {i}/{total} scenes, {time.perf_counter() - start:.0f} s: ok {100 * ok:.1f} %, "
          f"wrong {100 * _rate(rows, 'wrong frame'):.1f} %, refused "
          f"{100 * _rate(rows, 'refused'):.1f} %", flush=True)
