"""Algorithm 1 of the paper: finite-difference Adam ascent on a score, with its constants.

Every constant is the published one (influence-protocol.md). The optimiser draws its
random numbers (the start's jitter and the kicks) from ``rng``, which is anything with
numpy's ``normal`` / ``uniform`` methods: a ``np.random.RandomState`` continuing the
simulator's stream reproduces the reference draw order; the ``np.random`` module itself is
numpy's legacy global generator.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

LEARNING_RATE = 0.05
BETA1 = 0.9
BETA2 = 0.999
ADAM_EPS = 1e-8
STEPS = 200
KICK_EVERY = 40
KICK_STD = 0.05
TOL = 1e-5
PATIENCE = 30
FD_STEP = 1e-4
TOP_K = 5
INIT_STD = 0.1
RANDOM_INIT_BOX = (-5.0, 5.0)

BatchScore = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class AdamResult:
    """Final iterate of :func:`adam_ascent`, its score, and the whole path."""

    point: np.ndarray
    score: float
    path: np.ndarray
    stopped_early: bool


def top_k_mean(x: np.ndarray, a: np.ndarray, k: int = TOP_K) -> np.ndarray:
    """Mean position of the k samples with the largest |a_t| (Algorithm 1, line 1)."""
    norms = np.linalg.norm(a, axis=1)
    top = np.argsort(norms)[-k:]
    return np.mean(x[top], axis=0)


def top_k_start(x: np.ndarray, a: np.ndarray, rng, k: int = TOP_K) -> np.ndarray:
    """The top-k mean plus N(0, 0.1^2) per axis (Algorithm 1, line 2)."""
    return top_k_mean(x, a, k) + rng.normal(0, INIT_STD, size=x.shape[1])


def random_start(dim: int, rng, box: tuple[float, float] = RANDOM_INIT_BOX) -> np.ndarray:
    """A uniform draw in box^D: the "random initialisation" baseline."""
    return rng.uniform(box[0], box[1], size=dim)


def adam_ascent(
    score: BatchScore,
    x: np.ndarray,
    a: np.ndarray,
    start: np.ndarray,
    rng,
    steps: int = STEPS,
) -> AdamResult:
    """Maximise ``score`` from ``start`` as Algorithm 1 does.

    Central finite-difference gradient (step 1e-4), Adam (lr 0.05, betas 0.9 / 0.999,
    eps 1e-8) for 200 steps (``steps``: the authors' sequential script allows 2000), a
    kick p += N(0, 0.05^2) per axis every 40 steps, stop once the score has not improved
    by more than 1e-5 for 30 consecutive steps; the last iterate is returned. The score at
    p and at its 2D finite-difference neighbours are evaluated in one batched call.
    """
    dim = start.shape[0]
    offsets = FD_STEP * np.eye(dim)
    p = np.array(start, dtype=float)
    m = np.zeros_like(p)
    v = np.zeros_like(p)
    path = [p.copy()]
    best = -np.inf
    stall = 0
    values = score(np.concatenate([p + offsets, p - offsets]), x, a)
    current = None
    stopped = False
    for t in range(1, steps + 1):
        grad = (values[:dim] - values[dim:]) / (2 * FD_STEP)
        m = BETA1 * m + (1 - BETA1) * grad
        v = BETA2 * v + (1 - BETA2) * (grad**2)
        m_hat = m / (1 - BETA1**t)
        v_hat = v / (1 - BETA2**t)
        p += LEARNING_RATE * m_hat / (np.sqrt(v_hat) + ADAM_EPS)
        if t % KICK_EVERY == 0:
            p += rng.normal(0, KICK_STD, size=p.shape)
        path.append(p.copy())
        batch = score(np.concatenate([p[None, :], p + offsets, p - offsets]), x, a)
        current, values = batch[0], batch[1:]
        if current > best + TOL:
            best = current
            stall = 0
        else:
            stall += 1
        if stall >= PATIENCE:
            stopped = True
            break
    if current is None:
        current = score(p[None, :], x, a)[0]
    return AdamResult(point=p, score=float(current), path=np.array(path), stopped_early=stopped)
