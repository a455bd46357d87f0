"""3D figures of the task benchmark: the demonstration and a few generalised motions.

One PNG per task: the demonstration's tool path in the demonstration scene, then up to three
variations with the planned motion (the Cartesian rollout and the task phase the criterion
judged, through forward kinematics), each with the scene's truth: influence point,
interaction point and constraint (rod or hinge axis, board plane).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np

from tref6_ros.pipeline.chain import Learnt
from tref6_ros.plot3d import equal_axes
from tref6_ros.sim.scenes import SceneTruth, make_scene
from tref6_ros.skill.reading import task_phase

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

#: Half-length of the drawn axis and half-side of the drawn plane patch (m).
CONSTRAINT_HALF_M = 0.12
#: Variations drawn beside the demonstration.
PANELS = 3


def scene_truth(task: str, variation: str, seed: int, layout: str = "variation") -> SceneTruth:
    """Ground truth of a scene (rendered tiny: the truth does not depend on the resolution)."""
    return make_scene(task, variation, seed=seed, noise=False, resolution=(32, 24),
                      layout=layout).truth


def pick_panels(records: list, count: int = PANELS) -> list:
    """Records worth drawing: a success, a missed task, another failure, then others spread
    over the variations (those with a motion first).
    """
    with_motion = [r for r in records if r.outcome is not None and r.outcome.motion is not None]
    chosen = []
    for wanted in (lambda r: r.ok, lambda r: r.reason == "task missed", lambda r: not r.ok):
        hit = next((r for r in with_motion if wanted(r) and r not in chosen), None)
        if hit is not None:
            chosen.append(hit)
    rest = [r for r in dict.fromkeys(with_motion + records) if r not in chosen]
    if rest and len(chosen) < count:  # the others spread over the variations' order
        picks = np.linspace(0, len(rest) - 1, min(count - len(chosen), len(rest)))
        chosen += [rest[i] for i in dict.fromkeys(np.rint(picks).astype(int).tolist())]
    return chosen[:count]


def _constraint(ax, truth: SceneTruth) -> np.ndarray:
    c, centre = truth.constraint, truth.influence_point
    if c.kind == "axis":
        pts = centre + np.outer([-1.0, 1.0], c.vector) * CONSTRAINT_HALF_M
        label = "constraint axis (truth)"
    else:
        u = np.cross(c.vector, [1.0, 0.0, 0.0] if abs(c.vector[0]) < 0.9 else [0.0, 1.0, 0.0])
        u /= np.linalg.norm(u)
        v = np.cross(c.vector, u)
        corners = [(-1, -1), (1, -1), (1, 1), (-1, 1), (-1, -1)]
        pts = np.array([centre + CONSTRAINT_HALF_M * (a * u + b * v) for a, b in corners])
        label = "constraint plane (truth)"
    ax.plot(*pts.T, color="tab:gray", lw=2.0, ls="--", label=label)
    return pts


def _truth_points(ax, truth: SceneTruth) -> np.ndarray:
    p, q = truth.influence_point, truth.interaction_point
    ax.scatter(*p, color="magenta", s=50, marker="o", label="influence point (truth)")
    ax.scatter(*q, color="tab:cyan", s=50, marker="s", label="interaction point (truth)")
    return np.vstack([p, q, _constraint(ax, truth)])


def _demo_panel(ax, learnt: Learnt) -> None:
    demo = learnt.recording.demonstration
    phase = task_phase(demo.gripper)
    ax.plot(*demo.positions.T, color="tab:blue", lw=1.0, label="tool path")
    ax.plot(*demo.positions[phase].T, color="tab:blue", lw=3.0, label="task phase")
    ax.scatter(*learnt.influence_point, color="tab:orange", s=60, marker="x",
               label="influence point (inferred)")
    pts = _truth_points(ax, learnt.scene.truth)
    equal_axes(ax, np.vstack([demo.positions, pts, learnt.influence_point]), margin=1.05)
    ax.set_title("demonstration (demo scene)", fontsize=9)


def _variation_panel(ax, task: str, record, layout: str) -> None:
    truth = scene_truth(task, record.variation, record.seed, layout)
    pts = [_truth_points(ax, truth)]
    out = record.outcome
    if out is not None and out.motion is not None:
        planned = out.motion.trajectory.positions
        ax.plot(*planned.T, color="tab:green", lw=1.0, label="planned tool path")
        pts.append(planned)
        if out.tool_poses is not None and len(out.tool_poses):
            judged = out.tool_poses[:, :3, 3]
            ax.plot(*judged.T, color="tab:green", lw=3.0, label="judged task phase (FK)")
            pts.append(judged)
    verdict = "success" if record.ok else f"failed: {record.reason}"
    equal_axes(ax, np.vstack(pts), margin=1.05)
    ax.set_title(f"{record.variation} (seed {record.seed})\n{verdict}", fontsize=9)


def task_figure(task: str, learnt: Learnt | None, records: list, row: str, path: Path,
                layout: str = "variation") -> Path:
    """Draw the demonstration and up to :data:`PANELS` of ``records`` (one row's runs).

    ``layout`` is the scene layout the row ran in (``"demo"`` for the baseline's peg and
    wiping scenes), for the truth drawn beside each motion.
    """
    panels = pick_panels(records)
    n = len(panels) + (learnt is not None)
    fig = plt.figure(figsize=(4.6 * n, 5.0))
    axes = [fig.add_subplot(1, n, i + 1, projection="3d") for i in range(n)]
    if learnt is not None:
        _demo_panel(axes[0], learnt)
    for ax, record in zip(axes[n - len(panels):], panels, strict=True):
        _variation_panel(ax, task, record, layout)
    handles = {}
    for ax in axes:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(lab, h)
    fig.legend(list(handles.values()), list(handles), loc="lower center", ncol=4, fontsize=8)
    fig.suptitle(f"{task}: demonstration and generalised motions (row '{row}', base_link)")
    fig.tight_layout(rect=(0.0, 0.08, 1.0, 0.95))
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
