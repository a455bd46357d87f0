"""Input checks shared by every inference entry point: clear ``ValueError``s, never NaN."""

from __future__ import annotations

import math

import numpy as np


def check_positions(positions: object) -> np.ndarray:
    """Return ``positions`` as a float (T, D) array with D in {2, 3}, all finite.

    Raises
    ------
    ValueError
        If the array is not two-dimensional, D is not 2 or 3, it is empty, or it holds
        NaN/inf.
    """
    try:
        x = np.asarray(positions, dtype=float)
    except (TypeError, ValueError) as err:
        raise ValueError(f"positions must be a numeric (T, D) array: {err}") from None
    if x.ndim != 2:
        raise ValueError(f"positions must have shape (T, D), got shape {x.shape}")
    if x.shape[1] not in (2, 3):
        raise ValueError(f"positions must be 2-D or 3-D points (D = 2 or 3), got D = {x.shape[1]}")
    if x.shape[0] == 0:
        raise ValueError("positions is empty")
    # a finite sum is the cheap proof that every entry is finite (NaN and inf propagate)
    if not math.isfinite(float(x.sum())) and not np.isfinite(x).all():
        bad = int(np.argwhere(~np.isfinite(x))[0, 0])
        raise ValueError(f"positions contain NaN or inf (first at sample {bad})")
    return x


def check_times(times: object, n: int, strict: bool = True) -> np.ndarray:
    """Return sample times as a float (n,) strictly increasing array; None gives 0, 1, 2, ...

    ``strict=False`` lets a stamp repeat (a driver's odd duplicate, merged later); a
    decreasing stamp is refused either way.

    Raises
    ------
    ValueError
        If ``times`` has the wrong shape or length, is not finite, or is not strictly
        increasing.
    """
    if times is None:
        return np.arange(n, dtype=float)
    try:
        t = np.asarray(times, dtype=float)
    except (TypeError, ValueError) as err:
        raise ValueError(f"times must be a numeric (T,) array: {err}") from None
    if t.ndim != 1 or t.shape[0] != n:
        raise ValueError(f"times must have shape ({n},) to match positions, got shape {t.shape}")
    if not math.isfinite(float(t.sum())) and not np.isfinite(t).all():
        raise ValueError("times contain NaN or inf")
    steps = t[1:] - t[:-1]
    if not strict:
        steps = np.where(steps == 0, 1.0, steps)
    if steps.size and steps.min() <= 0:
        bad = int(np.argmax(steps <= 0))
        raise ValueError(
            f"times must be strictly increasing (times[{bad + 1}] = {t[bad + 1]!r} "
            f"<= times[{bad}] = {t[bad]!r})"
        )
    return t


def check_accelerations(accelerations: object, positions: np.ndarray) -> np.ndarray:
    """Return caller-supplied accelerations as a finite float array shaped like ``positions``."""
    try:
        a = np.asarray(accelerations, dtype=float)
    except (TypeError, ValueError) as err:
        raise ValueError(f"accelerations must be a numeric (T, D) array: {err}") from None
    if a.shape != positions.shape:
        raise ValueError(
            f"accelerations must have the shape of positions {positions.shape}, got {a.shape}"
        )
    if not np.all(np.isfinite(a)):
        raise ValueError("accelerations contain NaN or inf")
    return a


def check_min_samples(n: int, needed: int, method: str, what: str = "samples") -> None:
    """Raise a ValueError naming the method if fewer than ``needed`` samples are available."""
    if n < needed:
        raise ValueError(f"method {method!r} needs at least {needed} {what}, got {n}")


def check_has_acceleration(accel: np.ndarray, positions: np.ndarray, times: np.ndarray) -> None:
    """Raise if every acceleration is numerically zero (standing still or constant velocity).

    The yardstick is the acceleration a path would show if its steps reversed direction
    within its shortest sample interval: accelerations a billion times smaller than that
    (root-sum-square over the path, both) are rounding noise, not motion.
    """
    if positions.shape[0] > 1:
        moves = (positions[1:] - positions[:-1]).ravel()
        shortest = float((times[1:] - times[:-1]).min())
        scale = math.sqrt(float(moves.dot(moves))) / shortest**2
    else:
        scale = 0.0
    flat = accel.ravel()
    largest = math.sqrt(float(flat.dot(flat)))
    if scale == 0.0 and (positions.shape[0] > 1 or largest == 0.0):
        raise ValueError("the path has no acceleration: it stands still")
    if not largest > 1e-9 * scale:
        raise ValueError(
            "the path has no acceleration: it is a straight line at constant speed "
            "(or stands still), so it carries no direction to an influence point"
        )


def check_identifiable(directions: np.ndarray, method: str) -> None:
    """Raise if all acceleration directions are parallel, so no single point is determined.

    ``directions`` are unit vectors (n, D); the rays they define meet in a point only if
    sum_t (I - a_t a_t^T) is invertible.
    """
    d = directions.shape[1]
    check_gram(np.eye(d) * directions.shape[0] - directions.T @ directions, method)


def check_gram(gram: np.ndarray, method: str, det: float | None = None) -> None:
    """Raise if the rays' normal matrix sum_t (I - a_t a_t^T) is (numerically) singular.

    Its eigenvalues are needed only when a cheap bound cannot settle it: for a positive
    semi-definite matrix lambda_min / lambda_max >= det / trace^D (``det``: its
    determinant, if the caller has it).
    """
    trace = float(gram.trace())
    if det is None:
        det = float(np.linalg.det(gram))
    if trace > 0 and det > 1e-10 * trace ** gram.shape[0]:
        return
    eig = np.linalg.eigvalsh(gram)
    if eig[0] <= 1e-10 * max(eig[-1], 1e-300):
        raise ValueError(
            f"method {method!r}: all accelerations are parallel (e.g. a straight path), "
            "so the rays do not single out a point"
        )
