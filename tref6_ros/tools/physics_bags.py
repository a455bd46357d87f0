"""``tref6-make-physics-bags``: demonstration bags made in the physical world (MuJoCo).

A scripted teacher (:mod:`tref6_ros.sim.physics.teacher`) moves the simulated Gen3 through
each task by hand; the bag holds what the simulator's sensors gave: the encoders'
``/joint_states`` (with the knuckle from the fingers' measured travel) and the fixed camera's
RGB-D rendered by MuJoCo while the arm is still at its start. The topics, types, QoS and the
truth document are ``tref6-make-bags``' (:mod:`tref6_ros.tools.make_bags`, the same form as
record_node's bags), written with :class:`tref6_ros.bags.BagWriter`; the bag is named
``<task>_physics_fixed`` and its ``scene.json`` adds ``bag.world = "mujoco"`` and the
physical facts (the task joint reached, e.g. the hinge angle). The bags are written directly,
not through mujoco_sim_node and record_node: the same messages, made in seconds.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

from msg_adapters.joint_state import joint_state_msg
from msg_adapters.types import rosbags_factory
from tref6_ros.bags import BagWriter
from tref6_ros.jsonable import jsonable
from tref6_ros.sim.demos import load_demo_config
from tref6_ros.sim.demos.config import number
from tref6_ros.sim.physics.judges import judge
from tref6_ros.sim.physics.tasks import make_task
from tref6_ros.sim.physics.teacher import PhysicalDemo, physical_demo
from tref6_ros.tools import make_bags as mb

__all__ = ["SHIPPED", "TASK_JOINTS", "bag_name", "main", "physical_facts", "write_physical_bag"]

PROG = "tref6-make-physics-bags"
#: The tasks whose physical demonstration is shipped (wiping: the brush presses within
#: 1-20 N over 63 % of the stroke, not the judge's 90 %).
SHIPPED = ("door", "peg")
#: The task joint whose final value a physical demonstration reports, per task.
TASK_JOINTS = {"door": "door_hinge"}


def bag_name(task: str) -> str:
    """The shipped bag's directory name, e.g. ``door_physics_fixed``."""
    return f"{task}_physics_fixed"


def released_at(demo: PhysicalDemo) -> float:
    """When the gripper let go of the task's object (s): the plan's ``release``, else the
    teacher's ``let_go``.
    """
    phase = demo.phases.get("release", demo.phases["let_go"])
    return float(demo.times[phase.start])


def physical_facts(demo: PhysicalDemo) -> dict:
    """JSON-ready facts of a physical demonstration: phases, the physics judge's verdict,
    what the task joint reached.
    """
    t = demo.times
    facts = {
        "world": "mujoco",
        "teacher": "Cartesian spring through the Jacobian on make_demo's human path",
        "samples": int(t.size),
        "duration_s": float(t[-1]),
        "task_start_index": demo.plan.task_start_index,
        "phases": {name: {"start": s.start, "stop": s.stop, "start_s": float(t[s.start]),
                          "stop_s": float(t[s.stop - 1])} for name, s in demo.phases.items()},
        "grasped_knuckle_rad": float(np.median(demo.positions[demo.phases["hold"], -1])),
    }
    outcome = judge(make_task(demo.plan.task, demo.plan.variation, demo.plan.seed).truth,
                    demo.states, released_at=released_at(demo))
    facts["judge"] = {"success": outcome.success, "reason": outcome.reason,
                      "failure": outcome.failure, "measures": outcome.measures}
    joint = TASK_JOINTS.get(demo.plan.task)
    if joint is not None:
        values = demo.joint(joint)
        facts["task_joint"] = {"name": joint, "final_deg": float(np.degrees(values[-1])),
                               "max_deg": float(np.degrees(values.max()))}
    return facts


def write_physical_bag(path: Path, demo: PhysicalDemo, quality: int = 90,
                       start_time_s: float = 1_700_000_000.0) -> int:
    """Write ``demo`` as a bag at ``path`` (a new directory) with its ``scene.json``;
    returns the bag's size in bytes.
    """
    types = rosbags_factory()
    t0 = int(round(start_time_s)) * 1_000_000_000
    plan = demo.plan
    first = demo.frames[0][1]
    scene = SimpleNamespace(seed=plan.seed, camera=first.camera, truth=plan.truth)
    spec = mb.BagSpec(plan.task, plan.variation, "fixed")
    motion = mb._Motion(demo.joint_names, demo.times, demo.positions, demo.velocities, plan)
    doc = mb.truth_document(spec, scene, motion, [])
    doc["bag"].update(generator=PROG, world="mujoco", noise=True)
    doc["demonstration"] = jsonable({**plan.summary(), **physical_facts(demo)})
    text = json.dumps(doc, indent=2, sort_keys=True)
    with BagWriter(path) as writer:
        for topic, (msgtype, qos) in mb.TOPICS.items():
            writer.add_topic(topic, msgtype, qos)

        def put(topic: str, stamp_ns: int, msg: Any) -> None:
            writer.write(topic, stamp_ns, msg)

        transforms = [mb._transform_msg(p, c, T, t0, types)
                      for p, c, T in mb.mounting_transforms(scene, "fixed")]
        put(mb.TF_STATIC, t0, types.new("tf2_msgs/msg/TFMessage", transforms=transforms))
        put(mb.TRUTH, t0, types.new("std_msgs/msg/String", data=text))
        frames = iter(demo.frames)
        pending = next(frames, None)
        for t, q, dq in zip(np.rint(demo.times * 1e9).astype(np.int64), demo.positions,
                            demo.velocities, strict=True):
            while pending is not None and int(round(pending[0] * 1e9)) <= t:
                mb._write_frame(put, t0 + int(round(pending[0] * 1e9)), pending[1], quality, types)
                pending = next(frames, None)
            put(mb.JOINT_STATES, t0 + int(t),
                joint_state_msg(demo.joint_names, q, dq, stamp_ns=t0 + int(t), types=types))
    (path / mb.TRUTH_FILE).write_text(text + "\n")
    return sum(f.stat().st_size for f in path.iterdir() if f.is_file())


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog=PROG, description=(
        "Make the physical demonstration bags: a scripted teacher moves the MuJoCo Gen3 "
        "through each task; the bags hold the simulated sensors' /joint_states and RGB-D."))
    parser.add_argument("--output", default="bags", help="output directory (default: bags)")
    parser.add_argument("--tasks", nargs="+", choices=("door", "peg", "wiping"),
                        default=list(SHIPPED), help=f"tasks to record (default: {SHIPPED})")
    parser.add_argument("--seed", type=int, default=None,
                        help="seed of the task objects and tremor (default: bags.seed of "
                        "config/demos.yaml)")
    parser.add_argument("--overwrite", action="store_true", help="replace existing bags")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``tref6-make-physics-bags``; returns the exit status."""
    args = _parser().parse_args(argv)
    cfg = load_demo_config()
    seed = int(cfg["bags"].get("seed", 0)) if args.seed is None else args.seed
    out = Path(args.output)
    for task in args.tasks:
        path = out / bag_name(task)
        if path.exists() and not args.overwrite:
            print(f"{PROG}: {path} exists; pass --overwrite to replace it", file=sys.stderr)
            return 2
    for i, task in enumerate(args.tasks, 1):
        started = time.perf_counter()
        path = out / bag_name(task)
        try:
            demo = physical_demo(task, "demo", seed)
        except ValueError as exc:
            print(f"{PROG}: {task}: {exc}", file=sys.stderr)
            return 1
        if path.exists():
            shutil.rmtree(path)
        size = write_physical_bag(path, demo, int(number(cfg["bags"], "jpeg_quality", "bags", 1)),
                                  number(cfg["bags"], "start_time_s", "bags"))
        facts = physical_facts(demo)
        reached = facts.get("task_joint", {})
        verdict = facts["judge"]["reason"]
        print(f"[{i}/{len(args.tasks)}] {path.name}: {demo.times.size} joint states, "
              f"{len(demo.frames)} RGB-D frames over {demo.times[-1]:.1f} s"
              + (f", {reached['name']} {reached['final_deg']:.1f} deg" if reached else "")
              + f", {size / 1e6:.2f} MB, made in {time.perf_counter() - started:.1f} s; "
              f"physics judge: {verdict}",
              flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
