"""ground_node's ROS-free helpers in the core: the live frame buffer, the demonstration inputs,
the scene schedule, the camera mounting (and its CameraInfo adapter, with rosbags message
objects), the VLM and segmenter backends, the VLM key variable names.

No ROS graph and no rclpy: message objects come from the rosbags type store.
"""

import subprocess
import sys
import time

import numpy as np
import pytest

from msg_adapters.camera_info import camera_from_info, camera_to_camera_info
from msg_adapters.joint_state import ARM_JOINTS, joint_state_msg
from msg_adapters.types import rosbags_factory
from tref6_ros.perception import frame_buffer as fb
from tref6_ros.perception.grounding.backends import GroundingBackends, ground_demonstration
from tref6_ros.perception.grounding.vlm import key_env_names
from tref6_ros.perception.mounting import camera_mounting
from tref6_ros.sim.scenes import make_scene

SECOND = 1_000_000_000
SECRET = "sk-test-ground-node-0123456789"
ROSBAGS = rosbags_factory()


def test_the_helpers_import_no_ros():
    code = ("import sys, tref6_ros.perception.frame_buffer, tref6_ros.perception.mounting, "
            "tref6_ros.perception.grounding.vlm, tref6_ros.skill.reading; "
            "print(sorted(m for m in sys.modules if m.startswith(('rclpy', 'sensor_msgs'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["[]"]


def test_key_env_names_split_and_never_echo_a_key():
    assert key_env_names(" A_KEY, OPENAI_API_KEY ") == ["A_KEY", "OPENAI_API_KEY"]
    with pytest.raises(ValueError, match="environment variable NAMES") as info:
        key_env_names(SECRET)
    assert SECRET not in str(info.value)


def test_fixed_camera_pose_comes_from_config_and_a_foreign_frame_is_named():
    scene = make_scene("door", "demo", noise=False, resolution=(64, 48))
    info = camera_to_camera_info(scene.camera, types=ROSBAGS)
    camera, note = camera_from_info(info, "fixed")
    np.testing.assert_allclose(camera.T_base_camera, scene.camera.T_base_camera)
    np.testing.assert_allclose(camera.K, scene.camera.K)
    assert note == ""
    info.header.frame_id = "some_other_optical_frame"
    _, note = camera_from_info(info, "fixed")
    assert "'some_other_optical_frame' differs from 'camera_color_optical_frame'" in note
    with pytest.raises(ValueError, match="'fixed' or 'wrist'"):
        camera_mounting("ceiling")


def test_wrist_camera_pose_follows_the_joint_state():
    from tref6_ros.robot import Gen3

    gen3 = Gen3()
    scene = make_scene("door", "demo", noise=False, camera="wrist", resolution=(64, 48))
    q = gen3.ik(scene.T_base_ee, gen3.named_pose("home"))
    joints = joint_state_msg(list(reversed(ARM_JOINTS)), q[::-1], types=ROSBAGS)  # by name
    info = camera_to_camera_info(scene.camera, types=ROSBAGS)
    camera, note = camera_from_info(info, "wrist", joints=joints, robot=gen3)
    np.testing.assert_allclose(camera.T_base_camera, scene.camera.T_base_camera, atol=1e-5)
    assert note == ""
    mounting = camera_mounting("wrist", q=q, robot=gen3)
    np.testing.assert_allclose(mounting.T_base_camera, camera.T_base_camera)
    assert "differs from 'camera_color_frame' of the wrist mounting" in mounting.frame_note("x")
    with pytest.raises(ValueError, match="no joint state"):
        camera_from_info(info, "wrist")


def test_frame_buffer_pairs_by_stamp_and_respects_the_arrival_cutoff():
    buf = fb.FrameBuffer()
    buf.add("colour", fb.Received("c1", 1.0, 100 * SECOND))
    buf.add("depth", fb.Received("d1", 1.0, 100 * SECOND))
    buf.add("info", fb.Received("i1", 1.0, 100 * SECOND))
    with pytest.raises(fb.Incomplete) as info:
        buf.pick(2.0, 2.0, SECOND // 10)  # everything arrived before the cutoff
    assert info.value.missing == ["colour image", "depth image", "camera_info"]
    buf.add("colour", fb.Received("c2", 3.0, 200 * SECOND))
    buf.add("info", fb.Received("i2", 3.0, 200 * SECOND))
    buf.add("depth", fb.Received("d2", 3.01, 200 * SECOND + SECOND // 20))
    assert [r.msg for r in buf.pick(2.0, 2.0, SECOND // 10)] == ["c2", "d2", "i2"]
    buf.add("colour", fb.Received("c3", 10.0, 300 * SECOND))  # its depth never comes
    buf.add("info", fb.Received("i3", 10.0, 300 * SECOND))
    with pytest.raises(fb.Incomplete, match="no depth image within 0.100 s") as info:
        buf.pick(2.0, 2.0, SECOND // 10)  # c2 is 7 s older than c3: stale, not taken
    assert info.value.missing == ["depth image"]


def test_closest_takes_the_nearest_stamp_within_the_tolerance():
    items = [fb.Received(name, 0.0, stamp) for name, stamp in (("a", 100), ("b", 160), ("c", 0))]
    assert fb.closest(items[:2], 150, 20).msg == "b"
    assert fb.closest(items[:2], 130, 20) is None
    assert fb.closest(items, 130, 20).msg == "c"  # an unstamped item matches any stamp


def test_frame_buffer_waits_for_a_complete_set_then_gives_up():
    buf = fb.FrameBuffer()
    buf.add("colour", fb.Received("c", 1.0, 100 * SECOND))
    buf.add("info", fb.Received("i", 1.0, 100 * SECOND))
    started = time.monotonic()
    with pytest.raises(fb.Incomplete, match="no new depth image"):
        buf.wait_pick(0.0, 0.0, SECOND // 10, timeout=0.2, poll=0.05)
    assert 0.2 <= time.monotonic() - started < 2.0
    buf.add("depth", fb.Received("d", 1.0, 100 * SECOND))
    assert [r.msg for r in buf.wait_pick(0.0, 0.0, SECOND // 10, timeout=0.0)] == ["c", "d", "i"]


def test_latest_inputs_name_what_is_missing_and_settle_once():
    inputs = fb.LatestInputs()
    needed = [("point", "the point"), ("path", "the path")]
    assert inputs.missing(needed, match_stamps=True) == ["the point", "the path"]
    inputs.set("path", fb.Received("p", 1.0, 500), now=1.0)
    inputs.set("point", fb.Received("x", 1.1, 400), now=1.1)
    assert inputs.missing(needed, match_stamps=False) == []
    assert inputs.missing(needed, match_stamps=True) == [
        "the influence point of the current demo path (stamp 500 ns; the point has 400 ns)"]
    assert not inputs.settled(0.5, now=1.3)  # changed 0.2 s ago
    assert inputs.settled(0.5, now=1.7)
    assert not inputs.settled(0.5, now=2.0)  # once per change
    inputs.set("point", None, now=3.0)
    assert inputs.missing(needed, match_stamps=True) == ["the point"]
    assert inputs.settled(0.0, now=3.0)
    assert sorted(inputs.items()) == ["path"]


def test_scene_schedule_takes_only_frames_after_the_grounding():
    schedule = fb.SceneSchedule()
    assert not schedule.due(10.0, continuous=False, period=1.0)
    schedule.demo_grounded(10.0)
    assert schedule.due(10.0, continuous=False, period=1.0)
    assert schedule.colour_after() == 10.0
    schedule.attempted(colour_arrival=10.5, now=11.0)
    assert schedule.colour_after() == 10.5  # the next automatic scene is a newer image
    assert not schedule.due(11.5, continuous=False, period=1.0)  # within the period
    assert schedule.due(12.0, continuous=False, period=1.0)  # the one-shot is still pending
    schedule.pending = False
    assert not schedule.due(20.0, continuous=False, period=1.0)
    assert schedule.due(20.0, continuous=True, period=1.0)


def test_grounding_backends_follow_their_settings_and_keep_the_segmenter():
    settings = {"vlm_backend": "offline", "task_label": "open the cabinet door",
                "segmenter": "offline", "vlm_api_key_env": SECRET}
    backends = GroundingBackends(settings)
    vlm = backends.vlm(interaction_index=7)
    assert vlm.name == "offline"
    segmenter = backends.segmenter()
    assert backends.segmenter() is segmenter  # built once while the settings stay
    settings.update(vlm_backend="openai", vlm_base_url="http://localhost:1/v1", vlm_model="m",
                    vlm_timeout=1.0, vlm_max_retries=0)
    with pytest.raises(ValueError, match="environment variable NAMES") as info:
        backends.vlm()
    assert SECRET not in str(info.value)


def test_a_demonstration_grounding_names_the_failing_step():
    scene = make_scene("door", "demo", noise=False, resolution=(64, 48))
    backends = GroundingBackends({"vlm_backend": "openai", "vlm_base_url": "http://x/v1",
                                  "vlm_model": "m", "vlm_timeout": 1.0, "vlm_max_retries": 0,
                                  "vlm_api_key_env": "not a name", "task_label": "",
                                  "segmenter": "offline"})
    path = np.linspace(scene.truth.interaction_point, scene.truth.influence_point, 10)
    with pytest.raises(ValueError, match=r"describing the demonstration \(openai VLM backend\)"):
        ground_demonstration(backends, scene.rgb, scene.depth, scene.camera, path,
                             scene.truth.influence_point)
