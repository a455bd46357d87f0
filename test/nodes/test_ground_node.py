"""ground_node as a process over real DDS: demonstration and new-scene grounding, bad input.

The test process plays record_node, infer_node and the camera: it publishes (latched) the
start-state snapshot of a synthetic door scene (make_scene, noise on, 320x240 so that every
image stays below Fast DDS's default shared-memory segment), a demonstration path from the
handle upwards and an influence point a few millimetres off the true hinge point; then new
scenes on the live camera topics (best effort, as replay_node sends them). The openai backend
is exercised against test/fake_vlm_server.py. The tests share one node and run in order.
"""

import base64
import math
import subprocess
import sys
import time

import cv2
import numpy as np
import pytest
import ros_helpers
from diagnostic_msgs.msg import DiagnosticArray
from fake_vlm_server import Failure, FakeVLMServer
from geometry_msgs.msg import Point, PointStamped, PoseStamped
from nav_msgs.msg import Path
from ros_helpers import GraphClient, NodeProcess, node_help, status_of, wait_until
from sensor_msgs.msg import CameraInfo, CompressedImage, Image, PointCloud2
from std_msgs.msg import Float64MultiArray, Header, String

from msg_adapters.camera_info import camera_to_camera_info
from msg_adapters.compressed import depth_to_compressed, numpy_to_compressed
from msg_adapters.frames import pose_stamped_to_task_frame
from msg_adapters.image import depth_to_image, image_to_rgb, numpy_to_image
from msg_adapters.joint_state import ARM_JOINTS, joint_state_msg
from msg_adapters.path import arrays_to_path, point_stamped_msg, point_stamped_to_array
from msg_adapters.point_cloud import cloud_to_points
from msg_adapters.skill_io import features_to_dict, gripper_signal_msg
from msg_adapters.time import to_nanoseconds
from tref6_ros.nodes.node_support import DEFAULT_QOS, LATCHED_QOS, SENSOR_QOS, STATUS_QOS
from tref6_ros.perception.grounding.prompts import Prompts
from tref6_ros.sim.scenes import make_scene

SIZE = (320, 240)
T0_NS = 1_700_000_000_000_000_000
SECOND = 1_000_000_000
DEMO_STAMP = T0_NS  # the snapshot's stamp
LIVE_DEMO_STAMP = T0_NS + 5 * SECOND  # the demonstration scene on the live topics
KEY_ENV = "TREF6_TEST_GROUND_KEY"
SECRET = "sk-test-ground-node-0123456789"
TASK_LABEL = "open the cabinet door"
NEW_VARIATION = "hinge_left-frontal"  # hinge on the other side: the frame moves and turns
SNAPSHOT = "/tref6/demo/snapshot"


@pytest.fixture(scope="module")
def demo_scene():
    return make_scene("door", "demo", noise=True, resolution=SIZE)


@pytest.fixture(scope="module")
def new_scene():
    return make_scene("door", NEW_VARIATION, noise=True, resolution=SIZE)


@pytest.fixture(scope="module")
def vlm_server():
    with FakeVLMServer() as server:
        yield server


@pytest.fixture(scope="module")
def node(vlm_server):
    proc = NodeProcess(
        "ground_node",
        {"task_label": TASK_LABEL, "settle_time": 0.3, "scene_wait": 2.0, "scene_period": 0.5},
        ros_args=["--params-file", ros_helpers.params_file("ground_node")],
        env={KEY_ENV: SECRET},
    )
    yield proc
    proc.stop()


class Live:
    """Publishes one RGB-D frame (colour, depth, camera_info) on the live topics at 5 Hz."""

    def __init__(self, graph):
        self.pubs = {
            "colour": graph.publisher("/camera/color/image_raw", Image, SENSOR_QOS),
            "depth": graph.publisher("/camera/depth/image_raw", Image, SENSOR_QOS),
            "info": graph.publisher("/camera/color/camera_info", CameraInfo, SENSOR_QOS),
        }
        self.frame = None
        graph.node.create_timer(0.2, self._publish)

    def _publish(self):
        frame = self.frame
        for key, msg in (frame or {}).items():
            self.pubs[key].publish(msg)

    def show(self, frame, seconds=0.0):
        """Publish ``frame`` (dict of messages) from now on; None stops publishing."""
        self.frame = frame
        time.sleep(seconds)


@pytest.fixture(scope="module")
def io(node):
    graph = GraphClient("ground_test")
    pubs = {
        "point": graph.publisher("/tref6/influence_point", PointStamped, LATCHED_QOS),
        "path": graph.publisher("/tref6/demo/path", Path, LATCHED_QOS),
        "gripper": graph.publisher("/tref6/demo/gripper", Float64MultiArray, LATCHED_QOS),
        "colour": graph.publisher(
            f"{SNAPSHOT}/color/image_raw/compressed", CompressedImage, LATCHED_QOS
        ),
        "depth": graph.publisher(
            f"{SNAPSHOT}/depth/image_raw/compressedDepth", CompressedImage, LATCHED_QOS
        ),
        "info": graph.publisher(f"{SNAPSHOT}/color/camera_info", CameraInfo, LATCHED_QOS),
    }
    live = Live(graph)
    inbox = {
        "status": graph.subscribe("/ground_node/status", String, STATUS_QOS),
        "demo_frame": graph.subscribe("/tref6/demo_frame", PoseStamped, LATCHED_QOS),
        "features": graph.subscribe("/tref6/features", String, LATCHED_QOS),
        "refined": graph.subscribe("/tref6/demo/refined_point", PointStamped, LATCHED_QOS),
        "task_frame": graph.subscribe("/tref6/task_frame", PoseStamped, LATCHED_QOS),
        "point": graph.subscribe("/tref6/interaction_point", PointStamped, LATCHED_QOS),
        "cloud": graph.subscribe("/tref6/scene_points", PointCloud2, LATCHED_QOS),
        "debug": graph.subscribe("/tref6/debug_image", Image, LATCHED_QOS),
        "diagnostics": graph.subscribe("/diagnostics", DiagnosticArray, DEFAULT_QOS),
    }
    for pub in [*pubs.values(), *live.pubs.values()]:
        assert graph.wait_for_subscriber(pub), node.output()
    yield graph, pubs, live, inbox
    graph.close()


# ----------------------------------------------------------------------------- helpers
def frame_msgs(scene, stamp_ns, rgb=None):
    """Raw live messages of a scene: rgb8 colour, 16UC1 depth, colour camera_info."""
    cam = scene.camera
    return {
        "colour": numpy_to_image(
            scene.rgb if rgb is None else rgb, "rgb8", frame_id=cam.frame_id, stamp_ns=stamp_ns
        ),
        "depth": depth_to_image(scene.depth, "16UC1", frame_id=cam.frame_id, stamp_ns=stamp_ns),
        "info": camera_to_camera_info(cam, stamp_ns=stamp_ns),
    }


REST = np.array([0.4561, 0.0020, 0.4342])  # end_effector_link at Kinova's home pose
GRASP_INDEX = 10


def demo_path(scene):
    """From the home pose to the handle (10 poses), then 15 cm up from it (10 poses), 50 ms
    apart; the header carries the last pose's stamp, as record_node writes it."""
    handle = scene.truth.interaction_point
    reach = REST + np.linspace(0.0, 1.0, GRASP_INDEX, endpoint=False)[:, None] * (handle - REST)
    lift = handle + np.linspace(0.0, 0.15, 10)[:, None] * np.array([0.0, 0.0, 1.0])
    positions = np.vstack([reach, lift])
    return arrays_to_path(positions, stamps_ns=DEMO_STAMP + np.arange(20) * 50_000_000)


def gripper_signal():
    """Open while reaching, closed from the handle on (one value per path pose)."""
    return gripper_signal_msg(np.r_[np.zeros(GRASP_INDEX), np.ones(10)])


def influence_point(scene, stamp_ns):
    """The true influence point with a few millimetres of inference error."""
    point = scene.truth.influence_point + np.array([0.003, -0.002, 0.002])
    return point_stamped_msg(point, stamp_ns=stamp_ns)


def nan_point(stamp_ns):
    msg = PointStamped(header=Header(frame_id="base_link"), point=Point(x=math.nan, y=0.2, z=0.1))
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, SECOND)
    return msg


def wait_status(inbox, predicate, start=0, timeout=60.0):
    msg = inbox["status"].wait_for(lambda m: predicate(status_of(m)), start=start, timeout=timeout)
    return None if msg is None else status_of(msg)


def frame_errors(msg, scene):
    """(origin error m, z-axis error deg) of a PoseStamped against the scene's truth."""
    frame = pose_stamped_to_task_frame(msg)
    origin = np.linalg.norm(frame.origin - scene.truth.influence_point)
    cos = np.clip(frame.rotation[:, 2] @ scene.truth.surface_normal, -1.0, 1.0)
    return origin, math.degrees(math.acos(cos))


def nothing_new(inbox, key, count, seconds):
    return not wait_until(lambda: len(inbox[key].snapshot()) > count, seconds)


def stamps_of(inbox, key):
    return [to_nanoseconds(m.header.stamp) for m in inbox[key].snapshot()]


def ground_scene_until(graph, accept, attempts=6, pause=0.6):
    """Call ~/ground_scene until ``accept(reply)``: the frames under test are sent best effort
    and may still be in flight on a loaded machine (an older frame is grounded meanwhile)."""
    reply = None
    for _ in range(attempts):
        time.sleep(pause)
        reply = graph.trigger("/ground_node/ground_scene")
        if reply is not None and accept(reply):
            break
    return reply


def counts(inbox):
    return {k: len(v.snapshot()) for k, v in inbox.items()}


# ----------------------------------------------------------------------------- no graph
def test_help_needs_no_ros_graph():
    out = node_help("ground_node")
    for text in ("~/ground_scene", "/tref6/task_frame", "vlm_api_key_env", "{fixed|wrist}",
                 "ALIGNED TO COLOUR"):
        assert text in out


def test_node_loads_open3d_without_plotly_and_dash():
    # open3d.visualization would load plotly, dash and flask (~20 MB) for drawing nobody does.
    code = ("import sys, tref6_ros.nodes.ground_node, open3d; "
            "print(sorted(m for m in ('open3d', 'plotly', 'dash', 'flask') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["['open3d']"]


# ----------------------------------------------------------------------------- over DDS
def test_waits_for_the_demonstration_and_names_what_is_missing(node, io, demo_scene):
    graph, pubs, live, inbox = io
    reply = graph.trigger("/ground_node/ground_scene")
    assert reply is not None and not reply.success
    assert "no demonstration grounded" in reply.message
    # The demonstration scene on the live topics: buffered, and never to be used as a new scene.
    live.show(frame_msgs(demo_scene, LIVE_DEMO_STAMP), seconds=1.5)
    live.show(None)
    start = len(inbox["status"].snapshot())
    cam = demo_scene.camera
    pubs["colour"].publish(
        numpy_to_compressed(demo_scene.rgb, "rgb8", "png", frame_id=cam.frame_id,
                            stamp_ns=DEMO_STAMP)
    )
    pubs["info"].publish(camera_to_camera_info(cam, stamp_ns=DEMO_STAMP))
    pubs["gripper"].publish(gripper_signal())
    pubs["path"].publish(demo_path(demo_scene))
    pubs["point"].publish(influence_point(demo_scene, DEMO_STAMP - SECOND))  # another path's
    status = wait_status(inbox, lambda s: s["state"] == "waiting" and "the influence point of "
                         "the current demo path" in s["message"], start)
    assert status is not None, node.output()
    assert any("demo snapshot depth image" in w for w in status["waiting_for"])
    assert not status["demo_grounded"]
    assert not inbox["demo_frame"].snapshot()


def test_demonstration_is_grounded_near_the_truth(node, io, demo_scene):
    graph, pubs, live, inbox = io
    path = demo_path(demo_scene)
    pubs["depth"].publish(
        depth_to_compressed(demo_scene.depth, frame_id=demo_scene.camera.frame_id,
                            stamp_ns=DEMO_STAMP)
    )
    pubs["point"].publish(influence_point(demo_scene, to_nanoseconds(path.header.stamp)))
    msg = inbox["demo_frame"].wait_for(timeout=60.0)
    assert msg is not None, node.output()
    origin_error, z_error = frame_errors(msg, demo_scene)
    assert origin_error < 0.01 and z_error < 3.0, (origin_error, z_error)
    assert msg.header.frame_id == "base_link" and to_nanoseconds(msg.header.stamp) == DEMO_STAMP

    features = features_to_dict(inbox["features"].wait_for(timeout=10.0))
    assert features["task_label"] == TASK_LABEL
    assert "seam" in features["feature"] and "handle" in features["interaction"]
    refined = inbox["refined"].wait_for(timeout=10.0)
    _, xyz, frame_id = point_stamped_to_array(refined)
    np.testing.assert_allclose(xyz, pose_stamped_to_task_frame(msg).origin, atol=1e-4)
    debug = image_to_rgb(inbox["debug"].wait_for(timeout=10.0))
    assert debug.shape == (SIZE[1], SIZE[0], 3)
    assert np.count_nonzero(np.any(debug != demo_scene.rgb, axis=2)) > 200  # overlays drawn
    status = wait_status(inbox, lambda s: s["state"] == "demo_grounded")
    assert status["demo_grounded"] and status["features"] == features
    # The offline stand-in looked for the interaction where the gripper closed, not at the
    # path's first pose (the home pose, 40 cm from anything in the scene).
    assert status["demo"]["interaction_index"] == GRASP_INDEX
    assert status["demo"]["depth_tolerance_scale"] == 1.0  # the reference sensor's noise


def test_new_scene_is_grounded_from_frames_after_the_demo_only(node, io, new_scene):
    graph, pubs, live, inbox = io
    # The demonstration's own live frames are still buffered: auto_ground_scene must not take them.
    assert nothing_new(inbox, "task_frame", 0, seconds=2.5), node.output()
    stamp = T0_NS + 20 * SECOND
    live.show(frame_msgs(new_scene, stamp))
    frame = inbox["task_frame"].wait_for(timeout=60.0)
    assert frame is not None, node.output()
    point = inbox["point"].wait_for(lambda m: to_nanoseconds(m.header.stamp) == stamp,
                                    timeout=10.0)
    live.show(None)
    assert point is not None
    assert to_nanoseconds(frame.header.stamp) == stamp  # one shared stamp, the image's
    origin_error, z_error = frame_errors(frame, new_scene)
    assert origin_error < 0.01 and z_error < 3.0, (origin_error, z_error)
    _, xyz, _ = point_stamped_to_array(point)
    assert np.linalg.norm(xyz - new_scene.truth.interaction_point) < 0.02
    status = wait_status(inbox, lambda s: s["state"] == "scene_grounded")
    assert status["last_scene"]["stamp_ns"] == stamp
    # The scene's points for dmp_node's collision check: same stamp, base_link, downsampled.
    cloud = inbox["cloud"].wait_for(lambda m: to_nanoseconds(m.header.stamp) == stamp,
                                    timeout=10.0)
    assert cloud is not None, node.output()
    _, frame_id, points = cloud_to_points(cloud)
    assert frame_id == "base_link"
    assert 100 < len(points) < 0.5 * new_scene.depth.size  # one per 1 cm voxel
    nearest = np.linalg.norm(points - new_scene.truth.interaction_point, axis=1).min()
    assert nearest < 0.015  # the handle is among them, where the scene has it
    # Not continuous: one automatic grounding per demonstration grounding.
    live.show(frame_msgs(new_scene, stamp + SECOND), seconds=1.5)
    live.show(None)
    assert len(inbox["task_frame"].snapshot()) == 1


def test_image_size_disagreeing_with_camera_info_is_refused_then_a_good_frame_works(
    node, io, new_scene
):
    graph, pubs, live, inbox = io
    stamp = T0_NS + 30 * SECOND
    small = cv2.resize(new_scene.rgb, (SIZE[0] // 2, SIZE[1] // 2))
    live.show(frame_msgs(new_scene, stamp, rgb=small))
    reply = ground_scene_until(
        graph, lambda r: not r.success and "camera_info says" in r.message
    )
    live.show(None)
    assert reply is not None and not reply.success, node.output()
    assert "160x120 but its camera_info says 320x240" in reply.message
    status = wait_status(inbox, lambda s: s["level"] == "error" and "camera_info says"
                         in s["message"])
    assert status is not None and node.alive()
    assert stamp not in stamps_of(inbox, "task_frame")

    good = stamp + SECOND
    live.show(frame_msgs(new_scene, good))
    reply = ground_scene_until(graph, lambda r: r.success and f"stamp {good} ns" in r.message)
    live.show(None)
    assert reply is not None and reply.success, reply.message if reply else node.output()
    frame = inbox["task_frame"].wait_for(lambda m: to_nanoseconds(m.header.stamp) == good,
                                         timeout=10.0)
    assert frame is not None
    assert frame_errors(frame, new_scene)[0] < 0.01


def test_missing_depth_waits_then_fails_clearly(node, io, new_scene):
    graph, pubs, live, inbox = io
    stamp = T0_NS + 40 * SECOND
    msgs = frame_msgs(new_scene, stamp)
    del msgs["depth"]
    live.show(msgs)
    reply = ground_scene_until(graph, lambda r: not r.success and "depth" in r.message)
    live.show(None)
    assert reply is not None and not reply.success, node.output()
    assert "waiting for: depth image" in reply.message and "within 2.0 s" in reply.message
    assert node.alive() and stamp not in stamps_of(inbox, "task_frame")


def test_depth_in_a_colour_encoding_is_refused(node, io, new_scene):
    graph, pubs, live, inbox = io
    start = len(inbox["status"].snapshot())
    msgs = frame_msgs(new_scene, T0_NS + 50 * SECOND)
    msgs["depth"] = msgs["colour"]  # an rgb8 image on the depth topic
    live.show(msgs, seconds=0.6)
    live.show(None)
    status = wait_status(inbox, lambda s: "/camera/depth/image_raw ignored" in s["message"], start)
    assert status is not None, node.output()
    assert status["level"] == "error" and "'rgb8' is not a depth encoding" in status["message"]
    assert node.alive()


def test_openai_backend_gets_the_node_parameters(node, io, vlm_server, tmp_path):
    graph, pubs, live, inbox = io
    vlm_images = graph.subscribe("/tref6/vlm/point_image", Image, LATCHED_QOS)
    vlm_server.answers.extend(
        ["Open the cabinet door", "(1) thin blue seam\n(2) little metal door handle"]
    )
    results = graph.set_parameters("/ground_node", {
        "vlm_backend": "openai",
        "vlm_base_url": vlm_server.base_url,
        "vlm_model": "fake-vision-model",
        "vlm_timeout": 20.0,
        "vlm_max_retries": 0,
        "vlm_api_key_env": f"TREF6_NO_SUCH_VARIABLE,{KEY_ENV}",
        "publish_vlm_images": True,
        "save_dir": str(tmp_path),
    })
    assert all(r.successful for r in results), [r.reason for r in results]
    before = counts(inbox)
    reply = graph.trigger("/ground_node/ground_demo", timeout=60.0)
    assert reply is not None and reply.success, reply.message if reply else node.output()
    assert len(vlm_server.requests) == 2
    prompts = Prompts.load()
    for request, phase in zip(vlm_server.requests, (prompts.phase1, prompts.phase2), strict=True):
        assert request["path"] == "/v1/chat/completions"
        assert request["body"]["model"] == "fake-vision-model"
        assert request["headers"]["authorization"] == f"Bearer {SECRET}"
        assert request["body"]["messages"][0] == {"role": "system", "content": phase.system}
    phase2_text = vlm_server.requests[1]["body"]["messages"][1]["content"][0]["text"]
    assert "The task is Open the cabinet door." in phase2_text
    msg = inbox["features"].wait_for(start=before["features"], timeout=10.0)
    assert features_to_dict(msg) == {
        "task_label": "Open the cabinet door",
        "feature": "thin blue seam",
        "interaction": "little metal door handle",
    }
    assert inbox["demo_frame"].wait_count(before["demo_frame"] + 1, timeout=10.0)
    assert SECRET not in node.output()
    # The image of phase 2 went out as sent, and the PNGs were written.
    sent = vlm_server.requests[1]["body"]["messages"][1]["content"][1]["image_url"]["url"]
    png = np.frombuffer(base64.b64decode(sent.split(",", 1)[1]), np.uint8)
    sent_rgb = cv2.cvtColor(cv2.imdecode(png, cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)
    published = vlm_images.wait_for(timeout=10.0)
    assert published is not None
    np.testing.assert_array_equal(image_to_rgb(published), sent_rgb)
    for name in ("vlm_trajectory.png", "vlm_influence_point.png", "debug_demo.png"):
        assert (tmp_path / name).is_file(), name
    results = graph.set_parameters("/ground_node", {"publish_vlm_images": False, "save_dir": ""})
    assert all(r.successful for r in results)


def test_vlm_failure_is_an_error_and_the_node_keeps_running(node, io, vlm_server, demo_scene):
    graph, pubs, live, inbox = io
    before = counts(inbox)
    sent = len(vlm_server.requests)
    (result,) = graph.set_parameters("/ground_node", {"vlm_max_retries": 1})
    assert result.successful
    reply = graph.trigger("/ground_node/ground_demo", timeout=60.0)  # no answer scripted: 500
    assert reply is not None and not reply.success
    assert "request failed" in reply.message and "InternalServerError" in reply.message
    assert len(vlm_server.requests) == sent + 2  # the request, then one retry
    status = wait_status(inbox, lambda s: s["level"] == "error" and "request failed"
                         in s["message"], before["status"])
    assert status is not None and not status["demo_grounded"] and node.alive()
    assert counts(inbox)["demo_frame"] == before["demo_frame"]
    assert SECRET not in node.output()

    results = graph.set_parameters("/ground_node", {"vlm_backend": "offline"})
    assert results[0].successful
    reply = graph.trigger("/ground_node/ground_demo", timeout=60.0)
    assert reply is not None and reply.success, reply.message if reply else node.output()
    msg = inbox["demo_frame"].wait_for(start=before["demo_frame"], timeout=10.0)
    assert frame_errors(msg, demo_scene)[0] < 0.01


def test_the_key_echoed_by_the_endpoint_never_leaves_the_node(node, io, vlm_server):
    graph, pubs, live, inbox = io
    before = counts(inbox)
    results = graph.set_parameters("/ground_node", {
        "vlm_backend": "openai", "vlm_base_url": vlm_server.base_url, "vlm_max_retries": 0,
        "vlm_api_key_env": KEY_ENV})
    assert all(r.successful for r in results)
    failures = {
        "401": Failure(401, "Incorrect API key provided: Bearer {key}. You can find your API "
                            "key at https://platform.example/account/api-keys."),
        "500": Failure(500, "internal error while serving the request of key {key}"),
        "408": Failure(408, "Request timed out after 0.5 s (request with key={key})", 0.5),
    }
    replies = {}
    for code, failure in failures.items():
        vlm_server.answers.append(failure)
        replies[code] = graph.trigger("/ground_node/ground_demo", timeout=60.0)
    for code, reply in replies.items():
        assert reply is not None and not reply.success, code
        # The endpoint did echo the key: it arrives masked, the error named.
        assert "request failed" in reply.message and "[secret]" in reply.message, reply.message
        assert SECRET not in reply.message and code in reply.message
    assert wait_status(inbox, lambda s: "408" in s["message"], before["status"]) is not None
    state = graph.subscribe("/ground_node/state", String, LATCHED_QOS).wait_for(timeout=10.0)
    assert state is not None and "408" in status_of(state)["last_error"]
    assert "[secret]" in status_of(state)["last_error"]
    diagnostics = inbox["diagnostics"].wait_for(
        lambda m: any(s.name == "ground_node" and "408" in s.message for s in m.status),
        start=before["diagnostics"], timeout=10.0)
    assert diagnostics is not None
    published = ([m.data for m in inbox["status"].snapshot()] + [state.data]
                 + [str(m) for m in inbox["diagnostics"].snapshot()])
    assert not any(SECRET in text for text in published)
    assert SECRET not in node.output() and "[secret]" in node.output()
    (result,) = graph.set_parameters("/ground_node", {"vlm_backend": "offline"})
    assert result.successful and node.alive()


def test_nan_influence_point_is_refused_then_a_good_one_grounds_again(node, io, demo_scene):
    graph, pubs, live, inbox = io
    before = counts(inbox)
    path = demo_path(demo_scene)
    pubs["point"].publish(nan_point(to_nanoseconds(path.header.stamp)))
    status = wait_status(inbox, lambda s: s["level"] == "error" and "influence point"
                         in s["message"], before["status"])
    assert status is not None, node.output()
    assert "not finite" in status["message"]
    waiting = wait_status(inbox, lambda s: s["state"] == "waiting" and any(
        "influence point" in w for w in s["waiting_for"]), before["status"])
    assert waiting is not None and not waiting["demo_grounded"]
    reply = graph.trigger("/ground_node/ground_scene")
    assert reply is not None and not reply.success and "no demonstration grounded" in reply.message
    assert node.alive() and counts(inbox)["demo_frame"] == before["demo_frame"]

    pubs["point"].publish(influence_point(demo_scene, to_nanoseconds(path.header.stamp)))
    msg = inbox["demo_frame"].wait_for(start=before["demo_frame"], timeout=60.0)
    assert msg is not None, node.output()
    assert frame_errors(msg, demo_scene)[0] < 0.01


def test_continuous_keeps_grounding_newer_frames(node, io, new_scene):
    graph, pubs, live, inbox = io
    (result,) = graph.set_parameters("/ground_node", {"continuous": True})
    assert result.successful
    first, second = T0_NS + 60 * SECOND, T0_NS + 61 * SECOND
    try:
        live.show(frame_msgs(new_scene, first))
        assert inbox["task_frame"].wait_for(
            lambda m: to_nanoseconds(m.header.stamp) == first, timeout=30.0
        ), node.output()
        live.show(frame_msgs(new_scene, second))
        assert inbox["task_frame"].wait_for(
            lambda m: to_nanoseconds(m.header.stamp) == second, timeout=30.0
        ), node.output()
    finally:
        live.show(None)
        (result,) = graph.set_parameters("/ground_node", {"continuous": False})
    assert result.successful
    stamps = [to_nanoseconds(m.header.stamp) for m in inbox["point"].snapshot()]
    assert first in stamps and second in stamps  # every frame went out with its point


def test_bad_parameter_values_are_refused(node, io):
    graph, *_ = io
    (result,) = graph.set_parameters("/ground_node", {"segmenter": "magic"})
    assert not result.successful and "offline, grounded_sam" in result.reason
    (result,) = graph.set_parameters("/ground_node", {"scene_period": -1.0})
    assert not result.successful
    values = graph.get_parameters("/ground_node", ["segmenter", "scene_period"])
    assert values == {"segmenter": "offline", "scene_period": 0.5}


def test_clean_shutdown_on_ctrl_c(node, io):
    assert node.alive()
    assert node.stop() == 0
    assert "Traceback" not in node.output()


def test_wrist_camera_is_posed_by_the_joint_state_of_each_image(node, io):
    """A second node with camera_mount=wrist, started once the first one is stopped."""
    from sensor_msgs.msg import JointState

    from tref6_ros.nodes.node_support import DEFAULT_QOS
    from tref6_ros.robot import Gen3

    graph, pubs, live, inbox = io
    node.stop()  # one ground_node at a time: both would answer the same topics
    gen3 = Gen3()
    demo = make_scene("door", "demo", noise=True, camera="wrist", resolution=SIZE)
    new = make_scene("door", NEW_VARIATION, noise=True, camera="wrist", resolution=SIZE)
    q = gen3.ik(demo.T_base_ee, gen3.named_pose("home"))
    names = list(ARM_JOINTS)
    snapshot_joints = graph.publisher(f"{SNAPSHOT}/joint_states", JointState, LATCHED_QOS)
    joints = graph.publisher("/joint_states", JointState, DEFAULT_QOS)
    cam = demo.camera
    assert cam.frame_id == "camera_color_frame"
    pubs["colour"].publish(numpy_to_compressed(demo.rgb, "rgb8", "png", frame_id=cam.frame_id,
                                               stamp_ns=DEMO_STAMP))
    pubs["depth"].publish(depth_to_compressed(demo.depth, frame_id=cam.frame_id,
                                              stamp_ns=DEMO_STAMP))
    pubs["info"].publish(camera_to_camera_info(cam, stamp_ns=DEMO_STAMP))
    snapshot_joints.publish(joint_state_msg(names, q, stamp_ns=DEMO_STAMP))
    before = counts(inbox)
    proc = NodeProcess(
        "ground_node",
        {"camera_mount": "wrist", "task_label": TASK_LABEL, "settle_time": 0.3,
         "scene_wait": 2.0},
        ros_args=["--params-file", ros_helpers.params_file("ground_node")],
    )
    try:
        msg = inbox["demo_frame"].wait_for(start=before["demo_frame"], timeout=60.0)
        assert msg is not None, proc.output()
        origin_error, z_error = frame_errors(msg, demo)
        assert origin_error < 0.01 and z_error < 3.0, (origin_error, z_error)

        # A live frame whose joint states are 2 s away: the camera pose is unknown, refused.
        stamp = T0_NS + 70 * SECOND
        assert graph.wait_for_subscriber(joints), proc.output()
        arm = {"stamp": stamp - 2 * SECOND}
        graph.node.create_timer(
            0.05, lambda: joints.publish(joint_state_msg(names, q, stamp_ns=arm["stamp"]))
        )
        live.show(frame_msgs(new, stamp))
        reply = ground_scene_until(graph, lambda r: "nearest joint state" in r.message)
        assert reply is not None and not reply.success, proc.output()
        assert "nearest joint state is 2.000 s from the image" in reply.message
        # With the arm's state at the image's stamp, the new door is found.
        arm["stamp"] = stamp
        reply = ground_scene_until(graph, lambda r: r.success)
        assert reply is not None and reply.success, reply.message if reply else proc.output()
        frame = inbox["task_frame"].wait_for(lambda m: to_nanoseconds(m.header.stamp) == stamp,
                                             timeout=10.0)
        origin_error, z_error = frame_errors(frame, new)
        assert origin_error < 0.01 and z_error < 3.0, (origin_error, z_error)
    finally:
        live.show(None)
        assert proc.stop() == 0
