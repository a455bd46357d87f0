"""Bag-replay tests of the whole system: tref6-demo's runner, every node a separate process.

``run_demo`` starts record_node, infer_node, ground_node (offline backends), frame_node,
dmp_node, replay_node and arm_sim_node as processes on one fresh ROS_DOMAIN_ID (discovery on
loopback), replays a shipped demonstration bag into record_node, then a new scene's camera
topics, and the stand-in arm executes what dmp_node sends. New scenes: shipped bags, two per
task (fixed camera), among them the variations the paper's method failed on entirely (hinge at
the top, purple rod), and the wrist camera's door. This is issue 6's through-the-nodes subset:
the in-process benchmark (``tref6-bench tasks``) runs the same core on every variation.
The checks read what the nodes
PUBLISHED back from the run's bag (OUT/demo_bag, through tref6_ros.bags and msg_adapters),
not from the runner's summary, and compare it with the ground truth stored with the scenes
(scene.json):

- influence point within ``INFLUENCE_TOL_M[task]`` of the demo scene's true influence point;
- demo and new task frames: origin within ``ORIGIN_TOL_M`` (2 cm) of the true influence point,
  z axis within ``Z_TOL_DEG`` (5 deg) of the true surface normal;
- the JointTrajectory passes ``tref6_ros.robot.validate_trajectory`` again (from the arm's
  state when it arrived), the arm executed it, and its end-effector path (FK of the executed
  /joint_states) meets the new scene's constraint as config/success.yaml states it
  (door: within 2 cm of the true arc, opened >= 60 deg; peg: release within 1 cm of the rod
  axis, 0..3 cm above its top, from above; wiping: felt within 5 mm of the board for >= 90 %
  of the stroke, passing over the stain).

Memory (each node's VmHWM) is printed, not asserted. The demonstration is replayed at rate
``DEMO_RATE`` (record_node takes the stamps from the messages, so the path's timing is the
bag's), the arm executes in real time.
"""

import json
import os
import signal
import subprocess
import sys
import time
from types import SimpleNamespace

import numpy as np
import pytest

from msg_adapters.frames import pose_stamped_to_task_frame
from msg_adapters.joint_state import ARM_JOINTS, joint_state_to_arrays, joint_states_to_arrays
from msg_adapters.path import point_stamped_to_array
from msg_adapters.trajectory import joint_trajectory_to_plan
from tref6_ros.bags import BagReader
from tref6_ros.pipeline.success import door_report, load_criteria, peg_report, wiping_report
from tref6_ros.robot import TOOL_FRAME, Gen3, JointTrajectoryPlan, validate_trajectory
from tref6_ros.sim.demos.truth_io import truth_from_dict
from tref6_ros.system.demo import run_demo
from tref6_ros.system.options import DemoOptions, bags_dir

REPO_ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TRAJECTORY_TOPIC = "/joint_trajectory_controller/joint_trajectory"
DEMO_RATE = 4.0
#: The inferred influence point against the demo scene's stored truth. Wiping: the tool point
#: (the brush's top) circles brush_height = 3.8 cm above the stain, so the demonstrated motion's
#: own centre is that far off the surface point; ground_node's refinement brings it back.
#: Peg: the slow end of the straight descent onto the rod biases the point ~2 cm (median of
#: bench/results/influence/demonstrations.md); grounding refines it onto the rod top.
INFLUENCE_TOL_M = {"door": 0.01, "peg": 0.035, "wiping": 0.05}
ORIGIN_TOL_M = 0.02
Z_TOL_DEG = 5.0
CRITERIA = load_criteria()

def run_pipeline(tmp_path, task: str, scene: str, camera: str = "fixed"):
    """Run the pipeline on the shipped new-scene bag ``scene``; it must succeed."""
    lines: list[str] = []
    result = run_demo(DemoOptions(task=task, camera=camera, scene=scene, out=tmp_path,
                                  demo_rate=DEMO_RATE, timeout=240.0), log=lines.append)
    print("\n".join(lines))
    memory = result.summary.get("memory_mb", {})
    print("peak RSS per process (MB):", memory.get("peak_rss_per_process"),
          "of which private:", memory.get("peak_private_per_process"),
          "all at once:", memory.get("peak_simultaneous_total"))
    assert result.exit_code == 0, f"stage {result.failed_stage}: {result.message}"
    return result


def read_run(result) -> SimpleNamespace:
    """What the nodes published, from the run's bag."""
    with BagReader(result.bag) as reader:
        have = reader.topics
        topics = {t: [m for m in reader.read_topic(t)] for t in have}
    return SimpleNamespace(topics=topics, last=lambda t: topics[t][-1].msg)


def truths(result):
    s = result.summary
    demo_json = json.loads(open(os.path.join(s["demo_bag"], "scene.json")).read())
    scene_json = json.loads(open(os.path.join(s["scene_bag"], "scene.json")).read())
    return demo_json, scene_json


def check_published(result, task: str, scene: str) -> None:
    demo_json, scene_json = truths(result)
    demo_truth = truth_from_dict(demo_json["truth"])
    scene_truth = truth_from_dict(scene_json["truth"])
    run = read_run(result)

    # The recording lost nothing: record_node's path has one pose per joint state of the bag.
    with BagReader(result.summary["demo_bag"]) as reader:
        joint_states = reader.topics["/joint_states"].count
    assert len(run.last("/tref6/demo/path").poses) == joint_states

    # Influence point, demo frame, new task frame against the truth.
    point = point_stamped_to_array(run.last("/tref6/influence_point"))[1]
    assert np.linalg.norm(point - demo_truth.influence_point) <= INFLUENCE_TOL_M[task]
    for topic, truth in (("/tref6/demo_frame", demo_truth), ("/tref6/task_frame", scene_truth)):
        frame = pose_stamped_to_task_frame(run.last(topic))
        assert np.linalg.norm(frame.origin - truth.influence_point) <= ORIGIN_TOL_M, topic
        cos = frame.rotation[:, 2] @ truth.surface_normal
        assert np.degrees(np.arccos(np.clip(cos, -1, 1))) <= Z_TOL_DEG, topic

    # The JointTrajectory passes the validator again, from the arm's state at its arrival.
    (trajectory,) = run.topics[TRAJECTORY_TOPIC]
    arm = [m for m in run.topics["/joint_states"] if m.timestamp <= trajectory.timestamp]
    q_start = joint_state_to_arrays(arm[-1].msg).positions
    plan = joint_trajectory_to_plan(trajectory.msg)
    order = [ARM_JOINTS.index(n) for n in plan.joint_names]
    validate_trajectory(JointTrajectoryPlan(plan.joint_names, plan.positions, plan.velocities,
                                            plan.times, plan.stamp,
                                            start_positions=q_start[order]))

    # The arm executed it: it ends on the last point.
    series = joint_states_to_arrays([m.msg for m in run.topics["/joint_states"]])
    last = plan.positions[-1][np.argsort(order)]
    assert np.max(np.abs(series.positions[-1] - last)) < 1e-3

    # Its end-effector path over the task phase follows the new scene's constraint.
    t = series.times - trajectory.timestamp * 1e-9
    window = result.summary["constraint"]["window"]
    lo, hi = window.get("stroke_s", [window["task_start_s"], np.inf])
    keep = (t >= lo) & (t <= hi)
    poses = np.asarray(Gen3().fk(series.positions[keep], TOOL_FRAME)).reshape(-1, 4, 4)
    assert len(poses) > 50
    if task == "door":
        report = door_report(poses[:, :3, 3], scene_truth, CRITERIA)
    elif task == "peg":
        report = peg_report(poses[:, :3, 3], scene_truth, CRITERIA)
    else:
        height = demo_json["demonstration"]["geometry"]["brush_height"]
        report = wiping_report(poses, scene_truth, height, CRITERIA)
    print(f"{task} constraint: {report}")
    assert report["ok"], report

    # The three files exist.
    assert result.figure.stat().st_size > 10_000
    assert json.loads(result.summary_path.read_text())["trajectory"]["revalidated"] is True


# ----------------------------------------------------------------------------- whole pipeline
@pytest.mark.parametrize(
    "task, scene",
    [("door", "door_hinge_right-left_angled_fixed"),
     ("door", "door_hinge_top-frontal_fixed"),
     ("peg", "peg_green_ring-yellow_rod_fixed"),
     ("peg", "peg_red_cube-purple_rod_fixed"),
     ("wiping", "wiping_red_stain-tilt_30_fixed"),
     ("wiping", "wiping_black_stain-tilt_90_fixed")],
)
def test_shipped_new_scene(tmp_path, task, scene):
    result = run_pipeline(tmp_path, task, scene)
    check_published(result, task, scene)


def test_wrist_camera_new_scene(tmp_path):
    scene = "door_hinge_top-frontal_wrist"
    result = run_pipeline(tmp_path, "door", scene, camera="wrist")
    check_published(result, "door", scene)


# ----------------------------------------------------------------------------- runner behaviour
def _processes_mentioning(text: str) -> list[str]:
    found = []
    for pid in os.listdir("/proc"):
        if not pid.isdigit() or int(pid) == os.getpid():
            continue
        try:
            cmd = open(f"/proc/{pid}/cmdline", "rb").read().replace(b"\0", b" ").decode()
        except OSError:
            continue
        if text in cmd and "tref6_ros.nodes." in cmd:
            found.append(f"{pid}: {cmd}")
    return found


def test_timeout_fails_a_stage_and_stops_every_node(tmp_path):
    result = run_demo(DemoOptions(task="door", out=tmp_path, timeout=4.0), log=lambda s: None)
    assert result.exit_code == 1
    assert result.failed_stage in ("start", "record")
    summary = json.loads(result.summary_path.read_text())
    assert summary["failed_stage"] == result.failed_stage and summary["ok"] is False
    assert not _processes_mentioning(str(tmp_path))


def test_ctrl_c_stops_every_node(tmp_path):
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "tref6_ros.system.demo", "--out",
                             str(out)], cwd=REPO_ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not _processes_mentioning(str(out)):
        time.sleep(0.2)
    assert _processes_mentioning(str(out)), "the nodes never started"
    time.sleep(2.0)
    proc.send_signal(signal.SIGINT)
    output, _ = proc.communicate(timeout=60)
    assert proc.returncode == 130, output
    assert "interrupted" in output
    assert not _processes_mentioning(str(out))
    assert (out / "summary.json").is_file()


def test_bad_options_are_refused_before_anything_starts(tmp_path):
    with pytest.raises(ValueError, match="task must be one of"):
        DemoOptions(task="drawer")
    with pytest.raises(ValueError, match="world must be one of kinematic, mujoco"):
        DemoOptions(task="door", world="gazebo")
    with pytest.raises(ValueError, match="not found"):
        run_demo(DemoOptions(task="door", scene="no_such_scene", out=tmp_path))
    with pytest.raises(ValueError, match="is a peg scene"):
        run_demo(DemoOptions(task="door", scene="peg_red_cube-purple_rod_fixed", out=tmp_path))
    assert bags_dir().is_dir()


def test_the_door_demo_in_the_physical_world_is_judged_by_physics_and_filmed(tmp_path):
    # tref6-demo --world mujoco: mujoco_sim_node with the new scene's door is the arm.
    lines: list[str] = []
    result = run_demo(DemoOptions(task="door", out=tmp_path, demo_rate=DEMO_RATE,
                                  timeout=300.0, world="mujoco"), log=lines.append)
    print("\n".join(lines))
    assert result.exit_code == 0, f"stage {result.failed_stage}: {result.message}"
    physics = result.summary["physics"]
    angle = physics["measures"]["max_angle_deg"]
    # The skill's grasp holds the handle between the fingers and pulls the door open.
    assert physics["success"] and angle >= 60.0, physics["reason"]
    assert "deg" in physics["reason"]
    with BagReader(result.bag) as reader:
        assert reader.topics["/tref6/sim/object_states"].count >= physics["states"] > 10
        assert reader.topics["/tref6/sim/contacts"].count >= physics["with_contacts"] > 10
    from PIL import Image

    with Image.open(tmp_path / "demo.gif") as gif:
        assert gif.n_frames >= 10 and gif.size == (320, 240)

