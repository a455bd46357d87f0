"""Success judged by physics: a run's sequence of task states against the task's truth.

- **door** (:func:`judge_door`): the hinge angle reaches ``min_angle_deg`` (60 deg);
- **peg** (:func:`judge_peg`): the released object comes to rest on the rod: its centre within
  the rod's radius plus ``tolerance`` of the rod's axis, below the rod's top, moving slower
  than ``rest_speed`` over the last ``rest_window`` seconds, no longer held;
- **wiping** (:func:`judge_wiping`): the felt's normal force on the board within
  ``force_range`` (1-20 N) over ``force_fraction`` (90 %) of the stroke (from its first to
  its last contact with the board), and ``swept_fraction`` (80 %) of the stain's area under
  the felt while it pressed with at least the range's lower force (:func:`swept_fraction`).

Every judge takes the run's task states in time order, ``released_at`` (s: when the gripper
let go; the slip check needs it) and ``thresholds`` (entries that replace
``config/task_physics.yaml``'s ``judges``, e.g. ``{"door": {"min_angle_deg": 45}}``), and
returns an :class:`Outcome`; a failed run names one of :data:`FAILURES`. From the task's side
(:func:`classify_failure`) two are decidable: ``collision`` (anything but the task's own parts
and the environment touches a fixed part: cabinet, rod, board) and ``slip`` (the held object
loses its holder before the release). ``perception``, ``unreachable`` and ``controller`` are
the robot side's to attribute; a run that fails without any of these is ``not_achieved``.
A collision fails a run even when the task's criterion is met.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from matplotlib.path import Path
from scipy.spatial.transform import Rotation

from tref6_ros.sim.physics.environment import PREFIX as ENV_PREFIX
from tref6_ros.sim.physics.fragment import TaskState
from tref6_ros.sim.physics.tasks.base import TaskTruth, load_physics
from tref6_ros.sim.physics.tasks.door import DoorTruth
from tref6_ros.sim.physics.tasks.peg import PegTruth
from tref6_ros.sim.physics.tasks.wiping import WipingTruth

__all__ = ["FAILURES", "Outcome", "classify_failure", "judge", "judge_door", "judge_peg",
           "judge_wiping", "swept_fraction"]

#: Failure categories; every failed run is attributed to one.
FAILURES = ("collision", "slip", "perception", "unreachable", "controller", "not_achieved")


@dataclass(frozen=True)
class Outcome:
    """A judged run: success, why, the failure category (None on success) and the measures."""

    success: bool
    reason: str
    failure: str | None = None
    measures: dict[str, float] = field(default_factory=dict)


def _thresholds(overrides: dict | None) -> dict:
    judges = load_physics()["judges"]
    return {**judges, **(overrides or {})}


def _foreign(name: str, truth: TaskTruth) -> bool:
    """Whether a geom belongs to neither the task nor the environment (the arm, the gripper)."""
    return not (name.startswith(truth.prefix) or name.startswith(ENV_PREFIX))


def _held(state: TaskState, truth: TaskTruth) -> bool:
    moving = set(truth.moving_geoms)
    return any((c.geom1 in moving and _foreign(c.geom2, truth))
               or (c.geom2 in moving and _foreign(c.geom1, truth)) for c in state.contacts)


def classify_failure(truth: TaskTruth, states: Sequence[TaskState], *,
                     released_at: float | None = None, thresholds: dict | None = None
                     ) -> tuple[str, str] | None:
    """The task side's failure of a run, ``(category, reason)``, or None.

    ``collision``: a geom of neither the task nor the environment touches one of the task's
    fixed parts with at least ``collision_force``. ``slip``: the task's moving part, once held
    (in contact with such a geom), is free of every holder for ``slip_time`` or longer before
    ``released_at`` (not judged without it).
    """
    th = _thresholds(thresholds)
    fixed = set(truth.fixed_geoms)
    for s in states:
        for c in s.contacts:
            for part, other in ((c.geom1, c.geom2), (c.geom2, c.geom1)):
                if part in fixed and _foreign(other, truth) and c.force >= th["collision_force"]:
                    return "collision", (f"{other} touched {part} with {c.force:.1f} N at "
                                         f"{s.time:.2f} s")
    if released_at is None:
        return None
    held_since, free_since = None, None
    for s in states:
        if s.time >= released_at:
            break
        if _held(s, truth):
            held_since = s.time if held_since is None else held_since
            free_since = None
        elif held_since is not None:
            free_since = s.time if free_since is None else free_since
            if s.time - free_since >= th["slip_time"]:
                return "slip", (f"the grasp lost {truth.task}'s object at {free_since:.2f} s, "
                                f"{released_at - free_since:.2f} s before the release")
    return None


def _conclude(truth, states, achieved: bool, reason: str, measures: dict,
              released_at: float | None, thresholds: dict | None) -> Outcome:
    failure = classify_failure(truth, states, released_at=released_at, thresholds=thresholds)
    if failure is not None and (failure[0] == "collision" or not achieved):
        return Outcome(False, f"{failure[1]}; {reason}", failure[0], measures)
    if achieved:
        return Outcome(True, reason, None, measures)
    return Outcome(False, reason, "not_achieved", measures)


def _need_states(states: Sequence[TaskState]) -> None:
    if not states:
        raise ValueError("a judge needs at least one task state")


def judge_door(truth: DoorTruth, states: Sequence[TaskState], *,
               released_at: float | None = None, thresholds: dict | None = None) -> Outcome:
    """The door opened: its hinge angle reached ``door.min_angle_deg`` at some time."""
    _need_states(states)
    need = float(_thresholds(thresholds)["door"]["min_angle_deg"])
    angles = np.rad2deg([s.joints["door_hinge"] for s in states])
    peak = float(angles.max())
    achieved = peak >= need
    reason = (f"the door opened to {peak:.1f} deg" + (f" (>= {need:.0f})" if achieved
                                                       else f", short of {need:.0f} deg"))
    measures = {"max_angle_deg": peak, "final_angle_deg": float(angles[-1])}
    return _conclude(truth, states, achieved, reason, measures, released_at, thresholds)


def judge_peg(truth: PegTruth, states: Sequence[TaskState], *,
              released_at: float | None = None, thresholds: dict | None = None) -> Outcome:
    """The object rests on the rod at the run's end (see the module docstring)."""
    _need_states(states)
    th = _thresholds(thresholds)["peg"]
    times = np.array([s.time for s in states])
    centres = np.array([s.poses["peg_object"][0] for s in states])
    last = centres[-1]
    off_axis = float(np.linalg.norm(last[:2] - truth.rod_top[:2]))
    below = float(truth.rod_top[2] - last[2])
    window = times >= times[-1] - float(th["rest_window"])
    if window.sum() >= 2:
        span = times[window][-1] - times[window][0]
        moved = np.linalg.norm(np.diff(centres[window], axis=0), axis=1).sum()
        speed = float(moved / span) if span > 0 else float("inf")
    else:
        speed = float("inf")
    measures = {"off_axis_m": off_axis, "below_top_m": below, "speed_mps": speed}
    limit = truth.rod_radius + float(th["tolerance"])
    if _held(states[-1], truth):
        return _conclude(truth, states, False, "the object is still held at the run's end",
                         measures, released_at, thresholds)
    problems = []
    if off_axis > limit:
        problems.append(f"its centre is {1000 * off_axis:.0f} mm off the rod's axis "
                        f"(> {1000 * limit:.0f} mm)")
    if below <= 0:
        problems.append(f"it is {-1000 * below:.0f} mm above the rod's top")
    if speed > float(th["rest_speed"]):
        problems.append(f"it still moves at {speed:.3f} m/s")
    achieved = not problems
    reason = ("the object rests on the rod, " f"{1000 * off_axis:.1f} mm off its axis"
              if achieved else "the object is not on the rod: " + "; ".join(problems))
    return _conclude(truth, states, achieved, reason, measures, released_at, thresholds)


def _stain_cells(truth: WipingTruth, cell: float) -> np.ndarray:
    """Centres (N, 3, base_link) of the raster cells inside the stain's polygon."""
    poly = truth.stain_polygon
    lo, hi = poly.min(axis=0), poly.max(axis=0)
    a, b = np.meshgrid(np.arange(lo[0] + cell / 2, hi[0], cell),
                       np.arange(lo[1] + cell / 2, hi[1], cell), indexing="ij")
    ab = np.column_stack([a.ravel(), b.ravel()])
    ab = ab[Path(poly).contains_points(ab)]
    u, w, _ = truth.board_axes
    return truth.stain_centre + ab[:, :1] * u + ab[:, 1:] * w


def swept_fraction(truth: WipingTruth, poses: Sequence[tuple[np.ndarray, np.ndarray]], *,
                   cell: float = 0.001, gap: float = 0.003) -> float:
    """Fraction of the stain's area that the felt covered at some pose.

    The stain is rasterised in ``cell`` squares; a cell is swept when it lies under the felt's
    rectangle (``felt_size``'s length and width in the brush body's x, y) no more than ``gap``
    beyond its bottom face (the body's z = 0) and not deeper in than the felt is thick (a
    pressed felt sinks into the board). Consecutive poses farther apart than ``cell`` are
    interpolated (positions linearly, the rotation of the earlier pose), so a fast stroke
    sweeps its path.
    """
    cells = _stain_cells(truth, cell)
    if len(cells) == 0:
        raise ValueError("the stain's polygon holds no raster cell")
    swept = np.zeros(len(cells), dtype=bool)
    half = np.asarray(truth.felt_size[:2]) / 2
    samples = []
    for k, (pos, quat) in enumerate(poses):
        if k > 0:
            prev = np.asarray(poses[k - 1][0])
            steps = int(np.ceil(np.linalg.norm(np.asarray(pos) - prev) / cell))
            samples += [(prev + (np.asarray(pos) - prev) * i / steps, poses[k - 1][1])
                        for i in range(1, steps)]
        samples.append((np.asarray(pos), quat))
    for pos, quat in samples:
        local = Rotation.from_quat(quat).inv().apply(cells - pos)
        swept |= ((np.abs(local[:, 0]) <= half[0]) & (np.abs(local[:, 1]) <= half[1])
                  & (local[:, 2] >= -gap) & (local[:, 2] <= truth.felt_size[2]))
    return float(swept.mean())


def judge_wiping(truth: WipingTruth, states: Sequence[TaskState], *,
                 released_at: float | None = None, thresholds: dict | None = None) -> Outcome:
    """The stroke pressed within the force range and swept the stain (module docstring)."""
    _need_states(states)
    th = _thresholds(thresholds)["wiping"]
    lo, hi = (float(f) for f in th["force_range"])
    n = truth.board_axes[2]
    force = np.array([float(s.forces["wiping_contact"] @ n) for s in states])
    touching = np.flatnonzero(force > 0)
    if len(touching) == 0:
        return _conclude(truth, states, False, "the brush never touched the board",
                         {"force_fraction": 0.0, "swept_fraction": 0.0}, released_at,
                         thresholds)
    stroke = slice(touching[0], touching[-1] + 1)
    times = np.array([s.time for s in states])[stroke]
    f = force[stroke]
    dt = np.diff(times, append=times[-1] + (np.median(np.diff(times)) if len(times) > 1
                                            else 1.0))
    in_range = (f >= lo) & (f <= hi)
    force_frac = float(dt[in_range].sum() / dt.sum())
    pressed = [s.poses["wiping_brush"] for s, ok in zip(states[stroke], f >= lo, strict=True)
               if ok]
    swept = swept_fraction(truth, pressed, cell=float(th["raster"]),
                           gap=float(th["contact_gap"])) if pressed else 0.0
    measures = {"force_fraction": force_frac, "swept_fraction": swept,
                "median_force_n": float(np.median(f)), "max_force_n": float(f.max()),
                "stroke_s": float(times[-1] - times[0])}
    need_f, need_s = float(th["force_fraction"]), float(th["swept_fraction"])
    achieved = force_frac >= need_f and swept >= need_s
    reason = (f"force in {lo:.0f}-{hi:.0f} N over {100 * force_frac:.0f} % of the stroke "
              f"(need {100 * need_f:.0f} %), {100 * swept:.0f} % of the stain swept "
              f"(need {100 * need_s:.0f} %)")
    return _conclude(truth, states, achieved, reason, measures, released_at, thresholds)


_JUDGES = {"door": judge_door, "peg": judge_peg, "wiping": judge_wiping}


def judge(truth: TaskTruth, states: Sequence[TaskState], *, released_at: float | None = None,
          thresholds: dict | None = None) -> Outcome:
    """The judge of ``truth.task`` applied to a run's states."""
    if truth.task not in _JUDGES:
        raise ValueError(f"no judge for task {truth.task!r}; judges: {sorted(_JUDGES)}")
    return _JUDGES[truth.task](truth, states, released_at=released_at, thresholds=thresholds)
