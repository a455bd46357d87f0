"""``tref6-bench influence --robustness``: the defaults on real-like recordings.

Motions (:mod:`tref6_ros.sim.recordings`): door arcs about a vertical, horizontal or tilted
hinge (radius 0.2-0.6 m, 45-120 deg, minimum-jerk timing), the door arcs of the project's
own demonstrations (:mod:`tref6_ros.sim.demos`, task phase, re-recorded) and two-phase
reach-then-arc recordings (fitted on the gripper-closed phase, as infer_node does; the
switch also found by ``detect_switches``). Conditions: white noise 0-5 mm, sampling at
30 / 100 / 1000 Hz, rests of 0-1 s before and after, timestamp jitter with duplicates on
every draw; hand tremor (1-12 Hz, 0.5-3 mm) on a second grid at 100 Hz. Seeds 0-49 are the
tuning set (every default of :mod:`tref6_ros.influence.measurement` was chosen on them),
seeds 1000-1049 the held-out set. Every estimate is the documented call
``infer_influence_point(positions, times, parameterization="arc_length")``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tref6_ros.influence import detect_switches, infer_influence_point
from tref6_ros.sim import recordings as rec

MOTIONS = ("door, vertical hinge", "door, horizontal hinge", "door, tilted hinge",
           "demonstration door arcs", "reach then arc")
NOISE_MM = (0.0, 0.05, 0.2, 0.5, 1.0, 2.0, 5.0)
RATES = (30.0, 100.0, 1000.0)
TREMOR_RATE = 100.0
# the tremor grid's white-noise levels (one per target row, and none)
TREMOR_NOISE_MM = (0.0, 0.5, 2.0, 5.0)
SETS = {"tuning": 0, "held-out": 1000}
# rows of the targets: (largest noise in mm, mean and worst error in mm)
TARGETS = ((0.5, 3.0, 10.0), (2.0, 10.0, 30.0), (5.0, 25.0, 60.0))
DEMO_SEEDS = {"tuning": (0, 1, 2, 3, 4), "held-out": (5, 6, 7, 8, 9)}
SWITCH_NOISE_MM = 0.5

_DEMOS: dict[int, rec.Motion] = {}


def demo_motion(seed: int) -> rec.Motion:
    """The task phase of the door demonstration of ``seed`` as a clean motion (cached)."""
    if seed not in _DEMOS:
        from tref6_ros.benchmarks.influence.demonstrations import demo_truth
        from tref6_ros.sim.demos import make_demo
        from tref6_ros.skill.reading import read

        recording = make_demo("door", "demo", seed, camera="fixed")
        phase = read(recording.demonstration).task_phase
        demo = recording.demonstration
        _DEMOS[seed] = rec.demonstration_arc(
            demo.positions[phase], demo.times[phase], demo_truth(recording)
        )
    return _DEMOS[seed]


def load_demos(task: int) -> tuple[int, rec.Motion]:
    """Worker: one demonstration's motion (they take seconds each: built in parallel)."""
    return task, demo_motion(task)


def motion_of(kind: str, draw: int, rng: np.random.Generator, subset: str) -> rec.Motion:
    """The clean motion of one draw."""
    if kind.startswith("door,"):
        return rec.door_arc(rng, kind.split()[1])
    if kind == "demonstration door arcs":
        seeds = DEMO_SEEDS[subset]
        return demo_motion(seeds[draw % len(seeds)])
    return rec.reach_then_arc(rng, rec.AXES[draw % 3])


def circle_covariance(positions: np.ndarray, point: np.ndarray, noise: float) -> np.ndarray:
    """Cramer-Rao covariance (m^2) of the hinge point from noisy samples of its circle.

    As :mod:`tref6_ros.influence.crb` does for directions: the Fisher information from
    each sample's distance to the circle's sphere and to its plane (std ``noise`` each,
    the model :func:`~tref6_ros.influence.orbit.fit_orbit` fits), the radius and the
    plane's two tilts (the hinge's direction: unknown to the estimator) profiled out.
    Any unbiased estimator using only these samples has at least this covariance.
    """
    if noise <= 0 or positions.shape[0] < 4:
        return np.zeros((3, 3))
    normal = np.linalg.svd(positions - positions.mean(axis=0), full_matrices=False)[2][-1]
    e1, e2 = np.linalg.svd(np.eye(3) - np.outer(normal, normal))[0][:, :2].T
    d = positions - point
    d -= np.outer(d @ normal, normal)
    u = d / np.linalg.norm(d, axis=1, keepdims=True)
    k = u.shape[0]
    # gradients in (p, r, tilt_1, tilt_2): radial (-u, -1, 0, 0); axial (-n, 0, d.e1, d.e2)
    radial = np.hstack([-u, -np.ones((k, 1)), np.zeros((k, 2))])
    axial = np.hstack([-np.tile(normal, (k, 1)), np.zeros((k, 1)), (d @ e1)[:, None],
                       (d @ e2)[:, None]])
    jac = np.vstack([radial, axial])
    try:
        return np.linalg.inv(jac.T @ jac / noise**2)[:3, :3]
    except np.linalg.LinAlgError:
        return np.full((3, 3), np.inf)


def circle_bound(positions: np.ndarray, point: np.ndarray, noise: float) -> float:
    """RMSE bound (m) on the hinge point: sqrt(trace) of :func:`circle_covariance`."""
    return float(np.sqrt(max(np.trace(circle_covariance(positions, point, noise)), 0.0)))


def efficient_worst(covariances: list[np.ndarray], replicas: int = 2000) -> float:
    """Median over ``replicas`` of the worst error (m) of an efficient estimator on a cell.

    Each draw's error drawn from N(0, its Cramer-Rao covariance), the largest over the
    cell's draws taken; its median is what the best unbiased estimator's worst error is
    on a cell like this one (a fixed generator: the same number on every run).
    """
    covariances = [c for c in covariances if np.all(np.isfinite(c))]
    if not covariances or not any(np.trace(c) > 0 for c in covariances):
        return 0.0
    gen = np.random.default_rng(0)
    errors = np.stack([
        np.linalg.norm(gen.standard_normal((replicas, 3)) @ _root(c).T, axis=1)
        for c in covariances
    ], axis=1)
    return float(np.median(errors.max(axis=1)))


def _root(cov: np.ndarray) -> np.ndarray:
    """A square root of a covariance (eigen-decomposition: singular ones too)."""
    values, vectors = np.linalg.eigh(cov)
    return vectors * np.sqrt(np.clip(values, 0.0, None))


def robustness_task(task: tuple) -> dict:
    """One draw: record, infer with the defaults, compare with the truth (errors in mm)."""
    kind, noise_mm, rate, tremor, subset, draw = task
    seed = SETS[subset] + draw
    rng = np.random.default_rng([seed, int(noise_mm * 1000), int(rate), int(tremor)])
    motion = motion_of(kind, draw, rng, subset)
    amplitude = rng.uniform(0.5e-3, 3e-3) if tremor else 0.0
    recording = rec.record(
        motion, rng, rate=rate, noise=noise_mm * 1e-3, tremor=amplitude,
        rest_before=rng.uniform(0.0, 1.0), rest_after=rng.uniform(0.0, 1.0),
    )
    out = {"kind": kind, "noise": noise_mm, "rate": rate, "tremor": tremor, "subset": subset,
           "draw": draw, "samples": int(recording.times.size)}
    x, t = recording.positions, recording.times
    if recording.switch_index is not None:
        closed = recording.gripper >= 0.5
        phase = np.flatnonzero(closed)
        x, t = x[phase[0] : phase[-1] + 1], t[phase[0] : phase[-1] + 1]
    cov = circle_covariance(_fitted_truth(motion, recording), motion.point, noise_mm * 1e-3)
    out["bound"] = 1e3 * float(np.sqrt(max(np.trace(cov), 0.0)))
    out["bound_covariance"] = (1e6 * cov).tolist()
    try:
        est = infer_influence_point(x, t, parameterization="arc_length")
    except ValueError as exc:
        out.update(error=float("nan"), refused=str(exc), flagged=False, uncertainty=float("nan"))
    else:
        out.update(error=1e3 * float(np.linalg.norm(est.point - recording.point)), refused="",
                   flagged=bool(est.flagged), uncertainty=1e3 * float(est.uncertainty),
                   noise_measured=1e3 * float(est.noise_level), scale=float(est.scale))
    if recording.switch_index is not None and noise_mm == SWITCH_NOISE_MM and not tremor:
        out["switch"] = _switch_error(recording)
    return out


def _fitted_truth(motion: rec.Motion, recording: rec.Recording) -> np.ndarray:
    """The clean positions at the recording's instants where it is on the arc.

    Every instant of the fitted part (the gripper-closed phase of a two-phase motion),
    rests included: a hand resting at the arc's ends, holding the handle, is on the
    circle, and the estimator fits such rests too.
    """
    local = np.clip(recording.true_times - recording.rest_before, 0.0, motion.times[-1])
    on_arc = np.interp(local, motion.times, motion.gripper) >= 0.5
    local = local[on_arc]
    return np.stack([np.interp(local, motion.times, motion.positions[:, k]) for k in range(3)],
                    axis=1)


def _switch_error(recording: rec.Recording) -> float:
    """|detected - true switch| as a fraction of the duration (nan if none is found)."""
    try:
        found = detect_switches(recording.positions, recording.times,
                                parameterization="arc_length", max_switches=1)
    except ValueError:
        return float("nan")
    if not found:
        return float("nan")
    duration = float(recording.times[-1] - recording.times[0])
    miss = float(recording.times[found[0]] - recording.times[recording.switch_index])
    return abs(miss) / duration


def tasks(draws: int, subsets: tuple[str, ...] = tuple(SETS)) -> list[tuple]:
    """Every (motion, noise, rate, tremor, subset, draw) of the benchmark."""
    out = []
    for subset in subsets:
        for kind in MOTIONS:
            for noise in NOISE_MM:
                for rate in RATES:
                    out += [(kind, noise, rate, False, subset, d) for d in range(draws)]
                if noise in TREMOR_NOISE_MM:
                    out += [(kind, noise, TREMOR_RATE, True, subset, d) for d in range(draws)]
    return out


def write_figure(results: list[dict], path: Path) -> None:
    """Mean and worst error against white noise, one panel per motion type.

    Held-out seeds (tuning seeds when only those were run); green: the target means.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    subset = "held-out" if any(r["subset"] == "held-out" for r in results) else "tuning"
    fig, grid = plt.subplots(2, 3, figsize=(15, 8.5), sharey=True)
    axes = grid.ravel()
    x = [max(n, 0.02) for n in NOISE_MM]
    for ax, kind in zip(axes, MOTIONS, strict=False):
        for rate in RATES:
            rows = [_cell(results, kind, n, rate, False, subset) for n in NOISE_MM]
            line = ax.plot(x, [r["mean"] for r in rows], marker="o", label=f"{rate:g} Hz, mean")
            ax.plot(x, [r["worst"] for r in rows], ls=":", color=line[0].get_color(),
                    label=f"{rate:g} Hz, worst")
        rows = [_cell(results, kind, n, TREMOR_RATE, True, subset) for n in TREMOR_NOISE_MM]
        ax.plot([max(n, 0.02) for n in TREMOR_NOISE_MM], [r["mean"] for r in rows], marker="s",
                color="k", label="100 Hz + tremor, mean")
        bound = [_cell(results, kind, n, 30.0, False, subset)["bound"] for n in NOISE_MM]
        ax.plot(x, [b if b > 0 else np.nan for b in bound], "k--", label="bound, 30 Hz (mean)")
        for noise, mean, _ in TARGETS:
            ax.hlines([mean], 0.02, noise, colors="g", lw=2, alpha=0.6)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("white position noise [mm] (0 plotted at 0.02)")
        ax.set_ylabel(f"error |p_hat - p| [mm], {subset} seeds")
        ax.set_title(kind, fontsize=10)
        ax.grid(alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    axes[-1].axis("off")
    axes[-1].legend(handles + [plt.Line2D([], [], color="g", lw=2, alpha=0.6)],
                    labels + ["target mean (per noise row)"], loc="center", fontsize=9)
    fig.suptitle("Influence point on real-like recordings: infer_influence_point(x, t, "
                 "parameterization='arc_length'), defaults", fontsize=12)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _cell(results, kind, noise, rate, tremor, subset) -> dict:
    rows = [r for r in results if r["kind"] == kind and r["noise"] == noise
            and r["rate"] == rate and r["tremor"] == tremor and r["subset"] == subset]
    err = np.array([r["error"] for r in rows], dtype=float)
    ok = err[np.isfinite(err)]
    trusted = np.array([r["error"] for r in rows if not r["flagged"]], dtype=float)
    trusted = trusted[np.isfinite(trusted)]
    return {
        "unflagged": float(trusted.max()) if trusted.size else float("nan"),
        "n": len(rows),
        "mean": float(ok.mean()) if ok.size else float("nan"),
        "worst": float(ok.max()) if ok.size else float("nan"),
        "refused": int(np.sum(~np.isfinite(err))),
        "flagged": int(sum(r["flagged"] for r in rows)),
        "bound": float(np.mean([r["bound"] for r in rows])) if rows else float("nan"),
        "efficient_worst": 1e3 * efficient_worst(
            [1e-6 * np.asarray(r["bound_covariance"]) for r in rows]),
        "uncertainty": float(np.nanmean([r["uncertainty"] for r in rows])) if ok.size else
        float("nan"),
    }


def _target(noise: float) -> tuple[float, float] | None:
    for limit, mean, worst in TARGETS:
        if noise <= limit:
            return mean, worst
    return None


def _verdict(cell: dict, noise: float, use_bound: bool = True) -> str:
    """"met", or "**missed**"; "missed, bound X" where no efficient estimator meets it.

    The bound: the cell's mean ``bound`` above the target mean, or the worst error an
    efficient estimator has on the cell's draws (:func:`efficient_worst`, X mm) above the
    target worst (``use_bound``: white noise only, the bound knows no tremor).
    """
    target = _target(noise)
    if target is None:
        return ""
    met = cell["mean"] <= target[0] and cell["worst"] <= target[1] and cell["refused"] == 0
    if met or not use_bound:
        return "met" if met else "**missed**"
    if cell["efficient_worst"] > target[1]:
        return f"missed, bound {cell['efficient_worst']:.0f} > {target[1]:g}"
    if cell["bound"] > target[0]:
        return f"missed, bound {cell['bound']:.1f} > {target[0]:g}"
    return "**missed**"


def markdown(results: list[dict], command: str, draws: int) -> str:
    """robustness.md: per subset, motion and condition the mean / worst error and the verdict."""
    lines = [
        "# Influence inference on real-like recordings",
        "",
        f"Command: `{command}`",
        "",
        __doc__.split("\n\n", 1)[1].strip().replace("\n", " "),
        "",
        f"{draws} draws per cell. Errors |p_hat - p| in mm: mean / worst over the cell's "
        "draws that returned a point; `refused` counts the recordings refused with a "
        "ValueError (mostly rest, too short), `flagged` the estimates returned with "
        "`flagged=True` (uncertainty above max_uncertainty = 2 cm, or the orbit fit and the "
        "directional estimate disagreeing by more; they count in the errors), `worst unfl.` "
        "the worst error of the unflagged ones. "
        "`unc.` is the mean reported uncertainty (mm). `bound` is the mean over the draws of "
        "a Cramer-Rao bound (RMS, mm) on the hinge point from the clean arc at the "
        "recording's instants on it (moving, and resting at the arc's ends holding the "
        "handle), noise known, radius and hinge direction unknown (`circle_covariance`): no "
        "unbiased estimator using these samples does better on average. `eff. worst` is "
        "the worst error over the cell's draws of an efficient estimator (each draw's error "
        "from N(0, its bound's covariance); median over 2000 replicas, `efficient_worst`): "
        "a cell whose target an efficient estimator misses says `missed, bound X > target`. "
        "Targets (held-out): <= 0.5 mm noise "
        "mean <= 3 / worst <= 10; 2 mm 10 / 30; 5 mm 25 / 60 (1 mm: the 2 mm row). The "
        "targets are for white noise; the tremor rows (100 Hz, tremor of 0.5-3 mm at 1-12 Hz "
        "on top of the white noise) are judged against the same row for information.",
        "",
    ]
    for subset in [s for s in ("held-out", "tuning") if any(r["subset"] == s for r in results)]:
        lines += [f"## {subset.capitalize()} seeds", ""]
        lines += ["| motion | noise (mm) | rate (Hz) | tremor | mean | worst | refused | "
                  "flagged | worst unfl. | unc. | bound | eff. worst | target |",
                  "|---" * 13 + "|"]
        for kind in MOTIONS:
            for noise in NOISE_MM:
                conditions = [(r, False) for r in RATES]
                if noise in TREMOR_NOISE_MM:
                    conditions.append((TREMOR_RATE, True))
                for rate, tremor in conditions:
                    c = _cell(results, kind, noise, rate, tremor, subset)
                    verdict = _verdict(c, noise, use_bound=not tremor)
                    verdict = f"({verdict}, informative)" if tremor and verdict else verdict
                    lines.append(
                        f"| {kind} | {noise:g} | {rate:g} | {'on' if tremor else 'off'} | "
                        f"{c['mean']:.2f} | {c['worst']:.2f} | {c['refused']} | {c['flagged']} | "
                        f"{c['unflagged']:.2f} | "
                        f"{c['uncertainty']:.1f} | {c['bound']:.2f} | "
                        f"{c['efficient_worst']:.1f} | {verdict} |"
                    )
        lines.append("")
    lines += _switch_lines(results)
    return "\n".join(lines) + "\n"


def _switch_lines(results: list[dict]) -> list[str]:
    lines = ["## detect_switches on reach-then-arc recordings", "",
             f"White noise {SWITCH_NOISE_MM} mm, rests, jitter; `detect_switches(positions, "
             "times, parameterization='arc_length', max_switches=1)` on the whole recording; "
             "error |t_found - t_switch| / duration (target <= 5 %).", "",
             "| seeds | rate (Hz) | draws | within 5 % | median | worst |", "|---" * 6 + "|"]
    for subset in ("held-out", "tuning"):
        for rate in RATES:
            vals = np.array([r["switch"] for r in results if "switch" in r
                             and r["subset"] == subset and r["rate"] == rate], dtype=float)
            if not vals.size:
                continue
            within = int(np.sum(vals <= 0.05))
            lines.append(f"| {subset} | {rate:g} | {vals.size} | {within} | "
                         f"{100 * np.nanmedian(vals):.1f} % | {100 * np.nanmax(vals):.1f} % |")
    return [*lines, ""]
