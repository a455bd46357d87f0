"""IK benchmark: warm-started Cartesian-to-joint conversion of 500-waypoint pose trajectories.

Two tool paths from the arm's home pose: a 0.12 m circle with a wobbling orientation, and a
door-handle arc (0.35 m radius around a vertical hinge, 60 deg, the tool turning with the
door). For each: waypoints per second of :func:`tref6_ros.robot.cartesian_to_joint` (median
over runs), position and orientation error of every solved waypoint checked by an independent
forward kinematics pass, then the time parameterisation and the validator on the result.
Targets (issue 3): >= 2000 waypoints/s, every waypoint within 0.5 mm and 0.1 deg.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import matplotlib
import numpy as np
from scipy.spatial.transform import Rotation
from tqdm import tqdm

from tref6_ros.robot import Gen3, cartesian_to_joint, find_violations, time_parameterize

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

TARGET_RATE = 2000.0  # waypoints / s
TARGET_POSITION = 0.5e-3  # m
TARGET_ORIENTATION = np.radians(0.1)  # rad
DEFAULT_OUT = Path(__file__).resolve().parents[2] / "bench" / "results"


def circle_path(start: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """0.12 m circle in the y-z plane through the start pose, orientation wobbling +-0.1 rad."""
    s = np.linspace(0.0, 2.0 * np.pi, n)
    pos = start[:3, 3] + 0.12 * np.column_stack([np.zeros(n), np.sin(s), 1.0 - np.cos(s)])
    wobble = Rotation.from_rotvec(0.1 * np.column_stack([np.sin(s), np.sin(2 * s), np.zeros(n)]))
    return pos, (Rotation.from_matrix(start[:3, :3]) * wobble).as_quat()


def door_path(start: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """60 deg arc of the handle (start position) around a vertical hinge 0.35 m to its side."""
    hinge = start[:3, 3] - np.array([0.0, 0.35, 0.0])
    turn = Rotation.from_rotvec(np.linspace(0.0, np.radians(-60.0), n)[:, None] * [0.0, 0.0, 1.0])
    pos = hinge + turn.apply(start[:3, 3] - hinge)
    return pos, (turn * Rotation.from_matrix(start[:3, :3])).as_quat()


def pose_errors(robot: Gen3, q: np.ndarray, pos: np.ndarray, quat: np.ndarray) -> tuple:
    """Position (m) and orientation (rad) errors of the solved rows, by an independent FK."""
    reached = robot.fk(q, "tool_frame")
    p_err = np.linalg.norm(reached[:, :3, 3] - pos, axis=1)
    r_err = (Rotation.from_matrix(reached[:, :3, :3]).inv() * Rotation.from_quat(quat)).magnitude()
    return p_err, r_err


def run_path(robot: Gen3, name: str, pos: np.ndarray, quat: np.ndarray, runs: int) -> dict:
    """Time ``runs`` conversions of one path and check the last one."""
    start = robot.named_pose("home")
    rates = []
    for _ in tqdm(range(runs), desc=f"ik {name}", leave=False):
        tic = time.perf_counter()
        q, report = cartesian_to_joint(robot, pos, quat, start)
        rates.append(len(pos) / (time.perf_counter() - tic))
    solved = ~np.isnan(q[:, 0])
    p_err, r_err = pose_errors(robot, q[solved], pos[solved], quat[solved])
    tic = time.perf_counter()
    plan = time_parameterize(q[solved], start)
    timing_s = time.perf_counter() - tic
    return {
        "name": name,
        "n": len(pos),
        "rates": np.array(rates),
        "unreachable": report.unreachable.size,
        "iterations": report.iterations,
        "p_err": p_err,
        "r_err": r_err,
        "plan": plan,
        "timing_s": timing_s,
        "violations": find_violations(plan),
        "start": start,
    }


def verdict(ok: bool) -> str:
    """PASS / FAIL cell."""
    return "PASS" if ok else "FAIL"


def write_markdown(results: list[dict], command: str, out: Path, figure: Path) -> Path:
    """Markdown table of the results, the command that made them at the top."""
    lines = [
        "# IK benchmark: warm-started Cartesian-to-joint conversion",
        "",
        f"Command: `{command}`",
        "",
        "Machine: shared 2-core box (timings are pessimistic). Errors are measured by an",
        "independent forward-kinematics pass over every solved waypoint.",
        "",
        "| path | waypoints | median wp/s (min-max) | mean IK iterations | unreachable "
        "| max pos err (mm) | max ori err (deg) | rate | accuracy |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in results:
        rate = float(np.median(r["rates"]))
        accurate = r["p_err"].max() <= TARGET_POSITION and r["r_err"].max() <= TARGET_ORIENTATION
        spread = f"{r['rates'].min():.0f}-{r['rates'].max():.0f}"
        lines.append(
            f"| {r['name']} | {r['n']} | {rate:.0f} ({spread}) "
            f"| {r['iterations'].mean():.2f} | {r['unreachable']} | {r['p_err'].max() * 1e3:.4f} "
            f"| {np.degrees(r['r_err'].max()):.4f} | {verdict(rate >= TARGET_RATE)} "
            f"| {verdict(accurate and r['unreachable'] == 0)} |"
        )
    lines += [
        "",
        f"Targets: >= {TARGET_RATE:.0f} waypoints/s, every waypoint within "
        f"{TARGET_POSITION * 1e3:.1f} mm and {np.degrees(TARGET_ORIENTATION):.1f} deg.",
        "",
        "## Time parameterisation and validation of the same joint paths",
        "",
        "| path | duration (s) | time_parameterize (ms) | validator violations |",
        "|---|---|---|---|",
    ]
    for r in results:
        viol = "none" if not r["violations"] else "; ".join(str(v) for v in r["violations"])
        lines.append(
            f"| {r['name']} | {r['plan'].duration:.2f} | {r['timing_s'] * 1e3:.1f} | {viol} |"
        )
    lines += ["", f"![errors and joint speeds]({figure.name})", ""]
    path = out / "ik.md"
    path.write_text("\n".join(lines), encoding="utf-8")
    return path


def plot(results: list[dict], out: Path) -> Path:
    """Per-waypoint errors and the joint speeds of the timed plans."""
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    for r in results:
        idx = np.arange(r["p_err"].size)
        axes[0].semilogy(idx, np.maximum(r["p_err"], 1e-12) * 1e3, label=r["name"])
        axes[1].semilogy(idx, np.maximum(np.degrees(r["r_err"]), 1e-12), label=r["name"])
    axes[0].axhline(TARGET_POSITION * 1e3, color="k", ls="--", label="target")
    axes[1].axhline(np.degrees(TARGET_ORIENTATION), color="k", ls="--", label="target")
    axes[0].set(title="Position error per waypoint", xlabel="waypoint", ylabel="error (mm)")
    axes[1].set(title="Orientation error per waypoint", xlabel="waypoint", ylabel="error (deg)")
    plan = results[0]["plan"]
    t = np.linspace(0.0, plan.duration, 2000)
    limits = Gen3().limits
    _, qd = plan.sample(t)
    for j, name in enumerate(plan.joint_names):
        axes[2].plot(t, np.abs(qd[:, j]) / limits.velocity[j], label=name)
    axes[2].axhline(0.8, color="k", ls="--", label="80 % of limit")
    axes[2].set(
        title=f"Joint speeds of the timed {results[0]['name']} plan",
        xlabel="time (s)",
        ylabel="|velocity| / limit (-)",
    )
    axes[2].set_ylim(0.0, 1.15)
    for ax in axes[:2]:
        ax.legend(fontsize=7, loc="lower right")
    axes[2].legend(fontsize=7, loc="upper center", ncol=4)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    path = out / "ik.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; exit status 1 when a target is missed."""
    argv = sys.argv[1:] if argv is None else argv
    parser = argparse.ArgumentParser(prog="tref6-bench ik", description=__doc__)
    parser.add_argument("--runs", type=int, default=5, help="timed conversions per path")
    parser.add_argument("--waypoints", type=int, default=500, help="waypoints per path")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="results directory")
    args = parser.parse_args(argv)
    command = " ".join([".venv/bin/tref6-bench", "ik", *argv])
    args.out.mkdir(parents=True, exist_ok=True)

    robot = Gen3()
    start = robot.fk(robot.named_pose("home"), "tool_frame")
    results = []
    for name, make in (("circle", circle_path), ("door arc", door_path)):
        pos, quat = make(start, args.waypoints)
        results.append(run_path(robot, name, pos, quat, args.runs))
        r = results[-1]
        print(
            f"{name}: {np.median(r['rates']):.0f} waypoints/s, "
            f"max {r['p_err'].max() * 1e3:.4f} mm, "
            f"{np.degrees(r['r_err'].max()):.4f} deg, {r['unreachable']} unreachable, "
            f"plan {r['plan'].duration:.2f} s, {len(r['violations'])} violations",
            flush=True,
        )
    figure = plot(results, args.out)
    md = write_markdown(results, command, args.out, figure)
    print(f"wrote {md} and {figure}")
    ok = all(
        np.median(r["rates"]) >= TARGET_RATE
        and r["p_err"].max() <= TARGET_POSITION
        and r["r_err"].max() <= TARGET_ORIENTATION
        and r["unreachable"] == 0
        and not r["violations"]
        for r in results
    )
    return 0 if ok else 1
