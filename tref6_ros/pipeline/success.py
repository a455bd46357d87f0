"""Success criteria of the three tasks, judged by geometry against a scene's ground truth.

The same functions judge ``tref6-demo``'s executed motion and every row of the task benchmark
(``tref6-bench tasks``); the thresholds are in ``config/success.yaml``:

- door (:func:`door_report`): the handle's path stays within 2 cm of the true arc about the
  new hinge axis and opens the door at least 60 degrees;
- peg-in-hole (:func:`peg_report`): the release point lies within 1 cm of the rod's axis and
  0..3 cm above its top, the last 3 cm of the approach coming from above;
- wiping (:func:`wiping_report`): the brush's felt stays within 5 mm of the board's plane for
  at least 90 % of the stroke and passes over the stain's centre.

``truth`` is a :class:`tref6_ros.sim.scenes.SceneTruth` (or anything with its attributes).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from tref6_ros.config import load_yaml


def load_criteria() -> dict[str, Any]:
    """The success thresholds of ``config/success.yaml`` (a fresh copy)."""
    return dict(load_yaml("success.yaml")["criteria"])


def angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    """Angle between two vectors in degrees."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    cos = float(a @ b / (np.linalg.norm(a) * np.linalg.norm(b)))
    return float(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))))


def frame_errors(origin: np.ndarray, rotation: np.ndarray, truth: Any) -> dict[str, float]:
    """A task frame against the truth: origin to the true influence point, z to the normal.

    Also the rotation angle to the frame built from the true influence point, normal and
    interaction point (``TaskFrame.from_normal_and_interaction``, the paper's construction).
    """
    from tref6_ros.frames import TaskFrame

    true = TaskFrame.from_normal_and_interaction(truth.influence_point, truth.surface_normal,
                                                 truth.interaction_point)
    relative = np.asarray(rotation).T @ true.rotation
    turn = float(np.degrees(np.arccos(np.clip((np.trace(relative) - 1.0) / 2.0, -1.0, 1.0))))
    return {
        "origin_m": float(np.linalg.norm(np.asarray(origin) - truth.influence_point)),
        "z_angle_deg": angle_deg(np.asarray(rotation)[:, 2], truth.surface_normal),
        "rotation_deg": turn,
    }


def door_report(positions: np.ndarray, truth: Any, criteria: dict) -> dict[str, Any]:
    """How a tool path (N, 3) of the task phase follows the new door's arc.

    The true arc: the circle about the hinge axis (``truth.constraint``; a positive turn opens
    the door) through the true handle point (``truth.interaction_point``). Deviation of a
    sample: its distance to that circle (radial and along the axis); opening: the turn about
    the axis from the handle point to the last sample.
    """
    p = np.atleast_2d(np.asarray(positions, dtype=float))
    centre, axis = truth.constraint.point, truth.constraint.vector
    handle = truth.interaction_point - centre
    h0 = float(handle @ axis)
    radius = float(np.linalg.norm(handle - h0 * axis))
    d = p - centre
    along = d @ axis
    radial = np.linalg.norm(d - along[:, None] * axis, axis=1)
    deviation = np.hypot(radial - radius, along - h0)
    v0 = handle - h0 * axis
    v = d - along[:, None] * axis
    turn = np.degrees(np.arctan2(np.cross(v0, v) @ axis, v @ v0))
    out = {
        "criteria": f"handle path within {criteria['door_max_deviation_m'] * 100:.0f} cm of the "
                    f"true arc about the new hinge axis, door opened >= "
                    f"{criteria['door_min_opening_deg']:.0f} deg",
        "samples": len(p),
        "radius_m": radius,
        "max_deviation_m": float(deviation.max()),
        "mean_deviation_m": float(deviation.mean()),
        "opening_deg": float(turn[-1]),
        "max_opening_deg": float(turn.max()),
    }
    out["ok"] = bool(out["max_deviation_m"] <= criteria["door_max_deviation_m"]
                     and out["opening_deg"] >= criteria["door_min_opening_deg"])
    return out


def peg_report(positions: np.ndarray, truth: Any, criteria: dict) -> dict[str, Any]:
    """Where a tool path (N, 3) of the task phase releases the object, against the rod.

    The release point is the path's last sample (the demonstration opens the gripper there and
    holds still). The approach is the direction over the last 3 cm of path before it.
    """
    p = np.atleast_2d(np.asarray(positions, dtype=float))
    top, up = truth.influence_point, truth.constraint.vector
    release = p[-1]
    rel = release - top
    height = float(rel @ up)
    axis_distance = float(np.linalg.norm(rel - height * up))
    far = np.flatnonzero(np.linalg.norm(p - release, axis=1) >= 0.03)
    approach = angle_deg(release - p[far[-1]], -up) if far.size else float("nan")
    lo, hi = criteria["peg_height_m"]
    out = {
        "criteria": f"release point within {criteria['peg_axis_m'] * 100:.0f} cm of the rod's "
                    f"axis and {lo * 100:.0f}..{hi * 100:.0f} cm above its top, the last 3 cm "
                    f"of the approach within {criteria['peg_approach_deg']:.0f} deg of straight "
                    "down",
        "samples": len(p),
        "release_point": release.round(4).tolist(),
        "axis_distance_m": axis_distance,
        "height_above_top_m": height,
        "approach_from_vertical_deg": approach,
    }
    out["ok"] = bool(axis_distance <= criteria["peg_axis_m"] and lo <= height <= hi
                     and approach <= criteria["peg_approach_deg"])
    return out


def wiping_report(poses: np.ndarray, truth: Any, brush_height: float, criteria: dict
                  ) -> dict[str, Any]:
    """How the brush's felt follows the board during the stroke: tool poses (N, 4, 4).

    The felt is ``brush_height`` along the tool's z axis from the tool point. Reported: its
    distance to the true board plane, the fraction of the stroke within the criterion, and
    its closest approach (in the plane) to the stain's centre, which passes over the stain
    when it is within the stain's radius.
    """
    poses = np.asarray(poses, dtype=float).reshape(-1, 4, 4)
    felt = poses[:, :3, 3] + brush_height * poses[:, :3, 2]
    normal, point = truth.constraint.vector, truth.constraint.point
    distance = np.abs((felt - point) @ normal)
    stain = truth.influence_point
    offset = felt - stain
    in_plane = np.linalg.norm(offset - (offset @ normal)[:, None] * normal, axis=1)
    radius = float(truth.params.get("stain_radius", 0.028))
    within = float(np.mean(distance <= criteria["wiping_plane_m"])) if len(felt) else 0.0
    out = {
        "criteria": f"felt within {criteria['wiping_plane_m'] * 1e3:.0f} mm of the board's plane "
                    f"for >= {criteria['wiping_fraction'] * 100:.0f} % of the stroke, passing "
                    f"within the stain's radius ({radius * 100:.1f} cm) of its centre",
        "samples": len(felt),
        "fraction_within": within,
        "median_plane_distance_m": float(np.median(distance)) if len(felt) else float("nan"),
        "max_plane_distance_m": float(distance.max()) if len(felt) else float("nan"),
        "closest_to_stain_m": float(in_plane.min()) if len(felt) else float("nan"),
        "stroke_centre_to_stain_m": float(np.linalg.norm(
            np.mean(offset - (offset @ normal)[:, None] * normal, axis=0))) if len(felt)
        else float("nan"),
    }
    out["ok"] = bool(len(felt) and within >= criteria["wiping_fraction"]
                     and out["closest_to_stain_m"] <= radius)
    return out


def phase_window(demo_phase: tuple[int, int], demo_task_start: int, demo_samples: int,
                 rollout_task_start: int, rollout_samples: int) -> tuple[int, int]:
    """Rollout indices of a demonstration phase (sample range), by the task phase's progress.

    The task DMP runs the demonstrated task phase (samples ``demo_task_start`` .. end) over the
    rollout's samples ``rollout_task_start`` .. end at the same canonical phase; a demo sample
    maps to the rollout sample at the same fraction of the task phase.
    """
    span_demo = max(demo_samples - 1 - demo_task_start, 1)
    span_roll = rollout_samples - 1 - rollout_task_start
    lo, hi = (rollout_task_start + (np.asarray(demo_phase) - demo_task_start) / span_demo
              * span_roll)
    return (int(np.clip(round(lo), 0, rollout_samples - 1)),
            int(np.clip(round(hi), 0, rollout_samples - 1)))


def report_line(task: str, report: dict[str, Any]) -> str:
    """One line of a task report's numbers (for progress lines and failure details)."""
    if task == "door":
        return (f"max deviation from the true arc {report['max_deviation_m'] * 100:.1f} cm, "
                f"opened {report['opening_deg']:.0f} deg")
    if task == "peg":
        return (f"release {report['axis_distance_m'] * 100:.1f} cm from the rod axis, "
                f"{report['height_above_top_m'] * 100:.1f} cm above its top, approach "
                f"{report['approach_from_vertical_deg']:.0f} deg from vertical")
    return (f"{report['fraction_within'] * 100:.0f} % of the stroke within the plane band "
            f"(median {report['median_plane_distance_m'] * 1e3:.1f} mm from the board), "
            f"closest to the stain {report['closest_to_stain_m'] * 100:.1f} cm")
