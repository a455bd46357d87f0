"""Every node exits 0 on SIGINT or SIGTERM at any moment, however often the signal comes.

Start-up (imports, construction), idle, a long IK in dmp_node (a task frame 3 m away: tens of
seconds of IK), a VLM request that never gets an answer in ground_node, and arm_sim_node
executing a trajectory. ``ros2 launch`` sends each node SIGINT twice on Ctrl-C, 20-300 ms apart:
the idle case does so with gaps across that range. Each run prints its measured exit time;
the tests only require exit code 0 within EXIT_TIMEOUT s and no "never retrieved" exception.
"""

import signal
import time

import numpy as np
import pytest
from fake_vlm_server import FakeVLMServer
from geometry_msgs.msg import PointStamped, PoseStamped
from nav_msgs.msg import Path
from ros_helpers import HOME, NodeProcess, wait_until
from sensor_msgs.msg import CameraInfo, Image, JointState
from trajectory_msgs.msg import JointTrajectory

from msg_adapters.camera_info import camera_to_camera_info
from msg_adapters.frames import task_frame_to_pose_stamped
from msg_adapters.image import depth_to_image, numpy_to_image
from msg_adapters.joint_state import ARM_JOINTS, GRIPPER_JOINT, joint_state_msg
from msg_adapters.path import arrays_to_path, point_stamped_msg
from msg_adapters.time import to_nanoseconds
from msg_adapters.trajectory import plan_to_joint_trajectory
from tref6_ros.nodes.node_support import DEFAULT_QOS, LATCHED_QOS
from tref6_ros.robot import time_parameterize
from tref6_ros.sim.scenes import make_scene
from tref6_ros.skill import Skill
from tref6_ros.skill.synthetic import DoorScene, door_demonstration

NODES = ("arm_sim_node", "dmp_node", "frame_node", "ground_node", "infer_node", "record_node",
         "replay_node")
EXIT_TIMEOUT = 10.0  # s; the target, 2 s, is measured and printed, not asserted
SIGINT, SIGTERM = signal.SIGINT, signal.SIGTERM
LAUNCH_CTRL_C = [(SIGINT, 0.1), (SIGINT, 0.0)]  # the terminal's SIGINT, then launch's
T0_NS = 1_700_000_000_000_000_000
TRAJECTORY_TOPIC = "/joint_trajectory_controller/joint_trajectory"
DEMO_SCENE = DoorScene(hinge=(0.55, 0.25, 0.30), radius=0.30, hinge_point_height=-0.10)
FAR_SCENE = DoorScene(hinge=(3.0, 0.10, 0.30), yaw=np.radians(10.0), radius=0.30,
                      hinge_point_height=-0.10)  # 3 m away: every waypoint fails, slowly


def stop_with(proc: NodeProcess, signals: list[tuple[int, float]]
              ) -> tuple[int | None, float, int]:
    """Send ``signals`` ((signal, pause after it), ...) unless the process has exited; return
    (exit code, s from the first signal to the exit (to about 10 ms), signals sent).

    A process still running after EXIT_TIMEOUT s prints its stacks (SIGUSR1) and is killed:
    exit code None.
    """
    started = time.monotonic()
    due, sent = started, 0
    for signum, pause in signals:
        while time.monotonic() < due and proc.alive():
            time.sleep(0.005)
        if proc.alive():
            proc.proc.send_signal(signum)
            sent += 1
        due += pause
    while proc.alive() and time.monotonic() - started < EXIT_TIMEOUT:
        time.sleep(0.01)
    seconds = time.monotonic() - started
    if proc.alive():
        proc.proc.send_signal(signal.SIGUSR1)
        time.sleep(2.0)
        proc.proc.kill()
        proc.proc.wait(5.0)
        return None, float("inf"), sent
    return proc.proc.returncode, seconds, sent


def assert_stopped_cleanly(proc: NodeProcess, signals: list[tuple[int, float]], case: str
                           ) -> float:
    """Stop ``proc`` with ``signals``: exit code 0, no traceback, no "never retrieved"."""
    code, seconds, sent = stop_with(proc, signals)
    names = "+".join(f"{signal.Signals(s).name}" for s, _ in signals)
    print(f"{case}: {proc.name} {names} ({sent} sent) exit {code} after {seconds:.2f} s")
    output = proc.output()
    assert code == 0, f"{proc.name} ({case}, {names}): exit code {code}\n{output}"
    for text in ("never retrieved", "Traceback"):
        assert text not in output, f"{proc.name} ({case}): {text!r} in its output\n{output}"
    return seconds


def responsive(graph, name: str, timeout: float = 60.0) -> bool:
    """Whether node ``name`` answers a parameter request (it spins)."""
    try:
        graph.get_parameters(f"/{name}", ["use_sim_time"], timeout=timeout)
    except TimeoutError:
        return False
    return True


@pytest.mark.parametrize("signum", [SIGINT, SIGTERM], ids=["sigint", "sigterm"])
def test_a_signal_during_start_up_exits_0(signum):
    # Imports alone take seconds: the signals land in the imports, in the node's construction
    # and in its first spins, one node after another (from 1 s on: before that, the
    # interpreter's own start-up runs no tref6_ros code to catch a signal).
    procs = [NodeProcess(name) for name in NODES]
    started = time.monotonic()
    try:
        for i, proc in enumerate(procs):
            time.sleep(max(0.0, started + 1.0 + 0.5 * i - time.monotonic()))
            assert proc.alive(), proc.output()
            assert_stopped_cleanly(proc, [(signum, 0.0)], "start-up")
    finally:
        for proc in procs:
            proc.stop(timeout=1.0)


def test_idle_nodes_exit_0_on_a_double_sigint_or_sigterm(graph):
    procs = {name: NodeProcess(name) for name in NODES}
    gaps = dict(zip(NODES[:5], (0.02, 0.08, 0.15, 0.22, 0.3), strict=True))
    try:
        for name, proc in procs.items():
            assert responsive(graph, name), proc.output()
        for name, proc in procs.items():
            signals = [(SIGINT, gaps[name]), (SIGINT, 0.0)] if name in gaps else [(SIGTERM, 0.0)]
            assert_stopped_cleanly(proc, signals, "idle")
    finally:
        for proc in procs.values():
            proc.stop(timeout=1.0)


@pytest.fixture()
def skill_file(tmp_path):
    demo = door_demonstration(DEMO_SCENE)
    start = int(np.flatnonzero(demo.gripper >= 0.5)[0])
    path = tmp_path / "skill.yaml"
    Skill.learn(demo, DEMO_SCENE.frame(), task_start_index=start).save(path)
    return path


def arm_publisher(graph):
    """Publish /joint_states at Kinova's home pose at 20 Hz (the arm dmp_node plans from)."""
    pub = graph.publisher("/joint_states", JointState, DEFAULT_QOS)
    positions = np.r_[0.0, np.asarray(HOME)]
    names = [GRIPPER_JOINT, *ARM_JOINTS]
    stamp = graph.node.get_clock().now
    return graph.node.create_timer(0.05, lambda: pub.publish(
        joint_state_msg(names, positions, stamp_ns=stamp().nanoseconds)))


def test_dmp_node_exits_0_during_a_long_ik(graph, skill_file):
    timer = arm_publisher(graph)
    frame_pub = graph.publisher("/tref6/task_frame", PoseStamped, LATCHED_QOS)
    params = {"skill_file": str(skill_file), "dry_run": True, "auto_execute": True}
    procs = {
        stops: NodeProcess("dmp_node", params, ros_args=["-r", f"__node:=dmp_{stops}"])
        for stops in ("sigint", "sigterm")
    }
    try:
        for proc in procs.values():
            assert proc.wait_for_output("skill loaded", timeout=60.0), proc.output()
        assert graph.wait_for_subscriber(frame_pub, count=2)
        frame_pub.publish(task_frame_to_pose_stamped(FAR_SCENE.frame(), stamp_ns=T0_NS))
        time.sleep(3.0)  # both are in the IK now (tens of seconds for this frame)
        for proc in procs.values():
            assert "no trajectory" not in proc.output() and proc.alive(), proc.output()
        assert_stopped_cleanly(procs["sigint"], LAUNCH_CTRL_C, "long IK")
        assert_stopped_cleanly(procs["sigterm"], [(SIGTERM, 0.0)], "long IK")
        for proc in procs.values():
            assert "no trajectory" not in proc.output()  # stopped, not refused
    finally:
        graph.node.destroy_timer(timer)
        for proc in procs.values():
            proc.stop(timeout=1.0)


def ground_inputs(graph) -> list:
    """Latched publishers of a complete demonstration (snapshot, path, influence point)."""
    scene = make_scene("door", "demo", noise=False, resolution=(320, 240))
    cam = scene.camera
    prefix = "/tref6/demo/snapshot"
    handle = scene.truth.interaction_point
    positions = handle + np.linspace(0.0, 0.15, 10)[:, None] * np.array([0.0, 0.0, 1.0])
    path = arrays_to_path(positions, stamps_ns=T0_NS + np.arange(10) * 50_000_000)
    messages = [
        (f"{prefix}/color/image_raw", Image,
         numpy_to_image(scene.rgb, "rgb8", frame_id=cam.frame_id, stamp_ns=T0_NS)),
        (f"{prefix}/depth/image_raw", Image,
         depth_to_image(scene.depth, "16UC1", frame_id=cam.frame_id, stamp_ns=T0_NS)),
        (f"{prefix}/color/camera_info", CameraInfo, camera_to_camera_info(cam, stamp_ns=T0_NS)),
        ("/tref6/demo/path", Path, path),
        ("/tref6/influence_point", PointStamped, point_stamped_msg(
            scene.truth.influence_point, stamp_ns=to_nanoseconds(path.header.stamp))),
    ]
    return [(graph.publisher(topic, cls, LATCHED_QOS), msg) for topic, cls, msg in messages]


def test_ground_node_exits_0_during_a_vlm_request_that_never_returns(graph):
    with FakeVLMServer(hang=True) as server:
        params = {"vlm_backend": "openai", "vlm_base_url": server.base_url,
                  "vlm_model": "fake", "vlm_timeout": 120.0, "vlm_max_retries": 2,
                  "settle_time": 0.2}
        procs = {
            stops: NodeProcess("ground_node", params, ros_args=["-r", f"__node:=ground_{stops}"],
                               env={"TREF6_VLM_API_KEY": "sk-test"})
            for stops in ("sigint", "sigterm")
        }
        try:
            inputs = ground_inputs(graph)
            for pub, _ in inputs:
                assert graph.wait_for_subscriber(pub, count=2), procs["sigint"].output()
            for pub, msg in inputs:
                pub.publish(msg)
            assert wait_until(lambda: len(server.requests) >= 2, 60.0), [
                p.output() for p in procs.values()]
            time.sleep(0.5)  # the requests hang
            assert_stopped_cleanly(procs["sigint"], LAUNCH_CTRL_C, "hanging VLM request")
            assert_stopped_cleanly(procs["sigterm"], [(SIGTERM, 0.0)], "hanging VLM request")
        finally:
            for proc in procs.values():
                proc.stop(timeout=1.0)


def test_arm_sim_node_exits_0_while_executing(graph):
    pub = graph.publisher(TRAJECTORY_TOPIC, JointTrajectory, DEFAULT_QOS)
    states = graph.subscribe("/joint_states", JointState, DEFAULT_QOS)
    procs = {stops: NodeProcess("arm_sim_node", ros_args=["-r", f"__node:=arm_{stops}"])
             for stops in ("sigint", "sigterm")}
    try:
        assert graph.wait_for_subscriber(pub, count=2), procs["sigint"].output()
        assert states.wait_count(10), procs["sigint"].output()
        home = np.asarray(HOME)
        goal = home + np.array([0.5, -0.4, 0.6, 0.5, -0.5, 0.4, 0.6])
        plan = time_parameterize(np.vstack([(home + goal) / 2, goal]), home,
                                 velocity_fraction=0.1).validated()
        assert plan.duration > 5.0
        count = len(states.snapshot())
        pub.publish(plan_to_joint_trajectory(plan))
        time.sleep(1.5)
        moved = [m.position for m in states.snapshot()[count:]]
        assert len({tuple(p) for p in moved}) > 2  # executing: the joints change
        assert_stopped_cleanly(procs["sigint"], LAUNCH_CTRL_C, "executing")
        assert_stopped_cleanly(procs["sigterm"], [(SIGTERM, 0.0)], "executing")
    finally:
        for proc in procs.values():
            proc.stop(timeout=1.0)
