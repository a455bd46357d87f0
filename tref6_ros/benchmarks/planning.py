"""Planning benchmark: how fast far frames are refused and how soon long planning is cancelled.

The door skill (:func:`tref6_ros.skill.synthetic.door_demonstration`) is planned with
:func:`tref6_ros.pipeline.motion.plan_motion` from the home pose, as dmp_node does:

- far frames: doors hinged 1.1 .. 6 m from the base (tuning set: seed 0, 1.1 .. 5 m; held-out
  set: seed 1, 1.2 .. 6 m, other yaws and heights; and the issue's doors hinged at x = 1.2, 3
  and 5 m). Each must be refused by the reachability stage, in under 1 s (issue 13; before
  it: 12.7 s at 1.2 m, 68 s at 3 m, 90 s at 5 m). Nothing is tuned on these sets;
- near frames that the path IK must settle (doors hinged 0.25 .. 0.4 m in front of the base,
  whose arc runs into the arm's own column): planning is cancelled through the ``stop``
  predicate of a :class:`~tref6_ros.pipeline.planning.PlanningJob` with a budget of
  ``--budget`` s (dmp_node's ``max_planning_time``); reported is how long after the deadline
  the planner gave up;
- reachable frames (the doors of dmp_node's tests): the time the reachability check adds.

Writes ``planning.md`` (with the command) and ``planning.png`` to ``--out``.
"""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from pathlib import Path

import matplotlib
import numpy as np

from tref6_ros.pipeline.motion import MotionRefused, plan_motion
from tref6_ros.pipeline.planning import PlanningJob
from tref6_ros.robot import Gen3, PlanningStopped
from tref6_ros.robot.workspace import reachability_refusal
from tref6_ros.skill import Skill
from tref6_ros.skill.synthetic import DoorScene, door_demonstration

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

DEFAULT_OUT = Path(__file__).resolve().parents[2] / "bench" / "results"
TARGET_REFUSAL = 1.0  # s
DEMO_SCENE = DoorScene(hinge=(0.55, 0.25, 0.30), radius=0.30, hinge_point_height=-0.10)
REACHABLE = (
    DoorScene(hinge=(0.60, 0.15, 0.35), yaw=np.radians(25.0), radius=0.30,
              hinge_point_height=-0.10),
    DoorScene(hinge=(0.55, 0.10, 0.40), yaw=np.radians(-20.0), radius=0.30,
              hinge_point_height=-0.10),
)
SETS = {"tuning": (0, (1.1, 5.0)), "held-out": (1, (1.2, 6.0))}
#: The issue's frames (12.7 s, 68 s and 90 s before the check): doors hinged this far along x.
ISSUE_HINGES = (1.2, 3.0, 5.0)


def far_scenes(seed: int, distances: tuple[float, float], n: int) -> list[DoorScene]:
    """``n`` doors hinged ``distances`` m away in random directions in front of the arm."""
    if seed < 0:  # the issue's frames
        return [DoorScene(hinge=(x, 0.10, 0.30), yaw=np.radians(10.0), radius=0.30,
                          hinge_point_height=-0.10) for x in ISSUE_HINGES]
    rng = np.random.default_rng(seed)
    scenes = []
    for _ in range(n):
        d, bearing = rng.uniform(*distances), rng.uniform(-np.pi / 2, np.pi / 2)
        hinge = (d * np.cos(bearing), d * np.sin(bearing), rng.uniform(0.1, 0.8))
        scenes.append(DoorScene(hinge=hinge, yaw=rng.uniform(-np.pi, np.pi), radius=0.30,
                                hinge_point_height=-0.10))
    return scenes


def plan(skill: Skill, model: Gen3, scene: DoorScene, stop=None) -> tuple[str, float]:
    """Plan to ``scene``: (outcome, seconds); outcome is a stage, "planned" or "stopped"."""
    tic = time.perf_counter()
    try:
        plan_motion(skill, model, scene.frame(), model.named_pose("home"), mode="tref6",
                    goal_scaling="anchored", task_start=scene.handle(), dt=0.01,
                    velocity_fraction=0.8, max_duration=120.0, stop=stop)
        outcome = "planned"
    except MotionRefused as exc:
        outcome = exc.stage
    except PlanningStopped:
        outcome = "stopped"
    return outcome, time.perf_counter() - tic


def run(frames: int, budget: float, near: int) -> dict:
    """All measurements (see the module docstring)."""
    model = Gen3()
    demo = door_demonstration(DEMO_SCENE)
    skill = Skill.learn(demo, DEMO_SCENE.frame())
    out: dict = {"far": {}, "near": [], "check": []}
    for name, (seed, distances) in {**SETS, "issue 13's frames": (-1, (0, 0))}.items():
        rows = []
        for i, scene in enumerate(far_scenes(seed, distances, frames)):
            outcome, seconds = plan(skill, model, scene)
            distance = float(np.linalg.norm(scene.handle() - [0.0, 0.0, 0.15643]))
            rows.append((distance, outcome, seconds))
            print(f"far {name} {i + 1}/{frames}: {distance:.2f} m {outcome} {seconds:.3f} s",
                  flush=True)
        out["far"][name] = rows
    for i, x in enumerate(np.linspace(0.25, 0.40, near)):
        scene = DoorScene(hinge=(float(x), 0.0, 0.30), radius=0.30, hinge_point_height=-0.10)
        job = PlanningJob("bench", budget)
        outcome, seconds = plan(skill, model, scene, stop=job.stop)
        out["near"].append((float(x), outcome, seconds))
        print(f"near {i + 1}/{near}: hinge x {x:.2f} m {outcome} after {seconds:.2f} s",
              flush=True)
    for scene in REACHABLE:
        trajectory = skill.generalize(scene.frame(), model.fk(model.named_pose("home"),
                                                              "tool_frame"),
                                      task_start=scene.handle(), dt=0.01)
        tic = time.perf_counter()
        why = reachability_refusal(model, trajectory.positions, trajectory.quaternions,
                                   trajectory.task_start_index, model.named_pose("home"))
        check = time.perf_counter() - tic
        outcome, seconds = plan(skill, model, scene)
        out["check"].append((why or "passed", check, outcome, seconds))
    return out


def report(out: dict, budget: float, command: str) -> str:
    """The Markdown results."""
    lines = ["# Planning: far frames refused, long planning cancelled (issue 13)", "",
             f"Command: `{command}`", "",
             "| set | frames | distance (m) | refused by reachability | slowest refusal (s) "
             "| median (s) | target < 1 s |", "|---|---|---|---|---|---|---|"]
    for name, rows in out["far"].items():
        d = [r[0] for r in rows]
        t = np.array([r[2] for r in rows])
        refused = sum(r[1] == "reachability" for r in rows)
        met = "met" if t.max() < TARGET_REFUSAL and refused == len(rows) else "MISSED"
        lines.append(f"| {name} | {len(rows)} | {min(d):.2f} .. {max(d):.2f} | {refused} "
                     f"| {t.max():.3f} | {np.median(t):.3f} | {met} |")
    lines += ["", "Near frames the path IK cannot finish, budget (max_planning_time) "
              f"{budget:g} s:",
              "", "| hinge x (m) | outcome | ended after (s) | past the deadline (s) |",
              "|---|---|---|---|"]
    for x, outcome, seconds in out["near"]:
        late = f"{seconds - budget:.3f}" if outcome == "stopped" else "-"
        lines.append(f"| {x:.3f} | {outcome} | {seconds:.2f} | {late} |")
    lines += ["", "Reachable frames (dmp_node's test doors): the check's cost.", "",
              "| check | check (s) | plan | whole plan (s) |", "|---|---|---|---|"]
    for why, check, outcome, seconds in out["check"]:
        lines.append(f"| {why} | {check:.4f} | {outcome} | {seconds:.2f} |")
    return "\n".join(lines) + "\n"


def figure(out: dict, budget: float, path: Path) -> None:
    """Refusal time against distance, and the cancelled plans against the budget."""
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4))
    for (name, rows), marker in zip(out["far"].items(), "os^", strict=True):
        left.scatter([r[0] for r in rows], [r[2] * 1e3 for r in rows], marker=marker,
                     label=f"{name} set")
    left.axhline(TARGET_REFUSAL * 1e3, color="tab:red", ls="--", label="target 1 s")
    left.set(xlabel="task start distance from joint_1 (m)", ylabel="time to refusal (ms)",
             title="Far frames: refused by the reachability check", yscale="log")
    left.legend()
    near = out["near"]
    right.bar([f"{x:.2f}" for x, _, _ in near], [s for _, _, s in near], color="tab:blue",
              label="planning ended")
    right.axhline(budget, color="tab:red", ls="--", label=f"max_planning_time {budget:g} s")
    right.set(xlabel="door hinge x (m), arc into the arm's column", ylabel="time (s)",
              title="Plans the IK cannot finish: cancelled")
    right.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``tref6-bench planning``."""
    parser = argparse.ArgumentParser(prog="tref6-bench planning", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--frames", type=int, default=20, help="far frames per set")
    parser.add_argument("--near", type=int, default=4, help="near frames to cancel")
    parser.add_argument("--budget", type=float, default=5.0, help="max_planning_time (s)")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = parser.parse_args(argv)
    command = "tref6-bench planning " + shlex.join(argv if argv is not None else sys.argv[1:])
    out = run(args.frames, args.budget, args.near)
    args.out.mkdir(parents=True, exist_ok=True)
    text = report(out, args.budget, command.strip())
    (args.out / "planning.md").write_text(text)
    figure(out, args.budget, args.out / "planning.png")
    print(text)
    far = [r for rows in out["far"].values() for r in rows]
    met = all(r[1] == "reachability" and r[2] < TARGET_REFUSAL for r in far)
    return 0 if met else 1


if __name__ == "__main__":
    raise SystemExit(main())
