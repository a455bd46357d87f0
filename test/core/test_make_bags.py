"""The shipped bags: readable, complete, at the promised rates, consistent with their truth,
and what ``tref6-make-bags`` makes again (so they cannot rot silently)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from msg_adapters.camera_info import camera_info_fields
from msg_adapters.compressed import compressed_to_rgb
from msg_adapters.image import depth_to_metres
from msg_adapters.joint_state import ARM_JOINTS, GRIPPER_JOINT, joint_states_to_arrays
from msg_adapters.time import to_nanoseconds
from tref6_ros.bags import BagReader
from tref6_ros.perception.mounting import T_EE_CAMERA_LINK
from tref6_ros.robot import Gen3
from tref6_ros.sim.demos import load_demo_config, make_demo, start_joint_state
from tref6_ros.sim.demos.truth_io import truth_from_dict
from tref6_ros.sim.scenes import make_scene
from tref6_ros.tools import make_bags as mb
from tref6_ros.tools.physics_bags import SHIPPED, bag_name

BAGS = Path(__file__).resolve().parents[2] / "bags"
CFG = load_demo_config()
SPECS = mb.bag_specs(CFG)
MODEL = Gen3()
RATE = CFG["rates"]["joint_states_hz"]
T0 = int(CFG["bags"]["start_time_s"]) * 1_000_000_000
_read: dict = {}


def read(name: str, root: Path = BAGS) -> dict:
    """Every message of a bag, decoded, by topic (read once per session)."""
    key = (str(root), name)
    if key not in _read:
        with BagReader(root / name) as reader:
            topics = {t: s.msgtype for t, s in reader.topics.items()}
            msgs: dict[str, list] = {t: [] for t in topics}
            for m in reader.messages():
                msgs[m.topic].append(m)
        _read[key] = {"types": topics, "msgs": msgs,
                      "json": (root / name / mb.TRUTH_FILE).read_text()}
    return _read[key]


def expected_frames() -> int:
    return int(np.ceil(CFG["rates"]["camera_window_s"] * CFG["rates"]["camera_hz"] - 1e-9))


def test_the_shipped_set_is_complete_and_small():
    names = {s.name for s in SPECS}
    physical = {bag_name(task) for task in SHIPPED}  # tref6-make-physics-bags' own
    on_disk = {p.name for p in BAGS.iterdir() if p.is_dir()}
    assert names | physical == on_disk
    kinds = {(s.task, s.kind) for s in SPECS}
    assert kinds == {(t, k) for t in ("peg", "door", "wiping") for k in ("demonstration",
                                                                          "new_scene")}
    variations = {s.variation for s in SPECS}
    assert {"hinge_top-frontal", "red_cube-purple_rod"} <= variations  # the paper's failures
    total = sum(f.stat().st_size for f in BAGS.rglob("*") if f.is_file())
    assert total < 30e6
    readme = (BAGS / "README.md").read_text()
    assert all(f"`{n}`" in readme for n in names) and "tref6-make-bags" in readme


@pytest.mark.parametrize("spec", SPECS, ids=lambda s: s.name)
def test_bag_topics_rates_and_truth(spec):
    bag = read(spec.name)
    assert bag["types"] == {t: msgtype for t, (msgtype, _) in mb.TOPICS.items()}
    msgs = bag["msgs"]
    doc = json.loads(bag["json"])
    assert json.loads(msgs[mb.TRUTH][0].msg.data) == doc  # topic and scene.json agree
    assert len(msgs[mb.TRUTH]) == len(msgs[mb.TF_STATIC]) == 1
    assert doc["bag"]["kind"] == spec.kind and doc["format"] == mb.FORMAT
    assert (doc["bag"]["task"], doc["bag"]["variation"], doc["bag"]["camera"]) == (
        spec.task, spec.variation, spec.camera)

    # Joint states: every arm joint and the gripper, uniformly at the arm rate from t0.
    js = joint_states_to_arrays([m.msg for m in msgs[mb.JOINT_STATES]])
    assert list(msgs[mb.JOINT_STATES][0].msg.name) == [*ARM_JOINTS, GRIPPER_JOINT]
    stamps = np.array([to_nanoseconds(m.msg.header.stamp) for m in msgs[mb.JOINT_STATES]])
    assert np.array_equal(stamps, [m.timestamp for m in msgs[mb.JOINT_STATES]])
    assert stamps[0] == T0 and np.allclose(np.diff(stamps), 1e9 / RATE, atol=1)
    assert np.all(np.abs(js.positions[:, MODEL.continuous]) <= np.pi)
    q0 = start_joint_state(spec.task, spec.variation, spec.camera, MODEL)
    assert np.allclose(MODEL.limits.wrapped_delta(js.positions[0], q0), 0.0, atol=1e-9)
    assert np.allclose(doc["start_joint_state"]["position"][:7], js.positions[0])
    if spec.kind == "demonstration":
        assert len(stamps) == doc["demonstration"]["samples"]
        assert js.gripper.max() == pytest.approx(0.8) and js.gripper[0] == 0.0
    else:
        assert len(stamps) == int(CFG["bags"]["new_scene_duration_s"] * RATE) + 1
        assert np.ptp(js.positions, axis=0).max() == 0.0 and np.all(js.gripper == 0.0)

    # The truth round-trips and is the scene's.
    truth = truth_from_dict(doc["truth"])
    fresh = make_scene(spec.task, spec.variation, doc["bag"]["seed"], noise=False,
                       resolution=(80, 60)).truth
    for name in ("influence_point", "surface_normal", "interaction_point"):
        assert np.allclose(getattr(truth, name), getattr(fresh, name), atol=1e-12)
    assert truth.params == json.loads(json.dumps(fresh.params))

    # Camera: a few frames at the camera rate while the arm is still; registered depth.
    n = expected_frames()
    for topic in (mb.COLOR, mb.COLOR_INFO, mb.DEPTH, mb.DEPTH_INFO):
        times = np.array([m.timestamp for m in msgs[topic]])
        assert np.allclose(times - T0, np.arange(n) * 1e9 / CFG["rates"]["camera_hz"])
    frame = doc["bag"]["image_frame"]
    info = camera_info_fields(msgs[mb.COLOR_INFO][0].msg)
    assert info.frame_id == frame and (info.width, info.height) == tuple(doc["bag"]["image_size"])
    assert np.array_equal(camera_info_fields(msgs[mb.DEPTH_INFO][0].msg).k, info.k)
    rgb = compressed_to_rgb(msgs[mb.COLOR][0].msg)
    depth = depth_to_metres(msgs[mb.DEPTH][0].msg)
    assert rgb.shape == (info.height, info.width, 3) and depth.shape == rgb.shape[:2]
    assert msgs[mb.DEPTH][0].msg.encoding == "16UC1"
    assert msgs[mb.DEPTH][0].msg.header.frame_id == msgs[mb.COLOR][0].msg.header.frame_id == frame
    assert not np.array_equal(depth, depth_to_metres(msgs[mb.DEPTH][1].msg), equal_nan=True)

    # /tf_static places the camera where the truth says it is, and the depth agrees: the
    # influence point, projected with camera_info, is seen at its own depth.
    tf = {t.child_frame_id: t for t in msgs[mb.TF_STATIC][0].msg.transforms}

    def pose(t) -> np.ndarray:
        T = np.eye(4)
        r, p = t.transform.rotation, t.transform.translation
        T[:3, :3] = Rotation.from_quat([r.x, r.y, r.z, r.w]).as_matrix()
        T[:3, 3] = [p.x, p.y, p.z]
        return T

    if spec.camera == "fixed":
        assert tf["camera_color_frame"].header.frame_id == "base_link"
        T_cam = pose(tf["camera_color_frame"]) @ pose(tf[frame])
    else:
        assert tf["camera_link"].header.frame_id == "end_effector_link"
        assert np.allclose(pose(tf["camera_link"]), T_EE_CAMERA_LINK, atol=1e-12)
        T_cam = MODEL.fk(js.positions[0]) @ pose(tf["camera_link"]) @ pose(tf[frame])
    assert np.allclose(T_cam, doc["bag"]["T_base_camera"], atol=1e-9)
    p_cam = np.linalg.inv(T_cam) @ np.append(truth.influence_point, 1.0)
    uv = info.k @ (p_cam[:3] / p_cam[2])
    u, v = np.rint(uv[:2]).astype(int)
    assert abs(np.nanmedian(depth[v - 1 : v + 2, u - 1 : u + 2]) - p_cam[2]) < 0.01


@pytest.mark.parametrize("spec", [s for s in SPECS if s.kind == "demonstration"],
                         ids=lambda s: s.name)
def test_demonstration_bags_hold_what_make_demo_makes(spec):
    js = joint_states_to_arrays([m.msg for m in read(spec.name)["msgs"][mb.JOINT_STATES]])
    rec = make_demo(spec.task, spec.variation, int(CFG["bags"]["seed"]), camera=spec.camera,
                    model=MODEL)
    assert js.positions.shape == (len(rec.times), 7)
    assert np.allclose(MODEL.limits.wrapped_delta(js.positions, rec.joint_positions), 0.0,
                       atol=1e-7)
    assert np.allclose(js.gripper, rec.gripper_positions, atol=1e-9)


def test_regenerated_bags_equal_the_shipped_ones(tmp_path):
    picks = [s for s in SPECS if s.name in ("door_demo_fixed", "peg_red_cube-purple_rod_wrist")]
    assert len(picks) == 2
    for spec in picks:
        mb.write_bag(tmp_path / spec.name, spec, CFG, int(CFG["bags"]["seed"]), MODEL)
        new, old = read(spec.name, tmp_path), read(spec.name)
        assert {t: len(m) for t, m in new["msgs"].items()} == {
            t: len(m) for t, m in old["msgs"].items()}
        a, b = json.loads(new["json"]), json.loads(old["json"])
        assert a.keys() == b.keys() and a["bag"]["kind"] == b["bag"]["kind"]
        assert np.allclose(a["truth"]["influence_point"], b["truth"]["influence_point"])
        assert a["truth"]["params"] == b["truth"]["params"]
        for topic in (mb.JOINT_STATES, mb.DEPTH):
            for m_new, m_old in zip(new["msgs"][topic], old["msgs"][topic], strict=True):
                assert m_new.timestamp == m_old.timestamp
        q_new = joint_states_to_arrays([m.msg for m in new["msgs"][mb.JOINT_STATES]]).positions
        q_old = joint_states_to_arrays([m.msg for m in old["msgs"][mb.JOINT_STATES]]).positions
        assert np.allclose(MODEL.limits.wrapped_delta(q_new, q_old), 0.0, atol=1e-9)
        d_new = depth_to_metres(new["msgs"][mb.DEPTH][0].msg)
        d_old = depth_to_metres(old["msgs"][mb.DEPTH][0].msg)
        assert np.mean(np.abs(np.nan_to_num(d_new) - np.nan_to_num(d_old)) > 0.0015) < 1e-3


def test_command_line(tmp_path, capsys):
    assert mb.main(["--list"]) == 0
    assert capsys.readouterr().out.split() == [s.name for s in SPECS]
    assert mb.main(["--output", str(tmp_path), "--only", "no_such_bag"]) == 2
    assert "unknown bag" in capsys.readouterr().err
    name = "wiping_red_stain-tilt_30_fixed"
    assert mb.main(["--output", str(tmp_path), "--only", name]) == 0
    out = capsys.readouterr().out
    assert f"[1/1] {name}: 211 messages" in out and "MB" in out
    assert (tmp_path / name / "metadata.yaml").is_file() and not (tmp_path / "README.md").exists()
    assert mb.main(["--output", str(tmp_path), "--only", name]) == 2  # exists: refused
    assert "--overwrite" in capsys.readouterr().err
    assert mb.main(["--output", str(tmp_path), "--only", name, "--overwrite"]) == 0
    bad = tmp_path / "bad.yaml"
    cfg = load_demo_config()
    cfg["bags"]["new_scenes"]["fixed"]["door"] = ["hinge_middle-frontal"]
    bad.write_text(json.dumps(cfg))
    assert mb.main(["--config", str(bad), "--list"]) == 2
    assert "hinge_middle-frontal" in capsys.readouterr().err
