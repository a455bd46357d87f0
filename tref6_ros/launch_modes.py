"""What ``ros2 launch tref6_ros tref6.launch.py mode:=...`` starts, decided without ROS.

The launch file is a thin shell: it hands its arguments (strings) and the bag folders to
:func:`plan_launch` and turns the returned :class:`LaunchPlan` into Node actions. Everything
else is decided here, so that it is tested without ``launch`` (not on the wheel index):

- ``demo`` (needs ``bag``): replay_node plays the demonstration's ``/joint_states`` and
  camera; record_node records it by itself (``auto_record``: from the first joint state to
  the end of the replay); infer_node, ground_node and dmp_node then infer, ground and learn.
- ``scene`` (needs ``bag``; beside a running ``mode:=demo`` launch, which holds the skill):
  replay_scene plays only the new scene's camera, never its ``/joint_states``; arm_sim_node,
  the stand-in arm, starts at the scene's start joint state and executes dmp_node's motion.
- ``live``: the five pipeline nodes beside the real Gen3 driver and camera, nothing
  simulated, dmp_node's ``dry_run`` on unless ``dry_run:=false``.

An unknown mode or bag, a missing file or a combination that cannot work (a stand-in arm
while a bag publishes ``/joint_states``) raises :class:`LaunchRefused` with the reason, before
any node starts.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

MODES = ("demo", "scene", "live")
PIPELINE_NODES = ("record_node", "infer_node", "ground_node", "frame_node", "dmp_node")
"""The five pipeline executables (modes demo and live)."""
ARGUMENTS: dict[str, tuple[str, str]] = {
    "mode": ("live", f"what to run: {', '.join(MODES)}"),
    "bag": ("", "bag to replay (demo, scene): a shipped bag's name (door_demo_fixed) or a path"),
    "sim_arm": ("", "start arm_sim_node, the stand-in arm ('' = the mode's default: scene only)"),
    "world": ("kinematic", "the stand-in arm of mode scene: kinematic (arm_sim_node) or mujoco "
                           "(mujoco_sim_node: the arm in physics; its cameras off, the bag's "
                           "camera is the scene)"),
    "dry_run": ("", "dmp_node never sends the trajectory ('' = the mode's default: live true, "
                    "demo false)"),
    "rate": ("1.0", "replay speed factor (1 real time, 0 fastest)"),
    "loop": ("false", "replay the bag in a loop (scene only)"),
    "arm_pose": ("home", "stand-in arm's start pose when the bag has no scene.json: home, "
                         "retract or zero"),
    "output_dir": ("", "record_node's folder for recordings ('' = ~/.ros/tref6/demos)"),
    "use_sim_time": ("false", "every node follows /clock, published by the demo replay"),
}
"""Launch argument -> (default, description); the launch file declares exactly these."""
ARM_POSES = ("home", "retract", "zero")
WORLDS = {"kinematic": "arm_sim_node", "mujoco": "mujoco_sim_node"}
"""The ``world`` launch argument -> the stand-in arm's executable (mode scene)."""
SCENE_REPLAY_DELAY = 4.0
"""s from the scene replay's start to its first frame: every node of the demo launch must have
matched the stand-in arm first (Fast DDS re-announces every 3 s), or dmp_node plans from no
fresh joint state."""
DEMO_REPLAY_DELAY = 2.0
"""s from the demo replay's start to its first message, after its subscribers appeared."""


class LaunchRefused(ValueError):
    """The launch arguments cannot work; the message says why and what to do instead."""


@dataclass(frozen=True)
class NodeSpec:
    """One node to start: executable, node name, parameter overrides, remappings."""

    executable: str
    name: str
    parameters: dict[str, Any] = field(default_factory=dict)
    remappings: tuple[tuple[str, str], ...] = ()


@dataclass(frozen=True)
class LaunchPlan:
    """What one launch starts: its nodes and the lines it prints first."""

    mode: str
    nodes: tuple[NodeSpec, ...]
    notes: tuple[str, ...] = ()

    def node(self, name: str) -> NodeSpec:
        """The node called ``name``; KeyError if the plan does not start it."""
        for spec in self.nodes:
            if spec.name == name:
                return spec
        raise KeyError(name)


@dataclass(frozen=True)
class Bag:
    """A bag to replay: its path, its topics and its ``scene.json`` (empty if it has none)."""

    path: Path
    topics: tuple[str, ...]
    scene: dict = field(default_factory=dict)

    @property
    def camera_topics(self) -> list[str]:
        """The camera's topics (``/camera/...``), sorted."""
        return sorted(t for t in self.topics if t.startswith("/camera/"))


def parse_flag(args: Mapping[str, str], name: str) -> bool | None:
    """Launch argument ``name`` as a bool (``true``/``false``), None when left empty."""
    value = str(args.get(name, ARGUMENTS[name][0])).strip().lower()
    if value == "":
        return None
    if value not in ("true", "false"):
        raise LaunchRefused(f"{name}:={value} is not a boolean: use {name}:=true or "
                            f"{name}:=false")
    return value == "true"


def parse_rate(args: Mapping[str, str]) -> float:
    """The replay rate: a number in [0, 1000] (0 = as fast as possible)."""
    text = str(args.get("rate", ARGUMENTS["rate"][0]))
    try:
        rate = float(text)
    except ValueError:
        raise LaunchRefused(f"rate:={text} is not a number") from None
    if not 0.0 <= rate <= 1000.0:
        raise LaunchRefused(f"rate:={text} is outside [0, 1000] (1 real time, 0 fastest)")
    return rate


def shipped_bags(bag_dirs: Sequence[Path]) -> list[str]:
    """Names of the bags in ``bag_dirs`` (folders holding a ``metadata.yaml``), sorted."""
    return sorted({p.parent.name for d in bag_dirs if Path(d).is_dir()
                   for p in Path(d).glob("*/metadata.yaml")})


def resolve_bag(name: str, bag_dirs: Sequence[Path]) -> Path:
    """``name`` as a bag path: a shipped bag's name in one of ``bag_dirs``, else a path.

    Raises
    ------
    LaunchRefused
        When neither exists (listing the shipped bags), or the bag lacks its metadata.yaml.
    """
    text = name.strip()
    candidates = [Path(d) / text for d in bag_dirs if "/" not in text]
    candidates.append(Path(text).expanduser())
    for path in candidates:
        if path.is_file() and path.suffix == ".mcap":
            return path.resolve()
        if path.is_dir():
            if not (path / "metadata.yaml").is_file():
                raise LaunchRefused(f"bag {path} has no metadata.yaml: not a rosbag2 bag (or "
                                    "its recording was not closed)")
            return path.resolve()
    where = ", ".join(str(d) for d in bag_dirs) or "no bag folder"
    raise LaunchRefused(f"unknown bag {text!r}: no such path, and no shipped bag of that name "
                        f"in {where}; shipped bags: {', '.join(shipped_bags(bag_dirs)) or 'none'}")


def open_bag(name: str, bag_dirs: Sequence[Path]) -> Bag:
    """The bag ``name`` (see :func:`resolve_bag`) with its topics and scene.json."""
    from tref6_ros.bags import BagError, BagReader

    path = resolve_bag(name, bag_dirs)
    try:
        with BagReader(path) as reader:
            topics = tuple(sorted(reader.topics))
    except BagError as exc:
        raise LaunchRefused(str(exc)) from None
    scene_file = (path if path.is_dir() else path.parent) / "scene.json"
    scene = json.loads(scene_file.read_text()) if scene_file.is_file() else {}
    return Bag(path, topics, scene)


def plan_launch(args: Mapping[str, str], bag_dirs: Sequence[Path]) -> LaunchPlan:
    """The nodes, parameters and remappings of one launch, from its arguments (strings).

    Parameters
    ----------
    args
        Launch argument name -> value, as ``ros2 launch`` gives them (see :data:`ARGUMENTS`;
        missing ones take their defaults).
    bag_dirs
        Folders where a bag given by name is looked up (the package's share ``bags/``, the
        source checkout's ``bags/``).

    Raises
    ------
    LaunchRefused
        Naming the argument that cannot work and why.
    """
    unknown = sorted(set(args) - set(ARGUMENTS))
    if unknown:
        raise LaunchRefused(f"unknown launch argument(s) {unknown}; known: {sorted(ARGUMENTS)}")
    mode = str(args.get("mode", ARGUMENTS["mode"][0])).strip()
    if mode not in MODES:
        raise LaunchRefused(f"unknown mode {mode!r}: use mode:=demo, mode:=scene or mode:=live")
    if str(args.get("arm_pose", "home")) not in ARM_POSES:
        raise LaunchRefused(f"arm_pose:={args['arm_pose']} is not one of {', '.join(ARM_POSES)}")
    planner = {"demo": _plan_demo, "scene": _plan_scene, "live": _plan_live}[mode]
    return planner(args, bag_dirs)


def _need_bag(mode: str, args: Mapping[str, str], bag_dirs: Sequence[Path]) -> Bag:
    name = str(args.get("bag", "")).strip()
    if not name:
        have = ", ".join(shipped_bags(bag_dirs)) or "none shipped"
        raise LaunchRefused(f"mode:={mode} needs bag:=NAME_OR_PATH (shipped bags: {have})")
    return open_bag(name, bag_dirs)


def _sim_time(args: Mapping[str, str], mode: str) -> bool:
    sim_time = bool(parse_flag(args, "use_sim_time"))
    if sim_time and mode != "demo":
        raise LaunchRefused(f"use_sim_time:=true with mode:={mode}: nothing publishes /clock "
                            "(only mode:=demo's replay does)")
    return sim_time


def _pipeline(args: Mapping[str, str], sim_time: bool, dry_run: bool,
              ground: Mapping[str, Any], record: Mapping[str, Any]) -> list[NodeSpec]:
    """The five pipeline nodes with their overrides."""
    output_dir = str(args.get("output_dir", "")).strip()
    common = {"use_sim_time": sim_time}
    overrides: dict[str, dict[str, Any]] = {
        "record_node": {**record, **({"output_dir": output_dir} if output_dir else {})},
        "ground_node": dict(ground),
        "dmp_node": {"dry_run": dry_run, "auto_execute": True},
    }
    return [NodeSpec(name, name, {**common, **overrides.get(name, {})})
            for name in PIPELINE_NODES]


def _plan_demo(args: Mapping[str, str], bag_dirs: Sequence[Path]) -> LaunchPlan:
    sim_time = _sim_time(args, "demo")
    _world(args, "demo")
    if parse_flag(args, "sim_arm"):
        raise LaunchRefused("sim_arm:=true with mode:=demo: the bag publishes /joint_states and "
                            "so would the stand-in arm (two publishers, a mixed-up recording); "
                            "start the arm with mode:=scene once the skill is learnt")
    if parse_flag(args, "loop"):
        raise LaunchRefused("loop:=true with mode:=demo: the demonstration is recorded once, "
                            "from its first joint state to the end of the replay")
    bag = _need_bag("demo", args, bag_dirs)
    if "/joint_states" not in bag.topics:
        raise LaunchRefused(f"bag {bag.path} has no /joint_states: not a demonstration (a new "
                            "scene's camera is replayed with mode:=scene)")
    rate = parse_rate(args)
    info = bag.scene.get("bag", {})
    task, camera = info.get("task"), info.get("camera")
    ground: dict[str, Any] = {"auto_ground_scene": True, "continuous": False}
    record: dict[str, Any] = {"auto_record": True, "auto_stop_topic": "/replay_node/status"}
    if task:
        from tref6_ros.config import task_label

        ground["task_label"] = task_label(task)
        record["bag_prefix"] = f"{task}_demo"
    if camera:
        ground["camera_mount"] = camera
    dry_run = parse_flag(args, "dry_run")
    nodes = _pipeline(args, sim_time, bool(dry_run), ground, record)
    topics = [t for t in ("/joint_states", *bag.camera_topics) if t in bag.topics]
    nodes.append(NodeSpec("replay_node", "replay_node", {
        "use_sim_time": False,  # the source of /clock runs on wall time
        "bag_path": str(bag.path), "topics": ",".join(topics), "rate": rate, "loop": False,
        "publish_clock": sim_time, "start_delay": DEMO_REPLAY_DELAY,
        "wait_for_subscribers": True, "subscriber_timeout": 30.0}))
    notes = [f"mode demo: replaying {bag.path} ({len(topics)} topics, rate {rate:g}); "
             "record_node records from the first joint state to the end of the replay, then "
             "infer_node, ground_node and dmp_node infer, ground and learn (dmp_node status "
             "'learned')"]
    scene = _default_scene(task, camera)
    if scene:
        notes.append("then, with these nodes still running, in a second terminal: ros2 launch "
                     f"tref6_ros tref6.launch.py mode:=scene bag:={scene}")
    return LaunchPlan("demo", tuple(nodes), tuple(notes))


def _plan_scene(args: Mapping[str, str], bag_dirs: Sequence[Path]) -> LaunchPlan:
    _sim_time(args, "scene")
    if parse_flag(args, "sim_arm") is False:
        raise LaunchRefused("sim_arm:=false with mode:=scene: the scene is executed on the "
                            "stand-in arm; for the real arm use mode:=live")
    if parse_flag(args, "dry_run") is not None:
        raise LaunchRefused("dry_run with mode:=scene: dmp_node runs in the mode:=demo launch; "
                            "give dry_run there")
    if str(args.get("output_dir", "")).strip():
        raise LaunchRefused("output_dir with mode:=scene: record_node runs in the mode:=demo "
                            "launch; give output_dir there")
    bag = _need_bag("scene", args, bag_dirs)
    if not bag.camera_topics:
        raise LaunchRefused(f"bag {bag.path} has no /camera/ topics: nothing to ground a new "
                            "scene on")
    rate = parse_rate(args)
    start = bag.scene.get("start_joint_state")
    arm = _arm_parameters(start, str(args.get("arm_pose", "home")))
    replay = {"bag_path": str(bag.path), "topics": ",".join(bag.camera_topics), "rate": rate,
              "loop": bool(parse_flag(args, "loop")), "restamp": True,
              "start_delay": SCENE_REPLAY_DELAY, "wait_for_subscribers": True,
              "subscriber_timeout": 30.0}
    where = ("the scene's start joint state" if start
             else f"pose {args.get('arm_pose', 'home')} (the bag has no scene.json)")
    notes = [f"mode scene: replaying only the camera of {bag.path} (never its /joint_states); "
             f"arm_sim_node starts at {where}. The mode:=demo launch's nodes (still running) "
             "ground the new task frame, and dmp_node plans and sends the motion to "
             "arm_sim_node"]
    if "/joint_states" in bag.topics:
        notes.append(f"{bag.path.name}'s /joint_states is left out: the stand-in arm publishes "
                     "/joint_states")
    arm_node = WORLDS[_world(args, "scene")]
    if arm_node == "mujoco_sim_node":  # the bag's camera is the scene: no rendered images
        arm = {**arm, "wrist_camera_ns": "", "fixed_camera_ns": ""}
    nodes = (NodeSpec("replay_node", "replay_scene", replay),
             NodeSpec(arm_node, arm_node, arm))
    return LaunchPlan("scene", nodes, tuple(notes))


def _plan_live(args: Mapping[str, str], bag_dirs: Sequence[Path]) -> LaunchPlan:
    _sim_time(args, "live")
    _world(args, "live")
    if str(args.get("bag", "")).strip():
        raise LaunchRefused("bag with mode:=live: live runs on the real driver and camera; a "
                            "bag is replayed with mode:=demo or mode:=scene")
    if parse_flag(args, "sim_arm"):
        raise LaunchRefused("sim_arm:=true with mode:=live: nothing is simulated in live mode "
                            "(the stand-in arm comes with mode:=scene)")
    dry_run = parse_flag(args, "dry_run")
    dry_run = True if dry_run is None else dry_run
    nodes = _pipeline(args, False, dry_run, {}, {})
    sending = ("dmp_node plans and publishes the rollout but never sends a trajectory "
               "(dry_run:=false sends it to the controller)" if dry_run
               else "dmp_node SENDS validated trajectories to the arm's controller")
    notes = ["mode live: the five pipeline nodes beside the Kinova driver and camera; record a "
             "demonstration with ros2 service call /record_node/start std_srvs/srv/Trigger "
             f"(and /record_node/stop); {sending}"]
    return LaunchPlan("live", tuple(nodes), tuple(notes))


def _world(args: Mapping[str, str], mode: str) -> str:
    """The ``world`` argument, checked: any of :data:`WORLDS` in mode scene, kinematic else."""
    world = str(args.get("world", "kinematic")).strip() or "kinematic"
    if world not in WORLDS:
        raise LaunchRefused(f"world:={world}: choose one of {sorted(WORLDS)}")
    if mode != "scene" and world != "kinematic":
        raise LaunchRefused(f"world:={world} with mode:={mode}: only mode:=scene starts a "
                            "stand-in arm")
    return world


def _arm_parameters(start: Mapping[str, Any] | None, pose: str) -> dict[str, Any]:
    """arm_sim_node's start state: the scene's start joint state, else the named ``pose``."""
    if not start:
        return {"initial_pose": pose}
    from msg_adapters.joint_state import ARM_JOINTS, GRIPPER_JOINT

    index = {n: i for i, n in enumerate(start["name"])}
    missing = [j for j in ARM_JOINTS if j not in index]
    if missing:
        raise LaunchRefused(f"scene.json's start_joint_state lacks {missing}")
    params: dict[str, Any] = {
        "initial_pose": "custom",
        "initial_positions": [float(start["position"][index[j]]) for j in ARM_JOINTS]}
    if GRIPPER_JOINT in index:
        params["gripper_position"] = float(start["position"][index[GRIPPER_JOINT]])
    return params


def _default_scene(task: str | None, camera: str | None) -> str | None:
    """The configured new scene of ``task`` and ``camera`` (config/demo.yaml), if any."""
    if not task or not camera:
        return None
    from tref6_ros.config import load_yaml

    return load_yaml("demo.yaml").get("scenes", {}).get(camera, {}).get(task)


def bag_dirs_for(share_dir: str | Path | None) -> list[Path]:
    """Where bags given by name are looked up: ``<share>/bags``, then the source checkout's."""
    dirs = [Path(share_dir) / "bags"] if share_dir else []
    checkout = Path(__file__).resolve().parents[1] / "bags"
    if checkout.is_dir() and checkout not in dirs:
        dirs.append(checkout)
    return dirs
