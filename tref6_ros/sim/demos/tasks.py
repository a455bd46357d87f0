"""The three demonstrated tasks as chains of segments, built from a scene's ground truth.

Every demonstration starts with the same reach phase (:mod:`tref6_ros.sim.demos.planning`):
still at the start pose, a minimum-jerk swing of the arm to a pre-grasp pose, a slow straight
approach to the scene's interaction point, the gripper closing. A builder here chooses the
grasp and shapes the task phase after it. The task phases are shaped
so that the influence point is where the paper's model puts it, the point the accelerations
(and, after the authors' arc-length resampling, the curvature vectors) are directed to:

* peg: lift the object a little, carry it straight to beside and below the rod top, swing it
  up and over on a circle about the rod top to straight above the rod (curvature towards
  the rod top), pause, lower it onto the rod and open the gripper ``release_height`` above
  the rod top;
* door: pull the handle on its circle about the hinge axis, the tool turning with the door,
  at a near-constant speed (centripetal acceleration towards the axis);
* wiping: lift the brush, carry it to the board, press it on beside the stain, scrub loops
  of an ellipse about the stain's centre on the board (harmonic loops accelerate towards
  their centre), lift it off.

The tool point is the model's ``tool_frame`` (``config/robot.yaml``), placed on the scene's
interaction point: the object's top, the handle's front, the brush's top. A held brush's felt
is ``brush_height`` further along the tool's z axis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from tref6_ros.sim.demos.config import number
from tref6_ros.sim.demos.motion import (
    Segment,
    arc_path,
    ellipse_path,
    line_path,
    still_path,
)
from tref6_ros.sim.scenes import SceneTruth
from tref6_ros.sim.scenes.layout import load_config as load_scene_config

__all__ = ["BUILDERS", "TaskPlan", "Timing", "tool_rotation"]

UP = np.array([0.0, 0.0, 1.0])


def _unit(v: np.ndarray) -> np.ndarray:
    return np.asarray(v, dtype=float) / np.linalg.norm(v)


def tool_rotation(z: np.ndarray, y: np.ndarray) -> Rotation:
    """Tool orientation with its z axis along ``z`` and its y axis (the fingers' closing
    direction) along ``y`` made orthogonal to ``z``.
    """
    z = _unit(z)
    y = _unit(np.asarray(y, dtype=float) - (np.dot(y, z)) * z)
    return Rotation.from_matrix(np.column_stack([np.cross(y, z), y, z]))


def _by_turn(candidates: list[Rotation], reference: Rotation) -> list[Rotation]:
    """Candidate orientations, fewest degrees from ``reference`` first (an easy wrist turn);
    within a degree of each other (a symmetric start pose) they keep their given order.
    """
    angles = np.array([(c * reference.inv()).magnitude() for c in candidates])
    order = sorted(range(len(candidates)), key=lambda i: (round(np.degrees(angles[i])), i))
    return [candidates[i] for i in order]


@dataclass(frozen=True)
class TaskPlan:
    """What a task builder decides: where and how to grasp, and the task phase after it.

    Attributes
    ----------
    pregrasp, grasp
        Tool positions (m, ``base_link``) before the straight approach and at the grasp.
    rotation
        Tool orientation for the approach and the grasp.
    segments
        The task phase, from the closed grasp on.
    geometry
        Facts the task phase was built on (numpy values).
    """

    pregrasp: np.ndarray
    grasp: np.ndarray
    rotation: Rotation
    segments: list[Segment]
    geometry: dict


@dataclass(frozen=True)
class Timing:
    """Segment durations from ``config/demos.yaml``'s ``timing`` section."""

    cfg: dict

    def value(self, key: str) -> float:
        """A timing setting (s, m/s or rad/s)."""
        return number(self.cfg, key, "timing")

    def move(self, length: float, speed_key: str, angle: float = 0.0) -> float:
        """Seconds for ``length`` (m) at the mean speed ``speed_key`` and ``angle`` (rad) of
        tool rotation at ``turn_speed``, never below ``min_segment_s``.
        """
        speed = self.value(speed_key)
        if speed <= 0:
            raise ValueError(f"demos config timing.{speed_key} must be > 0")
        return max(self.value("min_segment_s"), length / speed,
                   angle / self.value("turn_speed"))


def _down(yaw: float) -> Rotation:
    """Tool pointing down, fingers closing along the horizontal direction ``yaw``."""
    return tool_rotation(-UP, np.array([np.cos(yaw), np.sin(yaw), 0.0]))


def peg(truth: SceneTruth, start: Rotation, cfg: dict) -> list[TaskPlan]:
    """Pick the object, bring it beside the rod top, swing it over on the circle about the rod
    top, lower it onto the rod and release it (one plan per way of grasping).
    """
    yaw = float(np.arctan2(truth.interaction_point[1], truth.interaction_point[0]))
    # The fingers close along the arm's radial direction, either way round.
    return [_peg(truth, rot, cfg) for rot in _by_turn([_down(yaw), _down(yaw + np.pi)], start)]


def _peg(truth: SceneTruth, rot: Rotation, cfg: dict) -> TaskPlan:
    timing, task = Timing(cfg["timing"]), cfg["peg"]
    grasp, top = truth.interaction_point, truth.influence_point
    pregrasp = grasp + UP * number(task, "pregrasp_height", "peg")

    radius = number(task, "swing_radius", "peg")
    begin = np.radians(number(task, "swing_start_deg", "peg"))
    towards = (top - grasp) * np.array([1.0, 1.0, 0.0])
    reach = float(np.linalg.norm(towards))
    if not 90.0 <= np.degrees(begin) < 180.0 or reach < radius * np.sin(begin) + 0.05:
        raise ValueError(f"peg demo: the swing (radius {radius} m from {np.degrees(begin):.0f} "
                         f"deg, in [90, 180)) must start >= 5 cm short of the object, which is "
                         f"{reach:.3f} m from the rod")
    towards /= reach
    lifted = grasp + UP * number(task, "lift_height", "peg")
    side = top + radius * (-np.sin(begin) * towards + np.cos(begin) * UP)
    axis = np.cross(UP, towards)  # turns ``side`` up and over the rod top
    apex = top + UP * radius
    release = top + UP * number(task, "release_height", "peg")
    closed = (1.0, 1.0)
    segments = [
        Segment("lift", timing.move(np.linalg.norm(lifted - grasp), "carry_speed"),
                line_path(grasp, lifted, rot), gripper=closed),
        Segment("carry", timing.move(np.linalg.norm(side - lifted), "carry_speed"),
                line_path(lifted, side, rot), gripper=closed),
        Segment("swing", timing.move(radius * begin, "carry_speed"),
                arc_path(side, rot, top, axis, begin, False), profile="cruise",
                gripper=closed, ramp=timing.value("cruise_ramp")),
        Segment("pause", number(task, "apex_pause_s", "peg", 0.01), still_path(apex, rot),
                gripper=closed),
        Segment("lower", timing.move(np.linalg.norm(apex - release), "carry_speed"),
                line_path(apex, release, rot), gripper=closed),
        Segment("release", timing.value("gripper_open_s"), still_path(release, rot),
                gripper=(1.0, 0.0)),
        Segment("end", timing.value("hold_s"), still_path(release, rot)),
    ]
    geometry = {"release_point": release, "apex": apex, "swing_centre": top,
                "swing_radius": radius, "swing_axis": axis,
                "swing_deg": float(np.degrees(begin)), "object_height": float(grasp[2])}
    return TaskPlan(pregrasp, grasp, rot, segments, geometry)


def door(truth: SceneTruth, start: Rotation, cfg: dict) -> list[TaskPlan]:
    """Grasp the handle and pull it on its circle about the hinge axis (one plan per way of
    grasping).
    """
    normal, axis = truth.surface_normal, truth.constraint.vector
    across = np.cross(axis, -normal)  # the fingers close across the bar (parallel to the axis)
    ways = [tool_rotation(-normal, across), tool_rotation(-normal, -across)]
    return [_door(truth, rot, cfg) for rot in _by_turn(ways, start)]


def _door(truth: SceneTruth, rot: Rotation, cfg: dict) -> TaskPlan:
    timing, task = Timing(cfg["timing"]), cfg["door"]
    grasp, normal = truth.interaction_point, truth.surface_normal
    centre, axis = truth.influence_point, truth.constraint.vector
    pregrasp = grasp + normal * number(task, "pregrasp_distance", "door")

    rel = grasp - centre
    radius = float(np.linalg.norm(rel - np.dot(rel, axis) * axis))
    angle = np.radians(number(task, "opening_deg", "door"))

    def along_arc(positions: np.ndarray) -> np.ndarray:
        tangent = np.cross(axis, positions - centre)
        tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
        return tangent[:, :, None] * tangent[:, None, :]

    closed = (1.0, 1.0)
    end_pos, end_rot = arc_path(grasp, rot, centre, axis, angle, True)(np.ones(1))
    segments = [
        Segment("pull", timing.move(radius * angle, "pull_speed", angle),
                arc_path(grasp, rot, centre, axis, angle, True), profile="cruise",
                gripper=closed, free=along_arc, ramp=timing.value("cruise_ramp")),
        Segment("end", timing.value("hold_s"), still_path(end_pos[0], end_rot[0]),
                gripper=closed, free=along_arc),
    ]
    geometry = {"hinge_point": centre, "axis": axis, "radius": radius,
                "opening_deg": float(np.degrees(angle))}
    return TaskPlan(pregrasp, grasp, rot, segments, geometry)


def _brush_height() -> float:
    """Height of the whiteboard brush (felt + body): its felt is this far below the grasp."""
    brush = load_scene_config()["wiping"]["brush"]
    return float(brush["size"][2]) + float(brush["felt"])


def wiping(truth: SceneTruth, start: Rotation, cfg: dict) -> list[TaskPlan]:
    """Pick the brush, press it on the board beside the stain, scrub loops about the stain
    (one plan per way of grasping).
    """
    grasp = truth.interaction_point
    brush_yaw = np.radians(float(load_scene_config()["wiping"]["brush"].get("yaw", 0.0)))
    # The fingers close across the brush's width (perpendicular to its heading); of the two
    # ways, the one nearer the arm's radial direction first.
    radial = float(np.arctan2(grasp[1], grasp[0]))
    ways = sorted([brush_yaw + np.pi / 2, brush_yaw - np.pi / 2],
                  key=lambda w: abs(np.angle(np.exp(1j * (w - radial)))))
    return [_wiping(truth, rot, cfg) for rot in _by_turn([_down(w) for w in ways], start)]


def _wiping(truth: SceneTruth, rot: Rotation, cfg: dict) -> TaskPlan:
    timing, task = Timing(cfg["timing"]), cfg["wiping"]
    grasp, normal, stain = truth.interaction_point, truth.surface_normal, truth.influence_point
    pregrasp = grasp + UP * number(task, "pregrasp_height", "wiping")

    height = _brush_height()
    up_slope = _unit(np.asarray(truth.params["board_up"], dtype=float))
    across = _unit(np.cross(normal, up_slope))
    centre = stain + normal * height  # the tool point while the felt is on the stain
    a, b = number(task, "loop_across", "wiping"), number(task, "loop_along", "wiping")
    loops = number(task, "loops", "wiping", 0.5)
    contact = centre + a * across
    align, _ = Rotation.align_vectors([-normal], [rot.apply([0.0, 0.0, 1.0])])
    board_rot = align * rot
    lifted = grasp + UP * number(task, "lift_height", "wiping")
    pre = contact + normal * number(task, "contact_distance", "wiping")
    liftoff = contact + normal * number(task, "liftoff_distance", "wiping")
    turn = (board_rot * rot.inv()).magnitude()
    in_plane = np.eye(3) - np.outer(normal, normal)
    closed = (1.0, 1.0)
    segments = [
        Segment("lift", timing.move(np.linalg.norm(lifted - grasp), "carry_speed"),
                line_path(grasp, lifted, rot), gripper=closed),
        Segment("carry", timing.move(np.linalg.norm(pre - lifted), "carry_speed", turn),
                line_path(lifted, pre, rot, board_rot), gripper=closed),
        Segment("press", timing.move(np.linalg.norm(contact - pre), "approach_speed"),
                line_path(pre, contact, board_rot), gripper=closed),
        Segment("wipe", loops / number(task, "loop_hz", "wiping"),
                ellipse_path(centre, a * across, b * up_slope, loops, board_rot),
                profile="cruise", gripper=closed, ramp=timing.value("cruise_ramp"),
                free=lambda p: np.broadcast_to(in_plane, (len(p), 3, 3))),
        Segment("liftoff", timing.move(np.linalg.norm(liftoff - contact), "approach_speed"),
                line_path(contact, liftoff, board_rot), gripper=closed),
    ]
    geometry = {"loop_centre": centre, "plane_normal": normal, "plane_point": stain,
                "brush_height": height, "loop_across": a * across, "loop_along": b * up_slope}
    return TaskPlan(pregrasp, grasp, rot, segments, geometry)


#: Task name -> builder ``(truth, start tool orientation, demos config) -> [TaskPlan]``, the
#: preferred way of grasping first.
BUILDERS = {"peg": peg, "door": door, "wiping": wiping}
