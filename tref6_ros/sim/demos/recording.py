"""One synthetic demonstration: the Cartesian tool path and the Gen3 joint states behind it.

:func:`make_demo` builds a task's plans from the scene's ground truth
(:mod:`tref6_ros.sim.demos.tasks`: one per way of grasping), ranks the arm's IK branches for
them (:mod:`tref6_ros.sim.demos.planning`), and for the best branch that works samples the
segments at the joint-state rate, adds the seeded tremor and solves every waypoint with
:func:`tref6_ros.robot.cartesian_to_joint`, slowing down where a joint would be too fast.
When no branch reaches every waypoint inside the joint limits it is a ``ValueError``.
:func:`start_joint_state` is the arm's joint state at the start of every bag.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from tref6_ros.dmp.params import skill_params
from tref6_ros.robot import TOOL_FRAME, CartesianReport, Gen3, cartesian_to_joint
from tref6_ros.sim.demos.config import load_demo_config, number
from tref6_ros.sim.demos.motion import Samples, Segment, sample_segments, speeds, tremor
from tref6_ros.sim.demos.planning import (
    HUMAN_IK,
    grasp_segments,
    pregrasp_branches,
    rank_branches,
    reach_segments,
    retime,
)
from tref6_ros.sim.demos.tasks import BUILDERS, TaskPlan, Timing
from tref6_ros.sim.scenes import Scene, SceneTruth, make_scene, wrist_observation_pose
from tref6_ros.skill import Demonstration
from tref6_ros.skill.phases import task_start_index

__all__ = ["CAMERAS", "DemoRecording", "make_demo", "start_joint_state", "wrap_joints"]

CAMERAS = ("fixed", "wrist")
#: Streams of the generator's random numbers (the scenes use [seed, 0] and [seed, 1]).
_TREMOR_STREAM = 2
#: Below this nominal speed (m/s, rad/s) the arm counts as still: no tremor at all.
_STILL_SPEED = 1e-6
#: Times a demonstration is slowed down where a joint is too fast before giving up.
_RETIMINGS = 3


def _check_task(task: str) -> None:
    if task not in BUILDERS:
        raise ValueError(f"unknown task {task!r}; tasks: {sorted(BUILDERS)}")


def _check_camera(camera: str) -> None:
    if camera not in CAMERAS:
        raise ValueError(f"camera must be one of {CAMERAS}, got {camera!r}")


def start_joint_state(task: str, variation: str = "demo", camera: str = "fixed",
                      model: Gen3 | None = None, config: dict | None = None) -> np.ndarray:
    """The arm's joint state (7,) at the start of a bag of ``task`` / ``variation``.

    ``config/demos.yaml``'s ``start`` section names it per camera: ``observation`` (the IK
    solution of the task's wrist observation pose, so that the wrist camera sees the work
    area: the same pose for every variation of a task) or a named pose of
    :data:`tref6_ros.robot.NAMED_POSES` (``home`` by default for the fixed camera).
    ``variation`` is checked but no start pose depends on it.

    Raises
    ------
    ValueError
        For an unknown task, variation or camera, or an unreachable observation pose.
    """
    _check_task(task)
    _check_camera(camera)
    from tref6_ros.sim.scenes import list_variations

    if variation not in list_variations(task, include_demo=True):
        raise ValueError(f"unknown {task} variation {variation!r}; "
                         f"known: {list_variations(task, include_demo=True)}")
    cfg = load_demo_config() if config is None else config
    model = Gen3() if model is None else model
    choice = cfg["start"].get(camera)
    if choice != "observation":
        return model.named_pose(str(choice))
    target = wrist_observation_pose(task)
    for seed in ("home", "retract"):
        result = model.solve(target, model.named_pose(seed), "end_effector_link", restarts=0,
                             **HUMAN_IK)
        if result.converged:
            return result.q
    raise ValueError(f"the {task} observation pose is out of the arm's reach "
                     f"(best residual {result.position_error * 1e3:.1f} mm)")


def wrap_joints(q: np.ndarray, continuous: np.ndarray) -> np.ndarray:
    """Continuous joints wrapped to [-pi, pi), as the real arm reports them."""
    q = np.array(q, dtype=float)
    q[..., continuous] = (q[..., continuous] + np.pi) % (2.0 * np.pi) - np.pi
    return q


@dataclass(frozen=True, eq=False)
class DemoRecording:
    """A synthetic kinesthetic demonstration of one task in one scene.

    Attributes
    ----------
    task, variation, seed, camera
        What was asked of :func:`make_demo`.
    truth
        The scene's ground truth.
    demonstration
        Tool (``tool_frame``) poses in ``base_link`` with the gripper signal (0 open, 1 closed).
    joint_names
        ``joint_1`` ... ``joint_7``.
    joint_positions, joint_velocities
        (T, 7) rad, rad/s; continuous joints unwrapped along the motion.
    gripper_joint, gripper_positions, gripper_velocities
        The Robotiq joint and its (T,) positions (0.0 open ... 0.8 closed) and velocities.
    phases
        Segment name -> sample slice (``rest``, ``reach``, ``approach``, ``close``, ``hold``,
        then the task's own).
    task_start_index
        First task-phase sample: where the gripper signal reaches the skill's
        ``gripper_closed_threshold`` (config/dmp.yaml), as the skill splits it.
    geometry
        Task facts the motion was built on (arc radius and angle, release point, loop
        centre...), numpy values.
    report
        :class:`tref6_ros.robot.CartesianReport` of the joint solution.
    continuous
        (7,) which joints are continuous.
    """

    task: str
    variation: str
    seed: int
    camera: str
    truth: SceneTruth
    demonstration: Demonstration
    joint_names: tuple[str, ...]
    joint_positions: np.ndarray
    joint_velocities: np.ndarray
    gripper_joint: str
    gripper_positions: np.ndarray
    gripper_velocities: np.ndarray
    phases: dict[str, slice]
    task_start_index: int
    geometry: dict
    report: CartesianReport
    continuous: np.ndarray

    @property
    def times(self) -> np.ndarray:
        """(T,) sample times, s from the start."""
        return self.demonstration.times

    @property
    def start_joints(self) -> np.ndarray:
        """The arm's joint state at t = 0."""
        return self.joint_positions[0]

    def joint_state_positions(self, wrap: bool = True) -> np.ndarray:
        """(T, 8) positions as ``/joint_states`` carries them: the arm (continuous joints
        wrapped to [-pi, pi) like the real arm's, unless ``wrap`` is False), then the gripper.
        """
        arm = wrap_joints(self.joint_positions, self.continuous) if wrap else self.joint_positions
        return np.column_stack([arm, self.gripper_positions])

    def joint_state_velocities(self) -> np.ndarray:
        """(T, 8) velocities in the order of :meth:`joint_state_positions`."""
        return np.column_stack([self.joint_velocities, self.gripper_velocities])

    def task_phase(self) -> tuple[np.ndarray, np.ndarray]:
        """(times, positions) of the task phase: what influence inference is fitted on."""
        k = self.task_start_index
        return self.times[k:] - self.times[k], self.demonstration.positions[k:]

    def summary(self) -> dict:
        """JSON-ready facts: phases (sample ranges and times), geometry, joint-solution stats."""
        def plain(v: object) -> object:
            return np.asarray(v).tolist() if isinstance(v, np.ndarray | np.floating) else v

        t = self.times
        return {
            "task": self.task,
            "variation": self.variation,
            "seed": self.seed,
            "frame": TOOL_FRAME,
            "samples": int(t.size),
            "duration_s": float(t[-1]),
            "task_start_index": self.task_start_index,
            "task_start_s": float(t[self.task_start_index]),
            "phases": {name: {"start": s.start, "stop": s.stop, "start_s": float(t[s.start]),
                              "stop_s": float(t[s.stop - 1])} for name, s in self.phases.items()},
            "geometry": {k: plain(v) for k, v in self.geometry.items()},
            "start_joint_state": self.start_joints.tolist(),
            "ik_worst_position_error_m": float(np.max(self.report.position_error)),
            "max_joint_speed_rad_s": float(np.max(np.abs(self.joint_velocities))),
        }


def _tremored(samples: Samples, cfg: dict,
              rng: np.random.Generator) -> tuple[np.ndarray, Rotation]:
    """Nominal poses plus the seeded tremor (across contacts only its compliant fraction).

    The tremor is signal-dependent, as human motor noise is (Harris and Wolpert, 1998): it
    scales with the nominal speed up to ``reference_speed`` (angular: ``reference_turn``), so
    the arm is still where the motion stops.
    """
    tr = cfg["tremor"]
    rate = number(cfg["rates"], "joint_states_hz", "rates")
    n = samples.times.size
    cutoff = number(tr, "cutoff_hz", "tremor")
    linear, angular = speeds(samples.times, samples.positions, samples.rotations)
    shake = tremor(n, rate, number(tr, "position_rms", "tremor"), cutoff, rng)
    linear[linear < _STILL_SPEED] = 0.0
    angular[angular < _STILL_SPEED] = 0.0
    shake *= np.clip(linear / number(tr, "reference_speed", "tremor"), 0.0, 1.0)[:, None]
    compliance = number(tr, "contact_compliance", "tremor")
    free = samples.free
    shake = (np.einsum("nij,nj->ni", free, shake)
             + compliance * np.einsum("nij,nj->ni", np.eye(3) - free, shake))
    turn = tremor(n, rate, np.radians(number(tr, "rotation_rms_deg", "tremor")), cutoff, rng)
    turn *= np.clip(angular / number(tr, "reference_turn", "tremor"), 0.0, 1.0)[:, None]
    return samples.positions + shake, Rotation.from_rotvec(turn) * samples.rotations


def make_demo(task: str, variation: str = "demo", seed: int = 0, *, camera: str = "fixed",
              scene: Scene | None = None, config: dict | None = None,
              model: Gen3 | None = None) -> DemoRecording:
    """A kinematically feasible Gen3 demonstration of ``task`` in a scene.

    Parameters
    ----------
    task
        ``"peg"``, ``"door"`` or ``"wiping"``.
    variation
        The scene (``"demo"``: the task's demonstration scene).
    seed
        Seeds the tremor (and the scene, when ``scene`` is not given).
    camera
        ``"fixed"`` or ``"wrist"``: decides the start joint state (:func:`start_joint_state`).
    scene
        The scene whose truth the motion is built from; rendered small and noise-free from
        (task, variation, seed) when not given (only its truth is used).
    config
        The demos configuration (default ``config/demos.yaml``).
    model
        The arm model (default a fresh :class:`tref6_ros.robot.Gen3`).

    Raises
    ------
    ValueError
        For unknown names, or when no way of grasping and no arm branch reaches every
        waypoint inside the joint limits (the message gives the last attempt's reason).
    """
    _check_task(task)
    _check_camera(camera)
    if not isinstance(seed, int | np.integer) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    cfg = load_demo_config() if config is None else config
    model = Gen3() if model is None else model
    if scene is None:
        scene = make_scene(task, variation, int(seed), noise=False, resolution=(80, 60))
    elif (scene.task, scene.variation) != (task, variation):
        raise ValueError(f"scene is {scene.task}/{scene.variation}, not {task}/{variation}")
    q_start = start_joint_state(task, variation, camera, model, cfg)
    timing = Timing(cfg["timing"])
    start_rot = Rotation.from_matrix(model.fk(q_start, TOOL_FRAME)[:3, :3])
    plans = BUILDERS[task](scene.truth, start_rot, cfg)
    tails = [grasp_segments(plan, timing) + plan.segments for plan in plans]
    branches, failures = [], []
    for i, (plan, tail) in enumerate(zip(plans, tails, strict=True)):
        try:
            branches += pregrasp_branches(model, plan, tail, q_start, i)
        except ValueError as exc:
            failures.append(str(exc))
    for branch in rank_branches(branches):
        segments = reach_segments(model, q_start, branch.q, timing) + tails[branch.plan]
        try:
            motion = _realise(segments, model, q_start, cfg, int(seed))
        except ValueError as exc:
            failures.append(str(exc))
            continue
        return _recording(task, variation, int(seed), camera, scene, plans[branch.plan],
                          motion, model, cfg)
    raise ValueError(f"{task}/{variation} demonstration is infeasible on the Gen3 from its "
                     f"start state ({len(branches)} arm branches tried); the last attempt: "
                     f"{failures[-1]}")


def _realise(segments: list[Segment], model: Gen3, q_start: np.ndarray, cfg: dict,
             seed: int) -> tuple:
    """Sample, add tremor, solve the joints; slow down segments with too fast joints.

    Returns ``(samples, positions, quaternions, q, dq, report)``.

    Raises
    ------
    ValueError
        If a waypoint is unreachable or a joint stays faster than its limit.
    """
    rate = number(cfg["rates"], "joint_states_hz", "rates")
    allowed = model.limits.velocity * number(cfg["timing"], "joint_speed_fraction", "timing")
    for _ in range(_RETIMINGS + 1):
        samples = sample_segments(segments, rate)
        positions, rotations = _tremored(samples, cfg, np.random.default_rng(
            [seed, _TREMOR_STREAM]))
        quats = rotations.as_quat()
        q, report = cartesian_to_joint(model, positions, quats, q_start, frame=TOOL_FRAME,
                                       **HUMAN_IK)
        report.raise_if_unreachable()
        dq = np.gradient(q, samples.times, axis=0)
        segments, worst = retime(segments, samples.segment, np.abs(dq), allowed)
        if worst <= 1.0:
            break
    over = np.abs(dq) > model.limits.velocity
    if over.any():
        t, j = np.argwhere(over)[0]
        raise ValueError(f"{model.joint_names[j]} moves at {abs(dq[t, j]):.2f} rad/s at "
                         f"t = {samples.times[t]:.2f} s, above its "
                         f"{model.limits.velocity[j]:.2f} rad/s limit")
    return samples, positions, quats, q, dq, report


def _recording(task: str, variation: str, seed: int, camera: str, scene: Scene,
               plan: TaskPlan, motion: tuple, model: Gen3, cfg: dict) -> DemoRecording:
    """Assemble the :class:`DemoRecording` of a realised motion."""
    samples, positions, quats, q, dq, report = motion
    times = samples.times
    grip = cfg["gripper"]
    g_open, g_closed = number(grip, "open", "gripper"), number(grip, "closed", "gripper")
    knuckle = g_open + samples.gripper * (g_closed - g_open)
    demo = Demonstration(times, positions, quats, samples.gripper)
    threshold = skill_params().gripper_closed_threshold
    return DemoRecording(
        task=task, variation=variation, seed=seed, camera=camera, truth=scene.truth,
        demonstration=demo, joint_names=tuple(model.joint_names), joint_positions=q,
        joint_velocities=dq, gripper_joint=str(grip["joint"]), gripper_positions=knuckle,
        gripper_velocities=np.gradient(knuckle, times), phases=samples.phase_slices(),
        task_start_index=task_start_index(demo, threshold), geometry=plan.geometry,
        report=report,
        continuous=np.asarray(model.continuous, dtype=bool).copy(),
    )
