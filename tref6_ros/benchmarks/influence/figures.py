"""Figures of the influence benchmark (matplotlib, written as PNG files)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tref6_ros.benchmarks.influence.experiments import NOISE, TABLE_METHODS
from tref6_ros.benchmarks.influence.plan import Plan
from tref6_ros.benchmarks.influence.report import stats


def noise_figure(results: list[dict], path: Path) -> None:
    """MEDE against noise for every method, 3D and 2D, with the directional bound."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colours = dict(
        zip(TABLE_METHODS, plt.rcParams["axes.prop_cycle"].by_key()["color"], strict=False)
    )
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    pct = [100 * s for s in NOISE]
    for ax, dim in zip(axes, (3, 2), strict=True):
        rows = [r for r in results if r["dim"] == dim]
        for label in rows[0]["errors"]:
            means = [stats(r["errors"][label] for r in rows if r["sigma"] == s)[0] for s in NOISE]
            ax.plot(pct, means, marker="o", color=colours[label], label=label)
        crb = [np.mean([r["crb_small"] for r in rows if r["sigma"] == s]) for s in NOISE]
        ax.plot(pct, crb, "k--", label="directional CRB (small noise)")
        ax.set_yscale("symlog", linthresh=1e-2)
        ax.set_xlabel("noise σ [% of force magnitude]")
        ax.set_ylabel("MEDE [position units]")
        ax.set_title(f"{dim}D protocol: mean error over seeds")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def partial_figure(results: list[dict], plan: Plan, path: Path) -> None:
    """MEDE +- 1 std against T, one panel per noise level (linear axes, as the paper)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    lengths = np.asarray(plan.partial_lengths)
    fig, axes = plt.subplots(1, len(NOISE), figsize=(20, 4), sharey=True)
    for ax, sigma in zip(axes, NOISE, strict=True):
        rows = [r for r in results if r["sigma"] == sigma]
        for method, colour in (("paper", "#D36000"), ("tref6", "#1f77b4")):
            errors = np.array([r[method] for r in rows], dtype=float)
            valid = np.isfinite(errors).all(axis=0)
            mean, std = errors[:, valid].mean(axis=0), errors[:, valid].std(axis=0)
            ax.plot(lengths[valid], mean, color=colour, label=f"{method} (mean)")
            ax.fill_between(
                lengths[valid],
                np.maximum(mean - std, 0.0),
                mean + std,
                color=colour,
                alpha=0.2,
                label=f"{method} ±1 std",
            )
        ax.set_ylim(0.0, 6.0)
        ax.set_title(f"{int(sigma * 100)} % noise")
        ax.set_xlabel("T, samples observed")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("MEDE [position units]")
    axes[0].legend(fontsize=8)
    fig.suptitle(f"Inference from the first T samples, seeds 0-{plan.partial_seeds - 1}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)

