"""Time parameterisation of joint waypoints for the joint_trajectory_controller.

The trajectory is a piecewise cubic through the current joint state (at rest, t = 0) and the
waypoints, with zero velocity at both ends: the C2 cubic spline, or, when that spline would
overshoot a position limit between waypoints, the monotone (PCHIP) cubic, which never leaves
the range of its waypoints. Given positions and velocities, the controller interpolates each
segment with the cubic Hermite polynomial of its end points, which is that same piecewise
cubic: the peaks computed here are the peaks the arm is commanded.

Segment durations start from the fastest allowed by the velocity limits (or from the caller's
times, never compressed). Then, round after round, the neighbourhood (in time) of every segment
whose exact peak velocity or acceleration exceeds the limits is stretched, by the square root
of the excess, so the path speed stays smooth. If rounds run out, a final uniform stretch,
which scales every velocity by 1/s and every acceleration by 1/s^2, guarantees the limits.
The result respects the limits exactly but is not time-optimal.
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicHermiteSpline, CubicSpline, PchipInterpolator, PPoly

from tref6_ros.robot.config import load_robot_config
from tref6_ros.robot.limits import JointLimits, default_limits
from tref6_ros.robot.trajectory import JointTrajectoryPlan

_LOCAL_ROUNDS = 100
_MARGIN = 1.0 + 1e-6


def _segment_peaks(spline: PPoly, h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Peak |velocity| and |acceleration| of every segment and joint, (nseg, n) each."""
    c0, c1, c2 = spline.c[0], spline.c[1], spline.c[2]
    span = h[:, None]
    v_end = 3 * c0 * span**2 + 2 * c1 * span + c2
    with np.errstate(divide="ignore", invalid="ignore"):
        x_star = -c1 / (3 * c0)
        v_star = c2 - c1**2 / (3 * c0)
    inside = np.isfinite(x_star) & (x_star > 0) & (x_star < span)
    v_peak = np.maximum(
        np.maximum(np.abs(c2), np.abs(v_end)), np.where(inside, np.abs(v_star), 0.0)
    )
    a_peak = np.maximum(np.abs(2 * c1), np.abs(6 * c0 * span + 2 * c1))
    return v_peak, a_peak


def _segment_position_range(spline: PPoly, h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lowest and highest position reached inside every segment, (nseg, n) each."""
    c0, c1, c2, c3 = spline.c
    span = h[:, None]
    lo = np.minimum(c3, c0 * span**3 + c1 * span**2 + c2 * span + c3)
    hi = np.maximum(c3, c0 * span**3 + c1 * span**2 + c2 * span + c3)
    with np.errstate(divide="ignore", invalid="ignore"):
        root = np.sqrt(np.maximum(c1**2 - 3 * c0 * c2, 0.0))
        linear = np.abs(c0) < 1e-12
        candidates = [
            np.where(linear, -c2 / (2 * c1), (-c1 + root) / (3 * c0)),
            np.where(linear, np.nan, (-c1 - root) / (3 * c0)),
        ]
    for x in candidates:
        ok = np.isfinite(x) & (x > 0) & (x < span)
        value = ((c0 * x + c1) * x + c2) * x + c3
        lo = np.where(ok, np.minimum(lo, value), lo)
        hi = np.where(ok, np.maximum(hi, value), hi)
    return lo, hi


def _initial_durations(
    deltas: np.ndarray, v_allowed: np.ndarray, min_segment: float, times: object, n: int
) -> np.ndarray:
    h = np.maximum(np.max(np.abs(deltas) / v_allowed, axis=1), min_segment)
    if times is None:
        return h
    t = np.asarray(times, dtype=float)
    if t.shape != (n,) or not np.all(np.isfinite(t)):
        raise ValueError(f"times: expected {n} finite values, got shape {t.shape}")
    desired = np.diff(np.concatenate([[0.0], t]))
    if np.any(desired < 0):
        raise ValueError(
            f"times: must start at >= 0 and not decrease (index {int(np.argmin(desired))})"
        )
    return np.maximum(h, desired)


def _smooth_in_time(factor: np.ndarray, h: np.ndarray, window: float) -> np.ndarray:
    """Windowed maximum, then windowed mean, of per-segment factors over +-window seconds.

    Stretching single segments of a dense path makes the durations jagged, and a jagged
    duration profile is itself a source of acceleration; stretching whole neighbourhoods keeps
    the path speed smooth in time.
    """
    mid = np.cumsum(h) - h / 2
    lo = np.searchsorted(mid, mid - window, side="left")
    hi = np.searchsorted(mid, mid + window, side="right")
    padded = np.append(factor, -np.inf)  # lets reduceat take hi == len(factor)
    peak = np.maximum.reduceat(padded, np.ravel(np.column_stack([lo, hi])))[::2]
    sums = np.concatenate([[0.0], np.cumsum(peak)])
    return (sums[hi] - sums[lo]) / (hi - lo)


def _spline(h: np.ndarray, knots_q: np.ndarray, monotone: bool) -> PPoly:
    """Piecewise cubic through the knots with segment durations ``h``, at rest at both ends.

    ``monotone=False``: the C2 cubic spline. ``monotone=True``: PCHIP slopes (zero at local
    extrema, so no overshoot), with the end slopes set to zero, which keeps it monotone.
    """
    t = np.concatenate([[0.0], np.cumsum(h)])
    if not monotone:
        return CubicSpline(t, knots_q, bc_type="clamped")
    slopes = PchipInterpolator(t, knots_q).derivative()(t)
    slopes[[0, -1]] = 0.0
    return CubicHermiteSpline(t, knots_q, slopes)


def _stretch(
    knots_q: np.ndarray,
    h: np.ndarray,
    v_allowed: np.ndarray,
    a_allowed: np.ndarray,
    window: float,
    monotone: bool,
) -> tuple[np.ndarray, PPoly]:
    """Segment durations (from ``h`` up) whose piecewise cubic stays inside the limits."""
    for _ in range(_LOCAL_ROUNDS):
        ratio = _ratios(_spline(h, knots_q, monotone), h, v_allowed, a_allowed)
        if np.max(ratio) <= 1.0:
            break
        h = h * np.sqrt(_smooth_in_time(np.maximum(ratio, 1.0), h, window)) * _MARGIN
    worst = float(np.max(_ratios(_spline(h, knots_q, monotone), h, v_allowed, a_allowed)))
    if worst > 1.0:
        h = h * worst * _MARGIN
    return h, _spline(h, knots_q, monotone)


def _leaves_limits(spline: PPoly, h: np.ndarray, limits: JointLimits) -> tuple[int, int] | None:
    """(segment, joint) of the first place the piecewise cubic leaves the position limits."""
    lo, hi = _segment_position_range(spline, h)
    bad = np.argwhere((lo < limits.lower - 1e-9) | (hi > limits.upper + 1e-9))
    return (int(bad[0][0]), int(bad[0][1])) if bad.size else None


def _ratios(
    spline: PPoly, h: np.ndarray, v_allowed: np.ndarray, a_allowed: np.ndarray
) -> np.ndarray:
    v_peak, a_peak = _segment_peaks(spline, h)
    return np.max(np.maximum(v_peak / v_allowed, np.sqrt(a_peak / a_allowed)), axis=1)


def _check_settings(
    fraction: float, accel: np.ndarray, max_duration: float, min_segment: float, n: int
) -> None:
    if not 0.0 < fraction <= 1.0:
        raise ValueError(f"velocity_fraction must be in (0, 1], got {fraction}")
    if accel.shape != (n,) or not np.all(np.isfinite(accel)) or np.any(accel <= 0):
        raise ValueError(f"acceleration_limit must be positive (scalar or {n} values), got {accel}")
    if not (max_duration > 0 and min_segment > 0):
        raise ValueError(
            f"max_duration and min_segment must be positive, got {max_duration}, {min_segment}"
        )


def time_parameterize(
    q_waypoints: object,
    q_current: object,
    *,
    times: object = None,
    limits: JointLimits | None = None,
    velocity_fraction: float | None = None,
    acceleration_limit: float | object | None = None,
    max_duration: float | None = None,
    min_segment: float | None = None,
    window: float | None = None,
) -> JointTrajectoryPlan:
    """Timed, velocity-filled joint trajectory from ``q_current`` through ``q_waypoints``.

    Parameters
    ----------
    q_waypoints : array_like (N, 7)
        Joint waypoints (rad), model joint order; continuous joints are unwrapped here.
    q_current : array_like (7,)
        Measured joint state (rad) the controller will start from, at rest.
    times : array_like (N,), optional
        Desired time from start of each waypoint (s); segments are only ever stretched.
    limits : JointLimits, optional
        Default: the default Gen3 model's.
    velocity_fraction : float, optional
        Every segment peaks below this fraction of the velocity limits (default 0.8, config).
    acceleration_limit : float or array_like (7,), optional
        Peak joint acceleration (rad/s^2), default from config.
    max_duration : float, optional
        Longest acceptable duration (s); longer after stretching is an error.
    min_segment : float, optional
        Shortest time between consecutive points (s), so the first point is at t > 0.
    window : float, optional
        Half-width (s) of the neighbourhood stretched together around a segment over a limit.

    Returns
    -------
    JointTrajectoryPlan
        Points = the (unwrapped) waypoints, velocities from the spline (last exactly zero),
        ``start_positions = q_current``. Call ``.validated()`` before sending.

    Raises
    ------
    ValueError
        On NaN, wrong shapes, states outside the position limits, or a trajectory that needs
        more than ``max_duration``.
    """
    cfg = load_robot_config().timing
    limits = default_limits() if limits is None else limits
    fraction = cfg.velocity_fraction if velocity_fraction is None else float(velocity_fraction)
    accel = cfg.acceleration_limit if acceleration_limit is None else acceleration_limit
    accel = np.broadcast_to(np.asarray(accel, dtype=float), (limits.n,)).copy()
    max_duration = cfg.max_duration if max_duration is None else float(max_duration)
    min_segment = cfg.min_segment if min_segment is None else float(min_segment)
    window = cfg.smoothing_window if window is None else float(window)
    _check_settings(fraction, accel, max_duration, min_segment, limits.n)

    start = limits.require_within(q_current, "start state q_current")
    if start.ndim != 1:
        raise ValueError(f"q_current: expected shape ({limits.n},), got {start.shape}")
    waypoints = limits.require_within(q_waypoints, "q_waypoints")
    if waypoints.ndim != 2 or waypoints.shape[0] == 0:
        raise ValueError(
            f"q_waypoints: expected shape (N, {limits.n}) with N >= 1, got {waypoints.shape}"
        )
    path = limits.unwrap(waypoints, reference=start)
    knots_q = np.vstack([start, path])
    v_allowed = fraction * limits.velocity

    h0 = _initial_durations(np.diff(knots_q, axis=0), v_allowed, min_segment, times, len(path))
    h, spline = _stretch(knots_q, h0, v_allowed, accel, window, monotone=False)
    if _leaves_limits(spline, h, limits) is not None:
        h, spline = _stretch(knots_q, h0, v_allowed, accel, window, monotone=True)
        bad = _leaves_limits(spline, h, limits)
        if bad is not None:  # only round-off can get here: PCHIP stays within its waypoints
            seg, j = bad
            raise ValueError(
                f"interpolation leaves the limits of {limits.names[j]} at segment {seg}"
            )
    total = float(np.sum(h))
    if total > max_duration:
        raise ValueError(
            f"trajectory needs {total:.2f} s to stay within {fraction:.0%} of the joint velocity "
            f"limits and {accel.max():.3g} rad/s^2, more than max_duration = {max_duration:.2f} s"
        )
    knots_t = spline.x
    velocities = spline(knots_t[1:], 1)
    velocities[-1] = 0.0
    return JointTrajectoryPlan(
        joint_names=limits.names,
        positions=path,
        velocities=velocities,
        times=knots_t[1:],
        start_positions=start,
    )
