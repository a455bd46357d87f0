"""Markdown writers of the influence benchmark: one function per results file."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from tref6_ros.benchmarks.influence.demonstrations import DEMO_TASKS, DEMO_VARIANTS
from tref6_ros.benchmarks.influence.experiments import (
    DIFF_VARIANTS,
    FORCE_LAWS,
    MAGNITUDE_VARIANTS,
    NOISE,
    RECORDING_NOISE,
    RECORDING_RATES,
    RECORDING_VARIANTS,
)
from tref6_ros.benchmarks.influence.plan import Plan
from tref6_ros.benchmarks.influence.published import (
    PUBLISHED_2D,
    PUBLISHED_3D,
    PUBLISHED_SEQ,
    TARGET_3D,
)
from tref6_ros.benchmarks.influence.sequential import SEQ_FRACTIONS, SEQ_NOISE

TABLE_NOTES = {
    3: [
        "`paper` is Algorithm 1 exactly as published (influence-protocol.md constants); the "
        "published Directional Consistency row came from an unpublished variant, which the "
        "protocol file says gives about 0.041 / 0.066 / 0.172 / 0.309 / 0.584 when run this "
        "way. `random_init` starts Algorithm 1 from uniform(-5, 5)^3; its published row (far "
        "worse, huge std) also came from a variant we cannot reproduce. Triangulation and "
        "quadratic reproduce the published rows to four decimals, cosine to ±0.0005.",
        "`tref6, directional only` is the projected-normal MLE with `magnitude='none'`.",
    ],
    2: [
        "In 2D the published rows are reproduced: `paper` (Directional Consistency), "
        "triangulation and quadratic to four decimals, cosine to ±0.0015. The paper has no "
        "2D random-initialisation row.",
        "`tref6, directional only` is the projected-normal MLE with `magnitude='none'`.",
    ],
}


def cell(values: Iterable[float]) -> str:
    """Mean +- std of the finite values, 4 decimals (np.std, ddof = 0, as the paper)."""
    v = np.asarray(list(values), dtype=float)
    v = v[np.isfinite(v)]
    return f"{v.mean():.4f} ± {v.std():.4f}" if v.size else "n/a"


def stats(values: Iterable[float]) -> tuple[float, float]:
    """Mean and std, ignoring NaN."""
    v = np.asarray(list(values), dtype=float)
    return float(np.nanmean(v)), float(np.nanstd(v))


def header(command: str, title: str) -> list[str]:
    """Title and the command that produced the file."""
    return [f"# {title}", "", f"Command: `{command}`", ""]


def table_markdown(results: list[dict], dim: int, plan: Plan, command: str) -> str:
    """The 3D or 2D table: measured cells with the published ones beside them."""
    published = PUBLISHED_3D if dim == 3 else PUBLISHED_2D
    rows = [r for r in results if r["dim"] == dim]
    by = {(r["sigma"], label): [] for r in rows for label in r["errors"]}
    for r in rows:
        for label, err in r["errors"].items():
            by[(r["sigma"], label)].append(err)
    labels = list(rows[0]["errors"])
    lines = header(
        command, f"Influence inference in {dim}D: MEDE ± std over seeds 0-{plan.seeds - 1}"
    )
    lines += [
        "Protocol: influence-protocol.md (each seed seeds numpy's legacy generator; the "
        "Adam-based fits continue its stream right after the simulation). Baselines see "
        "`np.gradient` accelerations, as published; `tref6` differentiates with `auto` "
        "(exact second differences at 10 Hz). Published cells in parentheses.",
        "",
        "| method | " + " | ".join(f"{int(s * 100)} % noise" for s in NOISE) + " |",
        "|---" * (len(NOISE) + 1) + "|",
    ]
    for label in labels:
        cells = []
        for i, sigma in enumerate(NOISE):
            text = cell(by[(sigma, label)])
            if label in published:
                m, s = published[label][i]
                text += f" ({m:.4f} ± {s:.4f})"
            if dim == 3 and label == "tref6":
                mean, std = stats(by[(sigma, label)])
                ok = mean <= TARGET_3D[i] and std < PUBLISHED_3D["paper"][i][1]
                text += " ✓" if ok else " ✗"
            cells.append(text)
        name = (
            "paper (Algorithm 1) / published: Directional Consistency"
            if label == "paper"
            else label
        )
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    for key, name in (
        ("crb_small", "directional CRB, small-noise (protocol formula)"),
        ("crb_exact", "directional CRB, exact projected normal"),
    ):
        vals = [np.mean([r[key] for r in rows if r["sigma"] == s]) for s in NOISE]
        lines.append(f"| *{name}* | " + " | ".join(f"{v:.4f}" for v in vals) + " |")
    lines += [
        "",
        "CRB rows: mean over seeds of sqrt(trace F⁻¹) with F = J(σ) Σ_t (I - u_t u_tᵀ)/r_t² on "
        "the 98 exact-force samples, J = 1/σ² (protocol) or the exact projected-normal "
        "factor. They bound estimators that use directions only (`tref6, directional only`); "
        "`tref6` also uses the magnitudes (power law of |a| against distance, fitted) and "
        "can go below them.",
    ]
    lines += ["", *TABLE_NOTES[dim]]
    if dim == 3:
        lines += [
            "",
            f"✓/✗ on the `tref6` row: MEDE ≤ target {TARGET_3D} and std below the "
            "published Directional Consistency std.",
        ]
    return "\n".join(lines) + "\n"


def partial_markdown(results: list[dict], plan: Plan, command: str) -> str:
    """The partial-trajectory numbers at a few T (the full curves are in partial.png)."""
    lines = header(command, "Partial trajectories: MEDE ± std against the first T samples")
    lines += [
        f"Seeds 0-{plan.partial_seeds - 1}; accelerations computed on the whole path, then cut "
        "(protocol). `tref6` needs two acceleration samples inside the first T (T ≥ 3); "
        "`paper` runs from T = 1. Figure: partial.png.",
        "",
        "| noise | method | " + " | ".join(f"T={t}" for t in shown_lengths(plan)) + " |",
        "|---|---" + "|---" * len(shown_lengths(plan)) + "|",
    ]
    idx = [plan.partial_lengths.index(t) for t in shown_lengths(plan)]
    for sigma in NOISE:
        rows = [r for r in results if r["sigma"] == sigma]
        for method in ("paper", "tref6"):
            cells = [cell(r[method][i] for r in rows) for i in idx]
            lines.append(f"| {int(sigma * 100)} % | {method} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def shown_lengths(plan: Plan) -> list[int]:
    """The T columns of partial.md (those the plan computed)."""
    wanted = (3, 5, 10, 20, 30, 50, 100)
    return [t for t in wanted if t in plan.partial_lengths]


SEQ_SIMULATORS = {
    "authors_2d": (
        "The authors' sequential setup: their public script",
        "Simulator: `tref6_ros.sim.pointmass.simulate_sequential_2d`, draw for draw the "
        "authors' public `simulation/test_sequential.py` (github.com/iqr-lab/tref-6): 2-D, "
        "the script's fixed points p1 = (2, 3) and p2 = (7, -2), v0 = uniform(-0.5, 0.5, 2), "
        "each step a force of magnitude uniform(0, 1) along the unit direction to the point "
        "plus additive noise normal(0, σ, 2) (σ = 0.1 for 10 %, not scaled by the force), "
        "the velocity carried across the switch; the script switches at T // 2, here at "
        "step int(f T) for each split f. `paper` is the authors' fitter as the script runs "
        "it (np.gradient accelerations, split at int(f T), top-5 starts for both segments "
        "drawn first, Adam up to 2000 steps). `tref6` gets the true switch (the first sample "
        "pushed towards p2, one before the script's split).",
    ),
    "protocol_3d": (
        "Extra: the project's 3-D variant of the protocol",
        "Simulator: `tref6_ros.sim.pointmass.simulate(..., switch_fractions=(f,))`, not "
        "the authors': the 3-D protocol of influence-protocol.md with two points drawn "
        "first (p1, then p2, each three uniform(-5, 5)), the force (m = u r, noise "
        "proportional to it) aimed at p1 for samples k < switch and at p2 after. `paper` "
        "is Algorithm 1 per segment (`infer_segments(method='paper')`).",
    ),
}


def _cell(results: list[dict], simulator: str, sigma: float, fraction: float) -> list[dict]:
    """The sequential runs of one simulator, noise level and split."""
    return [r for r in results
            if r["simulator"] == simulator and r["sigma"] == sigma and r["fraction"] == fraction]


def _sequential_rows(results: list[dict], simulator: str) -> list[str]:
    """Rows of one simulator's sequential table."""
    lines = []
    for sigma in SEQ_NOISE:
        for fraction in SEQ_FRACTIONS:
            rows = _cell(results, simulator, sigma, fraction)
            pub = PUBLISHED_SEQ[(sigma, fraction)]
            split = f"{int(fraction * 100)} / {int(round((1 - fraction) * 100))}"
            methods = ["tref6", "paper", "detected"]
            if rows and rows[0]["exact"] is not None:
                methods.append("exact")
            for method in methods:
                e1 = [r[method][0] for r in rows]
                e2 = [r[method][1] for r in rows]
                overall = [(a + b) / 2 for a, b in zip(e1, e2, strict=True)]
                cells = [cell(e1), cell(e2), cell(overall)]
                if method in ("tref6", "exact"):
                    marks = [
                        " ✓" if stats(v)[0] <= p[0] else " ✗"
                        for v, p in zip((e1, e2, overall), pub, strict=True)
                    ]
                    cells = [
                        f"{c}{m} ({p[0]:.4f} ± {p[1]:.4f})"
                        for c, m, p in zip(cells, marks, pub, strict=True)
                    ]
                label = {
                    "tref6": "tref6, known switch",
                    "paper": "paper, known switch",
                    "detected": "tref6, detected switches",
                    "exact": "*exact-law MLE (knows the law and σ)*",
                }[method]
                lines.append(
                    f"| {int(sigma * 100)} % | {split} | {label} | " + " | ".join(cells) + " |"
                )
            if rows:
                b1 = np.mean([r["crb"][0] for r in rows])
                b2 = np.mean([r["crb"][1] for r in rows])
                m1 = np.median([r["crb"][0] for r in rows])
                m2 = np.median([r["crb"][1] for r in rows])
                lines.append(
                    f"| {int(sigma * 100)} % | {split} | *directional CRB, mean (median)* | "
                    f"{b1:.4f} ({m1:.4f}) | {b2:.4f} ({m2:.4f}) | |"
                )
    return lines


def _detection_rows(results: list[dict], simulator: str) -> list[str]:
    """Counts of detected switches and the offset of a single one."""
    lines = []
    for sigma in SEQ_NOISE:
        for fraction in SEQ_FRACTIONS:
            rows = _cell(results, simulator, sigma, fraction)
            counts = np.bincount([r["n_found"] for r in rows], minlength=4)
            offsets = [r["offset"] for r in rows if r["offset"] is not None]
            off = f"{np.median(offsets):.0f}" if offsets else "n/a"
            lines.append(
                f"| {int(sigma * 100)} % | {int(fraction * 100)} / "
                f"{int(round((1 - fraction) * 100))} | "
                + " / ".join(str(c) for c in counts[:4])
                + f" | {off} |"
            )
    return lines


def sequential_markdown(results: list[dict], plan: Plan, command: str) -> str:
    """The sequential tables (authors' setup, then the 3-D variant) and detection counts."""
    lines = header(command, "Sequential influence: two points, MEDE ± std per point")
    lines += [
        f"Seeds 0-{plan.seq_seeds - 1} per cell. Published cells in parentheses; ✓ when the "
        "cell is at or below the published one. `detected` uses "
        "`detect_switches` (0-3 switches, no knowledge of the switch) and takes the first "
        "and last segments' points.",
        "",
        "Yardsticks per cell: the *directional CRB* (below each simulator's table) and, on "
        "the 3-D variant, where the magnitudes also tell distance, the *exact-law MLE* "
        "(`tref6_ros.sim.likelihood`). That one is not an estimator a demonstration "
        "allows: it maximises the simulator's own likelihood, knowing how the force "
        "magnitude is drawn (u ~ U(0, 1)) and the noise σ, from tref6's point on the "
        "segment's exact-difference samples. It is asymptotically efficient (at 30-70 "
        "samples close to the best any estimator does), so where even it stays above a "
        "published cell (✗ on its row), no estimator can be expected to reach that cell on "
        "this simulator: the published table came from a different one.",
        "",
    ]
    for simulator, (title, text) in SEQ_SIMULATORS.items():
        lines += [
            f"## {title}",
            "",
            text,
            "",
            "| noise | split | method | MEDE p1 | MEDE p2 | overall |",
            "|---|---|---|---|---|---|",
            *_sequential_rows(results, simulator),
            "",
        ]
        if simulator == "authors_2d":
            lines += [
                "The CRB rows bound the RMSE of any unbiased estimator on each segment's "
                "samples (F = Σ m_t²/σ² (I - u_t u_tᵀ)/r_t², m_t the drawn force magnitude, "
                "since the noise is added to the force). Where the published cell lies far "
                "below the bound, it cannot have come from this setup: the authors' own "
                "fitter on it (the `paper` rows) lands near or above the bound, not at the "
                "published numbers, so the published table came from an unpublished variant "
                "of the script (the paper's text speaks of a 3-D initial velocity).",
                "",
            ]
        else:
            lines += [
                "The CRB rows: F = J(σ) Σ (I - u_t u_tᵀ)/r_t² on each segment's samples "
                "(the direction noise is σ whatever the magnitude). The magnitudes carry "
                "more (|a_t| grows with r_t), which `tref6` uses through its fitted power "
                "law and the exact-law MLE fully: both can go below the directional bound.",
                "",
            ]
        lines += [
            "Switch detection on this simulator (`detect_switches`, default penalty):",
            "",
            "| noise | split | found 0 / 1 / 2 / 3 switches | median offset of a single "
            "switch (samples) |",
            "|---|---|---|---|",
            *_detection_rows(results, simulator),
            "",
        ]
    return "\n".join(lines)


def demonstrations_markdown(results: list[dict], plan: Plan, command: str) -> str:
    """Errors (mm) on the task phase of the shipped demonstrations, per task and estimator."""
    lines = header(command, "Influence point of the shipped demonstrations (task phase)")
    lines += [
        f"`tref6_ros.sim.demos.make_demo(task, 'demo', seed, camera='fixed')`, seeds "
        f"0-{plan.demo_seeds - 1}: kinesthetic demonstrations on the Gen3 model, sampled at "
        "100 Hz with sub-mm tremor. Fitted on the task phase only (gripper closed: from its "
        "close, `task_start_index`, to its reopening), as the authors and infer_node do. "
        "Truth: the hinge axis point at handle height (door), the rod top (peg), the loop "
        "centre on the brush tool point (wiping: stain centre + 38 mm along the board "
        "normal). Error |p_hat - p| in mm: median / mean / max over the seeds.",
        "",
        "| task | samples | " + " | ".join(DEMO_VARIANTS) + " |",
        "|---|---" + "|---" * len(DEMO_VARIANTS) + "|",
    ]
    for task in DEMO_TASKS:
        rows = [r for r in results if r["task"] == task]
        if not rows:
            continue
        cells = []
        for label in DEMO_VARIANTS:
            mm = 1e3 * np.asarray([r[label] for r in rows])
            cells.append(f"{np.median(mm):.1f} / {mm.mean():.1f} / {mm.max():.1f}")
        n = int(np.median([r["samples"] for r in rows]))
        lines.append(f"| {task} | {n} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "With `parameterization='arc_length'` (the authors' choice for human "
        "demonstrations) the accelerations are curvature vectors of the path resampled to "
        "equal arc length; `tref6`'s defaults there (chosen on these demonstrations): "
        "`differentiation='auto'` over `window_length` = 5 mm of path (Savitzky-Golay over "
        "5 samples at the demonstrations' 1 mm spacing; 3 mm, the bare second difference, "
        "does as well here but lets white sensor noise through: "
        "test_influence_derivatives.py), `noise='curvature'` (each direction's concentration "
        "|a| / sqrt(|a|² + median²): a straight stretch, whose curvature is tremor, counts "
        "little; relative to the median, so that one spike cannot set the scale), and "
        "`magnitude='none'` (a curvature does not tell the distance).",
        "",
        "Peg: the rod-top estimate sits about 2 cm above the rod top on every seed. The "
        "swing around the rod alone gives 1-2 mm; the bias comes from the last samples of "
        "the straight descent onto the rod, 15-30 mm above it, where the tool slows to a "
        "stop and tremor gives large curvatures in random horizontal directions, with the "
        "leverage of samples that close to the point.",
    ]
    return "\n".join(lines) + "\n"


def timing_markdown(timing: dict[int, dict], command: str, recording: dict | None = None) -> str:
    """Median time per call of tref6 and paper, and their ratio; a real-like recording's."""
    lines = header(command, "Timing: median wall time per call, same paths, same run")
    lines += [
        "3D protocol paths at 30 % noise, 10 s long, T samples (dt = 10/T), timed in one "
        "process after the parallel sections finished; per path `tref6` is called 3 times "
        "in a row, then `paper` once. `tref6 cold` is the median of each path's first call, "
        "which follows the previous path's `paper` fit (caches filled by other work, as in "
        "a node that fits one demonstration now and then). Wall time on the shared 2-core "
        "machine (other jobs running), so absolute numbers are pessimistic; the ratio "
        "compares like with like.",
        "",
        "| T | tref6 median (ms) | paper median (ms) | paper / tref6 | tref6 cold (ms) "
        "| paper / tref6 cold | tref6 per 1000 samples (ms) |",
        "|---|---|---|---|---|---|---|",
    ]
    for length, row in timing.items():
        lines.append(
            f"| {length} | {row['tref6'] * 1e3:.3f} | {row['paper'] * 1e3:.2f} | "
            f"{row['paper'] / row['tref6']:.1f}x | {row['tref6_cold'] * 1e3:.3f} | "
            f"{row['paper'] / row['tref6_cold']:.1f}x | {row['tref6'] * 1e6 / length:.3f} |"
        )
    if recording is not None:
        lines += [
            "",
            "Real-like recording, end to end: a 10 s door-arc recording at 1 kHz "
            f"({recording['samples']} samples, 0.5 mm white noise, rests, jitter, duplicate "
            "stamps), `infer_influence_point(x, t, parameterization='arc_length')` with the "
            "defaults (noise measured, rests dropped, scale chosen, resampled, fitted): median "
            f"**{recording['median'] * 1e3:.1f} ms**, slowest {recording['max'] * 1e3:.1f} ms "
            f"over {recording['calls']} calls (target <= 50 ms).",
        ]
    return "\n".join(lines) + "\n"


def differentiation_markdown(
    tables: list[dict], recordings: list[dict], laws: list[dict], plan: Plan, command: str
) -> str:
    """Differentiation on the protocol and on recordings, and the magnitude law."""
    lines = header(command, "Differentiation and magnitude choices of tref6, by measurement")
    rows3 = [r for r in tables if r["dim"] == 3]
    lines += [
        f"## On the protocol (3D, seeds 0-{plan.seeds - 1})",
        "",
        "| differentiation | " + " | ".join(f"{int(s * 100)} %" for s in NOISE) + " |",
        "|---" * (len(NOISE) + 1) + "|",
    ]
    for label in DIFF_VARIANTS:
        cells = [cell(r["diff"][label] for r in rows3 if r["sigma"] == s) for s in NOISE]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    lines += ["", "Under the protocol's integrator the second difference is the exact force at "
              "the sample; `np.gradient` twice averages three forces (1/4, 1/2, 1/4) and "
              "smears directions."]
    if recordings:
        lines += [
            "",
            f"## Sensor-like recordings (seeds 0-{plan.recording_seeds - 1})",
            "",
            "A 10 s protocol run integrated at 100 Hz (σ = 0.1), recorded at the given rate "
            "with ±15 % timing jitter and Gaussian position noise (std in position "
            "units; paths span about 5 units).",
            "",
            "| rate (Hz) | position noise | samples | " + " | ".join(RECORDING_VARIANTS) + " |",
            "|---" * (3 + len(RECORDING_VARIANTS)) + "|",
        ]
        for rate in RECORDING_RATES:
            for noise in RECORDING_NOISE:
                rows = [r for r in recordings if r["rate"] == rate and r["noise"] == noise]
                n = int(np.median([r["n"] for r in rows]))
                cells = [cell(r[label] for r in rows) for label in RECORDING_VARIANTS]
                lines.append(f"| {rate:.0f} | {noise:g} | {n} | " + " | ".join(cells) + " |")
        lines += [
            "",
            "Arc length discards timing, so the tangential part of each force "
            "vanishes and only curvature is left: right for real demonstrations whose "
            "timing is meaningless, wrong for these force-driven paths.",
        ]
    if laws:
        lines += [
            "",
            f"## Magnitude law (3D, seeds 0-{plan.seeds - 1})",
            "",
            "Same draws, different force magnitude m: `distance` is the protocol (m = u r), "
            "`constant` m = 3u, `inverse` m = 9u / max(r, 0.5).",
            "",
            "| force law | tref6 magnitude | "
            + " | ".join(f"{int(s * 100)} %" for s in NOISE)
            + " |",
            "|---" * (len(NOISE) + 2) + "|",
        ]
        for law in FORCE_LAWS:
            for label in MAGNITUDE_VARIANTS:
                cells = [
                    cell(r[label] for r in laws if r["law"] == law and r["sigma"] == s)
                    for s in NOISE
                ]
                lines.append(f"| {law} | {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def summary_lines(tables: list[dict], timing: dict[int, dict]) -> list[str]:
    """The headline table printed to the terminal and written to summary.md."""
    rows = [r for r in tables if r["dim"] == 3]
    lines = [
        "| 3D MEDE ± std | " + " | ".join(f"{int(s * 100)} %" for s in NOISE) + " |",
        "|---" * (len(NOISE) + 1) + "|",
    ]
    pub = PUBLISHED_3D["paper"]
    lines.append("| paper, published | " + " | ".join(f"{m:.4f} ± {s:.4f}" for m, s in pub) + " |")
    for label in ("paper", "triangulation", "tref6", "tref6, directional only"):
        lines.append(
            f"| {label} (measured) | "
            + " | ".join(cell(r["errors"][label] for r in rows if r["sigma"] == s) for s in NOISE)
            + " |"
        )
    lines.append("| tref6 target | " + " | ".join(f"≤ {t}" for t in TARGET_3D) + " |")
    crb = [np.mean([r["crb_small"] for r in rows if r["sigma"] == s]) for s in NOISE]
    lines.append("| directional CRB | " + " | ".join(f"{v:.4f}" for v in crb) + " |")
    if timing:
        lines += [""] + timing_lines(timing)
    return lines


def timing_lines(timing: dict[int, dict]) -> list[str]:
    """Median ms per call of tref6 and paper and their ratio, one row per T."""
    lines = ["| T | tref6 (ms) | paper (ms) | ratio |", "|---|---|---|---|"]
    for length, row in timing.items():
        lines.append(
            f"| {length} | {row['tref6'] * 1e3:.3f} | {row['paper'] * 1e3:.2f} | "
            f"{row['paper'] / row['tref6']:.1f}x |"
        )
    return lines


def demo_summary_lines(demos: list[dict]) -> list[str]:
    """Median error (mm) of tref6 (arc length) per shipped demonstration task."""
    label = next(iter(DEMO_VARIANTS))
    cells = []
    for task in DEMO_TASKS:
        mm = [1e3 * r[label] for r in demos if r["task"] == task]
        if mm:
            cells.append(f"{task} {np.median(mm):.1f} (max {np.max(mm):.1f})")
    if not cells:
        return []
    return ["", f"Demonstrations, {label}, median error in mm: " + ", ".join(cells)]

