"""Real-like recordings: door arcs and reach-then-arc paths, as sensors deliver them.

A real recording differs from the simulator's output: white measurement noise (encoders and
forward kinematics 0.01-0.2 mm; camera, motion capture or teleoperation tracking 0.5-5 mm),
hand tremor (1-12 Hz, 0.5-3 mm), dense sampling (joint states at up to 1 kHz), rests before
and after the task and pauses in it, and jittered timestamps with the odd duplicate.
:func:`record` turns a clean, densely sampled motion into such a recording;
:func:`door_arc` and :func:`reach_then_arc` draw the clean motions (minimum-jerk timing about a
hinge axis of any direction). The influence tests and ``tref6-bench influence --robustness``
share them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

#: hinge axis families: vertical (a door), horizontal (a lid, a drawer-like flap), tilted
AXES = ("vertical", "horizontal", "tilted")
#: the clean motion is tabulated at this rate before it is recorded
CLEAN_RATE = 2000.0


@dataclass(frozen=True)
class Motion:
    """A clean motion: a function of time tabulated densely, and its truth.

    ``times`` (N,) s and ``positions`` (N, 3) m; ``point`` the true influence point (the
    hinge axis at handle height); ``switch_time`` the start of the arc (None: one phase);
    ``gripper`` (N,) closure 0 open .. 1 closed.
    """

    times: np.ndarray
    positions: np.ndarray
    point: np.ndarray
    switch_time: float | None
    gripper: np.ndarray


@dataclass(frozen=True)
class Recording:
    """What a sensor delivered: stamps (s, jittered, may repeat), noisy positions (m).

    Also the truth: the influence point, the gripper closure per sample, the first sample
    of the arc (``switch_index``, two-phase motions), the true sample instants and the rest
    before the motion (s).
    """

    times: np.ndarray
    positions: np.ndarray
    point: np.ndarray
    gripper: np.ndarray
    switch_index: int | None
    true_times: np.ndarray
    rest_before: float


def minimum_jerk(u: np.ndarray) -> np.ndarray:
    """The minimum-jerk profile 10u^3 - 15u^4 + 6u^5 on [0, 1] (clipped outside)."""
    u = np.clip(u, 0.0, 1.0)
    return u**3 * (10.0 - 15.0 * u + 6.0 * u * u)


def hinge_axis(kind: str, rng: np.random.Generator) -> np.ndarray:
    """A unit hinge axis: vertical, horizontal (random azimuth) or tilted 20-70 deg."""
    azimuth = rng.uniform(0.0, 2.0 * np.pi)
    if kind == "vertical":
        tilt = 0.0
    elif kind == "horizontal":
        tilt = np.pi / 2
    elif kind == "tilted":
        tilt = np.radians(rng.uniform(20.0, 70.0))
    else:
        raise ValueError(f"unknown hinge axis {kind!r}; choose one of {', '.join(AXES)}")
    return np.array([np.sin(tilt) * np.cos(azimuth), np.sin(tilt) * np.sin(azimuth), np.cos(tilt)])


def _frame(axis: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors spanning the plane normal to ``axis``, at a random angle."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(axis, helper)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    phi = rng.uniform(0.0, 2.0 * np.pi)
    return np.cos(phi) * e1 + np.sin(phi) * e2, -np.sin(phi) * e1 + np.cos(phi) * e2


def arc_positions(
    centre: np.ndarray, e1: np.ndarray, e2: np.ndarray, radius: float, angle: np.ndarray
) -> np.ndarray:
    """Points on the circle of ``radius`` about ``centre`` in the plane (e1, e2) at ``angle``."""
    return centre + radius * (np.cos(angle)[:, None] * e1 + np.sin(angle)[:, None] * e2)


def door_arc(
    rng: np.random.Generator,
    axis: str = "vertical",
    radius: tuple[float, float] = (0.2, 0.6),
    opening_deg: tuple[float, float] = (45.0, 120.0),
    speed: tuple[float, float] = (0.15, 0.35),
) -> Motion:
    """A handle pulled on its circle about a hinge axis, minimum-jerk timing, no rests.

    Radius and opening angle uniform in the ranges; the mean speed along the arc uniform in
    ``speed`` (m/s). The hinge point lies in the Gen3's workspace.
    """
    u = hinge_axis(axis, rng)
    e1, e2 = _frame(u, rng)
    r = rng.uniform(*radius)
    theta = np.radians(rng.uniform(*opening_deg))
    duration = r * theta / rng.uniform(*speed)
    centre = np.array([rng.uniform(0.4, 0.7), rng.uniform(-0.3, 0.3), rng.uniform(0.2, 0.6)])
    t = np.arange(0.0, duration + 0.5 / CLEAN_RATE, 1.0 / CLEAN_RATE)
    x = arc_positions(centre, e1, e2, r, theta * minimum_jerk(t / duration))
    return Motion(t, x, centre, None, np.ones(t.size))


def reach_then_arc(rng: np.random.Generator, axis: str = "vertical") -> Motion:
    """A straight reach to the handle (0.15-0.35 m, minimum jerk), a grasp pause, a door arc.

    The gripper closes at the end of the pause; ``switch_time`` is the start of the arc.
    """
    arc = door_arc(rng, axis)
    start = arc.positions[0]
    direction = rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    length = rng.uniform(0.15, 0.35)
    reach_time = length / rng.uniform(0.15, 0.3)
    pause = rng.uniform(0.2, 0.6)
    t_reach = np.arange(0.0, reach_time, 1.0 / CLEAN_RATE)
    reach = start + length * direction * (1.0 - minimum_jerk(t_reach / reach_time))[:, None]
    t_pause = np.arange(0.0, pause, 1.0 / CLEAN_RATE)
    t0 = reach_time + pause
    times = np.concatenate([t_reach, reach_time + t_pause, t0 + arc.times])
    positions = np.vstack([reach, np.repeat(start[None], t_pause.size, axis=0), arc.positions])
    gripper = np.concatenate([np.zeros(t_reach.size + t_pause.size), np.ones(arc.times.size)])
    return Motion(times, positions, arc.point, float(t0), gripper)


def demonstration_arc(positions: np.ndarray, times: np.ndarray, point: np.ndarray) -> Motion:
    """A recorded (e.g. :mod:`tref6_ros.sim.demos`) task phase as a clean motion to re-record."""
    t = np.asarray(times, dtype=float) - float(times[0])
    grid = np.arange(0.0, t[-1], 1.0 / CLEAN_RATE)
    x = CubicSpline(t, np.asarray(positions, dtype=float), axis=0)(grid)
    return Motion(grid, x, np.asarray(point, dtype=float), None, np.ones(grid.size))


def tremor_signal(
    times: np.ndarray, amplitude: float, rng: np.random.Generator, band=(1.0, 12.0)
) -> np.ndarray:
    """(N, 3) hand tremor: a sinusoid per axis of one frequency in ``band`` (Hz), random phase.

    ``amplitude`` is the peak deviation (m) of each axis; the frequency wanders by +-10 %
    over the recording, as a physiological tremor does.
    """
    freq = rng.uniform(*band)
    phase = rng.uniform(0.0, 2.0 * np.pi, size=3)
    wander = 0.1 * freq * np.sin(2.0 * np.pi * times[:, None] / max(times[-1], 1e-9) + phase)
    return amplitude * np.sin(2.0 * np.pi * (freq + wander) * times[:, None] + phase)


def record(
    motion: Motion, rng: np.random.Generator, *, rate: float = 100.0, noise: float = 0.0,
    tremor: float = 0.0, rest_before: float = 0.0, rest_after: float = 0.0,
    jitter: float = 0.2, duplicates: float = 0.005,
) -> Recording:
    """Sample ``motion`` as a sensor would.

    Parameters
    ----------
    motion : Motion
        The clean motion.
    rng : np.random.Generator
    rate : float
        Nominal sampling rate (Hz).
    noise : float
        Std (m) of white Gaussian position noise, per axis.
    tremor : float
        Peak amplitude (m) of hand tremor (:func:`tremor_signal`; 0 = none).
    rest_before, rest_after : float
        Seconds the hand rests (noise only) before and after the motion.
    jitter : float
        Std of the stamps' timing jitter, in sample intervals (the positions are taken at
        the true instants; the stamps are off), kept increasing except for duplicates.
    duplicates : float
        Fraction of samples whose stamp repeats the previous one.
    """
    duration = float(motion.times[-1]) + rest_before + rest_after
    true_t = np.arange(0.0, duration, 1.0 / rate)
    shifted = np.clip(true_t - rest_before, 0.0, motion.times[-1])
    x = CubicSpline(motion.times, motion.positions, axis=0)(shifted)
    if tremor > 0:
        x = x + tremor_signal(true_t, tremor, rng)
    x = x + rng.normal(scale=noise, size=x.shape) if noise > 0 else x
    dt = 1.0 / rate
    shift = np.clip(rng.normal(scale=jitter * dt, size=true_t.size), -0.45 * dt, 0.45 * dt)
    stamps = true_t + shift
    stamps = np.maximum.accumulate(stamps)
    repeat = np.flatnonzero(rng.random(true_t.size) < duplicates)
    repeat = repeat[repeat > 0]
    stamps[repeat] = stamps[repeat - 1]
    gripper = np.interp(shifted, motion.times, motion.gripper)
    if motion.switch_time is None:
        switch = None
    else:
        switch = int(np.searchsorted(true_t, motion.switch_time + rest_before))
    return Recording(stamps, x, motion.point, gripper, switch, true_t, rest_before)
