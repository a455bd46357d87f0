"""Segmented inference: one influence point per segment, with known or detected switches.

``infer_segments`` is the paper's sequential experiment: accelerations are computed on the
whole path (so the samples next to a switch keep their exact values) and each segment's
samples are fitted on their own. With ``parameterization="arc_length"`` each segment is
resampled and differentiated on its own instead, as the authors treat the phases of a
real demonstration.

``detect_switches`` goes beyond the paper: it finds 0 ... ``max_switches`` switches by
dynamic programming over segment costs, the cost of a segment being minus its maximised
directional ``tref6`` log-likelihood (its own point and noise scale), with a BIC penalty
for every switch: ``penalty`` * (D + 2) / 2 * log(n), counting the new point, its noise
scale and the switch position. For each number of switches the best cuts are found on a
grid of every ``stride``-th sample, refined to the single sample, and the penalised totals
are compared after refinement (a switch between grid points would otherwise look like
two).
"""

from __future__ import annotations

import numpy as np

from tref6_ros.influence.defaults import DETECT_SWITCHES, METHOD, PARAMETERIZATION
from tref6_ros.influence.directional import fit_directional
from tref6_ros.influence.estimate import InfluenceEstimate
from tref6_ros.influence.inference import (
    fit_samples,
    infer_influence_point,
    make_rng,
    path_accelerations,
    prepare_path,
    split_options,
)
from tref6_ros.influence.magnitude import MagnitudeTerm
from tref6_ros.influence.methods import METHODS
from tref6_ros.influence.validation import check_identifiable, check_positions


def _check_switches(switches, n: int) -> list[int]:
    out = [int(s) for s in switches]
    if out != sorted(set(out)) or any(not 0 < s < n for s in out):
        raise ValueError(
            f"switches must be strictly increasing sample indices inside (0, {n}), got {switches}"
        )
    return out


def infer_segments(
    positions,
    times=None,
    switches=(),
    *,
    method: str = METHOD,
    parameterization: str = PARAMETERIZATION,
    seed=0,
    **options,
) -> list[InfluenceEstimate]:
    """Fit one influence point per segment between switches.

    Parameters
    ----------
    positions, times, method, parameterization, seed, **options
        As for :func:`infer_influence_point`.
    switches : sequence of int
        Sample indices at which a new segment starts (e.g. where the gripper closes, or
        the output of :func:`detect_switches`); sample k belongs to segment j when
        switches[j-1] <= k < switches[j].

    Returns
    -------
    list of InfluenceEstimate
        One per segment, in order; their ``sample_indices`` index the whole path.
    """
    x_in = check_positions(positions)
    cuts = _check_switches(switches, x_in.shape[0])
    rng = make_rng(seed) if METHODS[method].uses_rng else None
    if parameterization == "arc_length":
        bounds = [0, *cuts, x_in.shape[0]]
        t_in = None if times is None else np.asarray(times, dtype=float)
        out = []
        for lo, hi in zip(bounds[:-1], bounds[1:], strict=True):
            seg_t = None if t_in is None else t_in[lo:hi]
            out.append(
                infer_influence_point(
                    x_in[lo:hi],
                    seg_t,
                    method=method,
                    parameterization="arc_length",
                    seed=rng,
                    **options,
                )
            )
        return out
    deriv, params = split_options(method, options, parameterization)
    path = prepare_path(x_in, times, parameterization, deriv)
    x, t = path.x, path.t
    indices, accel = path_accelerations(path, deriv, parameterization)
    segment = np.searchsorted(np.asarray(cuts, dtype=int), indices, side="right")
    out = []
    for j in range(len(cuts) + 1):
        mine = segment == j
        if not np.any(mine):
            raise ValueError(f"segment {j} between the switches has no acceleration samples")
        out.append(fit_samples(method, x, t, indices[mine], accel[mine], rng, params))
    return out


def detect_switches(
    positions,
    times=None,
    *,
    max_switches: int = DETECT_SWITCHES["max_switches"],
    min_segment: int = DETECT_SWITCHES["min_segment"],
    penalty: float = DETECT_SWITCHES["penalty"],
    stride: int = DETECT_SWITCHES["stride"],
    parameterization: str = PARAMETERIZATION,
    **options,
) -> list[int]:
    """Find where the influence point changes, choosing how many switches (0 ... max).

    Parameters
    ----------
    positions, times, parameterization
        As for :func:`infer_influence_point` (``tref6`` differentiation options apply).
    max_switches : int
        Most switches considered (0 ... 3 in the benchmark).
    min_segment : int
        Fewest acceleration samples in a segment.
    penalty : float
        Multiplier of the BIC penalty per switch; larger finds fewer switches.
    stride : int
        Grid of the first search, in samples (refined to 1 afterwards).

    Returns
    -------
    list of int
        Sample indices (into ``positions``) at which new segments start, increasing (empty:
        one point). With ``parameterization="arc_length"`` the search runs on the measured,
        resampled path (:func:`~tref6_ros.influence.inference.prepare_path`) and each cut
        is mapped back to the input sample at its arc length -- or, when a dropped pause
        lies within one differentiation window of it, to where the motion resumes after
        the pause (a phase changes where the hand stops to grasp or let go).
    """
    if max_switches < 0 or min_segment < 3 or stride < 1 or penalty < 0:
        raise ValueError(
            "need max_switches >= 0, min_segment >= 3, stride >= 1 and penalty >= 0, got "
            f"{max_switches}, {min_segment}, {stride}, {penalty}"
        )
    # the segment costs' magnitude model, from the config: directional, since a magnitude law
    # may change across phases
    deriv, params = split_options(
        "tref6", {"magnitude": DETECT_SWITCHES["magnitude"], **options}, parameterization
    )
    path = prepare_path(positions, times, parameterization, deriv)
    x = path.x
    indices, accel = path_accelerations(path, deriv, parameterization)
    norms = np.linalg.norm(accel, axis=1)
    keep = norms > params["min_accel_ratio"] * norms.max() if norms.size else norms > 0
    xs, ys, idx = x[indices[keep]], accel[keep] / norms[keep, None], indices[keep]
    n = xs.shape[0]
    if n < 2:
        raise ValueError(f"detect_switches needs at least 2 samples with acceleration, got {n}")
    check_identifiable(ys, "detect_switches")
    log_mag = np.log(norms[keep]) if params["magnitude"] == "power_law" else None
    costs = _SegmentCosts(xs, ys, log_mag, params)
    per_switch = penalty * 0.5 * (xs.shape[1] + 2) * np.log(n)

    grid = sorted(set(range(0, n, stride)) | {n})
    best_score, best_cuts = costs(0, n), []
    for k, grid_cuts, _ in _grid_partitions(costs, grid, max_switches, min_segment):
        cuts = _refine(costs, grid_cuts, n, min_segment, stride)
        score = _total(costs, cuts, n) + k * per_switch
        if score < best_score:
            best_score, best_cuts = score, cuts
    if path.measure is None:
        return [int(idx[c]) for c in best_cuts]
    return [_input_switch(path, idx[c]) for c in best_cuts]


def _input_switch(path, cut: int) -> int:
    """The input sample of a switch found at resampled sample ``cut`` (arc length).

    A phase changes where the hand pauses (to grasp, to let go): when a dropped pause lies
    within one differentiation window of the cut -- the resolution of the curvature the
    cut was found on -- the switch is where the motion resumes after it; otherwise the input
    sample at the cut's arc length.
    """
    if path.pauses.shape[0]:
        near = np.abs(path.pauses[:, 0] - path.t[cut])
        best = int(np.argmin(near))
        if near[best] <= path.window:
            return int(path.pauses[best, 1])
    return int(path.source[cut])


class _SegmentCosts:
    """Minus the maximised tref6 log-likelihood of samples [i, j), memoised."""

    def __init__(self, xs: np.ndarray, ys: np.ndarray, log_mag, params: dict):
        self.xs, self.ys, self.params = xs, ys, params
        self.log_mag = log_mag
        self.cache: dict[tuple[int, int], float] = {}

    def __call__(self, i: int, j: int) -> float:
        key = (i, j)
        if key not in self.cache:
            self.cache[key] = self._cost(i, j)
        return self.cache[key]

    def _cost(self, i: int, j: int) -> float:
        xs, ys, p = self.xs[i:j], self.ys[i:j], self.params
        gram = np.eye(xs.shape[1]) * xs.shape[0] - ys.T @ ys
        eig = np.linalg.eigvalsh(gram)
        if eig[0] <= 1e-10 * max(eig[-1], 1e-300):
            return np.inf
        fit = fit_directional(
            xs,
            ys,
            core_radius=p["core_radius"],
            core_radius_ratio=p["core_radius_ratio"],
            kappa_bounds=(p["kappa_min"], p["kappa_max"]),
            max_iter=int(p["max_iter"]),
            tol=float(p["tol"]),
            magnitude=None if self.log_mag is None else MagnitudeTerm(self.log_mag[i:j]),
            prior_scale=p["prior_scale"],
            scan=p["scan"] is True,  # only when asked: most candidate segments mix two points
        )
        return -fit.mean_log_likelihood * xs.shape[0]


def _total(costs: _SegmentCosts, cuts: list[int], n: int) -> float:
    bounds = [0, *cuts, n]
    return float(sum(costs(a, b) for a, b in zip(bounds[:-1], bounds[1:], strict=True)))


def _grid_partitions(costs, grid: list[int], max_k: int, min_segment: int):
    """For k = 1 ... max_k, the best k cuts on the grid and their total cost (one DP)."""
    m = len(grid)
    best = np.full((max_k + 1, m), np.inf)
    back = np.zeros((max_k + 1, m), dtype=int)
    for b in range(1, m):
        if grid[b] >= min_segment:
            best[0, b] = costs(0, grid[b])
    for level in range(1, max_k + 1):
        for b in range(1, m):
            for a in range(1, b):
                if grid[b] - grid[a] < min_segment or not np.isfinite(best[level - 1, a]):
                    continue
                value = best[level - 1, a] + costs(grid[a], grid[b])
                if value < best[level, b]:
                    best[level, b], back[level, b] = value, a
        if not np.isfinite(best[level, m - 1]):
            break
        cuts, b = [], m - 1
        for lev in range(level, 0, -1):
            b = back[lev, b]
            cuts.append(grid[b])
        yield level, sorted(cuts), float(best[level, m - 1])


def _refine(costs, cuts: list[int], n: int, min_segment: int, stride: int) -> list[int]:
    """Move each cut to the best single sample within +-stride, the others held fixed."""
    cuts = list(cuts)
    for i in range(len(cuts)):
        lo = (cuts[i - 1] if i else 0) + min_segment
        hi = (cuts[i + 1] if i + 1 < len(cuts) else n) - min_segment
        left = cuts[i - 1] if i else 0
        right = cuts[i + 1] if i + 1 < len(cuts) else n
        options = range(max(lo, cuts[i] - stride), min(hi, cuts[i] + stride) + 1)
        cuts[i] = min(options, key=lambda c, a=left, b=right: costs(a, c) + costs(c, b))
    return cuts
