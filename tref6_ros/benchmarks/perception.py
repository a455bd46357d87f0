"""``tref6-bench perception``: the 6-DoF task frame from RGB-D, over every scene variation.

Every variation of the three tasks (and each task's demonstration scene) is rendered with the
depth-noise model on, with the fixed RealSense and the Kinova wrist camera, for several
seeds. :func:`~tref6_ros.perception.grounding.extract_task_frame` (offline segmenter) then
builds the frame in three modes:

- ``inferred``: the demonstration case, the influence point given with a simulated inference
  error (Gaussian, ``--point-error-m`` per axis) and the authors' descriptions;
- ``new scene``: ``influence_point=None``, the authors' descriptions;
- ``offline VLM``: the descriptions produced by the offline VLM stand-in (phase 2 on a
  straight stand-in demonstration from 1 cm above the true interaction point to 6 cm above
  the influence point), then as ``inferred``.

A run succeeds when the frame's origin is within 1 cm of the true influence point and its
z axis within 3 degrees of the true surface normal; failures are listed with the reason.
The extraction time is that of ``extract_task_frame`` alone (segmentation + geometry, no VLM,
no Grounded-SAM) on the 640x480 frames. Writes ``bench/results/perception.md``,
``perception.png`` (errors and times) and ``perception_overlays.png`` (debug images).
"""

from __future__ import annotations

import argparse
import os
import platform
import shlex
import sys
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from tqdm import tqdm  # noqa: E402

from tref6_ros.benchmarks import default_out_dir  # noqa: E402
from tref6_ros.perception.grounding import describe, extract_task_frame  # noqa: E402
from tref6_ros.sim.scenes import list_variations, make_scene  # noqa: E402

TASKS = ("peg", "door", "wiping")
MODES = ("inferred", "new scene", "offline VLM")
ORIGIN_TARGET_M = 0.01
ANGLE_TARGET_DEG = 3.0
SUCCESS_TARGET = 0.95
TIME_TARGET_S = 0.100
#: A noisier sensor than the model's reference (three times the axial noise) with a flying
#: pixel at every depth edge: reported beside the nominal runs, without a target.
STRESS_NOISE = {"sigma0": 0.0015, "k_range2": 0.006, "flying_pixels": 1.0}
STRESS_MODES = ("inferred", "new scene")


@dataclass
class Run:
    """One frame extraction and how it compares with the truth."""

    task: str
    variation: str
    camera: str
    seed: int
    mode: str
    origin_mm: float = float("nan")
    angle_deg: float = float("nan")
    seconds: float = float("nan")
    reason: str = ""

    @property
    def ok(self) -> bool:
        """Origin and z axis within the targets."""
        return not self.reason


def _stand_in_demo(truth) -> np.ndarray:
    return np.linspace(
        truth.interaction_point + [0.0, 0.0, 0.01], truth.influence_point + [0.0, 0.0, 0.06], 25
    )


def evaluate(
    scene, mode: str, rng: np.random.Generator, point_error_m: float, **options: object
) -> tuple[Run, object]:
    """Extract the frame of one scene in one mode; (run record, result or None).

    ``options`` go to ``extract_task_frame`` (e.g. ``adapt_to_noise``).
    """
    truth = scene.truth
    run = Run(scene.task, scene.variation, "", scene.seed, mode)
    point = (
        None if mode == "new scene" else truth.influence_point + rng.normal(0.0, point_error_m, 3)
    )
    feature, interaction = truth.feature, truth.interaction
    try:
        if mode == "offline VLM":
            words = describe(
                scene.rgb,
                scene.camera,
                _stand_in_demo(truth),
                point,
                depth=scene.depth,
                vlm="offline",
            )
            feature, interaction = words.feature, words.interaction
        result = extract_task_frame(
            scene.rgb, scene.depth, scene.camera, point, feature, interaction, **options
        )
    except ValueError as err:
        run.reason = f"{type(err).__name__}: {err}"
        return run, None
    run.seconds = result.timings_s["total"]
    run.origin_mm = 1e3 * float(np.linalg.norm(result.frame.origin - truth.influence_point))
    cos = float(np.clip(result.frame.rotation[:, 2] @ truth.surface_normal, -1.0, 1.0))
    run.angle_deg = float(np.degrees(np.arccos(cos)))
    reasons = []
    if run.origin_mm > 1e3 * ORIGIN_TARGET_M:
        reasons.append(f"origin {run.origin_mm:.1f} mm > {1e3 * ORIGIN_TARGET_M:.0f} mm")
    if run.angle_deg > ANGLE_TARGET_DEG:
        reasons.append(f"z axis {run.angle_deg:.2f} deg > {ANGLE_TARGET_DEG:.0f} deg")
    if reasons:
        run.reason = "; ".join(reasons) + f" (feature {feature!r} as {result.feature_shape})"
    return run, result


def _figure(runs: list[Run], path: Path) -> None:
    fig, (ax_err, ax_time) = plt.subplots(1, 2, figsize=(12, 4.8))
    colours = dict(zip(TASKS, ("tab:red", "tab:blue", "tab:green"), strict=True))
    for task in TASKS:
        sel = [r for r in runs if r.task == task and np.isfinite(r.origin_mm)]
        ax_err.scatter(
            [r.origin_mm for r in sel],
            [r.angle_deg for r in sel],
            s=10,
            alpha=0.6,
            color=colours[task],
            label=f"{task} ({len(sel)} runs)",
        )
    ax_err.axvline(1e3 * ORIGIN_TARGET_M, color="k", ls="--", lw=1, label="targets")
    ax_err.axhline(ANGLE_TARGET_DEG, color="k", ls="--", lw=1)
    ax_err.set(
        xlabel="origin error (mm)",
        ylabel="z-axis error (deg)",
        title="Task-frame error vs ground truth (noise on)",
    )
    ax_err.legend(loc="upper right")
    times = [
        [1e3 * r.seconds for r in runs if r.task == t and np.isfinite(r.seconds)] for t in TASKS
    ]
    ax_time.boxplot(times, tick_labels=list(TASKS))
    ax_time.axhline(1e3 * TIME_TARGET_S, color="k", ls="--", lw=1, label="100 ms target")
    ax_time.set(
        xlabel="task",
        ylabel="extraction time (ms)",
        title="extract_task_frame time, 640x480 (no VLM, no SAM)",
    )
    ax_time.legend(loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _overlays(examples: list[tuple[str, np.ndarray]], path: Path) -> None:
    fig, axes = plt.subplots(1, len(examples), figsize=(5.2 * len(examples), 4.4))
    for ax, (title, image) in zip(np.atleast_1d(axes), examples, strict=True):
        ax.imshow(image)
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("u (px)")
        ax.set_ylabel("v (px)")
    fig.suptitle("Debug overlays (masks, influence point, refined point, frame x/y/z = r/g/b)")
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def _stat(function, values: np.ndarray, decimals: int) -> str:
    """``function(values)`` formatted, or "-" when no run gave a value."""
    return f"{function(values):.{decimals}f}" if values.size else "-"


def _summary_rows(runs: list[Run], key, target: bool = True) -> list[str]:
    """One table row per group of runs; ``target`` False leaves the verdict column empty."""
    lines = []
    groups: dict[tuple, list[Run]] = {}
    for r in runs:
        groups.setdefault(key(r), []).append(r)
    for name, sel in groups.items():
        ok = [r.ok for r in sel]
        o = np.array([r.origin_mm for r in sel if np.isfinite(r.origin_mm)])
        a = np.array([r.angle_deg for r in sel if np.isfinite(r.angle_deg)])
        rate = float(np.mean(ok))
        verdict = ("PASS" if rate >= SUCCESS_TARGET else "FAIL") if target else "-"
        lines.append(
            f"| {' | '.join(map(str, name))} | {len(sel)} | {100 * rate:.1f} % | {verdict} "
            f"| {_stat(np.median, o, 1)} | {_stat(np.max, o, 1)} | {_stat(np.median, a, 2)} "
            f"| {_stat(np.max, a, 2)} |"
        )
    return lines


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; 0 when every target is met, 1 otherwise."""
    argv = sys.argv[1:] if argv is None else argv
    parser = argparse.ArgumentParser(
        prog="tref6-bench perception",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--out", type=Path, default=default_out_dir(), help="results directory")
    parser.add_argument("--seeds", type=int, default=3, help="seeds per variation and camera")
    parser.add_argument("--cameras", default="fixed,wrist", help="comma-separated: fixed,wrist")
    parser.add_argument(
        "--point-error-m",
        type=float,
        default=0.01,
        help="std (m, per axis) of the simulated influence-point error",
    )
    randomised = parser.add_argument_group(
        "randomised suite", "procedural scenes on two renderers (perception_randomised)"
    )
    randomised.add_argument("--randomised", action="store_true", help="run that suite instead")
    randomised.add_argument("--scenes", type=int, default=250, help="drawn scenes in all")
    randomised.add_argument("--workers", type=int, default=2, help="worker processes")
    randomised.add_argument("--renderers", default="open3d,mujoco", help="comma-separated")
    randomised.add_argument("--segmenter", default="offline", choices=("offline", "grounded_sam"))
    args = parser.parse_args(argv)
    if args.randomised:
        from tref6_ros.benchmarks import perception_randomised

        return perception_randomised.main(
            argv, args.out, args.scenes, max(1, args.workers),
            [r for r in args.renderers.split(",") if r], args.segmenter,
        )
    cameras = [c for c in args.cameras.split(",") if c]
    if not cameras or set(cameras) - {"fixed", "wrist"} or args.seeds < 1:
        parser.error("--cameras takes fixed and/or wrist, --seeds at least 1")
    args.out.mkdir(parents=True, exist_ok=True)
    command = " ".join(["tref6-bench", "perception", *map(shlex.quote, argv)])

    jobs = [
        (t, v, c, s)
        for c in cameras
        for t in TASKS
        for v in list_variations(t, True)
        for s in range(args.seeds)
    ]
    rng = np.random.default_rng(12345)
    runs: list[Run] = []
    examples: list[tuple[str, np.ndarray]] = []
    warm = make_scene("peg", "demo", seed=0)
    extract_task_frame(
        warm.rgb, warm.depth, warm.camera, None, warm.truth.feature, warm.truth.interaction
    )  # import and cache before timing
    for task, variation, cam, seed in tqdm(jobs, desc="perception"):
        scene = make_scene(task, variation, seed=seed, noise=True, camera=cam)
        if (scene.camera.width, scene.camera.height) != (640, 480):
            raise ValueError(f"{cam} camera renders {scene.camera.width}x{scene.camera.height}")
        for mode in MODES:
            run, result = evaluate(scene, mode, rng, args.point_error_m)
            run.camera = cam
            runs.append(run)
            if (
                result is not None
                and variation == "demo"
                and seed == 0
                and cam == cameras[0]
                and mode == "inferred"
            ):
                examples.append(
                    (
                        f"{task} demo ({cam}): origin {run.origin_mm:.1f} mm, "
                        f"z {run.angle_deg:.2f} deg",
                        result.debug_image(scene.rgb, scene.camera, _stand_in_demo(scene.truth)),
                    )
                )

    stress: list[Run] = []
    for task, variation, cam, seed in tqdm(jobs, desc="noisier sensor"):
        scene = make_scene(
            task, variation, seed=seed, noise=True, camera=cam, noise_params=STRESS_NOISE
        )
        for adapt in (True, False):
            for mode in STRESS_MODES:
                run, _ = evaluate(scene, mode, rng, args.point_error_m, adapt_to_noise=adapt)
                run.camera = cam
                run.mode = f"{mode}, {'adaptive' if adapt else 'fixed'} tolerances"
                stress.append(run)

    _figure(runs, args.out / "perception.png")
    _overlays(examples, args.out / "perception_overlays.png")
    times = np.array([r.seconds for r in runs if np.isfinite(r.seconds)])
    time_ok = bool(np.median(times) <= TIME_TARGET_S)
    per_task = {t: float(np.mean([r.ok for r in runs if r.task == t])) for t in TASKS}
    all_ok = time_ok and all(v >= SUCCESS_TARGET for v in per_task.values())
    header = (
        "| runs | success | target | origin median (mm) | origin max (mm) "
        "| z median (deg) | z max (deg) |"
    )
    rule = "|---|---|---|---|---|---|---|"
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    lines = [
        "# Perception benchmark: task frame from RGB-D over every scene variation, noise on",
        "",
        f"Command: `.venv/bin/{command}`".rstrip(),
        "",
        f"Machine: {platform.machine()}, {os.cpu_count()} cores shared with other jobs "
        f"(load average {load}): timings are pessimistic. Python {platform.python_version()}.",
        "",
        f"{len(jobs)} scenes ({', '.join(cameras)} camera; {args.seeds} seeds per variation, "
        f"demo scenes included), {len(MODES)} modes each: {len(runs)} frame extractions. "
        f"Success: origin <= {1e3 * ORIGIN_TARGET_M:.0f} mm and z axis <= "
        f"{ANGLE_TARGET_DEG:.0f} deg from the truth; target >= {100 * SUCCESS_TARGET:.0f} % "
        "per task. Inferred-point error: "
        f"N(0, {1e3 * args.point_error_m:.0f} mm) per axis.",
        "",
        "## Per task",
        "",
        "| task " + header,
        "|---" + rule,
        *_summary_rows(runs, lambda r: (r.task,)),
        "",
        "## Per task, camera and mode",
        "",
        "| task | camera | mode " + header,
        "|---|---|---" + rule,
        *_summary_rows(runs, lambda r: (r.task, r.camera, r.mode)),
        "",
        "## Extraction time (640x480, extract_task_frame alone: no VLM, no Grounded-SAM)",
        "",
        "| runs | median (ms) | 90th percentile (ms) | max (ms) | target | verdict |",
        "|---|---|---|---|---|---|",
        f"| {len(times)} | {1e3 * np.median(times):.1f} | {1e3 * np.percentile(times, 90):.1f} "
        f"| {1e3 * times.max():.1f} | median <= {1e3 * TIME_TARGET_S:.0f} ms "
        f"| {'PASS' if time_ok else 'FAIL'} |",
        "",
        "## Failures",
        "",
    ]
    failures = [r for r in runs if not r.ok]
    if failures:
        lines += [
            "| task | variation | camera | seed | mode | reason |",
            "|---|---|---|---|---|---|",
        ]
        lines += [
            f"| {r.task} | {r.variation} | {r.camera} | {r.seed} | {r.mode} | {r.reason} |"
            for r in failures
        ]
    else:
        lines.append("None.")
    noise_words = ", ".join(f"{k} {v:g}" for k, v in STRESS_NOISE.items())
    lines += [
        "",
        "## A noisier sensor (no target)",
        "",
        f"The same scenes with three times the axial depth noise and a flying pixel at every "
        f"depth edge (`noise_params` {noise_words}; the reference sensor has sigma0 0.0005, "
        "k_range2 0.002, no flying pixels), modes `inferred` and `new scene`. `adaptive`: "
        "grounding measures each frame's depth noise and scales its depth tolerances "
        "(grounding.yaml `depth`, the default); `fixed`: the tolerances as set for the "
        "reference sensor.",
        "",
        "| task | mode " + header,
        "|---|---" + rule,
        *_summary_rows(stress, lambda r: (r.task, r.mode), target=False),
        "",
        "## Per variation (all cameras, seeds and modes)",
        "",
        "| task | variation " + header,
        "|---|---" + rule,
        *_summary_rows(runs, lambda r: (r.task, r.variation)),
        "",
        "Figures: `perception.png` (errors, times), `perception_overlays.png` "
        "(debug images of the demo scenes).",
        "",
    ]
    (args.out / "perception.md").write_text("\n".join(lines))
    print("\n".join(lines[: 16 + len(TASKS)]))
    print(f"overall: {'PASS' if all_ok else 'FAIL'}; time median {1e3 * np.median(times):.1f} ms")
    return 0 if all_ok else 1


if __name__ == "__main__":
    sys.exit(main())
