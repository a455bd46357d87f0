"""tref6_ros.launch_modes: the nodes, parameters and refusals of every launch mode.

The launch file (launch/tref6.launch.py) is a thin shell over plan_launch; this checks the
decision itself on the shipped bags, without `launch` (not on the wheel index).
"""

import json
import shutil

import pytest

from tref6_ros.launch_modes import (
    ARGUMENTS,
    MODES,
    PIPELINE_NODES,
    LaunchRefused,
    bag_dirs_for,
    plan_launch,
    resolve_bag,
)

DEMO = "door_demo_fixed"
SCENE = "door_hinge_right-left_angled_fixed"


@pytest.fixture(scope="module")
def dirs():
    found = bag_dirs_for(None)
    assert found and (found[0] / DEMO / "metadata.yaml").is_file(), found
    return found


def plan(dirs, **args):
    return plan_launch({k: str(v) for k, v in args.items()}, dirs)


def names(launch_plan):
    return [n.name for n in launch_plan.nodes]


def test_every_mode_is_planned(dirs):
    planned = {"demo": plan(dirs, mode="demo", bag=DEMO),
               "scene": plan(dirs, mode="scene", bag=SCENE),
               "live": plan(dirs, mode="live")}
    assert set(planned) == set(MODES)
    assert plan(dirs).mode == "live"  # no mode: the real arm, dry run
    for launch_plan in planned.values():
        assert launch_plan.notes and len(set(names(launch_plan))) == len(launch_plan.nodes)


def test_demo_replays_joint_states_and_camera_and_records_by_itself(dirs):
    p = plan(dirs, mode="demo", bag=DEMO, rate="2", output_dir="/tmp/rec")
    assert names(p) == [*PIPELINE_NODES, "replay_node"]
    replay = p.node("replay_node")
    topics = replay.parameters["topics"].split(",")
    assert topics[0] == "/joint_states" and len(topics) == 5
    assert all(t.startswith("/camera/") for t in topics[1:])
    assert replay.parameters["bag_path"] == str((dirs[0] / DEMO).resolve())
    assert replay.parameters["rate"] == 2.0 and replay.parameters["loop"] is False
    assert replay.parameters["wait_for_subscribers"] is True
    record = p.node("record_node").parameters
    assert record["auto_record"] is True and record["auto_stop_topic"] == "/replay_node/status"
    assert record["output_dir"] == "/tmp/rec" and record["bag_prefix"] == "door_demo"
    ground = p.node("ground_node").parameters
    assert ground["camera_mount"] == "fixed" and ground["task_label"] == "open the cabinet door"
    assert ground["auto_ground_scene"] is True
    dmp = p.node("dmp_node").parameters
    assert dmp["dry_run"] is False and dmp["auto_execute"] is True
    assert "arm_sim_node" not in names(p)
    assert any(f"mode:=scene bag:={SCENE}" in note for note in p.notes)


def test_demo_with_sim_time_publishes_the_clock_from_the_replay(dirs):
    p = plan(dirs, mode="demo", bag="door_demo_wrist", use_sim_time="true", dry_run="true")
    assert p.node("replay_node").parameters["publish_clock"] is True
    assert p.node("replay_node").parameters["use_sim_time"] is False
    assert all(p.node(n).parameters["use_sim_time"] is True for n in PIPELINE_NODES)
    assert p.node("ground_node").parameters["camera_mount"] == "wrist"
    assert p.node("dmp_node").parameters["dry_run"] is True


def test_scene_replays_only_the_camera_and_starts_the_arm_at_the_scene_start(dirs):
    p = plan(dirs, mode="scene", bag=SCENE, loop="true")
    assert names(p) == ["replay_scene", "arm_sim_node"]
    replay = p.node("replay_scene")
    assert replay.executable == "replay_node"
    topics = replay.parameters["topics"].split(",")
    assert "/joint_states" not in topics and all(t.startswith("/camera/") for t in topics)
    assert replay.parameters["restamp"] is True and replay.parameters["loop"] is True
    start = json.loads((dirs[0] / SCENE / "scene.json").read_text())["start_joint_state"]
    arm = p.node("arm_sim_node").parameters
    assert arm["initial_pose"] == "custom"
    assert arm["initial_positions"] == pytest.approx(start["position"][:7])
    assert arm["gripper_position"] == pytest.approx(start["position"][7])


def test_scene_in_the_physical_world_starts_mujoco_sim_node_without_its_cameras(dirs):
    p = plan(dirs, mode="scene", bag=SCENE, world="mujoco")
    assert names(p) == ["replay_scene", "mujoco_sim_node"]
    arm = p.node("mujoco_sim_node")
    assert arm.executable == "mujoco_sim_node"
    assert arm.parameters["initial_pose"] == "custom"
    assert arm.parameters["wrist_camera_ns"] == "" and arm.parameters["fixed_camera_ns"] == ""


def test_scene_without_scene_json_starts_the_arm_at_the_named_pose(dirs, tmp_path):
    bag = tmp_path / "my_scene"
    shutil.copytree(dirs[0] / SCENE, bag, ignore=shutil.ignore_patterns("scene.json"))
    p = plan(dirs, mode="scene", bag=str(bag), arm_pose="retract")
    assert p.node("arm_sim_node").parameters == {"initial_pose": "retract"}


def test_live_runs_the_pipeline_dry_by_default_and_simulates_nothing(dirs):
    p = plan(dirs, mode="live")
    assert names(p) == list(PIPELINE_NODES)
    assert p.node("dmp_node").parameters["dry_run"] is True
    assert "auto_record" not in p.node("record_node").parameters
    assert plan(dirs, mode="live", dry_run="false").node("dmp_node").parameters["dry_run"] is False


def test_bags_resolve_by_shipped_name_or_by_path(dirs, tmp_path):
    by_name = resolve_bag(DEMO, dirs)
    assert by_name == (dirs[0] / DEMO).resolve()
    assert resolve_bag(str(by_name), dirs) == by_name
    mcap = next(by_name.glob("*.mcap"))
    assert resolve_bag(str(mcap), dirs) == mcap.resolve()
    assert resolve_bag(DEMO, [tmp_path, *dirs]) == by_name  # the first folder holding it


REFUSED = [
    ({"mode": "demo", "bag": DEMO, "sim_arm": "true"}, "two publishers"),
    ({"mode": "demo", "bag": DEMO, "loop": "true"}, "recorded once"),
    ({"mode": "demo"}, "needs bag:="),
    ({"mode": "demo", "bag": "door_demo"}, "unknown bag 'door_demo'"),
    ({"mode": "demo", "bag": SCENE + "/../nowhere"}, "unknown bag"),
    ({"mode": "demo", "bag": DEMO, "rate": "fast"}, "rate:=fast is not a number"),
    ({"mode": "demo", "bag": DEMO, "rate": "-1"}, "outside [0, 1000]"),
    ({"mode": "demo", "bag": DEMO, "sim_arm": "yes"}, "not a boolean"),
    ({"mode": "scene"}, "needs bag:="),
    ({"mode": "scene", "bag": SCENE, "sim_arm": "false"}, "stand-in arm"),
    ({"mode": "scene", "bag": SCENE, "dry_run": "true"}, "dry_run there"),
    ({"mode": "scene", "bag": SCENE, "output_dir": "/tmp/x"}, "output_dir there"),
    ({"mode": "scene", "bag": SCENE, "use_sim_time": "true"}, "nothing publishes /clock"),
    ({"mode": "scene", "bag": SCENE, "arm_pose": "up"}, "arm_pose:=up"),
    ({"mode": "live", "bag": DEMO}, "real driver and camera"),
    ({"mode": "live", "sim_arm": "true"}, "nothing is simulated"),
    ({"mode": "scene", "bag": SCENE, "world": "gazebo"}, "world:=gazebo"),
    ({"mode": "demo", "bag": DEMO, "world": "mujoco"}, "only mode:=scene"),
    ({"mode": "live", "use_sim_time": "true"}, "nothing publishes /clock"),
    ({"mode": "sim"}, "unknown mode 'sim'"),
    ({"mode": "demo", "bags": DEMO}, "unknown launch argument(s) ['bags']"),
]


@pytest.mark.parametrize(("args", "reason"), REFUSED, ids=[str(a) for a, _ in REFUSED])
def test_refused_combinations_name_the_reason(dirs, args, reason):
    with pytest.raises(LaunchRefused) as refused:
        plan_launch(args, dirs)
    assert reason in str(refused.value)


def test_bag_problems_are_refused_with_the_missing_file(dirs, tmp_path):
    (tmp_path / "half_recorded").mkdir()
    with pytest.raises(LaunchRefused, match="has no metadata.yaml"):
        plan_launch({"mode": "demo", "bag": str(tmp_path / "half_recorded")}, dirs)
    camera_only = camera_only_copy(dirs[0] / SCENE, tmp_path / "camera_only")
    with pytest.raises(LaunchRefused, match="has no /joint_states: not a demonstration"):
        plan_launch({"mode": "demo", "bag": str(camera_only)}, dirs)
    assert plan_launch({"mode": "scene", "bag": str(camera_only)}, dirs).notes
    broken = tmp_path / "broken"
    shutil.copytree(dirs[0] / DEMO, broken)
    (broken / "metadata.yaml").write_text("rosbag2_bagfile_information: {version: 9}\n")
    with pytest.raises(LaunchRefused, match="cannot be read"):
        plan_launch({"mode": "demo", "bag": str(broken)}, dirs)


def camera_only_copy(source, target):
    """A copy of bag ``source`` at ``target`` with its camera topics only (one message each)."""
    from tref6_ros.bags import BagReader, BagWriter

    with BagReader(source) as reader, BagWriter(target) as writer:
        for topic in [t for t in reader.topics if t.startswith("/camera/")]:
            first = next(iter(reader.messages([topic], decode=False)))
            writer.add_topic(topic, first.msgtype)
            writer.write_raw(topic, first.timestamp, first.data)
    return target


def test_arguments_have_defaults_and_descriptions():
    assert set(ARGUMENTS) >= {"mode", "bag", "sim_arm", "dry_run", "use_sim_time"}
    assert all(isinstance(d, str) and text for d, text in ARGUMENTS.values())
