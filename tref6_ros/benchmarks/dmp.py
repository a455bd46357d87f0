"""``tref6-bench dmp``: pose-DMP fit + rollout time and reproduction error, ours vs CartesianDMP.

Each motion is a 1000-sample, 3 s 6-DoF pose demonstration (minimum-jerk move, door arc,
zig-zag wiping from :mod:`tref6_ros.skill.synthetic`). In the same run, on the same data, it
times ``PoseDMP().fit(...).rollout()`` against movement_primitives' ``CartesianDMP``
(``imitate`` then ``open_loop``, its defaults apart from ``dt``), reports medians over the
repeats and the RMS position (mm) and orientation (deg) error of the rollout against the
demonstration, and writes ``bench/results/dmp.md`` and ``dmp.png``.
"""

from __future__ import annotations

import argparse
import os
import platform
import shlex
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from tref6_ros.benchmarks import default_out_dir
from tref6_ros.dmp import PoseDMP
from tref6_ros.skill import synthetic

MOTIONS: dict[str, Callable[..., tuple[np.ndarray, np.ndarray, np.ndarray]]] = {
    "minimum-jerk": synthetic.minimum_jerk_demo,
    "door arc": synthetic.door_arc_demo,
    "zig-zag wiping": synthetic.zigzag_demo,
}
N_SAMPLES = 1000
DURATION = 3.0


def reproduction_error(
    positions: np.ndarray, quaternions: np.ndarray, ref_p: np.ndarray, ref_q: np.ndarray
) -> tuple[float, float]:
    """RMS position error (mm) and RMS orientation error (deg) against the reference."""
    pos = float(np.sqrt(np.mean(np.sum((positions - ref_p) ** 2, axis=1)))) * 1e3
    angle = (Rotation.from_quat(quaternions) * Rotation.from_quat(ref_q).inv()).magnitude()
    return pos, float(np.degrees(np.sqrt(np.mean(angle**2))))


class Clock:
    """Wall-clock and process CPU time since construction, in s."""

    def __init__(self) -> None:
        self.wall, self.cpu = time.perf_counter(), time.process_time()

    def lap(self) -> tuple[float, float]:
        """(wall, cpu) seconds since construction."""
        return time.perf_counter() - self.wall, time.process_time() - self.cpu


def shifted_position_error(positions: np.ndarray, ref_p: np.ndarray) -> tuple[float, int]:
    """Smallest RMS position error (mm) over shifts of -1, 0, +1 samples, and that shift.

    movement_primitives' ``open_loop`` returns at time stamp ``k`` the state of step
    ``k + 1``; this measures each rollout without penalising such a one-sample offset.
    """
    best = (np.inf, 0)
    for shift in (-1, 0, 1):
        a = positions[max(0, -shift): len(positions) - max(0, shift)]
        b = ref_p[max(0, shift): len(ref_p) - max(0, -shift)]
        rms = float(np.sqrt(np.mean(np.sum((a - b) ** 2, axis=1)))) * 1e3
        best = min(best, (rms, shift))
    return best


def run_ours(times: np.ndarray, p: np.ndarray, q: np.ndarray) -> dict[str, object]:
    """One fit + rollout of :class:`PoseDMP` (defaults of ``config/dmp.yaml``)."""
    clock = Clock()
    dmp = PoseDMP().fit(times, p, q)
    fit_wall, _ = clock.lap()
    _, rp, rq = dmp.rollout()
    wall, cpu = clock.lap()
    return {"fit": fit_wall, "total": wall, "cpu": cpu, "positions": rp, "quaternions": rq}


def run_theirs(times: np.ndarray, p: np.ndarray, q: np.ndarray, n_weights: int
               ) -> dict[str, object]:
    """One ``imitate`` + ``open_loop`` of movement_primitives' CartesianDMP."""
    from movement_primitives.dmp import CartesianDMP

    dt = float(times[1] - times[0])
    y = np.hstack((p, q[:, [3, 0, 1, 2]]))  # their quaternions are w, x, y, z
    clock = Clock()
    dmp = CartesianDMP(execution_time=float(times[-1]), dt=dt, n_weights_per_dim=n_weights)
    dmp.imitate(times, y)
    fit_wall, _ = clock.lap()
    _, out = dmp.open_loop()
    wall, cpu = clock.lap()
    n = len(times)
    return {"fit": fit_wall, "total": wall, "cpu": cpu, "positions": out[:n, :3],
            "quaternions": out[:n, [4, 5, 6, 3]]}


IMPLEMENTATIONS: dict[str, Callable[..., dict[str, object]]] = {
    "ours PoseDMP (50 basis/dim)": run_ours,
    "CartesianDMP (10 weights/dim, default)": lambda *a: run_theirs(*a, n_weights=10),
    "CartesianDMP (50 weights/dim)": lambda *a: run_theirs(*a, n_weights=50),
}


def benchmark(repeats: int, reference_repeats: int, motions: list[str]
              ) -> tuple[list[dict[str, object]], dict[str, dict[str, np.ndarray]]]:
    """Rows of the result table and, per implementation, the door-arc position error (m).

    Ours runs ``repeats`` times per motion, CartesianDMP ``reference_repeats`` times (each of
    its runs takes about a hundred times longer); every cell starts with an untimed warm-up.
    """
    rows, traces = [], {}
    for motion in motions:
        times, p, q = MOTIONS[motion](n=N_SAMPLES, duration=DURATION)
        for name, run in IMPLEMENTATIONS.items():
            n_runs = repeats if name.startswith("ours") else reference_repeats
            run(times, p, q)  # warm-up: imports, caches, first-call allocations
            runs = [run(times, p, q) for _ in range(n_runs)]
            result = runs[-1]
            err_p, err_q = reproduction_error(result["positions"], result["quaternions"], p, q)
            med = {key: float(np.median([r[key] for r in runs])) for key in ("fit", "total", "cpu")}
            err_shifted, shift = shifted_position_error(result["positions"], p)
            rows.append({"motion": motion, "impl": name, "repeats": n_runs, **med,
                         "p90": float(np.percentile([r["total"] for r in runs], 90)),
                         "err_p": err_p, "err_q": err_q, "err_shifted": err_shifted,
                         "shift": shift})
            if motion == "door arc":
                traces[name] = {"times": times,
                                "error": np.linalg.norm(result["positions"] - p, axis=1)}
            print(f"  {motion:15s} {name:40s} fit+rollout {med['total'] * 1e3:8.2f} ms wall "
                  f"{med['cpu'] * 1e3:8.2f} ms CPU  pos {err_p:.4f} mm  rot {err_q:.5f} deg",
                  flush=True)
    return rows, traces


def write_markdown(path: Path, command: str, rows: list[dict[str, object]]) -> None:
    """Result table, speed-ups and the machine it ran on."""
    ours = {r["motion"]: r for r in rows if r["impl"].startswith("ours")}
    lines = [
        "# DMP benchmark: fit + rollout of a 1000-sample, 3 s pose demonstration",
        "",
        f"Command: `{command}`",
        "",
        f"Machine: {platform.machine()}, {os.cpu_count()} cores shared with other jobs, load "
        f"average {', '.join(f'{x:.2f}' for x in os.getloadavg())} at the end of the run; "
        f"Python {platform.python_version()}. All implementations ran in the same process on "
        "the same data; each cell is the median over its repeats, after one untimed warm-up "
        "call. Wall time is what a caller waits; CPU time (process time) is less sensitive to "
        "the other jobs on the machine.",
        "",
        "| motion | implementation | repeats | fit (ms) | fit + rollout (ms) | p90 (ms) | "
        "CPU (ms) | speed-up of ours (wall) | position RMS (mm) | orientation RMS (deg) | "
        "position RMS, best shift (mm) |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        speedup = r["total"] / ours[r["motion"]]["total"]
        lines.append(f"| {r['motion']} | {r['impl']} | {r['repeats']} | {r['fit'] * 1e3:.2f} | "
                     f"{r['total'] * 1e3:.2f} | {r['p90'] * 1e3:.2f} | {r['cpu'] * 1e3:.2f} | "
                     f"{speedup:.1f}x | {r['err_p']:.4f} | {r['err_q']:.5f} | "
                     f"{r['err_shifted']:.4f} ({r['shift']:+d}) |")
    lines += [
        "",
        "Speed-up of ours = that row's median fit + rollout wall time / ours on the same motion.",
        "Errors compare the rollout sample by sample with the demonstration. The last column "
        "allows a shift of one sample (in parentheses): CartesianDMP's `open_loop` returns at "
        "time stamp k the state of step k + 1, so its error is much smaller once that shift "
        "is undone; ours needs no shift.",
        "",
        "Ours: `tref6_ros.dmp.PoseDMP` with the defaults of `config/dmp.yaml` (alpha_z = 25, "
        "beta_z = 6.25, phase down to 0.01 at t = tau, 50 Gaussians per dimension), "
        "least-squares fit, rollout solved exactly for a piecewise-linear forcing term by a "
        "linear filter (no per-step Python loop). CartesianDMP: movement_primitives "
        "`CartesianDMP(execution_time=3, dt=3/999, n_weights_per_dim=...)`, `imitate` then "
        "`open_loop()` (its default Cython RK4 step, int_dt = 1 ms).",
        "",
        "![timing and door-arc reproduction error](dmp.png)",
        "",
    ]
    path.write_text("\n".join(lines), encoding="utf-8")


def write_figure(path: Path, rows: list[dict[str, object]],
                 traces: dict[str, dict[str, np.ndarray]]) -> None:
    """Two panels: median fit + rollout time per implementation, door-arc error over time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_t, ax_e) = plt.subplots(1, 2, figsize=(12, 4.5))
    motions = list(dict.fromkeys(r["motion"] for r in rows))
    impls = list(dict.fromkeys(r["impl"] for r in rows))
    width = 0.8 / len(impls)
    for i, impl in enumerate(impls):
        values = [next(r["total"] for r in rows if r["motion"] == m and r["impl"] == impl) * 1e3
                  for m in motions]
        ax_t.bar(np.arange(len(motions)) + i * width, values, width, label=impl)
    ax_t.set_xticks(np.arange(len(motions)) + width * (len(impls) - 1) / 2, motions)
    ax_t.set_yscale("log")
    ax_t.set_ylabel("median fit + rollout time (ms, log scale)")
    ax_t.set_title("Fit + rollout time, 1000-sample 6-DoF pose demo")
    ax_t.legend(fontsize=8)
    for impl, trace in traces.items():
        ax_e.semilogy(trace["times"], np.maximum(trace["error"], 1e-9) * 1e3, label=impl)
    ax_e.set_xlabel("time (s)")
    ax_e.set_ylabel("position error (mm, log scale)")
    ax_e.set_title("Door-arc reproduction error")
    ax_e.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and write ``dmp.md`` and ``dmp.png``; 0 on success."""
    argv = sys.argv[1:] if argv is None else argv
    parser = argparse.ArgumentParser(prog="tref6-bench dmp", description=__doc__)
    parser.add_argument("--repeats", type=int, default=200, help="timed repeats of ours")
    parser.add_argument("--reference-repeats", type=int, default=20,
                        help="timed repeats of CartesianDMP")
    parser.add_argument("--quick", action="store_true", help="3 repeats each (a smoke run)")
    parser.add_argument("--out", type=Path, default=None, help="output directory")
    parser.add_argument("--motions", default=",".join(MOTIONS),
                        help=f"comma-separated subset of: {', '.join(MOTIONS)}")
    args = parser.parse_args(argv)
    repeats, reference_repeats = (3, 3) if args.quick else (args.repeats, args.reference_repeats)
    if min(repeats, reference_repeats) < 1:
        parser.error("repeats must be >= 1")
    motions = [m.strip() for m in args.motions.split(",") if m.strip()]
    unknown = sorted(set(motions) - set(MOTIONS))
    if unknown or not motions:
        parser.error(f"unknown motions {unknown}; choose from {', '.join(MOTIONS)}")
    out = args.out or default_out_dir()
    out.mkdir(parents=True, exist_ok=True)
    command = shlex.join([".venv/bin/tref6-bench", "dmp", *argv])
    print(f"DMP benchmark: {repeats} repeats of ours, {reference_repeats} of CartesianDMP",
          flush=True)
    rows, traces = benchmark(repeats, reference_repeats, motions)
    write_markdown(out / "dmp.md", command, rows)
    write_figure(out / "dmp.png", rows, traces)
    print(f"wrote {out / 'dmp.md'} and {out / 'dmp.png'}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
