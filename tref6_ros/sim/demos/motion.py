"""Building blocks of a synthetic human demonstration: timed segments, speed profiles, tremor.

A demonstration is a chain of :class:`Segment` objects, each a geometric path (line, arc,
rest) of the tool with its own timing; :func:`sample_segments` evaluates the chain on one
uniform clock (the joint-state rate), so segment ends are continuous by construction.
Timing follows the minimum-jerk model of human point-to-point reaching (Flash and Hogan),
or a cruise profile (smooth ramps around a constant speed) for the strokes of a task.
Tremor is a seeded, low-pass Gaussian process; across a contact (a door handle on its arc,
a brush on a board) only a ``compliance`` fraction of it survives.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.signal import butter, sosfiltfilt
from scipy.spatial.transform import Rotation, Slerp

from tref6_ros.skill.reach import minimum_jerk

__all__ = [
    "PROFILES",
    "Samples",
    "Segment",
    "arc_path",
    "cruise",
    "ellipse_path",
    "line_path",
    "sample_segments",
    "speeds",
    "still_path",
    "tremor",
]

#: Path of a segment: phase s in [0, 1] (n,) -> positions (n, 3), orientations (n rotations).
PathFunction = Callable[[np.ndarray], tuple[np.ndarray, Rotation]]
#: Tremor projector of a segment: positions (n, 3) -> (n, 3, 3) projector on the free directions.
FreeDirections = Callable[[np.ndarray], np.ndarray]


def cruise(u: np.ndarray, ramp: float) -> np.ndarray:
    """Progress (0 -> 1) of a move that ramps up, cruises at constant speed, ramps down.

    The speed rises as a minimum-jerk step over the first ``ramp`` fraction of the time and
    falls the same way over the last, so acceleration stays continuous; ``ramp = 0.5`` has no
    constant part. ``u`` is normalised time, clipped to [0, 1].
    """
    if not 0.0 < ramp <= 0.5:
        raise ValueError(f"cruise ramp must be in (0, 0.5], got {ramp}")
    u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)

    def ramp_area(x: np.ndarray) -> np.ndarray:  # integral of minimum_jerk from 0 to x
        return x**4 * (2.5 - 3.0 * x + x**2)

    total = 1.0 - ramp
    out = (u - ramp / 2.0) / total
    head, tail = u < ramp, u > 1.0 - ramp
    out[head] = ramp * ramp_area(u[head] / ramp) / total
    out[tail] = 1.0 - ramp * ramp_area((1.0 - u[tail]) / ramp) / total
    return out


PROFILES: dict[str, Callable[[np.ndarray, float], np.ndarray]] = {
    "minimum_jerk": lambda u, ramp: minimum_jerk(u),
    "cruise": cruise,
}


@dataclass(frozen=True)
class Segment:
    """One timed piece of a demonstration.

    Attributes
    ----------
    name
        Phase label (``"reach"``, ``"close"``, ``"pull"``...).
    duration
        Seconds.
    path
        Phase (0 -> 1) to tool positions and orientations.
    profile
        ``"minimum_jerk"`` or ``"cruise"``: how the phase advances with time.
    gripper
        (start, end) of the gripper signal, 0 open to 1 closed; moved minimum-jerk.
    free
        Projector on the directions the tremor may move the tool (None: all of them).
    ramp
        Ramp fraction of the cruise profile.
    """

    name: str
    duration: float
    path: PathFunction
    profile: str = "minimum_jerk"
    gripper: tuple[float, float] = (0.0, 0.0)
    free: FreeDirections | None = None
    ramp: float = 0.2

    def __post_init__(self) -> None:
        if not np.isfinite(self.duration) or self.duration <= 0:
            raise ValueError(f"segment {self.name!r}: duration must be > 0 s, got {self.duration}")
        if self.profile not in PROFILES:
            raise ValueError(f"segment {self.name!r}: unknown profile {self.profile!r}")


def still_path(position: np.ndarray, rotation: Rotation) -> PathFunction:
    """The tool still at one pose."""
    position = np.asarray(position, dtype=float)

    def path(s: np.ndarray) -> tuple[np.ndarray, Rotation]:
        return np.tile(position, (s.size, 1)), Rotation.from_quat(
            np.tile(rotation.as_quat(), (s.size, 1)))

    return path


def line_path(start: np.ndarray, end: np.ndarray, rot_start: Rotation,
              rot_end: Rotation | None = None) -> PathFunction:
    """Straight line from ``start`` to ``end`` while the tool turns the short way (slerp)."""
    start, end = np.asarray(start, dtype=float), np.asarray(end, dtype=float)
    slerp = Slerp([0.0, 1.0], Rotation.concatenate([rot_start, rot_end or rot_start]))

    def path(s: np.ndarray) -> tuple[np.ndarray, Rotation]:
        return start + s[:, None] * (end - start), slerp(s)

    return path


def arc_path(start: np.ndarray, rotation: Rotation, centre: np.ndarray, axis: np.ndarray,
             angle: float, turn_tool: bool) -> PathFunction:
    """Circular arc: ``start`` turned by ``angle`` (rad) about the line (``centre``, ``axis``).

    With ``turn_tool`` the tool turns with the arc (a handle held on a door), else it keeps
    its orientation (an object carried upright).
    """
    start, centre = np.asarray(start, dtype=float), np.asarray(centre, dtype=float)
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    still = still_path(start, rotation)

    def path(s: np.ndarray) -> tuple[np.ndarray, Rotation]:
        turn = Rotation.from_rotvec(np.outer(s * angle, axis))
        positions = centre + turn.apply(start - centre)
        return positions, (turn * rotation) if turn_tool else still(s)[1]

    return path


def ellipse_path(centre: np.ndarray, across: np.ndarray, along: np.ndarray, loops: float,
                 rotation: Rotation) -> PathFunction:
    """``loops`` turns of the ellipse ``centre + cos(t) across + sin(t) along`` from t = 0."""
    centre, across, along = (np.asarray(v, dtype=float) for v in (centre, across, along))
    still = still_path(centre, rotation)

    def path(s: np.ndarray) -> tuple[np.ndarray, Rotation]:
        t = 2.0 * np.pi * loops * s
        positions = centre + np.outer(np.cos(t), across) + np.outer(np.sin(t), along)
        return positions, still(s)[1]

    return path


@dataclass(frozen=True)
class Samples:
    """A chain of segments evaluated on a uniform clock.

    Attributes
    ----------
    times
        (T,) s from 0.
    positions
        (T, 3) nominal tool positions (no tremor), m.
    rotations
        T nominal tool orientations.
    gripper
        (T,) 0 open to 1 closed.
    segment
        (T,) index of the segment each sample belongs to.
    free
        (T, 3, 3) projectors on the directions the tremor may move the tool.
    names
        Segment names.
    bounds
        Segment start times (len(segments) + 1), the last one the total duration.
    """

    times: np.ndarray
    positions: np.ndarray
    rotations: Rotation
    gripper: np.ndarray
    segment: np.ndarray
    free: np.ndarray
    names: list[str] = field(default_factory=list)
    bounds: np.ndarray = field(default_factory=lambda: np.zeros(1))

    def phase_slices(self) -> dict[str, slice]:
        """Sample slice of each named phase (the union of its segments, which are adjacent)."""
        out: dict[str, slice] = {}
        for name in dict.fromkeys(self.names):
            idx = np.flatnonzero(np.isin(self.segment, [i for i, n in enumerate(self.names)
                                                        if n == name]))
            if idx.size:
                out[name] = slice(int(idx[0]), int(idx[-1]) + 1)
        return out


def sample_segments(segments: list[Segment], rate: float) -> Samples:
    """Evaluate ``segments`` one after the other at ``rate`` Hz from t = 0 to their end.

    The last sample is the end of the last segment (the clock is cut there, so the total
    duration is rounded down to a whole number of samples).
    """
    if not segments:
        raise ValueError("a demonstration needs at least one segment")
    if not np.isfinite(rate) or rate <= 0:
        raise ValueError(f"rate must be > 0 Hz, got {rate}")
    bounds = np.concatenate([[0.0], np.cumsum([s.duration for s in segments])])
    n = int(np.floor(bounds[-1] * rate + 1e-9)) + 1
    times = np.arange(n) / rate
    which = np.clip(np.searchsorted(bounds, times, side="right") - 1, 0, len(segments) - 1)
    positions = np.empty((n, 3))
    quats = np.empty((n, 4))
    gripper = np.empty(n)
    free = np.tile(np.eye(3), (n, 1, 1))
    for i, seg in enumerate(segments):
        idx = np.flatnonzero(which == i)
        if idx.size == 0:
            continue
        u = (times[idx] - bounds[i]) / seg.duration
        pos, rot = seg.path(PROFILES[seg.profile](u, seg.ramp))
        positions[idx], quats[idx] = pos, rot.as_quat()
        g0, g1 = seg.gripper
        gripper[idx] = g0 + (g1 - g0) * minimum_jerk(u)
        if seg.free is not None:
            free[idx] = seg.free(pos)
    return Samples(times, positions, Rotation.from_quat(quats), gripper, which, free,
                   [s.name for s in segments], bounds)


def speeds(times: np.ndarray, positions: np.ndarray,
           rotations: Rotation) -> tuple[np.ndarray, np.ndarray]:
    """(T,) linear (m/s) and angular (rad/s) speeds of a sampled pose path (central)."""
    if times.size < 2:
        return np.zeros(times.size), np.zeros(times.size)
    linear = np.linalg.norm(np.gradient(positions, times, axis=0), axis=1)
    steps = (rotations[1:] * rotations[:-1].inv()).magnitude() / np.diff(times)
    angular = np.concatenate([[steps[0]], (steps[1:] + steps[:-1]) / 2.0, [steps[-1]]])
    return linear, angular


def tremor(n: int, rate: float, rms: float, cutoff_hz: float,
           rng: np.random.Generator) -> np.ndarray:
    """(n, 3) low-pass Gaussian tremor with ``rms`` per axis.

    White noise filtered forwards and backwards by a 4th-order Butterworth low-pass at
    ``cutoff_hz`` (zero phase), then scaled to the requested RMS.
    """
    if rms < 0 or not np.isfinite(rms):
        raise ValueError(f"tremor rms must be >= 0, got {rms}")
    if rms == 0 or n == 0:
        return np.zeros((n, 3))
    if not 0 < cutoff_hz < rate / 2:
        raise ValueError(f"tremor cutoff must be in (0, {rate / 2}) Hz, got {cutoff_hz}")
    pad = int(rate / cutoff_hz) * 4
    white = rng.standard_normal((n + 2 * pad, 3))
    sos = butter(4, cutoff_hz, fs=rate, output="sos")
    noise = sosfiltfilt(sos, white, axis=0)[pad : pad + n]
    noise *= rms / np.sqrt(np.mean(noise**2, axis=0))
    return noise
