"""The paper's point-mass simulation, draw for draw (influence-protocol.md).

One run per seed: ``np.random.RandomState(seed)`` -- the same stream as numpy's legacy
global generator after ``np.random.seed(seed)`` -- serves, in order:

1. each influence point, one scalar ``uniform(-5, 5)`` per axis (points in turn);
2. the initial velocity, ``uniform(-0.5, 0.5, D)``;
3. per integration step: ``uniform(0, 1)`` = u, then ``normal(0, sigma, D)`` = n (drawn
   even when sigma = 0).

With x0 = 0, d = p - x, r = |d|, the force at x is a = m d/r + m n with m = u r, and the
state advances by semi-implicit Euler, v <- v + a dt, x <- x + v dt, to T positions.

Sequential runs, two simulators:

* :func:`simulate_sequential_2d` -- the authors' public sequential script
  (``simulation/test_sequential.py`` of github.com/iqr-lab/tref-6), draw for draw: 2-D,
  two fixed points (2, 3) and (7, -2), a force of magnitude u = uniform(0, 1) along the
  unit direction to the point plus *additive* Gaussian noise normal(0, sigma, 2) (not
  proportional to the force), the velocity carried across the switch. The script hard-codes
  the switch at T // 2; here it is at the step int(f T) for the split f, in the same
  place of the loop.
* :func:`simulate` with ``switch_fractions`` -- the project's 3-D variant of the protocol:
  the same draws as a single-point run with the points drawn first; the force at sample k
  is toward point j for ``switches[j-1] <= k < switches[j]``.

The run keeps its generator, in its state right after the simulation's draws, so a fitter
can continue the stream as the reference code does.

``force_law`` varies the magnitude law for robustness checks (same draws, same noise
model): ``"distance"`` is the protocol's m = u r; ``"constant"`` is m = u * FORCE_SCALE,
unrelated to distance; ``"inverse"`` is m = u * FORCE_SCALE^2 / max(r, 0.5), growing as
the point nears.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import CubicSpline

AUTHORS_SEQUENTIAL_POINTS = ((2.0, 3.0), (7.0, -2.0))
DIRECTION_EPS = 1e-8  # the authors' script: direction = d / (|d| + 1e-8)
POINT_BOX = (-5.0, 5.0)
VELOCITY_BOX = (-0.5, 0.5)
PROTOCOL_STEPS = 100
PROTOCOL_DT = 0.1
FORCE_LAWS = ("distance", "constant", "inverse")
FORCE_SCALE = 3.0


@dataclass(frozen=True)
class PointMassRun:
    """One simulated trajectory and its ground truth.

    Attributes
    ----------
    positions : ndarray, shape (T, D)
    times : ndarray, shape (T,)
        ``dt * arange(T)`` seconds.
    points : ndarray, shape (K, D)
        The true influence points, in the order they act.
    switches : tuple of int
        Sample index at which each later point takes over (empty for one point).
    forces : ndarray, shape (T - 1, D)
        The force applied at positions[k], k = 0 ... T-2 (never shown to an estimator).
    magnitudes : ndarray, shape (T - 1,)
        The noise-free force magnitude m at each of those samples (u r for the protocol,
        u for the authors' sequential script): the scale the direction noise is relative
        to (the Cramer-Rao bounds use it).
    noise : float
        sigma, the noise fraction.
    seed : int
    rng : np.random.RandomState
        The generator, right after the simulation's draws.
    """

    positions: np.ndarray
    times: np.ndarray
    points: np.ndarray
    switches: tuple[int, ...]
    forces: np.ndarray
    magnitudes: np.ndarray
    noise: float
    seed: int
    rng: np.random.RandomState = field(repr=False, compare=False)

    @property
    def point(self) -> np.ndarray:
        """The first (for single-point runs, the only) influence point."""
        return self.points[0]

    @property
    def dt(self) -> float:
        """Integration step in seconds."""
        return float(self.times[1] - self.times[0])

    def protocol_accelerations(self) -> np.ndarray:
        """``np.gradient(np.gradient(x, dt), dt)``: what the published tables were computed on."""
        return np.gradient(np.gradient(self.positions, self.dt, axis=0), self.dt, axis=0)

    def generator(self) -> np.random.RandomState:
        """A copy of the generator as the simulation left it (each fitter gets its own)."""
        copy = np.random.RandomState()
        copy.set_state(self.rng.get_state())
        return copy

    def segment_of(self, index: int) -> int:
        """Which point acts at sample ``index``."""
        return int(np.searchsorted(np.asarray(self.switches), index, side="right"))


def switch_indices(fractions: tuple[float, ...] | list[float], steps: int) -> tuple[int, ...]:
    """Sample indices of the switches at the given fractions of the trajectory (e.g. 0.3 -> 30)."""
    idx = tuple(int(round(f * steps)) for f in fractions)
    if any(not 0 < i < steps - 1 for i in idx) or list(idx) != sorted(set(idx)):
        raise ValueError(f"switch fractions {fractions} must be increasing and inside (0, 1)")
    return idx


def simulate(
    seed: int,
    noise: float,
    *,
    dim: int = 3,
    steps: int = PROTOCOL_STEPS,
    dt: float = PROTOCOL_DT,
    switch_fractions: tuple[float, ...] = (),
    force_law: str = "distance",
) -> PointMassRun:
    """Simulate one protocol run.

    Parameters
    ----------
    seed : int
        Seeds ``np.random.RandomState``, which serves every draw of the run.
    noise : float
        sigma (0.3 for "30 % noise").
    dim : {2, 3}
    steps : int
        Number of positions T (the protocol: 100).
    dt : float
        Integration step (the protocol: 0.1 s).
    switch_fractions : tuple of float
        Empty for one influence point; (0.3,) for the 30/70 sequential run, and so on.
    force_law : {"distance", "constant", "inverse"}
        Magnitude law (module docstring); "distance" is the protocol.

    Returns
    -------
    PointMassRun
    """
    if dim not in (2, 3):
        raise ValueError(f"dim must be 2 or 3, got {dim}")
    if noise < 0:
        raise ValueError(f"noise must be >= 0, got {noise}")
    if steps < 3:
        raise ValueError(f"steps must be >= 3, got {steps}")
    if force_law not in FORCE_LAWS:
        raise ValueError(f"force_law must be one of {FORCE_LAWS}, got {force_law!r}")
    switches = switch_indices(switch_fractions, steps) if switch_fractions else ()
    rng = np.random.RandomState(seed)
    points = np.array(
        [[rng.uniform(*POINT_BOX) for _ in range(dim)] for _ in range(len(switches) + 1)]
    )
    v = rng.uniform(*VELOCITY_BOX, dim)
    x = np.zeros((steps, dim))
    forces = np.zeros((steps - 1, dim))
    magnitudes = np.zeros(steps - 1)
    target = 0
    for k in range(steps - 1):
        while target < len(switches) and k >= switches[target]:
            target += 1
        d = points[target] - x[k]
        r = np.linalg.norm(d)
        u = rng.uniform(0, 1)
        n = rng.normal(0, noise, dim)
        m = magnitudes[k] = _magnitude(force_law, u, r)
        forces[k] = m * d / r + m * n
        v = v + forces[k] * dt
        x[k + 1] = x[k] + v * dt
    return PointMassRun(
        positions=x,
        times=dt * np.arange(steps),
        points=points,
        switches=switches,
        forces=forces,
        magnitudes=magnitudes,
        noise=float(noise),
        seed=int(seed),
        rng=rng,
    )


def simulate_sequential_2d(
    seed: int,
    noise: float,
    switch_fraction: float = 0.5,
    *,
    points: tuple[tuple[float, float], ...] = AUTHORS_SEQUENTIAL_POINTS,
    steps: int = PROTOCOL_STEPS,
    dt: float = PROTOCOL_DT,
) -> PointMassRun:
    """The authors' sequential simulator (their public ``test_sequential.py``), draw for draw.

    ``np.random.RandomState(seed)`` (the stream of ``np.random.seed(seed)``) serves, in
    order: the initial velocity ``uniform(-0.5, 0.5, 2)``; then for each loop step
    t = 1 ... T-1, ``uniform(0, 1)`` = u and ``normal(0, noise, 2)`` = n. With x0 = 0 and
    p the first point while t < int(switch_fraction T), the second after, the force at
    x[t-1] is u (p - x) / (|p - x| + 1e-8) + n, and v <- v + a dt, x <- x + v dt.

    Parameters
    ----------
    seed : int
    noise : float
        Standard deviation of the additive force noise (0.1 for "10 %": the force itself
        has magnitude uniform(0, 1)).
    switch_fraction : float
        Share of the loop steps driven by the first point (the script: 0.5).
    points : pair of 2-D points
        The script's fixed points by default.
    steps, dt
        T = 100 positions, 0.1 s, as the script.

    Returns
    -------
    PointMassRun
        ``switches`` = (int(switch_fraction T) - 1,): the first sample whose force aims at
        the second point (the script's fitter splits one sample later, at
        int(split_ratio T)).
    """
    if noise < 0:
        raise ValueError(f"noise must be >= 0, got {noise}")
    if steps < 3:
        raise ValueError(f"steps must be >= 3, got {steps}")
    switch = int(switch_fraction * steps)
    if not 1 < switch < steps:
        raise ValueError(f"switch_fraction {switch_fraction} must leave both points steps")
    pts = np.asarray(points, dtype=float)
    if pts.shape != (2, 2):
        raise ValueError(f"points must be two 2-D points, got shape {pts.shape}")
    rng = np.random.RandomState(seed)
    v = rng.uniform(*VELOCITY_BOX, size=2)
    x = np.zeros((steps, 2))
    forces = np.zeros((steps - 1, 2))
    magnitudes = np.zeros(steps - 1)
    for t in range(1, steps):
        d = pts[0 if t < switch else 1] - x[t - 1]
        u = magnitudes[t - 1] = rng.uniform(0, 1)
        forces[t - 1] = u * d / (np.linalg.norm(d) + DIRECTION_EPS)
        forces[t - 1] += rng.normal(0, noise, size=2)
        v = v + forces[t - 1] * dt
        x[t] = x[t - 1] + v * dt
    return PointMassRun(
        positions=x,
        times=dt * np.arange(steps),
        points=pts,
        switches=(switch - 1,),
        forces=forces,
        magnitudes=magnitudes,
        noise=float(noise),
        seed=int(seed),
        rng=rng,
    )


def _magnitude(law: str, u: float, r: float) -> float:
    if law == "distance":
        return u * r
    if law == "constant":
        return u * FORCE_SCALE
    return u * FORCE_SCALE**2 / max(r, 0.5)


def observe(
    run: PointMassRun,
    rate_hz: float,
    *,
    jitter: float = 0.0,
    position_noise: float = 0.0,
    rng: np.random.Generator | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The run as a sensor would record it: irregular sample times and noisy positions.

    The simulated positions are interpolated by a cubic spline in time and sampled at
    ``rate_hz`` with each sample time displaced by ``jitter`` (a fraction of the nominal
    period, uniform in +-jitter/2), then Gaussian position noise of std
    ``position_noise`` (same units as positions) is added -- joint-encoder logging at
    40-1000 Hz, say.

    Returns
    -------
    positions : ndarray, shape (N, D)
    times : ndarray, shape (N,)
    """
    if rate_hz <= 0:
        raise ValueError(f"rate_hz must be > 0, got {rate_hz}")
    if not 0 <= jitter < 1:
        raise ValueError(f"jitter must be in [0, 1), got {jitter}")
    rng = np.random.default_rng(0) if rng is None else rng
    period = 1.0 / rate_hz
    t0, t1 = float(run.times[0]), float(run.times[-1])
    nominal = np.arange(t0, t1 + 0.5 * period, period)
    times = nominal + jitter * period * (rng.random(nominal.size) - 0.5)
    times = np.clip(times, t0, t1)
    times = np.unique(times)
    spline = CubicSpline(run.times, run.positions, axis=0)
    positions = spline(times) + position_noise * rng.standard_normal(
        (times.size, run.positions.shape[1])
    )
    return positions, times
