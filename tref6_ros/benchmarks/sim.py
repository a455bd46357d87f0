"""``tref6-bench sim``: the physical world's speed and how its arm tracks the JTC's command.

- **Real-time factor** without rendering: simulated over wall-clock seconds while the arm
  executes a 10 s trajectory through the JTC command generator, alone and with free boxes
  resting on the table (contacts), median of ``--repeats`` (target >= 1).
- **Camera frame rate** at 640x480 (colour + depth, one camera): config/cameras.yaml's fixed
  camera and the wrist camera, exact and with the depth-noise model (target >= 5 Hz).
- **Tracking error** of the joint servo (|measured - commanded| joint position, and the
  end-effector's distance to where the command puts it): on the tuning set (min-jerk joint
  moves, seeds 0-4, up to 0.6 rad, 2-4 s; a door DMP trajectory of the pipeline, variation
  ``hinge_right-frontal``) and the held-out set (seeds 100-104, up to 1.0 rad, 1.5-3 s; door
  ``hinge_left-left_angled`` and ``hinge_top-right_angled``). A gain sweep on the tuning set
  shows where the default servo (:class:`~tref6_ros.sim.physics.gen3.ArmServo`) sits.

Writes ``bench/results/sim.md`` and ``sim.png``.
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from tref6_ros.benchmarks import default_out_dir
from tref6_ros.robot.model import ARM_JOINTS, NAMED_POSES
from tref6_ros.robot.trajectory import JointTrajectoryPlan
from tref6_ros.skill.reach import minimum_jerk

HOME = np.array(NAMED_POSES["home"])
TARGET_RTF, TARGET_FPS = 1.0, 5.0
TUNING = {"seeds": range(0, 5), "amplitude": 0.6, "durations": (2.0, 4.0),
          "door": ("hinge_right-frontal",)}
HELD_OUT = {"seeds": range(100, 105), "amplitude": 1.0, "durations": (1.5, 3.0),
            "door": ("hinge_left-left_angled", "hinge_top-right_angled")}
GAIN_SCALES = (0.25, 0.5, 1.0, 2.0)


def min_jerk_move(seed: int, amplitude: float, durations: tuple[float, float],
                  dt: float = 0.01) -> JointTrajectoryPlan:
    """A min-jerk joint move from home to a random offset (within the joint limits)."""
    from tref6_ros.robot.limits import default_limits

    rng = np.random.default_rng(seed)
    limits = default_limits()
    goal = limits.clip(HOME + rng.uniform(-amplitude, amplitude, HOME.shape))
    duration = float(rng.uniform(*durations))
    t = np.linspace(0.0, duration, int(np.ceil(duration / dt)) + 1)[1:]  # ends at rest
    u = t / duration
    s = minimum_jerk(u)
    sd = 30.0 * u**2 * (1.0 - u) ** 2 / duration
    return JointTrajectoryPlan(ARM_JOINTS, HOME + s[:, None] * (goal - HOME),
                               sd[:, None] * (goal - HOME), t, start_positions=HOME)


def door_plan(variation: str, learnt) -> JointTrajectoryPlan | None:
    """The pipeline's validated joint plan of the door skill in ``variation`` (None: refused)."""
    from tref6_ros.pipeline.chain import run_variation

    outcome = run_variation(learnt, variation, noise=False)
    return None if outcome.motion is None else outcome.motion.plan.plan


def track(plan: JointTrajectoryPlan, servo=None, settle: float = 0.5) -> dict:
    """Execute ``plan`` in a fresh world; the joint and end-effector tracking errors."""
    from tref6_ros.robot import Gen3
    from tref6_ros.sim.physics.world import PhysicsWorld

    start = plan.start_positions if plan.start_positions is not None else plan.positions[0]
    world = PhysicsWorld(initial_positions=start, servo=servo, wrist_intrinsics=None)
    verdict = world.send_trajectory(plan)
    if not verdict.accepted:
        raise ValueError(f"the controller rejected the plan: {verdict.rejections[0]}")
    robot = Gen3()
    times, joint, cartesian = [], [], []
    for k in range(int((plan.duration + settle) / 0.01)):
        world.step(0.01)
        q, _ = world.measured()
        command, _ = world.command_target()
        times.append(world.time)
        joint.append(np.abs(q - command).max())
        if k % 5 == 0:
            cartesian.append(np.linalg.norm(robot.fk(q)[:3, 3] - robot.fk(command)[:3, 3]))
    joint = np.asarray(joint)
    return {"times": np.asarray(times), "joint": joint, "max": float(joint.max()),
            "rms": float(np.sqrt(np.mean(joint**2))), "ee_max_mm": 1e3 * float(max(cartesian)),
            "final": world.finished[-1].error if world.finished else float("nan"),
            "duration": plan.duration}


def real_time_factor(boxes: int, repeats: int, seconds: float = 10.0) -> float:
    """Median simulated / wall seconds of the arm executing a move, with ``boxes`` on the table."""
    from tref6_ros.sim.physics.fragment import MjcfFragment
    from tref6_ros.sim.physics.world import PhysicsWorld

    fragments = [MjcfFragment(f"box{i}", worldbody=(
        f'<body name="box{i}" pos="{0.4 + 0.08 * i:.3f} -0.3 0.021"><freejoint/>'
        '<geom type="box" size="0.02 0.02 0.02" mass="0.1"/></body>')) for i in range(boxes)]
    plan = min_jerk_move(0, 0.6, (seconds, seconds))
    rates = []
    for _ in range(repeats):
        world = PhysicsWorld(fragments=fragments, wrist_intrinsics=None)
        world.send_trajectory(plan)
        t0 = time.perf_counter()
        while world.data.time < seconds:
            world.step(0.01)
        rates.append(world.data.time / (time.perf_counter() - t0))
    return float(np.median(rates))


def frame_rate(camera: str, frames: int, noise: bool) -> float:
    """Frames per second of one 640x480 camera (colour + depth), exact or noisy."""
    from tref6_ros.perception.mounting import fixed_camera
    from tref6_ros.sim.physics.world import PhysicsWorld, noisy_frame
    from tref6_ros.sim.scenes import noise_model

    model, rng = noise_model(), np.random.default_rng(0)
    with PhysicsWorld(fixed_camera=fixed_camera()) as world:
        world.render(camera)  # the first frame makes the GL context
        t0 = time.perf_counter()
        for _ in range(frames):
            frame = world.render(camera)
            if noise:
                noisy_frame(frame, model, rng)
            world.step(0.01)
        return frames / (time.perf_counter() - t0)


def trajectory_sets(quick: bool) -> dict[str, list[tuple[str, JointTrajectoryPlan]]]:
    """The tuning and held-out trajectories (``quick``: two moves each, no door)."""
    sets: dict[str, list[tuple[str, JointTrajectoryPlan]]] = {}
    learnt = None
    if not quick:
        from tref6_ros.pipeline.chain import learn_demo

        print("learning the door demonstration (the pipeline, offline)", flush=True)
        learnt = learn_demo("door", noise=False)
    for name, spec in (("tuning", TUNING), ("held-out", HELD_OUT)):
        seeds = list(spec["seeds"])[:2] if quick else spec["seeds"]
        plans = [(f"min-jerk seed {s}", min_jerk_move(s, spec["amplitude"], spec["durations"]))
                 for s in seeds]
        for variation in () if learnt is None else spec["door"]:
            plan = door_plan(variation, learnt)
            if plan is None:
                print(f"door {variation}: the pipeline refused to plan it; skipped", flush=True)
                continue
            plans.append((f"door DMP {variation}", plan))
        sets[name] = plans
    return sets


def plot(results: dict, sweep: dict, out: Path) -> Path:
    """Tracking error over time per trajectory (both sets) and the gain sweep."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(16, 4.5))
    for ax, name in zip(axes[:2], ("tuning", "held-out"), strict=True):
        for label, r in results[name]:
            ax.plot(r["times"], 1e3 * r["joint"], label=label, lw=1)
        ax.set(title=f"Joint tracking error, {name} set", xlabel="time from start (s)",
               ylabel="max |measured - commanded| (mrad)")
        ax.legend(fontsize=7)
        ax.grid(True, alpha=0.3)
    scales = sorted(sweep)
    axes[2].plot(scales, [1e3 * sweep[s]["max"] for s in scales], "o-", label="max")
    axes[2].plot(scales, [1e3 * sweep[s]["rms"] for s in scales], "s-", label="RMS")
    axes[2].axvline(1.0, color="k", ls="--", label="default servo")
    axes[2].set(xscale="log", title="Gain sweep (tuning set): kp x scale, kv x sqrt(scale)",
                xlabel="gain scale (-)", ylabel="tracking error (mrad)")
    axes[2].set_xticks(scales, [f"{s:g}" for s in scales])
    axes[2].minorticks_off()
    axes[2].legend(fontsize=8)
    axes[2].grid(True, alpha=0.3)
    fig.tight_layout()
    path = out / "sim.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def sweep_gains(plans: list[tuple[str, JointTrajectoryPlan]]) -> dict[float, dict]:
    """Max and RMS tracking error over ``plans`` per gain scale."""
    from tref6_ros.sim.physics.gen3 import ArmServo

    base, out = ArmServo(), {}
    for scale in GAIN_SCALES:
        servo = replace(base, kp=tuple(k * scale for k in base.kp),
                        kv=tuple(k * np.sqrt(scale) for k in base.kv))
        runs = [track(plan, servo) for _, plan in plans]
        out[scale] = {"max": max(r["max"] for r in runs),
                      "rms": float(np.sqrt(np.mean([r["rms"] ** 2 for r in runs])))}
        print(f"gain x{scale:g}: max {1e3 * out[scale]['max']:.3f} mrad", flush=True)
    return out


def write_markdown(out: Path, command: str, rtf: dict, fps: dict, results: dict, sweep: dict,
                   figure: Path) -> Path:
    """bench/results/sim.md."""
    from tref6_ros.sim.physics.gen3 import ArmServo

    servo = ArmServo()
    lines = [
        "# The physical world (MuJoCo): speed and tracking", "",
        f"Command: `{command}`", "",
        f"Machine: {platform.machine()}, {platform.python_version()}, shared 2-core box "
        "(other jobs running: wall-clock numbers are pessimistic).", "",
        "## Real-time factor without rendering (target >= 1)", "",
        "| scene | simulated s / wall s |", "|---|---|",
        *(f"| {name} | {value:.2f} |" for name, value in rtf.items()), "",
        "## Camera frame rate at 640x480, colour + depth (target >= 5 Hz)", "",
        "| camera | frames/s |", "|---|---|",
        *(f"| {name} | {value:.1f} |" for name, value in fps.items()), "",
        "## Tracking error of the joint servo under the JTC's command", "",
        f"Servo: kp {servo.kp} N m/rad, kv {servo.kv} N m s/rad (velocity fed forward), "
        f"damping {servo.damping} N m s/rad, armature {servo.armature} kg m^2, gravity "
        "compensated through the actuators, effort-limited as the URDF. Error = "
        "|measured - commanded| joint position at the same instant, max over joints and time; "
        "end effector = distance between end_effector_link at the measured and at the "
        "commanded joints (the URDF's kinematics).", "",
        "| set | trajectory | duration (s) | max (mrad) | RMS (mrad) | end effector max (mm) "
        "| final error (mrad) |",
        "|---|---|---|---|---|---|---|",
    ]
    for name in results:
        for label, r in results[name]:
            lines.append(f"| {name} | {label} | {r['duration']:.2f} | {1e3 * r['max']:.3f} | "
                         f"{1e3 * r['rms']:.3f} | {r['ee_max_mm']:.3f} | "
                         f"{1e3 * r['final']:.3f} |")
    lines += ["", "Gain sweep on the tuning set (kp x scale, kv x sqrt(scale)):", "",
              "| scale | max (mrad) | RMS (mrad) |", "|---|---|---|",
              *(f"| {s:g} | {1e3 * v['max']:.3f} | {1e3 * v['rms']:.3f} |"
                for s, v in sweep.items()),
              "", "Not validated against a real Gen3's logs: the real arm's tracking under the "
              "JTC depends on Kinova's low-level controller, which is not published.", "",
              f"![tracking]({figure.name})", ""]
    path = out / "sim.md"
    path.write_text("\n".join(lines))
    return path


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; exit status 1 when a target is missed."""
    argv = sys.argv[1:] if argv is None else argv
    parser = argparse.ArgumentParser(prog="tref6-bench sim", description=__doc__)
    parser.add_argument("--repeats", type=int, default=3, help="timed runs per scene")
    parser.add_argument("--frames", type=int, default=30, help="frames timed per camera")
    parser.add_argument("--quick", action="store_true",
                        help="two min-jerk moves per set, no door, one repeat (development)")
    parser.add_argument("--out", type=Path, default=default_out_dir(), help="results directory")
    args = parser.parse_args(argv)
    command = " ".join(["tref6-bench", "sim", *argv])
    args.out.mkdir(parents=True, exist_ok=True)
    repeats = 1 if args.quick else args.repeats
    rtf = {}
    for boxes in (0, 5):
        rtf[f"arm{f' + {boxes} boxes' if boxes else ''}"] = real_time_factor(boxes, repeats)
        print(f"real-time factor, {boxes} boxes: {list(rtf.values())[-1]:.2f}", flush=True)
    fps = {}
    for camera in ("fixed_camera", "wrist_camera"):
        for noise in (False, True):
            name = f"{camera}{' + depth noise' if noise else ''}"
            fps[name] = frame_rate(camera, args.frames, noise)
            print(f"{name}: {fps[name]:.1f} frames/s", flush=True)
    sets = trajectory_sets(args.quick)
    results = {}
    for name, plans in sets.items():
        results[name] = []
        for label, plan in plans:
            results[name].append((label, track(plan)))
            r = results[name][-1][1]
            print(f"{name} {label}: max {1e3 * r['max']:.3f} mrad, rms {1e3 * r['rms']:.3f} "
                  f"mrad, end effector {r['ee_max_mm']:.3f} mm", flush=True)
    sweep = sweep_gains(sets["tuning"])
    figure = plot(results, sweep, args.out)
    md = write_markdown(args.out, command, rtf, fps, results, sweep, figure)
    print(f"wrote {md} and {figure}")
    ok = min(rtf.values()) >= TARGET_RTF and min(
        v for k, v in fps.items() if "noise" not in k) >= TARGET_FPS
    return 0 if ok else 1
