"""The whole TReF-6 chain in one process, on the synthetic scenes: demo -> skill -> new scene.

The same core calls the ROS nodes make, in the same order, without a ROS graph:

1. :func:`learn_demo`: the task's demonstration (:func:`tref6_ros.sim.demos.make_demo`: Gen3
   joint states through the model, human-like timing, tremor), influence inference on its task
   phase (read by :func:`tref6_ros.skill.reading.read`, as every node reads it: the poses while
   the gripper is closed; arc-length parameterisation, as infer_node),
   the two-phase description and the demo frame on the start image (as ground_node), and
   :meth:`Skill.learn` (as dmp_node).
2. :func:`run_variation`: the new scene's image, grounding with the demo's descriptions, then
   :func:`~tref6_ros.pipeline.motion.plan_motion` (generalisation, IK, time parameterisation,
   validator) from the arm's start joint state, and the task's success criterion
   (:mod:`tref6_ros.pipeline.success`) on the planned motion through forward kinematics. The
   criterion judges the motion as if the object were held: a run whose interaction point (the
   grasp, the handle) was grounded more than 3 cm from the true one fails as a wrong segment.

Every failure is caught and classified (:data:`REASONS`): perception (no segment, wrong
segment, bad normal), reachability (IK), trajectory rejected (timing, validator), or the motion
missing the task (criterion).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tref6_ros.config import task_label
from tref6_ros.frames import TaskFrame
from tref6_ros.influence import infer_influence_point
from tref6_ros.parameters import defaults
from tref6_ros.perception.grounding import (
    Descriptions,
    Segmenter,
    TaskFrameResult,
    describe,
    extract_task_frame,
    make_segmenter,
    make_vlm,
)
from tref6_ros.perception.scene_points import scene_points
from tref6_ros.pipeline.evaluation import judge_poses
from tref6_ros.pipeline.motion import Motion, MotionRefused, plan_motion
from tref6_ros.pipeline.success import frame_errors, load_criteria, report_line
from tref6_ros.robot import TOOL_FRAME, Gen3
from tref6_ros.robot.clearance import ClearanceChecker, Obstacles
from tref6_ros.robot.collision import CollisionModel
from tref6_ros.sim.demos import DemoRecording, make_demo, start_joint_state
from tref6_ros.sim.scenes import Scene, make_scene
from tref6_ros.skill import Demonstration, Skill
from tref6_ros.skill.reading import DemoReading, read

#: Failure reasons, as the paper groups them.
REASONS = {
    "perception: no segment": "grounding found no segment for a description",
    "perception: wrong segment": "the task frame's origin or the interaction point (the "
    "grasp, the handle) is more than 3 cm off the truth",
    "perception: bad normal": "the task frame's z axis is more than 10 deg off the normal",
    "reachability": "IK failed along the path (joint limits, workspace)",
    "trajectory rejected": "time parameterisation or the validator refused the plan",
    "collision": "the validator's collision rule refused the plan (a link near the table, a "
    "scene point or another link)",
    "task missed": "a valid motion that does not meet the task's success criterion",
}
#: A grounded frame this far off the truth is the wrong segment / a bad normal.
WRONG_SEGMENT_M = 0.03
BAD_NORMAL_DEG = 10.0
#: Where the new scene's task frame comes from: grounding in the image, or the ground truth.
PERCEPTION = ("grounded", "truth")
#: Planning settings: dmp_node's defaults (config/schema/dmp_node.yaml).
PLAN = {k: defaults("dmp_node")[k] for k in ("dt", "velocity_fraction", "max_duration")}
#: The collision check's settings: dmp_node's and ground_node's defaults.
COLLISION = {k: defaults("dmp_node")[k] for k in ("clearance", "table_height", "contact_radius")}
VOXEL = defaults("ground_node")["scene_points_voxel"]


@dataclass
class Learnt:
    """A task's demonstration and everything learnt from it."""

    task: str
    camera: str
    recording: DemoRecording
    scene: Scene
    influence_point: np.ndarray
    descriptions: Descriptions
    grounding: TaskFrameResult
    skill: Skill
    seconds: dict[str, float] = field(default_factory=dict)


@dataclass
class Outcome:
    """One variation's run: success, the failing stage and reason, and the measured facts."""

    task: str
    variation: str
    ok: bool
    reason: str = ""
    detail: str = ""
    frame: dict[str, float] = field(default_factory=dict)
    report: dict[str, Any] = field(default_factory=dict)
    motion: Motion | None = None
    tool_poses: np.ndarray | None = None
    seconds: dict[str, float] = field(default_factory=dict)


def scene_layout(task: str, mode: str) -> str:
    """Where a run's objects stand: the baseline's privileged set-up puts the peg task's objects
    and rods, and the wiping task's brush and board, at the demonstration's places (the paper,
    Section "Privileged baselines"); everything else runs in the variation's own layout.
    """
    return "demo" if mode == "baseline" and task in ("peg", "wiping") else "variation"


def _scene(task: str, variation: str, camera: str, *, seed: int, noise: bool,
           layout: str = "variation", cfg: dict | None = None) -> Scene:
    return make_scene(task, variation, seed=seed, noise=noise, camera=camera, layout=layout,
                      cfg=cfg)


def demo_influence(demo: Demonstration, *, estimator: str = "tref6", seed: int = 0
                   ) -> tuple[Any, DemoReading]:
    """The influence-point estimate of ``demo``'s task phase, and the reading it was fitted on.

    As infer_node fits a demonstration path: the tool poses while the gripper is closed
    (:func:`~tref6_ros.skill.reading.read`), arc-length parameterisation.
    """
    reading = read(demo)
    phase = reading.task_phase
    estimate = infer_influence_point(reading.positions[phase], demo.times[phase],
                                     method=estimator, parameterization="arc_length", seed=seed)
    return estimate, reading


def learn_demo(
    task: str,
    *,
    camera: str = "fixed",
    estimator: str = "tref6",
    noise: bool = True,
    seed: int = 0,
    segmenter: Segmenter | None = None,
) -> Learnt:
    """Learn ``task``'s skill from its demonstration scene, as the nodes do.

    Raises
    ------
    ValueError
        When a step fails (the message names it): a demonstration that cannot be learnt
        fails every variation, so the caller reports it once.
    """
    clock: dict[str, float] = {}
    t0 = time.perf_counter()
    recording = make_demo(task, "demo", seed=seed, camera=camera)
    scene = _scene(task, "demo", camera, seed=seed, noise=noise)
    clock["demo"] = time.perf_counter() - t0
    demo = recording.demonstration
    t0 = time.perf_counter()
    estimate, reading = demo_influence(demo, estimator=estimator, seed=seed)
    clock["influence"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    vlm = make_vlm("offline", task_label=task_label(task),
                   **({} if reading.close is None else {"interaction_index": reading.close}))
    try:
        descriptions = describe(scene.rgb, scene.camera, reading.positions, estimate.point,
                                depth=scene.depth, vlm=vlm)
        grounding = extract_task_frame(scene.rgb, scene.depth, scene.camera, estimate.point,
                                       descriptions.feature, descriptions.interaction,
                                       segmenter=segmenter or make_segmenter("offline"))
    except ValueError as exc:
        raise ValueError(f"grounding the {task} demonstration: {exc}") from None
    clock["ground_demo"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    skill = Skill.learn(demo, grounding.frame, features=descriptions.features())
    clock["learn"] = time.perf_counter() - t0
    return Learnt(task, camera, recording, scene, np.asarray(estimate.point), descriptions,
                  grounding, skill, clock)


def _classify_frame(errors: dict[str, float]) -> str:
    if max(errors["origin_m"], errors.get("interaction_m", 0.0)) > WRONG_SEGMENT_M:
        return "perception: wrong segment"
    if errors["z_angle_deg"] > BAD_NORMAL_DEG:
        return "perception: bad normal"
    return ""


def run_variation(
    learnt: Learnt,
    variation: str,
    *,
    mode: str = "tref6",
    goal_scaling: str | None = None,
    noise: bool = True,
    seed: int = 0,
    perception: str = "grounded",
    model: Gen3 | None = None,
    segmenter: Segmenter | None = None,
    criteria: dict | None = None,
    collision: CollisionModel | None = None,
    cfg: dict | None = None,
) -> Outcome:
    """Generalise ``learnt`` to ``variation`` and judge the planned motion.

    ``mode="baseline"`` is the paper's privileged DMP: the scene laid out at the
    demonstration's places (peg, wiping), the true interaction point given as the task
    start, the motion not re-oriented. ``perception="truth"`` takes the task frame and the
    interaction point from the scene's ground truth instead of grounding them (what the
    rest of the chain can do with perfect perception). With a ``collision`` model the plan is
    checked against the table and the scene's points as ground_node publishes them
    (:func:`scene_clearance`). ``cfg`` is the scenes configuration that names ``variation``
    (a randomised variant's; ``config/scenes.yaml`` when None). Never raises for a failing
    variation: the :class:`Outcome` says why it failed.
    """
    if perception not in PERCEPTION:
        raise ValueError(f"perception must be one of {PERCEPTION}, got {perception!r}")
    model = model or Gen3()
    task, camera = learnt.task, learnt.camera
    out = Outcome(task, variation, ok=False)
    layout = scene_layout(task, mode)
    t0 = time.perf_counter()
    scene = _scene(task, variation, camera, seed=seed, noise=noise, layout=layout, cfg=cfg)
    # No start pose depends on the variation: a drawn one starts where the demo's does.
    q_start = start_joint_state(task, variation if cfg is None else "demo", camera,
                                model=model)
    out.seconds["scene"] = time.perf_counter() - t0
    truth = scene.truth
    frame, task_start = learnt.skill.frame, truth.interaction_point
    if mode != "baseline" and perception == "truth":
        frame = TaskFrame.from_normal_and_interaction(truth.influence_point, truth.surface_normal,
                                                      truth.interaction_point)
    elif mode != "baseline":
        t0 = time.perf_counter()
        features = learnt.skill.features
        try:
            result = extract_task_frame(scene.rgb, scene.depth, scene.camera, None,
                                        features["feature"], features["interaction"],
                                        segmenter=segmenter or make_segmenter("offline"))
        except ValueError as exc:
            out.reason, out.detail = "perception: no segment", str(exc)
            return out
        out.seconds["ground"] = time.perf_counter() - t0
        frame, task_start = result.frame, result.interaction_point
        out.frame = frame_errors(frame.origin, frame.rotation, truth)
        out.frame["interaction_m"] = float(np.linalg.norm(task_start - truth.interaction_point))
    t0 = time.perf_counter()
    clearance = None if collision is None else scene_clearance(collision, scene)
    try:
        out.motion = plan_motion(learnt.skill, model, frame, q_start, mode=mode,
                                 goal_scaling=goal_scaling or learnt.skill.params.goal_scaling,
                                 task_start=task_start, clearance=clearance, **PLAN)
    except MotionRefused as exc:
        out.seconds["plan"] = time.perf_counter() - t0
        reachability = exc.stage in ("reachability", "inverse kinematics")
        out.reason = _classify_frame(out.frame) if out.frame else ""
        rejected = "collision" if "[collision]" in str(exc) else "trajectory rejected"
        out.reason = out.reason or ("reachability" if reachability else rejected)
        out.detail = str(exc)
        return out
    out.seconds["plan"] = time.perf_counter() - t0
    out.report, out.tool_poses = judge(learnt, out.motion, truth,
                                          criteria or load_criteria(), model)
    out.ok = bool(out.report["ok"])
    off = out.frame.get("interaction_m", 0.0)
    if out.ok and off > WRONG_SEGMENT_M:  # the criterion judges the motion as if it held it
        out.ok, out.reason = False, "perception: wrong segment"
        out.detail = (f"the interaction point (grasp, handle) was grounded {off * 100:.0f} cm "
                      f"from the true one; {report_line(task, out.report)}")
    elif not out.ok:
        out.reason = (_classify_frame(out.frame) if out.frame else "") or "task missed"
        out.detail = report_line(task, out.report)
    return out


def scene_clearance(collision: CollisionModel, scene: Scene, **settings: float
                    ) -> ClearanceChecker:
    """dmp_node's collision check for a scene: its points as ground_node publishes them.

    ``settings`` override dmp_node's defaults (``clearance``, ``table_height``,
    ``contact_radius``).
    """
    options = {**COLLISION, **settings}
    obstacles = Obstacles(scene_points(scene.depth, scene.camera, VOXEL),
                          options.pop("table_height"))
    return ClearanceChecker(collision, obstacles, **options)


def judge(learnt: Learnt, motion: Motion, truth: Any, criteria: dict, model: Gen3
          ) -> tuple[dict[str, Any], np.ndarray]:
    """The task's criterion on the planned motion's task phase (tool poses through FK).

    The plan has one joint point per rollout pose (time parameterisation only retimes), so
    the rollout's task-start index is the plan's; wiping is judged over the demonstrated
    stroke's share of the task phase (:func:`~tref6_ros.pipeline.evaluation.task_window`).
    """
    poses = np.asarray(model.fk(motion.plan.positions, TOOL_FRAME)).reshape(-1, 4, 4)
    if len(poses) != len(motion.trajectory.times):
        raise ValueError(f"the plan has {len(poses)} points for {len(motion.trajectory.times)} "
                         "rollout poses: cannot find its task phase")
    stroke: dict[str, Any] = {}
    if learnt.task == "wiping":
        demo = learnt.recording
        wipe = demo.phases["wipe"]
        stroke = {"wipe": (wipe.start, wipe.stop),
                  "demo_task_start": learnt.skill.demo_info["task_start_index"],
                  "demo_samples": len(demo.demonstration),
                  "brush_height": float(demo.geometry["brush_height"])}
    return judge_poses(learnt.task, poses, truth, criteria,
                       task_start=motion.trajectory.task_start_index or 0, **stroke)


__all__ = ["REASONS", "Learnt", "Outcome", "demo_influence", "learn_demo", "run_variation",
           "scene_clearance"]
