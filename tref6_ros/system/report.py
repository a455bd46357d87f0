"""The outputs of a ``tref6-demo`` run: ``summary.json``, the figure and the printed summary.

Built after the nodes stopped, from what the stages found (:class:`~tref6_ros.system.stages.
StageState`) and what the observer received: errors against the scenes' ground truth, the
re-validated trajectory, the executed motion, the task's criterion on it
(:mod:`tref6_ros.pipeline.evaluation`), memory and DDS counts. A section whose stage was not
reached holds a note instead.
"""

from __future__ import annotations

import json
import os
import time
from typing import TYPE_CHECKING, Any

import numpy as np

from tref6_ros.jsonable import jsonable
from tref6_ros.pipeline.evaluation import task_report, task_window
from tref6_ros.pipeline.success import frame_errors, report_line
from tref6_ros.system.figure import write_figure
from tref6_ros.system.options import PROG
from tref6_ros.system.physical import physics_section, write_video
from tref6_ros.system.processes import read_memory_kb
from tref6_ros.system.stages import (
    StageFailed,
    duration_s,
    from_order,
    in_order,
    need,
    stamp_ns,
    wrap,
)

if TYPE_CHECKING:
    from tref6_ros.system.stages import DemoRun


def write_outputs(run: DemoRun, failed: StageFailed | None) -> dict:
    """Write ``summary.json`` and ``demo.png``, print the summary; return the summary."""
    summary = summarise(run, failed)
    try:
        figure_note = write_figure(run.out / "demo.png", figure_data(run), title(run))
    except Exception as exc:  # noqa: BLE001 - the summary must still be written
        figure_note = f"figure failed: {type(exc).__name__}: {exc}"
    summary["figure"] = figure_note
    if run.options.world == "mujoco":
        try:
            summary["video"] = write_video(run, run.out / "demo.gif")
        except Exception as exc:  # noqa: BLE001 - the summary must still be written
            summary["video"] = f"video failed: {type(exc).__name__}: {exc}"
    (run.out / "summary.json").write_text(json.dumps(jsonable(summary, finite=True), indent=2)
                                          + "\n")
    print_summary(run, summary)
    return summary


def title(run: DemoRun) -> str:
    """Figure title."""
    return (f"TReF-6 {run.options.task} ({run.options.camera} camera): demonstration "
            f"{run.demo_bag.name} -> new scene {run.scene_bag.name}")


def summarise(run: DemoRun, failed: StageFailed | None) -> dict:
    """The summary's sections (JSON-ready; NaN kept, see :func:`write_outputs`)."""
    summary: dict[str, Any] = {
        "ok": failed is None,
        "failed_stage": failed.stage if failed else None,
        "failure": str(failed) if failed else None,
        "task": run.options.task,
        "camera": run.options.camera,
        "world": run.options.world,
        "demo_bag": str(run.demo_bag),
        "scene_bag": str(run.scene_bag),
        "ros_domain_id": run.domain_id,
        "demo_rate": run.rate,
        "wall_time_s": time.monotonic() - run.t0,
        "stages": [vars(s) for s in run.stages],
    }
    for section, build in (("errors", errors), ("trajectory", trajectory),
                           ("execution", execution), ("constraint", constraint),
                           ("memory_mb", memory), ("dds", dds),
                           *((("physics", physics_section),) if run.options.world == "mujoco"
                             else ())):
        try:
            summary[section] = build(run)
        except Exception as exc:  # noqa: BLE001 - a missing stage output leaves a note
            summary[section] = {"unavailable": f"{type(exc).__name__}: {exc}"}
    return jsonable(summary)


def errors(run: DemoRun) -> dict:
    """The inferred point and the frames against the scenes' ground truth."""
    from msg_adapters.path import point_stamped_to_array

    out: dict[str, Any] = {}
    f = run.state
    if f.influence is not None:
        out["influence_point_m"] = float(np.linalg.norm(
            f.influence - run.demo_truth.influence_point))
        out["influence_point"] = f.influence
        out["influence_point_true"] = run.demo_truth.influence_point
    since = f.record_stop_ns
    refined = run.observer.last("/tref6/demo/refined_point", since) if run.observer else None
    if refined is not None:
        p = point_stamped_to_array(refined)[1]
        out["refined_point_m"] = float(np.linalg.norm(p - run.demo_truth.influence_point))
    if f.demo_frame is not None:
        out["demo_frame"] = frame_errors(f.demo_frame.origin, f.demo_frame.rotation,
                                         run.demo_truth)
    if f.task_frame is not None:
        out["task_frame"] = frame_errors(f.task_frame.origin, f.task_frame.rotation,
                                         run.scene_truth)
        point = run.observer.last("/tref6/interaction_point", since)
        if point is not None and stamp_ns(point) == f.task_frame_stamp:
            p = point_stamped_to_array(point)[1]
            out["interaction_point_m"] = float(np.linalg.norm(
                p - run.scene_truth.interaction_point))
    out["tolerances_note"] = ("frame origin vs the true influence point, z vs the true "
                              "surface normal, rotation vs the frame built from the true "
                              "influence point, normal and interaction point")
    return out


def trajectory(run: DemoRun) -> dict:
    """Re-validate the received JointTrajectory (from the arm's state at receipt)."""
    from msg_adapters.trajectory import joint_trajectory_to_plan
    from tref6_ros.robot import TrajectoryRejected, validate_trajectory

    msg = need(run.state.trajectory, "trajectory")
    plan = joint_trajectory_to_plan(msg)
    q_start = run.arm_state_at(run.state.trajectory_arrival)
    with_start = type(plan)(plan.joint_names, plan.positions, plan.velocities, plan.times,
                            plan.stamp, start_positions=in_order(q_start, plan.joint_names),
                            accelerations=plan.accelerations)
    out = {"points": plan.n_points, "duration_s": plan.duration,
           "joint_names": list(plan.joint_names)}
    try:
        validate_trajectory(with_start)
        out.update(revalidated=True, violations=[])
    except TrajectoryRejected as exc:
        out.update(revalidated=False, violations=[str(v) for v in exc.violations[:10]])
    planned = run.state.planned.get("last_trajectory") or {}
    out["dmp_node"] = {k: planned.get(k) for k in ("mode", "goal_scaling", "goal_scale",
                                                   "task_start_time", "validated")}
    return out


def execution(run: DemoRun) -> dict:
    """How closely the stand-in arm ended on the trajectory's last point."""
    from tref6_ros.robot import TOOL_FRAME, Gen3

    status = need(run.state.executed, "executed")
    msg = need(run.state.trajectory, "trajectory")
    t, q = run.executed_motion()
    last = np.asarray(msg.points[-1].positions)
    model = Gen3()
    q_end = q[-1]
    target_tool = model.fk(from_order(last, msg.joint_names), TOOL_FRAME)[:3, 3]
    return {
        "arm_sim_final_error_rad": status.get("final_error"),
        "final_joint_error_rad": float(np.max(np.abs(wrap(
            q_end - from_order(last, msg.joint_names))))),
        "final_tool_error_m": float(np.linalg.norm(
            model.fk(q_end, TOOL_FRAME)[:3, 3] - target_tool)),
        "joint_state_samples": int(np.sum(t >= 0)),
        "trajectory_s": duration_s(msg.points[-1].time_from_start),
    }


def task_window_poses(run: DemoRun) -> tuple[np.ndarray, np.ndarray, dict]:
    """Executed tool poses (N, 4, 4) with times, of the task phase; and the window facts.

    The window is :func:`~tref6_ros.pipeline.evaluation.task_window` on the rollout's
    samples (dmp_node's task start), as times of the plan: the executed samples between them
    (to one second after the plan's end when the window runs to it).
    """
    from tref6_ros.robot import TOOL_FRAME, Gen3

    state = run.state
    rollout = need(state.rollout, "rollout")
    stamps = np.array([stamp_ns(p) for p in rollout.poses], dtype=np.int64)
    plan_t = (stamps - stamps[0]) * 1e-9 + duration_s(
        need(state.trajectory, "trajectory").points[0].time_from_start)
    task_t = (state.planned.get("last_trajectory") or {}).get("task_start_time")
    k = int(np.argmin(np.abs(plan_t - task_t))) if task_t is not None else 0
    t, q = run.executed_motion()
    poses = np.asarray(Gen3().fk(q, TOOL_FRAME)).reshape(-1, 4, 4)
    window = {"rollout_task_start": k, "rollout_samples": len(stamps),
              "task_start_s": float(plan_t[k])}
    stroke: dict[str, Any] = {}
    if run.options.task == "wiping":
        demo = run.demo_json["demonstration"]
        wipe = demo["phases"]["wipe"]
        stroke = {"wipe": (wipe["start"], wipe["stop"]),
                  "demo_task_start": int(state.skill.get("task_start_index")
                                         or demo["task_start_index"]),
                  "demo_samples": int(need(state.recording, "recording")["path_poses"])}
    lo, hi = task_window(run.options.task, k, len(stamps), **stroke)
    lo_t = plan_t[lo]
    hi_t = plan_t[hi] if hi < len(stamps) else plan_t[-1] + 1.0
    if stroke:
        window.update(stroke_rollout=[lo, hi], stroke_s=[float(lo_t), float(hi_t)])
    keep = (t >= lo_t) & (t <= hi_t)
    return t[keep], poses[keep], window


def constraint(run: DemoRun) -> dict:
    """The task's criterion on the executed motion's task phase."""
    _, poses, window = task_window_poses(run)
    task, height = run.options.task, 0.0
    if task == "wiping":
        height = float(run.demo_json["demonstration"]["geometry"]["brush_height"])
    out = task_report(task, poses, run.scene_truth, run.criteria, height)
    out["window"] = window
    return out


def memory(run: DemoRun) -> dict:
    """Each node's peak resident and private memory, the runner's, the peak total (MB)."""
    nodes = {name: round(child.peak_kb / 1024, 1) for name, child in run.children.items()}
    private = {name: round(child.private_peak_kb / 1024, 1)
               for name, child in run.children.items()}
    runner = round((run.memory.runner_peak_kb if run.memory else 0) / 1024, 1)
    evaluation = round(read_memory_kb(os.getpid())[1] / 1024, 1)
    return {
        "peak_rss_per_process": nodes,
        "peak_private_per_process": private,
        "runner": runner,
        "runner_with_evaluation": evaluation,
        "sum_of_node_peaks": round(sum(nodes.values()), 1),
        "sum_of_peaks_with_runner": round(sum(nodes.values()) + runner, 1),
        "peak_simultaneous_total": round((run.memory.peak_total_kb if run.memory else 0)
                                         / 1024, 1),
        "largest_node": max(nodes, key=nodes.get) if nodes else None,
        "note": "VmHWM from /proc/<pid>/status, sampled every 0.5 s and before each stop "
                "(private: the peak of RssAnon, the rest is shared-library pages); the "
                "runner's evaluation (truth, FK, figure) runs after the nodes stopped",
    }


def dds(run: DemoRun) -> dict:
    """Messages the runner received per topic; the replays' and the recording's summaries."""
    received = dict(run.observer.counts) if run.observer else {}
    out: dict[str, Any] = {"received_by_runner": received}
    if run.state.replay_demo is not None:
        out["replay_demo"] = run.state.replay_demo
    if run.state.recording is not None:
        out["recording"] = run.state.recording
    if run.observer is not None:
        scene = run.replay_done("replay_scene", 0)()
        if scene:
            out["replay_scene"] = {k: v for k, v in scene.items() if k != "_arrival"}
    return out


def figure_data(run: DemoRun) -> dict:
    """What the figure shows (whatever the run got to)."""
    from msg_adapters.path import path_to_arrays, point_stamped_to_array
    from msg_adapters.skill_io import path_to_demonstration
    from tref6_ros.robot import TOOL_FRAME, Gen3

    f = run.state
    data: dict[str, Any] = {"demo_truth": run.demo_truth, "scene_truth": run.scene_truth,
                            "task": run.options.task}
    model = Gen3()
    if f.path is not None:
        demo, _ = path_to_demonstration(f.path, tool_offset=model.tool_offset)
        data["demo"] = demo.positions
    if f.influence is not None:
        data["influence"] = f.influence
    if run.observer is not None:
        refined = run.observer.last("/tref6/demo/refined_point", f.record_stop_ns)
        if refined is not None:
            data["refined"] = point_stamped_to_array(refined)[1]
    if f.demo_frame is not None:
        data["demo_frame"] = f.demo_frame
    if f.task_frame is not None:
        data["task_frame"] = f.task_frame
    if f.rollout is not None:
        data["rollout"] = path_to_arrays(f.rollout).positions
    if f.executed is not None:
        t, q = run.executed_motion()
        data["executed"] = np.asarray(model.fk(q[t >= 0], TOOL_FRAME)).reshape(-1, 4, 4)[
            :, :3, 3]
    return data


def print_summary(run: DemoRun, s: dict) -> None:
    """The summary's headline numbers, one line each, through the run's log."""
    lines = [f"{PROG} summary ({s['wall_time_s']:.1f} s wall time):"]
    e = s.get("errors", {})
    if "influence_point_m" in e:
        lines.append(f"  influence point   {e['influence_point_m'] * 100:5.1f} cm from the "
                     "truth")
    for key, what in (("demo_frame", "demo frame"), ("task_frame", "new task frame")):
        if key in e:
            lines.append(f"  {what:<17} {e[key]['origin_m'] * 100:5.1f} cm, z "
                         f"{e[key]['z_angle_deg']:.1f} deg from the truth")
    tr = s.get("trajectory", {})
    if "revalidated" in tr:
        lines.append(f"  trajectory        {tr['points']} points, {tr['duration_s']:.2f} s, "
                     f"re-validated: {tr['revalidated']}")
    c = s.get("constraint", {})
    if "ok" in c:
        lines.append(f"  constraint        {'met' if c['ok'] else 'NOT met'}: "
                     f"{report_line(run.options.task, c)}")
    p = s.get("physics", {})
    if "success" in p:
        lines.append(f"  physics judge     {'success' if p['success'] else 'FAILED'}: "
                     f"{p['reason']}")
    m = s.get("memory_mb", {})
    if "peak_rss_per_process" in m:
        worst = m["largest_node"]
        lines.append(f"  memory            largest node {worst} "
                     f"{m['peak_rss_per_process'][worst]:.0f} MB resident "
                     f"({m['peak_private_per_process'][worst]:.0f} MB private), all nodes "
                     f"+ runner at once {m['peak_simultaneous_total']:.0f} MB")
    video = f", {run.out / 'demo.gif'}" if (run.out / "demo.gif").is_file() else ""
    lines.append(f"  files             {run.out / 'demo_bag'}, {run.out / 'demo.png'}, "
                 f"{run.out / 'summary.json'}{video}")
    for line in lines:
        run.log(line)
