"""A skill: one demonstration's DMPs, anchored to its task frame, replayed in new scenes.

Learning follows the paper's "DMP Reparameterization": the demonstration is expressed in its
task frame, split into a reach phase and a task phase (gripper close, or the influence engine's
switch), and a pose DMP is fitted to the task phase's relative motion
``dx_t = x_t - x_0`` and ``dq_t = q_t * conj(q_0)`` (local frame). The reach phase gets its own
pose DMP (absolute local poses) when it has enough samples.

Deployment (``generalize``) has three rules for the task phase:

- ``"paper"``: the relative motion rolled out from the new task start ``(x0, q0)`` in the new
  frame, ``x_t = x0 + k dx_t`` and ``q_t = dq_t * q0``, with the paper's goal scaling
  ``k = |p* - x0_new| / |p* - x0_demo|``. Scaling the goal and the forcing term of a DMP that
  starts at 0 by ``k`` scales its whole output by ``k``, which is how it is applied.
- ``"none"``: the same with ``k = 1`` (the plain relative DMP).
- ``"anchored"`` (this project's rule): when the grasp moves relative to the influence point
  (a peg object and its rod, a brush and its board placed independently), both rules above
  carry the whole motion with the grasp and its end lands off target. Here the task phase is
  split (:func:`~tref6_ros.skill.phases.anchor_start_index`) into a transfer (new task start
  to the part worked near p*) and that anchored part, each with its own pose DMP of absolute
  poses in the task frame. The anchored part is replayed as demonstrated in the frame, so the
  goal, the peg's descent onto the rod and the wiping loops on the board stay where they were
  relative to p*. The transfer is the demonstrated one with its start moved onto the new task
  start by a minimum-jerk blend (:func:`~tref6_ros.skill.reach.warp`): the shape (a lift
  before the carry) is kept and no spring transient is added, where a DMP restarted far from
  its demonstrated start would first pull straight towards its goal. Durations stay the
  demonstrated ones, so the task phase keeps its timing under every rule.

The reach goes from the arm's pose to the first task pose: the demonstrated reach (in the task
frame) with its ends moved there by a minimum-jerk blend, see :mod:`tref6_ros.skill.reach`.

The baseline (``baseline``) is the paper's "baseline DMP": the same DMPs in the base frame with
start and goal shifted, i.e. the demonstration's motion translated to a new task start and
never rotated. Because the fit is linear and the same in every axis, the DMP fitted in the
base frame is exactly the local one seen through the demonstration's frame, so the baseline is
the deployment rule with the demonstration's own frame and no scaling.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np
import scipy
import yaml

import tref6_ros
from tref6_ros.dmp import quaternion as quat
from tref6_ros.dmp.linear import MIN_SAMPLES
from tref6_ros.dmp.params import GOAL_SCALINGS, DMPParams, SkillParams, load_params
from tref6_ros.dmp.pose import PoseDMP
from tref6_ros.frames import TaskFrame, finite_array
from tref6_ros.skill.gripper import GripperEvent, demonstration_events
from tref6_ros.skill.phases import anchor_start_index
from tref6_ros.skill.phases import task_start_index as find_task_start
from tref6_ros.skill.reach import minimum_jerk_reach, shortest_rotation, warp
from tref6_ros.skill.trajectory import Demonstration, PoseTrajectory

FORMAT = "tref6_ros/skill"
FORMAT_VERSION = 3
#: Versions :meth:`Skill.from_dict` reads; version 1 has no transfer/anchored parts (it lacks
#: goal_scaling="anchored" and the new skill parameters, which take the config's values);
#: versions 1 and 2 have no gripper events (a skill read from them has none).
READABLE_VERSIONS = (1, 2, 3)
#: Below this distance (m) from the influence point the paper's goal scaling is undefined.
MIN_SCALING_DISTANCE = 1e-6
#: Floors of the demonstrated reach length (m) and turn (rad) when the reach is slowed down in
#: proportion to a longer new reach.
MIN_REACH_DISTANCE = 0.05
MIN_REACH_TURN = np.radians(15.0)

Pose = tuple[np.ndarray, np.ndarray]
#: Times (n,), local positions (n, 3) and quaternions (n, 4) of a generated path.
Path = tuple[np.ndarray, np.ndarray, np.ndarray]


def _pose_from_matrix(matrix: Any, name: str) -> Pose:
    """(position, quaternion) of a 4x4 pose, with a clear error for anything else."""
    try:
        frame = TaskFrame.from_matrix(matrix)
    except ValueError as exc:
        raise ValueError(f"{name}: {exc}") from exc
    return frame.origin.copy(), frame.quaternion


def _plain(value: Any, name: str) -> Any:
    """Check that ``value`` is plain YAML data (str keys; str, number, bool, None, lists)."""
    if isinstance(value, dict):
        if not all(isinstance(k, str) for k in value):
            raise ValueError(f"{name} must have string keys")
        return {k: _plain(v, f"{name}.{k}") for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v, f"{name}[]") for v in value]
    if value is None or isinstance(value, str | bool | int | float):
        return value
    raise ValueError(f"{name} must hold plain text, numbers or lists, got {type(value).__name__}")


class Skill:
    """A learnt skill. Build with :meth:`learn` or :meth:`load`, not directly.

    Attributes
    ----------
    frame
        The demonstration's task frame.
    task
        Pose DMP of the task phase's relative motion in that frame.
    task_start
        (position, quaternion) of the demonstration's first task pose in that frame.
    reach
        Pose DMP of the reach phase in that frame, or ``None`` if none was demonstrated.
    transfer, anchored
        Pose DMPs (absolute poses in that frame) of the task phase before and from
        ``demo_info["anchor_index"]`` for ``goal_scaling="anchored"``; either is ``None`` when
        that part is empty, both for a skill read from a version-1 file.
    features
        The demonstration's feature descriptions (task label, influence and interaction
        features as the VLM named them), stored as given.
    params
        Skill parameters (goal scaling, rollout rate, reach fallback).
    demo_info
        Facts about the demonstration: duration, samples, where the task phase starts.
    gripper_events
        The demonstration's grasp and release (:mod:`tref6_ros.skill.gripper`), times relative
        to the task phase's start; empty without a gripper signal or from a file older than
        format_version 3.
    """

    def __init__(
        self,
        frame: TaskFrame,
        task: PoseDMP,
        task_start: Pose,
        reach: PoseDMP | None,
        features: dict[str, Any],
        params: SkillParams,
        demo_info: dict[str, Any],
        transfer: PoseDMP | None = None,
        anchored: PoseDMP | None = None,
        gripper_events: tuple[GripperEvent, ...] = (),
    ) -> None:
        self.frame = frame
        self.task = task
        self.task_start = task_start
        self.reach = reach
        self.transfer = transfer
        self.anchored = anchored
        self.features = features
        self.params = params
        self.demo_info = demo_info
        self.gripper_events = tuple(gripper_events)

    # learning ------------------------------------------------------------------------------

    @classmethod
    def learn(
        cls,
        demo: Demonstration,
        frame: TaskFrame,
        *,
        task_start_index: int | None = None,
        features: dict[str, Any] | None = None,
        dmp_params: DMPParams | None = None,
        skill_params: SkillParams | None = None,
    ) -> Skill:
        """Fit the skill of ``demo`` in its task ``frame``.

        Parameters
        ----------
        demo
            The demonstration (base frame).
        frame
            Its task frame (for example from ``TaskFrame.from_normal_and_interaction``).
        task_start_index
            First sample of the task phase; by default where the gripper closes, or the first
            switch of ``tref6_ros.influence.detect_switches`` without a gripper signal.
        features
            Feature descriptions to keep with the skill (plain text / numbers).
        dmp_params, skill_params
            Defaults from ``config/dmp.yaml``.
        """
        if not isinstance(demo, Demonstration):
            raise ValueError(f"demo must be a Demonstration, got {type(demo).__name__}")
        if not isinstance(frame, TaskFrame):
            raise ValueError(f"frame must be a TaskFrame, got {type(frame).__name__}")
        default_dmp, default_skill = load_params()
        dmp_params = dmp_params or default_dmp
        skill_params = skill_params or default_skill
        k = find_task_start(demo, skill_params.gripper_closed_threshold, task_start_index)
        times = demo.times - demo.times[0]
        x = frame.to_local_positions(demo.positions)
        q = frame.to_local_quaternions(demo.quaternions)
        x0, q0 = x[k].copy(), q[k].copy()
        task = PoseDMP(dmp_params).fit(times[k:], x[k:] - x0,
                                       quat.multiply(q[k:], quat.conjugate(q0)))
        reach = None
        if k + 1 >= MIN_SAMPLES:
            reach = PoseDMP(dmp_params).fit(times[: k + 1], x[: k + 1], q[: k + 1])
        a = anchor_start_index(times[k:], x[k:], skill_params.anchor_fraction,
                               skill_params.rest_speed_fraction)
        split = len(demo) - 1 if a is None else k + a
        transfer = anchored = None
        if split > k:
            transfer = PoseDMP(dmp_params).fit(times[k:split + 1], x[k:split + 1],
                                               q[k:split + 1])
        if a is not None:
            anchored = PoseDMP(dmp_params).fit(times[split:], x[split:], q[split:])
        info = {
            "duration": demo.duration,
            "n_samples": len(demo),
            "task_start_index": k,
            "task_start_time": float(times[k]),
            "has_gripper": demo.gripper is not None,
            "anchor_index": None if a is None else split,
        }
        events = demonstration_events(times, demo.gripper,
                                      skill_params.gripper_closed_threshold, k)
        return cls(frame, task, (x0, q0), reach, _plain(features or {}, "features"),
                   skill_params, info, transfer, anchored, events)

    # deployment ----------------------------------------------------------------------------

    def goal_scale(self, new_frame: TaskFrame, task_start: Any = None) -> float:
        """The paper's ``|p* - x0_new| / |p* - x0_demo|`` for a task start in ``new_frame``.

        Raises
        ------
        ValueError
            If the demonstration's task start is at its influence point (ratio undefined).
        """
        x0_new, _ = self._local_task_start(new_frame, task_start)
        demo_distance = float(np.linalg.norm(self.task_start[0]))
        if demo_distance < MIN_SCALING_DISTANCE:
            raise ValueError("goal_scaling='paper' is undefined: the demonstration's task "
                             "starts at its influence point; use goal_scaling='none'")
        return float(np.linalg.norm(x0_new)) / demo_distance

    def generalize(
        self,
        new_frame: TaskFrame,
        start_pose: Any,
        *,
        task_start: Any = None,
        goal_scaling: str | None = None,
        dt: float | None = None,
        task_duration: float | None = None,
        reach_duration: float | None = None,
    ) -> PoseTrajectory:
        """Pose trajectory (base frame) performing the skill in the scene of ``new_frame``.

        Parameters
        ----------
        new_frame
            Task frame inferred in the new scene.
        start_pose
            4x4 pose of the tool now (base frame): the reach starts here.
        task_start
            Where the task phase starts in the new scene, base frame: a position (3,) or a
            4x4 pose (for example the perceived interaction point). By default the
            demonstration's task start carried over through the frames.
        goal_scaling
            ``"anchored"`` (goal and near-p* part kept in the frame), ``"paper"`` (published
            rule) or ``"none"``; default from ``config/dmp.yaml``.
        dt
            Sample interval, s (default ``rollout_dt``).
        task_duration, reach_duration
            New durations (temporal scaling); by default the demonstrated ones.
        """
        if not isinstance(new_frame, TaskFrame):
            raise ValueError(f"new_frame must be a TaskFrame, got {type(new_frame).__name__}")
        scaling = self.params.goal_scaling if goal_scaling is None else goal_scaling
        if scaling not in GOAL_SCALINGS:
            raise ValueError(f"goal_scaling must be one of {GOAL_SCALINGS}, got {scaling!r}")
        dt = self.params.rollout_dt if dt is None else dt
        start = self._local_task_start(new_frame, task_start)
        if scaling == "anchored":
            task = self._anchored_task(start, dt, task_duration)
        else:
            scale = self.goal_scale(new_frame, task_start) if scaling == "paper" else 1.0
            task = self._relative_task(start, scale, dt, task_duration)
        return self._deploy(new_frame, start_pose, task, dt, reach_duration)

    def baseline(
        self,
        start_pose: Any,
        task_start: Any = None,
        *,
        dt: float | None = None,
        task_duration: float | None = None,
        reach_duration: float | None = None,
    ) -> PoseTrajectory:
        """The paper's baseline DMP: the demonstrated motion shifted to ``task_start``.

        ``task_start`` is the privileged information the baseline gets (for the door, the
        handle position): a position (3,) or 4x4 pose in the base frame; by default the
        demonstration's own task start. A position keeps the demonstrated orientation.
        """
        dt = self.params.rollout_dt if dt is None else dt
        task = self._relative_task(self._local_task_start(self.frame, task_start), 1.0, dt,
                                   task_duration)
        return self._deploy(self.frame, start_pose, task, dt, reach_duration)

    def _local_task_start(self, frame: TaskFrame, task_start: Any) -> Pose:
        x0, q0 = self.task_start
        if task_start is None:
            return x0, q0
        value = finite_array(task_start, "task_start")
        if value.shape == (3,):
            return frame.to_local_positions(value), q0
        if value.shape == (4, 4):
            position, quaternion = _pose_from_matrix(value, "task_start")
            return frame.to_local_positions(position), frame.to_local_quaternions(quaternion)
        raise ValueError(f"task_start must be a position (3,) or a 4x4 pose, got {value.shape}")

    def _relative_task(self, task_start: Pose, scale: float, dt: float,
                       task_duration: float | None) -> Path:
        """Task phase of the "paper"/"none" rules: relative motion from ``task_start``, x k."""
        x0, q0 = task_start
        t_task, dx, dq = self.task.rollout(goal_position=scale * self.task.goal_position,
                                           position_scale=scale, duration=task_duration, dt=dt)
        return t_task, x0 + dx, quat.multiply(dq, q0)

    def _anchored_task(self, task_start: Pose, dt: float, task_duration: float | None) -> Path:
        """Task phase of the "anchored" rule: transfer from ``task_start``, then anchored part.

        Raises
        ------
        ValueError
            For a skill read from a version-1 file, which has no transfer/anchored parts.
        """
        if self.transfer is None and self.anchored is None:
            raise ValueError("goal_scaling='anchored' needs a skill learnt in format_version "
                             "2 or later; this one was read from format_version 1: "
                             "learn it again, or use goal_scaling='paper' or 'none'")
        stretch = 1.0 if task_duration is None else task_duration / self.task.duration
        anchored = None
        if self.anchored is not None:
            anchored = self.anchored.rollout(duration=stretch * self.anchored.duration, dt=dt)
            goal = (anchored[1][0], anchored[2][0])
        else:
            goal = (self.transfer.goal_position, self.transfer.goal_quaternion)
        if self.transfer is None:
            return anchored
        times, x, q = self.transfer.rollout(duration=stretch * self.transfer.duration, dt=dt)
        transfer = (times, *warp(times, x, q, task_start, goal))
        if anchored is None:
            return transfer
        return (np.concatenate((times, times[-1] + anchored[0][1:])),
                np.vstack((transfer[1], anchored[1][1:])),
                np.vstack((transfer[2], anchored[2][1:])))

    def _deploy(
        self,
        frame: TaskFrame,
        start_pose: Any,
        task: Path,
        dt: float,
        reach_duration: float | None,
    ) -> PoseTrajectory:
        """Reach from ``start_pose`` (base frame) to the task phase ``task`` (local), joined."""
        t_task, x_task, q_task = task
        position, quaternion = _pose_from_matrix(start_pose, "start_pose")
        start = (frame.to_local_positions(position), frame.to_local_quaternions(quaternion))
        t_reach, x_reach, q_reach = self._reach(start, (x_task[0], q_task[0]), dt,
                                                reach_duration)
        n_reach = t_reach.size
        times = np.concatenate((t_reach, t_reach[-1] + t_task[1:]))
        x = np.vstack((x_reach, x_task[1:]))
        q = np.vstack((q_reach, q_task[1:]))
        gripper = None
        if self.demo_info["has_gripper"]:
            gripper = (np.arange(times.size) >= n_reach - 1).astype(float)
        return PoseTrajectory(times, frame.to_base_positions(x), frame.to_base_quaternions(q),
                              gripper, task_start_index=n_reach - 1)

    def _reach(
        self, start: Pose, goal: Pose, dt: float, duration: float | None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Reach from ``start`` to ``goal`` (local poses), ending exactly on ``goal``.

        With a demonstrated reach: its DMP's rollout, warped onto the new ends
        (:func:`~tref6_ros.skill.reach.warp`), by default lasting the demonstrated time
        stretched by how much longer (in distance or turn) the new reach is. Without one: a
        minimum-jerk move at ``reach_speed``, at least ``reach_min_duration`` long.
        """
        distance = float(np.linalg.norm(goal[0] - start[0]))
        if self.reach is None:
            if duration is None:
                duration = max(self.params.reach_min_duration,
                               distance / self.params.reach_speed)
            return minimum_jerk_reach(start, goal, duration, dt)
        if duration is None:
            demo = self.reach
            demo_distance = float(np.linalg.norm(demo.goal_position - demo.start_position))
            demo_turn = float(np.linalg.norm(demo.error0))
            turn = float(np.linalg.norm(shortest_rotation(start[1], goal[1])))
            duration = demo.duration * max(1.0, distance / max(demo_distance, MIN_REACH_DISTANCE),
                                           turn / max(demo_turn, MIN_REACH_TURN))
        times, x, q = self.reach.rollout(duration=duration, dt=dt)
        x, q = warp(times, x, q, start, goal)
        return times, x, q

    # persistence ---------------------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        """Everything needed to roll the skill out again, as plain Python."""
        return {
            "format": FORMAT,
            "format_version": FORMAT_VERSION,
            "versions": {"tref6_ros": tref6_ros.__version__, "numpy": np.__version__,
                         "scipy": scipy.__version__},
            "features": self.features,
            "frame": self.frame.to_dict(),
            "demonstration": self.demo_info,
            "skill_params": self.params.to_dict(),
            "task_start": {"position": self.task_start[0].tolist(),
                           "quaternion": self.task_start[1].tolist()},
            "task": self.task.to_dict(),
            "reach": None if self.reach is None else self.reach.to_dict(),
            "transfer": None if self.transfer is None else self.transfer.to_dict(),
            "anchored": None if self.anchored is None else self.anchored.to_dict(),
            "gripper_events": [event.to_dict() for event in self.gripper_events],
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Skill:
        """Inverse of :meth:`to_dict`.

        Raises
        ------
        ValueError
            If ``data`` is not a skill of a known format version, or is incomplete.
        """
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            raise ValueError(f"not a skill description (format must be {FORMAT!r})")
        version = data.get("format_version")
        if version not in READABLE_VERSIONS:
            raise ValueError(f"unsupported skill format_version {version!r} "
                             f"(this reads {', '.join(map(str, READABLE_VERSIONS))})")
        try:
            start = data["task_start"]
            task_start = (finite_array(start["position"], "task_start.position", (3,)),
                          finite_array(start["quaternion"], "task_start.quaternion", (4,)))
            params = data["skill_params"]
            if version == 1 and isinstance(params, dict):
                params = {**load_params()[1].to_dict(), **params}
            parts = {name: None if data.get(name) is None else PoseDMP.from_dict(data[name])
                     for name in ("transfer", "anchored")}
            if version >= 2 and all(p is None for p in parts.values()):
                raise ValueError(f"a format_version {version} skill needs a transfer or "
                                 "anchored part")
            events = ()
            if version >= 3:
                events = tuple(GripperEvent.from_dict(e) for e in data["gripper_events"])
            return cls(
                frame=TaskFrame.from_dict(data["frame"]),
                task=PoseDMP.from_dict(data["task"]),
                task_start=task_start,
                reach=None if data["reach"] is None else PoseDMP.from_dict(data["reach"]),
                features=_plain(data["features"], "features"),
                params=SkillParams.from_dict(params),
                demo_info=dict(data["demonstration"]),
                gripper_events=events,
                **parts,
            )
        except (KeyError, TypeError) as exc:
            raise ValueError(f"incomplete skill description: missing {exc}") from exc

    def save(self, path: str | os.PathLike) -> None:
        """Write the skill to one YAML file."""
        with open(path, "w", encoding="utf-8") as handle:
            yaml.safe_dump(self.to_dict(), handle, sort_keys=False, default_flow_style=None,
                           width=100)

    @classmethod
    def load(cls, path: str | os.PathLike) -> Skill:
        """Read a skill written by :meth:`save`."""
        with open(path, encoding="utf-8") as handle:
            try:
                data = yaml.safe_load(handle)
            except yaml.YAMLError as exc:
                raise ValueError(f"{path}: not valid YAML: {exc}") from exc
        return cls.from_dict(data)
