"""``tref6-demo``: the whole TReF-6 system as separate ROS 2 processes, on the shipped bags.

One fresh ROS_DOMAIN_ID (discovery on loopback, the Fast DDS profile of
``config/fastdds_profile.xml`` for the 640x480 frames) holds record_node, infer_node,
ground_node (offline backends), frame_node, dmp_node and two replay_nodes. The stages:

1. ``start``: every node up (its ``~/status`` or its services seen over DDS).
2. ``record``: record_node ``~/start``; replay_node plays the demonstration bag; ``~/stop``
   once playback ended: the demo path, gripper signal and start-state snapshot go out.
3. ``infer``: infer_node's influence point for that path.
4. ``ground_demo``: ground_node's demo frame (VLM stand-in + segmentation on the snapshot).
5. ``learn``: dmp_node's skill.
6. ``arm``: arm_sim_node starts at the new scene's start joint state (``scene.json``); it
   never runs during the demo replay (both would publish ``/joint_states``).
7. ``ground_scene``: the new-scene bag's camera topics only are played; ground_node's task
   frame and interaction point.
8. ``plan``: dmp_node's validated JointTrajectory (and rollout).
9. ``execute``: arm_sim_node executes it.

With ``--world mujoco`` the arm is mujoco_sim_node (under arm_sim_node's name) holding the
new scene's task objects: the summary gets the physics judge's verdict (``physics``: the
hinge angle the evaluation topic carried) and ``demo.gif`` shows the execution, rendered by
MuJoCo from the scene's fixed camera after the run (:mod:`tref6_ros.system.physical`).

The runner observes everything with an rclpy node of its own and writes under ``--out``:
``demo_bag/`` (a rosbag2 MCAP bag of the pipeline's topics, ``/joint_states`` from the arm's
start on), ``demo.png`` (3D figure) and ``summary.json`` (errors against the scenes' ground
truth, the constraint check of the executed motion, stage wall times, each node's peak
resident memory, DDS message counts); node logs go to ``logs/``. Every child is stopped
(SIGINT, then SIGKILL) on success, failure, timeout and Ctrl-C; a failure names the stage and
prints the tail of the responsible node's log. Exit code 0 only when a validated trajectory
for the new scene was executed and the three files exist.

The motion is judged by :mod:`tref6_ros.pipeline.success` (ROS-free, thresholds in
``config/success.yaml``) through :mod:`tref6_ros.pipeline.evaluation`; rclpy is imported
only when a run starts, so ``tref6-demo --help`` needs no ROS graph. The run's parts live in
:mod:`tref6_ros.system`: options, processes, observer, stages, report, figure.
"""

from __future__ import annotations

import argparse
import shlex
import shutil
import signal
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tref6_ros.system.options import CAMERAS, PROG, TASKS, DemoOptions
from tref6_ros.system.physical import WORLDS
from tref6_ros.system.report import write_outputs
from tref6_ros.system.stages import STAGES, DemoRun, StageFailed

__all__ = ["DemoResult", "main", "run_demo"]


@dataclass
class DemoResult:
    """Outcome of :func:`run_demo`: exit code, the failing stage (if any), files, summary."""

    exit_code: int
    failed_stage: str | None
    message: str
    summary: dict = field(default_factory=dict)
    out: Path = Path("out")

    @property
    def bag(self) -> Path:
        """The run's rosbag2 bag."""
        return self.out / "demo_bag"

    @property
    def figure(self) -> Path:
        """The 3D figure."""
        return self.out / "demo.png"

    @property
    def summary_path(self) -> Path:
        """The JSON summary."""
        return self.out / "summary.json"


def run_demo(options: DemoOptions, log: Callable[[str], None] = print) -> DemoResult:
    """Run the whole pipeline once (see the module docstring); never leaves a child running.

    Raises
    ------
    ValueError
        For bad options or missing bags (before anything starts).
    KeyboardInterrupt
        After the cleanup, when interrupted.
    """
    run = DemoRun(options, log)
    _prepare_out(run.out)
    run.say(f"{PROG}: task {options.task}, {options.camera} camera; demonstration "
            f"{run.demo_bag.name} -> new scene {run.scene_bag.name}; ROS_DOMAIN_ID "
            f"{run.domain_id}; output {run.out}")
    failed: StageFailed | None = None
    interrupted = False
    try:
        for name in STAGES:
            run.run_stage(name, getattr(run, f"stage_{name}"))
    except StageFailed as exc:
        failed = exc
    except KeyboardInterrupt:
        interrupted = True
        running = run.stages[-1].name if run.stages else "start"
        failed = StageFailed(running, None, "interrupted (Ctrl-C)")
    finally:
        run.shutdown()
    if failed is not None:
        _report_failure(run, failed)
    summary = write_outputs(run, failed)
    if interrupted:
        raise KeyboardInterrupt
    return _result(run, failed, summary)


def _prepare_out(out: Path) -> None:
    """Create ``out``; remove an earlier run's bag, figure and summary (nothing else)."""
    out.mkdir(parents=True, exist_ok=True)
    old = out / "demo_bag"
    if old.exists():
        if not (old / "metadata.yaml").is_file():
            raise ValueError(f"{old} exists and is not a bag of an earlier run: not "
                             "overwriting it")
        shutil.rmtree(old)
    for name in ("demo.png", "summary.json", "demo.gif"):
        (out / name).unlink(missing_ok=True)
    (out / "logs").mkdir(exist_ok=True)


def _report_failure(run: DemoRun, failed: StageFailed) -> None:
    run.say(f"FAILED at stage {failed.stage}: {failed}")
    child = run.children.get(failed.node or "")
    if child is not None:
        run.log(f"--- last lines of {child.name}'s log ({child.log_path}) ---")
        run.log(child.tail(25))
        run.log("---")


def _result(run: DemoRun, failed: StageFailed | None, summary: dict) -> DemoResult:
    out = run.out
    files = [out / "demo_bag" / "metadata.yaml", out / "demo.png", out / "summary.json"]
    executed = failed is None and bool(run.state.executed)
    validated = bool(summary.get("trajectory", {}).get("revalidated"))
    ok = executed and validated and all(f.is_file() for f in files)
    if failed is not None:
        message = f"failed at stage {failed.stage}: {failed}"
    elif not ok:
        message = "trajectory not re-validated or an output file is missing"
    else:
        message = "validated trajectory for the new scene executed"
    return DemoResult(0 if ok else 1, failed.stage if failed else None, message, summary, out)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Run the whole TReF-6 system (record_node, infer_node, ground_node, "
                    "frame_node, dmp_node, replay_node, arm_sim_node) as separate ROS 2 "
                    "processes on the shipped bags: demonstration in, validated trajectory for "
                    "a new scene executed by the stand-in arm.",
        epilog="Writes OUT/demo_bag (rosbag2 MCAP), OUT/demo.png, OUT/summary.json and "
               "OUT/logs/<node>.log. Exit code 0 only when a validated trajectory for the new "
               "scene was executed and the three files exist.")
    parser.add_argument("--task", choices=TASKS, default="door", help="default: door")
    parser.add_argument("--camera", choices=CAMERAS, default="fixed", help="default: fixed")
    parser.add_argument("--scene", default=None, help="new-scene bag name (in bags/) or path; "
                        "default: config/demo.yaml's per task and camera")
    parser.add_argument("--out", type=Path, default=Path("out"), help="output folder "
                        "(default: out/)")
    parser.add_argument("--timeout", type=float, default=None, help="seconds for the whole run "
                        "(default: config/demo.yaml, 480)")
    parser.add_argument("--rate", type=float, default=None, help="replay speed of the "
                        "demonstration bag (default 1.0, real time)")
    parser.add_argument("--bags", type=Path, default=None, help="folder of the shipped bags")
    parser.add_argument("--domain-id", type=int, default=None, help="ROS_DOMAIN_ID (default: "
                        "a free one)")
    parser.add_argument("--world", choices=WORLDS, default="kinematic", help="the stand-in "
                        "arm: kinematic (arm_sim_node, default) or mujoco (mujoco_sim_node "
                        "with the new scene's task objects: the execution judged by physics, "
                        "and OUT/demo.gif rendered by MuJoCo)")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``tref6-demo``; the exit code (0: validated trajectory executed)."""
    args = _parser().parse_args(sys.argv[1:] if argv is None else list(argv))
    try:
        options = DemoOptions(args.task, args.camera, args.scene, args.out, args.timeout,
                              args.rate, args.bags, args.domain_id, args.world)
    except ValueError as exc:
        print(f"{PROG}: {exc}", file=sys.stderr)
        return 2

    def on_term(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, on_term)
    try:
        result = run_demo(options)
    except ValueError as exc:
        print(f"{PROG}: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted; every node was stopped", file=sys.stderr)
        return 130
    finally:
        signal.signal(signal.SIGTERM, previous)
    print(f"{PROG}: {result.message} (exit {result.exit_code}); command: "
          f"{shlex.join([PROG, *(sys.argv[1:] if argv is None else argv)])}")
    return result.exit_code


if __name__ == "__main__":
    raise SystemExit(main())
