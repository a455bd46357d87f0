"""Scene benchmark: render every variation of the three tasks with both cameras, noise on.

Measures the wall time of :func:`tref6_ros.sim.scenes.make_scene` at 640x480 (target from
issue 4: well under one second per frame), and checks on every frame that the truth
influence point is in the image, not occluded, and that the exact depth there matches it
(within 2 mm), with the incidence angle of the view at that point and the fraction of the
feature's pixels the noise model left with depth. Writes ``scenes.md`` and one contact
sheet per camera (``scenes_fixed.png``, ``scenes_wrist.png``) with the truth points drawn.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import matplotlib
import numpy as np
from tqdm import tqdm

from tref6_ros.sim.scenes import list_variations, make_scene

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

TASKS = ("peg", "door", "wiping")
CAMERAS = ("fixed", "wrist")
TARGET_SECONDS = 1.0
DEFAULT_OUT = Path(__file__).resolve().parents[2] / "bench" / "results"


def check_scene(scene) -> dict:
    """Truth-versus-render checks of one scene (see the module docstring)."""
    t = scene.truth
    uv, z = scene.camera.project(t.influence_point)
    inside = bool(scene.camera.in_image(uv)[0])
    row = {"inside": inside, "visible": False, "depth_err_mm": np.nan}
    if inside:
        u, v = np.rint(uv[0]).astype(int)
        row["visible"] = t.labels.get(int(t.ids[v, u])) == t.feature_part
        row["depth_err_mm"] = 1000.0 * abs(float(scene.exact_depth[v, u]) - z[0])
    ray = t.influence_point - scene.camera.position
    ray /= np.linalg.norm(ray)
    row["incidence_deg"] = float(np.degrees(np.arccos(np.clip(-ray @ t.surface_normal, -1, 1))))
    mask = t.feature_mask
    row["feature_px"] = int(mask.sum())
    row["feature_valid"] = float(np.isfinite(scene.depth[mask]).mean()) if mask.any() else 0.0
    row["uv"] = uv[0]
    row["uv_interaction"] = scene.camera.project(t.interaction_point)[0][0]
    return row


def contact_sheet(frames: list[tuple[str, object, dict]], title: str, path: Path) -> None:
    """All frames of one camera in a grid, truth influence and interaction points marked."""
    cols = 6
    rows = int(np.ceil(len(frames) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(cols * 3.2, rows * 2.6))
    for ax in axes.ravel():
        ax.axis("off")
    for ax, (name, scene, row) in zip(axes.ravel(), frames, strict=False):
        ax.imshow(scene.rgb)
        ax.plot(*row["uv"], "o", mfc="none", mec="magenta", ms=9, label="influence point (truth)")
        ax.plot(
            *row["uv_interaction"], "s", mfc="none", mec="cyan", ms=9, label="interaction point"
        )
        ax.set_title(name, fontsize=7)
    handles, labels = axes.ravel()[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower right")
    fig.suptitle(title)
    fig.supxlabel("u (px)")
    fig.supylabel("v (px)")
    fig.tight_layout(rect=(0.0, 0.0, 1.0, 0.97))
    fig.savefig(path, dpi=80)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; returns 0 when every frame passes its checks and the time target."""
    parser = argparse.ArgumentParser(prog="tref6-bench scenes", description=__doc__)
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="results directory")
    parser.add_argument("--seed", type=int, default=0, help="noise seed")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)

    make_scene("peg", "demo", resolution=(32, 24))  # load config and libraries before timing
    jobs = [(t, v, c) for c in CAMERAS for t in TASKS for v in list_variations(t, True)]
    rows, sheets = [], {c: [] for c in CAMERAS}
    for task, variation, cam in tqdm(jobs, desc="scenes"):
        tic = time.perf_counter()
        scene = make_scene(task, variation, seed=args.seed, camera=cam)
        seconds = time.perf_counter() - tic
        row = check_scene(scene) | {"task": task, "variation": variation, "camera": cam}
        row["seconds"] = seconds
        rows.append(row)
        sheets[cam].append((f"{task}: {variation}", scene, row))

    for cam in CAMERAS:
        contact_sheet(
            sheets[cam],
            f"Synthetic scenes, {cam} camera, noise on (seed {args.seed})",
            args.out / f"scenes_{cam}.png",
        )

    times = np.array([r["seconds"] for r in rows])
    ok = [r["inside"] and r["visible"] and r["depth_err_mm"] < 2.0 for r in rows]
    lines = [
        "# Scene benchmark: every variation rendered with both cameras, noise on",
        "",
        f"Command: `.venv/bin/tref6-bench scenes --seed {args.seed}`",
        "",
        "Machine: shared 2-core box (timings are pessimistic). 640x480, one ray per pixel.",
        "",
        "| camera | frames | median time (s) | max time (s) | target | truth checks |",
        "|---|---|---|---|---|---|",
    ]
    for cam in CAMERAS:
        sel = [i for i, r in enumerate(rows) if r["camera"] == cam]
        t = times[sel]
        verdict = "PASS" if t.max() < TARGET_SECONDS else "FAIL"
        passed = sum(ok[i] for i in sel)
        lines.append(
            f"| {cam} | {len(sel)} | {np.median(t):.3f} | {t.max():.3f} | {verdict} "
            f"| {passed}/{len(sel)} |"
        )
    lines += [
        "",
        f"Target: every frame under {TARGET_SECONDS:.0f} s. Truth checks: the influence point",
        "projects inside the image, the feature is what the camera sees there, and the exact",
        "depth at that pixel is within 2 mm of the point's depth.",
        "",
        "## Per frame",
        "",
        "| task | variation | camera | time (s) | depth err (mm) | incidence (deg) "
        "| feature px | feature px with depth |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['task']} | {r['variation']} | {r['camera']} | {r['seconds']:.3f} "
            f"| {r['depth_err_mm']:.2f} | {r['incidence_deg']:.1f} | {r['feature_px']} "
            f"| {100 * r['feature_valid']:.0f} % |"
        )
    lines += ["", "Contact sheets: `scenes_fixed.png`, `scenes_wrist.png`.", ""]
    (args.out / "scenes.md").write_text("\n".join(lines))
    print("\n".join(lines[:12]))
    return 0 if all(ok) and times.max() < TARGET_SECONDS else 1


if __name__ == "__main__":
    sys.exit(main())
