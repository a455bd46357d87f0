"""Clearance of a joint plan: self-collision, the table and the scene's points (ROS-free).

:func:`check_clearance` walks a plan's points with the Gen3's :class:`CollisionModel` and
returns the first point where a link comes within ``clearance`` of the table or of a scene
point, or within ``self_clearance`` of another link (the validator's ``collision`` rule).

Method (exact at every plan point, without computing every point):

1. Checkpoints. Joint k turning by d rad moves any point of a link by at most
   ``reach[link, k] * |d|`` (a chain-length bound), so the plan is cut into runs in which no
   link moves more than ``sweep_margin`` from the run's first point. Only those first points
   are computed.
2. Bounds at the checkpoints, vectorised: every volume as the capsule around its segment (it
   contains the cylinders), segment-segment distances for the self pairs, the lowest point for
   the table, exact distances to the scene points near each volume (a k-d tree). A run is
   cleared when its checkpoint is farther than the clearance plus the margin the run's motion
   can use up (twice the margin for two moving links).
3. Exact check of the other runs, point by point: coal (``pinocchio.computeDistance``) for
   the self pairs and link-table pairs whose bound did not clear the run (only those), exact
   point-to-volume distances for the scene points that are not the task object's.

The contact region: while the tool is in contact with the task object (from the plan point
``contact_start``, the task phase, and before it wherever the tool is within
``contact_radius`` of the task start), scene points within ``contact_radius`` of the tool
point are the object being handled, not obstacles; so is the table where its nearest point to
a link is that near the tool (the object's support: a handle 6 cm above the table top).
Scene points within ``self_filter`` of the arm at the plan's start are the arm itself as the
camera saw it, and are dropped.
Not covered: the motion between two plan points (the controller interpolates; at the default
dt of 10 ms no link moves more than a few mm between them), dynamic obstacles, people.
"""

from __future__ import annotations

import dataclasses
import itertools
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from tref6_ros.robot.collision import TABLE, CollisionModel
from tref6_ros.robot.trajectory import JointTrajectoryPlan
from tref6_ros.robot.validator import Violation

#: From this many configurations on, scene pairs are found tree against tree.
SPARSE_PAIRS = 64


@dataclass(frozen=True)
class Obstacles:
    """What the arm must keep clear of, in ``base_link``.

    ``points`` (N, 3): the scene as seen at grounding (may be empty); ``table_height``: the
    table top's z (m), None for no table.
    """

    points: np.ndarray
    table_height: float | None = 0.0

    def __post_init__(self) -> None:
        pts = np.asarray(self.points, dtype=float).reshape(-1, 3)
        object.__setattr__(self, "points", pts[np.all(np.isfinite(pts), axis=1)])


@dataclass(frozen=True)
class Contact:
    """The first place a plan comes too close: plan point, link, obstacle, its point, distance."""

    index: int
    link: str
    obstacle: str
    point: np.ndarray
    distance: float
    limit: float
    others: tuple[str, ...] = ()  # the other links too close at the same plan point

    @property
    def links(self) -> tuple[str, ...]:
        """Every link too close at this plan point, the deepest first."""
        return (self.link, *self.others)

    def describe(self, time: float | None = None) -> str:
        """One line naming the link, the obstacle, the point and the time."""
        when = f" at t = {time:.2f} s" if time is not None else ""
        xyz = ", ".join(f"{v:.3f}" for v in self.point)
        also = f"; also too close: {', '.join(self.others)}" if self.others else ""
        return (f"{self.link} {self.distance * 100:.1f} cm from {self.obstacle} at "
                f"({xyz}) m{when} (point {self.index}; limit {self.limit * 100:.1f} cm{also})")


@dataclass(frozen=True)
class ClearanceReport:
    """Outcome of one check: the first contact (None: clear) and what was computed."""

    contact: Contact | None
    points: int
    checkpoints: int
    exact_points: int
    scene_points: int


def _segment_distances(a0: np.ndarray, a1: np.ndarray, b0: np.ndarray, b1: np.ndarray
                       ) -> np.ndarray:
    """Distances between segments a0-a1 and b0-b1 (broadcast rows; Ericson's clamped method)."""
    d1, d2, r = a1 - a0, b1 - b0, a0 - b0
    a = np.einsum("...i,...i", d1, d1)
    e = np.einsum("...i,...i", d2, d2)
    f = np.einsum("...i,...i", d2, r)
    c = np.einsum("...i,...i", d1, r)
    b = np.einsum("...i,...i", d1, d2)
    denom = a * e - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(denom > 1e-12, np.clip((b * f - c * e) / denom, 0.0, 1.0), 0.0)
        t = (b * s + f) / e
        s = np.where(t < 0, np.clip(-c / a, 0.0, 1.0), np.where(t > 1, np.clip((b - c) / a,
                                                                                 0.0, 1.0), s))
    t = np.clip(t, 0.0, 1.0)
    return np.linalg.norm(a0 + d1 * s[..., None] - b0 - d2 * t[..., None], axis=-1)


def _pairs_within(centre: np.ndarray, reach: np.ndarray, tree: cKDTree
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(configuration, volume, scene point) index triples with the point within ``reach``.

    ``centre`` (N, V, 3) and ``reach`` (N, V): each volume's search ball per configuration
    (a volume's radius is the same in every one). Many configurations (the bounds of a whole
    plan): one tree of each volume's centres against the scene's, pairs as arrays; few (an
    exact run): ball queries.
    """
    n, volumes = reach.shape
    if n < SPARSE_PAIRS:
        found = tree.query_ball_point(centre.reshape(-1, 3), reach.ravel(), return_sorted=False)
        counts = np.fromiter(map(len, found), dtype=int, count=len(found))
        idx = np.fromiter(itertools.chain.from_iterable(found), dtype=int,
                          count=int(counts.sum()))
        config, v = np.divmod(np.repeat(np.arange(len(found)), counts), volumes)
        return config, v, idx
    found = [cKDTree(centre[:, k]).sparse_distance_matrix(tree, float(reach[:, k].max()),
                                                           output_type="ndarray")
             for k in range(volumes)]
    return (np.concatenate([f["i"] for f in found]).astype(int),
            np.concatenate([np.full(len(f), k) for k, f in enumerate(found)]),
            np.concatenate([f["j"] for f in found]).astype(int))


class ClearanceChecker:
    """Checks joint plans against one set of obstacles (the scene's k-d tree built once)."""

    def __init__(self, model: CollisionModel, obstacles: Obstacles, *,
                 clearance: float, contact_radius: float) -> None:
        settings = model.settings
        self.model = model
        self.obstacles = obstacles
        self.clearance = float(clearance)
        self.contact_radius = float(contact_radius)
        if self.clearance < 0 or self.contact_radius < 0:
            raise ValueError(f"clearance {self.clearance} and contact_radius "
                             f"{self.contact_radius} must be >= 0 m")
        self.self_clearance = settings.self_clearance
        self.margin = settings.sweep_margin
        self._moving = np.array([v.joint > 0 for v in model.volumes])  # the base never moves
        self._pairs = np.array(model.self_pairs, dtype=int).reshape(-1, 2)
        self.points = self._reachable(obstacles)

    def _reachable(self, obstacles: Obstacles) -> np.ndarray:
        """The scene points a link could come within clearance of, above the table band.

        Points farther from joint_1's origin (fixed) than any link can be (the chain lengths
        plus the radii, ``CollisionModel.joint_reach``) plus the clearance are out of reach;
        points less than ``table_band`` above the table top are the table, which the table
        plane already stands for.
        """
        points = obstacles.points
        if obstacles.table_height is not None:
            points = points[points[:, 2] >= obstacles.table_height + self.model.settings.table_band]
        shoulder = self.model.joint_poses(np.zeros(self.model.robot.n_joints))[0, 1, :3, 3]
        reach = self.model.joint_reach[:, 0].max() + self.clearance
        return points[np.linalg.norm(points - shoulder, axis=1) <= reach]

    # ------------------------------------------------------------------ public
    def check(self, positions: np.ndarray, start: np.ndarray | None = None,
              contact_start: int | None = None) -> ClearanceReport:
        """The first plan point too close to an obstacle (``contact`` None: the plan is clear).

        Parameters
        ----------
        positions : ndarray (N, 7)
            The plan's joint points (rad), in the model's joint order.
        start : ndarray (7,), optional
            The arm's state the plan starts from (default: the first point); the scene points
            on the arm there are dropped.
        contact_start : int, optional
            First plan point of the contact (task) phase; None: no contact region.
        """
        q = np.atleast_2d(np.asarray(positions, dtype=float))
        q0 = q[0] if start is None else np.asarray(start, dtype=float)
        points = self._without_arm(self.points, q0)
        tree = cKDTree(points) if len(points) else None
        travel = np.vstack([np.zeros((1, q.shape[1])),
                            np.cumsum(np.abs(np.diff(q, axis=0)), axis=0)])
        heads, ends = self._runs(travel)
        runs = list(zip(heads.tolist(), ends.tolist(), strict=True))
        moved = travel[ends - 1] - travel[heads]  # (runs, 7) rad
        window = self._contact_window(q, contact_start)
        run_window = np.minimum.reduceat(window.astype(int), heads).astype(bool)
        s, e, tool = self.model.segments(q[heads])
        pairs_bad, scene_ok = self._bounds(s, e, tool, moved, run_window, points, tree)
        exact = 0
        every: tuple[np.ndarray, ...] = ()  # every plan point's segments, once needed
        for n, (a, b) in enumerate(runs):
            pairs = np.flatnonzero(pairs_bad[n])
            if not pairs.size and scene_ok[n]:
                continue
            exact += int(b - a)
            every = every or self.model.segments(q)
            contact = self._exact(q[a:b], a, window[a:b], points, tree,
                                  tuple(x[a:b] for x in every), pairs=pairs,
                                  scene=not scene_ok[n])
            if contact is not None:
                return ClearanceReport(contact, len(q), len(runs), exact, len(points))
        return ClearanceReport(None, len(q), len(runs), exact, len(points))

    # ------------------------------------------------------------------ steps
    def _without_arm(self, points: np.ndarray, q0: np.ndarray) -> np.ndarray:
        """``points`` minus those within self_filter of the arm at ``q0`` (the arm seen)."""
        if not len(points):
            return points
        s, e, _ = self.model.segments(q0)
        tree = cKDTree(points)
        reach = (np.linalg.norm(e[0] - s[0], axis=1) / 2 + self.model.radii
                 + self.model.settings.self_filter)
        on_arm = np.zeros(len(points), dtype=bool)
        for v, found in enumerate(tree.query_ball_point((s[0] + e[0]) / 2, reach)):
            idx = np.asarray(found, dtype=int)
            if not idx.size:
                continue
            n = len(idx)
            d = self.model.point_distances(np.repeat(s[0, v][None], n, 0),
                                           np.repeat(e[0, v][None], n, 0), points[idx],
                                           np.full(n, v))
            on_arm[idx[d < self.model.settings.self_filter]] = True
        return points[~on_arm]

    def _runs(self, travel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Runs [head, end) in which no volume moves more than the margin from the head.

        The bound on any volume's motion uses each joint's largest reach; the runs are the
        points whose cumulative bound falls in one ``sweep_margin`` bin.
        """
        bound = travel @ self.model.joint_reach.max(axis=0)
        bins = np.floor(bound / self.margin) if self.margin > 0 else np.arange(len(bound))
        heads = np.flatnonzero(np.r_[True, np.diff(bins) != 0])
        return heads, np.r_[heads[1:], len(bound)]

    def _contact_window(self, q: np.ndarray, contact_start: int | None) -> np.ndarray:
        """Plan points where the contact region applies (see the module docstring)."""
        window = np.zeros(len(q), dtype=bool)
        if contact_start is None or not 0 <= contact_start < len(q) or not self.contact_radius:
            return window
        window[contact_start:] = True
        _, _, tool = self.model.segments(q[:contact_start + 1])
        window[:contact_start + 1] |= (np.linalg.norm(tool - tool[-1], axis=1)
                                       < self.contact_radius)
        return window

    def _bounds(self, s: np.ndarray, e: np.ndarray, tool: np.ndarray, moved: np.ndarray,
                in_window: np.ndarray, points: np.ndarray, tree: cKDTree | None
                ) -> tuple[np.ndarray, np.ndarray]:
        """Per run: (the collision pairs not cleared, scene clear) by the bounds of step 2.

        The first is a (runs, collision pairs) mask over the model's pairs (self pairs, then
        each volume with the table): only those need coal at the run's points. ``moved``
        (runs, 7) is each joint's travel over the run (rad): a volume moves at most
        ``moved @ reach`` in it, a pair's relative pose changes only through the joints
        between them.
        """
        radii = self.model.radii
        sweep = moved @ self.model.joint_reach.T  # (runs, volumes) m
        table_ids = self.model.table_pair_ids
        pairs_bad = np.zeros((len(s), len(self._pairs) + int((table_ids >= 0).sum())),
                             dtype=bool)
        if len(self._pairs):
            i, j = self._pairs[:, 0], self._pairs[:, 1]
            d = _segment_distances(s[:, i], e[:, i], s[:, j], e[:, j]) - radii[i] - radii[j]
            pairs_bad[:, :len(self._pairs)] = (d - moved @ self.model.pair_reach.T
                                               < self.self_clearance)
        height = self.obstacles.table_height
        if height is not None:
            lower = np.where((s[..., 2] <= e[..., 2])[..., None], s, e)  # (runs, volumes, 3)
            low = lower[..., 2] - radii - height - sweep
            # the table near the tool in contact: the volume's nearest table point lies within
            # its radius (plus the run's motion) of the lower end's foot
            foot = np.linalg.norm(lower[..., :2] - tool[:, None, :2], axis=-1)
            under = np.hypot(foot, tool[:, None, 2] - height) + radii + 2 * sweep
            exempt = in_window[:, None] & (under < self.contact_radius)
            near = ~((low >= self.clearance) | exempt)
            pairs_bad[:, table_ids[self._moving]] = near[:, self._moving]
        scene_ok = np.ones(len(s), dtype=bool)
        if tree is not None:
            tool_sweep = sweep[:, -1]
            d, _, _ = self._scene_nearest(s, e, tool, in_window, points, tree,
                                          self.margin, tool_sweep, sweep)
            scene_ok = np.isinf(d)
        return pairs_bad, scene_ok

    def _scene_nearest(self, s: np.ndarray, e: np.ndarray, tool: np.ndarray,
                       in_window: np.ndarray, points: np.ndarray, tree: cKDTree,
                       extra: float, tool_sweep: np.ndarray | float, sweep: np.ndarray | float
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per configuration: the nearest non-exempt scene point closer than the clearance.

        Distances are reduced by ``sweep`` (per configuration and volume) and the contact
        radius by ``tool_sweep``; ``extra`` widens the search. Returns (distance, inf when none;
        volume index; point).
        """
        moving = np.flatnonzero(self._moving)
        s, e = s[:, moving], e[:, moving]
        sweep = np.broadcast_to(np.asarray(sweep, dtype=float), (len(s), len(self._moving)))
        sweep = sweep[:, moving]
        radii = self.model.radii[moving]
        centre = (s + e) / 2
        reach = np.linalg.norm(e - s, axis=-1) / 2 + radii + self.clearance + extra
        out = np.full(len(s), np.inf)
        vol = np.zeros(len(s), dtype=int)
        near = np.zeros((len(s), 3))
        config, v, idx = _pairs_within(centre, reach, tree)
        if not len(idx):
            return out, vol, near
        p = points[idx]
        # the task object near the tool first (cheap): most pairs of a tool in contact
        exempt = self.contact_radius - np.broadcast_to(tool_sweep, (len(s),))[config]
        rel = p - tool[config]
        keep = ~(in_window[config] & (exempt > 0)
                 & (np.einsum("ij,ij->i", rel, rel) < np.maximum(exempt, 0.0) ** 2))
        config, v, p = config[keep], v[keep], p[keep]
        if not len(p):
            return out, vol, near
        d = self.model.point_distances(s[config, v], e[config, v], p, moving[v])
        d = d - sweep[config, v]
        d = np.where(d >= self.clearance, np.inf, d)
        order = np.lexsort((d, config))
        first = order[np.r_[True, np.diff(config[order]) != 0]]
        out[config[first]] = d[first]
        vol[config[first]] = moving[v[first]]
        near[config[first]] = p[first]
        return out, vol, near

    def _exact(self, q: np.ndarray, offset: int, window: np.ndarray, points: np.ndarray,
               tree: cKDTree | None, segments: tuple[np.ndarray, ...], *, pairs: np.ndarray,
               scene: bool) -> Contact | None:
        """The first plan point of a run closer than a limit, by coal and exact distances.

        ``segments``: the run's :meth:`CollisionModel.segments`; ``pairs``: the collision
        pairs to compute (those the bounds did not clear).
        """
        scene_d = np.full(len(q), np.inf)
        s, e, tool = segments
        if scene and tree is not None:
            scene_d, vol, near = self._scene_nearest(s, e, tool, window, points, tree,
                                                     0.0, 0.0, 0.0)
        for k in range(len(q)):
            found = []
            if pairs.size:
                for a, b, dist, point in self.model.pair_distances(
                        q[k], self.obstacles.table_height, pairs):
                    limit = self.clearance if b == TABLE else self.self_clearance
                    if dist >= limit or (b == TABLE and window[k] and np.linalg.norm(
                            point - tool[k]) < self.contact_radius):
                        continue  # clear, or the table under the task object near the tool
                    other = "the table" if b == TABLE else b
                    found.append(Contact(int(offset + k), a, other, point, dist, limit))
            if np.isfinite(scene_d[k]):
                found.append(Contact(int(offset + k), self.model.names[vol[k]], "a scene point",
                                     near[k], float(scene_d[k]), self.clearance))
            if found:  # the deepest at the first point too close, naming the others
                found.sort(key=lambda c: c.distance - c.limit)
                others = tuple(dict.fromkeys(c.link for c in found[1:] if c.link != found[0].link))
                return dataclasses.replace(found[0], others=others)
        return None

@dataclass(frozen=True)
class PlanClearance:
    """The validator's ``collision`` rule for one plan: a checker and the contact phase's start.

    ``contact_start`` is the plan point where the task phase begins (the rollout's
    ``task_start_index``: time parameterisation keeps one plan point per rollout pose).
    """

    checker: ClearanceChecker
    contact_start: int | None = None

    def violations(self, plan: JointTrajectoryPlan) -> list[Violation]:
        """One ``collision`` violation naming the link, the obstacle, the point and the time."""
        order = self.checker.model.robot.limits.order_of(plan.joint_names)
        q = np.empty_like(plan.positions)
        q[:, order] = plan.positions
        start = None
        if plan.start_positions is not None:
            start = np.empty_like(plan.start_positions)
            start[order] = plan.start_positions
        contact = self.checker.check(q, start, self.contact_start).contact
        if contact is None:
            return []
        return [Violation("collision", contact.index,
                          contact.describe(float(plan.times[contact.index])))]


__all__ = ["ClearanceChecker", "ClearanceReport", "Contact", "Obstacles", "PlanClearance"]
