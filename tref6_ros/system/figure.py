"""The whole-system run in one 3D figure (matplotlib, headless).

:func:`write_figure` draws what a ``tref6-demo`` run got to: the demonstration, the inferred
and true points, the demo and new task frames, the rollout, the executed motion and the new
scene's true constraint.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from tref6_ros.plot3d import equal_axes


def write_figure(path: Path, data: dict, title: str) -> str:
    """The run in 3D (metres, base_link): demonstration, points, frames, rollout, execution.

    Returns a note listing what was drawn.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(13, 8))
    ax = fig.add_subplot(projection="3d")
    drawn = []
    points = []

    def line(key: str, label: str, **style: Any) -> None:
        if key in data and len(data[key]):
            p = np.asarray(data[key])
            ax.plot(p[:, 0], p[:, 1], p[:, 2], label=label, **style)
            points.append(p)
            drawn.append(key)

    def marker(p: np.ndarray, label: str, **style: Any) -> None:
        p = np.asarray(p, dtype=float)
        ax.scatter([p[0]], [p[1]], [p[2]], label=label, s=60, depthshade=False, **style)
        points.append(p[None])

    line("demo", "demonstration (tool point)", color="tab:blue", lw=1.5)
    line("rollout", "generalised rollout (dmp_node)", color="tab:orange", lw=1.5, ls="--")
    line("executed", "executed (FK of /joint_states)", color="tab:green", lw=2.5, alpha=0.7)
    demo_truth, scene_truth = data["demo_truth"], data["scene_truth"]
    marker(demo_truth.influence_point, "influence point, true (demo)", color="black",
           marker="+")
    if "influence" in data:
        marker(data["influence"], "influence point, inferred", color="tab:red", marker="x")
        drawn.append("influence")
    if "refined" in data:
        marker(data["refined"], "refined point (ground_node)", color="tab:purple", marker="^")
        drawn.append("refined")
    marker(scene_truth.influence_point, "influence point, true (new scene)", color="grey",
           marker="P")
    _draw_constraint(ax, scene_truth, data["task"], points)
    colours = ("tab:red", "tab:green", "tab:blue")
    for key, name, length, width in (("demo_frame", "demo frame", 0.08, 2.5),
                                     ("task_frame", "new task frame", 0.06, 1.2)):
        frame = data.get(key)
        if frame is None:
            continue
        for i, axis_name in enumerate("xyz"):
            v = frame.rotation[:, i] * length
            ax.quiver(*frame.origin, *v, color=colours[i], lw=width,
                      label=f"{name} {axis_name} ({length * 100:.0f} cm)")
        points.append(frame.origin[None])
        drawn.append(key)
    equal_axes(ax, np.vstack(points), frame="base_link")
    ax.set_title(title, fontsize=10)
    ax.legend(loc="upper left", fontsize=8, bbox_to_anchor=(1.05, 1.0))
    fig.subplots_adjust(left=0.0, right=0.72, top=0.93, bottom=0.04)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return "drew " + ", ".join(drawn)


def _draw_constraint(ax: Any, truth: Any, task: str, points: list) -> None:
    """The new scene's constraint: the hinge arc, the rod axis, or the board's outline."""
    c = truth.constraint
    if task == "door":
        handle = truth.interaction_point - c.point
        h0 = handle @ c.vector
        v0 = handle - h0 * c.vector
        w = np.cross(c.vector, v0)
        a = np.radians(np.linspace(0, 90, 50))[:, None]
        arc = c.point + h0 * c.vector + np.cos(a) * v0 + np.sin(a) * w
        ax.plot(*arc.T, color="grey", lw=1, label="true arc of the new handle")
        axis = c.point + np.outer([-0.15, 0.15], c.vector)
        ax.plot(*axis.T, color="grey", lw=1, ls="-.", label="true hinge axis (new scene)")
        points.append(arc)
    elif task == "peg":
        axis = c.point + np.outer([-0.2, 0.05], c.vector)
        ax.plot(*axis.T, color="grey", lw=3, label="true rod (new scene)")
        points.append(axis)
    else:
        n = c.vector
        u = np.cross(n, [0.0, 1.0, 0.0]) if abs(n[1]) < 0.9 else np.cross(n, [1.0, 0.0, 0.0])
        u /= np.linalg.norm(u)
        v = np.cross(n, u)
        corners = np.array([c.point + 0.1 * (a * u + b * v)
                            for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1), (-1, -1))])
        ax.plot(*corners.T, color="grey", lw=1, label="true board plane (new scene, 20 cm)")
        points.append(corners)
