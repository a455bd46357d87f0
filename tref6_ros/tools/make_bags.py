"""``tref6-make-bags``: the shipped rosbag2 MCAP bags, made deterministically from the scenes.

One demonstration bag per task and camera (the task's demo scene, the arm moved through the
task by :func:`tref6_ros.sim.demos.make_demo`) and a few new-scene bags (the arm still at its
start state in another variation), all listed in ``config/demos.yaml`` (``bags``). Every bag
holds:

* ``/joint_states`` (sensor_msgs/JointState): ``joint_1`` ... ``joint_7`` (continuous joints
  wrapped to [-pi, pi) as the real arm reports them) and ``robotiq_85_left_knuckle_joint``
  (0.0 open, 0.8 closed), positions and velocities, at the arm rate;
* ``/camera/color/image_raw/compressed`` (sensor_msgs/CompressedImage, JPEG, as
  image_transport records it), ``/camera/depth/image_raw`` (sensor_msgs/Image 16UC1, mm, 0 =
  no reading) and both ``camera_info`` topics, at the camera rate while the arm is still at
  its start state. The depth is *registered to the colour image*: it is stamped with the
  colour frame and its camera_info is the colour camera's (the synthetic scenes render depth
  from the colour camera's viewpoint, as a RealSense aligns it);
* ``/tf_static`` (tf2_msgs/TFMessage, latched): the camera mounting. Fixed camera:
  ``base_link -> camera_color_frame`` (REP 103 body frame) and ``camera_color_frame ->
  camera_color_optical_frame`` (the frame the images are stamped with). Wrist camera: Kinova's
  ``end_effector_link -> camera_link``, ``camera_link -> camera_color_frame`` (the images'
  frame) and ``camera_link -> camera_depth_frame``; ``base_link -> end_effector_link`` is the
  arm's forward kinematics of ``/joint_states``;
* ``/tref6/scene_truth`` (std_msgs/String, latched): the scene's ground truth and the bag's
  facts as JSON, also written beside the ``.mcap`` as ``scene.json`` (same text).

Run as ``tref6-make-bags`` (or ``python -m tref6_ros.tools.make_bags``); ``--help`` lists the
options. It also writes ``README.md`` in the output directory.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from msg_adapters.camera_info import camera_to_camera_info
from msg_adapters.compressed import numpy_to_compressed
from msg_adapters.header import header_msg
from msg_adapters.image import depth_to_image
from msg_adapters.joint_state import joint_state_msg
from msg_adapters.types import MessageFactory, rosbags_factory
from tref6_ros.bags import BagWriter
from tref6_ros.jsonable import jsonable
from tref6_ros.perception.mounting import (
    T_CAMERA_LINK_COLOR,
    T_CAMERA_LINK_DEPTH,
    T_EE_CAMERA_LINK,
    transform_from_xyz_rpy,
)
from tref6_ros.robot import EE_FRAME, Gen3
from tref6_ros.sim.demos import CAMERAS, DemoRecording, load_demo_config, make_demo
from tref6_ros.sim.demos import start_joint_state as arm_start_state
from tref6_ros.sim.demos.config import number
from tref6_ros.sim.demos.truth_io import truth_to_dict
from tref6_ros.sim.scenes import Scene, list_variations, make_scene

__all__ = ["BagSpec", "bag_specs", "main", "mounting_transforms", "write_bag"]

PROG = "tref6-make-bags"
FORMAT = "tref6_ros/bag_truth"
FORMAT_VERSION = 1

JOINT_STATES = "/joint_states"
COLOR = "/camera/color/image_raw/compressed"
COLOR_INFO = "/camera/color/camera_info"
DEPTH = "/camera/depth/image_raw"
DEPTH_INFO = "/camera/depth/camera_info"
TF_STATIC = "/tf_static"
TRUTH = "/tref6/scene_truth"
#: Topic -> (message type, offered QoS profile of tref6_ros.bags).
TOPICS = {
    JOINT_STATES: ("sensor_msgs/msg/JointState", "default"),
    COLOR: ("sensor_msgs/msg/CompressedImage", "sensor"),
    COLOR_INFO: ("sensor_msgs/msg/CameraInfo", "sensor"),
    DEPTH: ("sensor_msgs/msg/Image", "sensor"),
    DEPTH_INFO: ("sensor_msgs/msg/CameraInfo", "sensor"),
    TF_STATIC: ("tf2_msgs/msg/TFMessage", "latched"),
    TRUTH: ("std_msgs/msg/String", "latched"),
}
TRUTH_FILE = "scene.json"
#: REP 103 body frame -> optical frame (z forward, x right, y down).
T_BODY_OPTICAL = transform_from_xyz_rpy((0.0, 0.0, 0.0), (-np.pi / 2, 0.0, -np.pi / 2))


@dataclass(frozen=True)
class BagSpec:
    """One bag to make: a demonstration, or the start state of a new scene."""

    task: str
    variation: str
    camera: str

    @property
    def kind(self) -> str:
        """``"demonstration"`` (the demo scene) or ``"new_scene"``."""
        return "demonstration" if self.variation == "demo" else "new_scene"

    @property
    def name(self) -> str:
        """Directory name, e.g. ``door_demo_fixed`` or ``peg_red_cube-purple_rod_wrist``."""
        return f"{self.task}_{self.variation}_{self.camera}"


@dataclass
class BagSummary:
    """What was written: counts per topic, size, duration, facts for the README."""

    spec: BagSpec
    path: Path
    counts: dict[str, int]
    size_bytes: int
    duration_s: float
    seconds: float
    facts: dict = field(default_factory=dict)


def bag_specs(cfg: dict) -> list[BagSpec]:
    """The bags ``config/demos.yaml`` asks for: demonstrations first, then new scenes.

    Raises
    ------
    ValueError
        For an unknown camera, task or variation in the config.
    """
    bags = cfg["bags"]
    specs = []
    tasks = ("peg", "door", "wiping")
    for camera in bags.get("demo_cameras", []):
        specs += [BagSpec(task, "demo", camera) for task in tasks]
    for camera, per_task in (bags.get("new_scenes") or {}).items():
        for task, variations in (per_task or {}).items():
            if task not in tasks:
                raise ValueError(f"demos config bags.new_scenes.{camera}: unknown task {task!r}")
            known = list_variations(task)
            for variation in variations:
                if variation not in known:
                    raise ValueError(f"demos config bags.new_scenes.{camera}.{task}: unknown "
                                     f"variation {variation!r}; known: {known}")
                specs.append(BagSpec(task, variation, camera))
    for spec in specs:
        if spec.camera not in CAMERAS:
            raise ValueError(f"demos config bags: camera must be one of {CAMERAS}, "
                             f"got {spec.camera!r}")
    return specs


# ------------------------------------------------------------------------------ mounting
def mounting_transforms(scene: Scene, camera: str) -> list[tuple[str, str, np.ndarray]]:
    """The camera's static transforms as (parent, child, 4x4): what ``/tf_static`` carries.

    Fixed camera: ``base_link -> camera_color_frame`` (body) and ``camera_color_frame ->``
    the optical frame the images are stamped with. Wrist camera: Kinova's mounting on
    ``end_effector_link`` (see :mod:`tref6_ros.perception.mounting`).
    """
    if camera == "fixed":
        optical = scene.camera.frame_id
        body = "camera_color_frame"
        if optical == body:
            return [("base_link", body, scene.camera.T_base_camera)]
        T_body = scene.camera.T_base_camera @ np.linalg.inv(T_BODY_OPTICAL)
        return [("base_link", body, T_body), (body, optical, T_BODY_OPTICAL)]
    if camera == "wrist":
        return [
            (EE_FRAME, "camera_link", T_EE_CAMERA_LINK),
            ("camera_link", "camera_color_frame", T_CAMERA_LINK_COLOR),
            ("camera_link", "camera_depth_frame", T_CAMERA_LINK_DEPTH),
        ]
    raise ValueError(f"camera must be one of {CAMERAS}, got {camera!r}")


def _transform_msg(parent: str, child: str, T: np.ndarray, stamp_ns: int,
                   types: MessageFactory) -> Any:
    """geometry_msgs/TransformStamped for the 4x4 ``T`` (``child`` in ``parent``)."""
    x, y, z = (float(v) for v in T[:3, 3])
    qx, qy, qz, qw = (float(v) for v in Rotation.from_matrix(T[:3, :3]).as_quat())
    return types.new(
        "geometry_msgs/msg/TransformStamped",
        header=header_msg(parent, stamp_ns=stamp_ns, types=types),
        child_frame_id=child,
        transform=types.new(
            "geometry_msgs/msg/Transform",
            translation=types.new("geometry_msgs/msg/Vector3", x=x, y=y, z=z),
            rotation=types.new("geometry_msgs/msg/Quaternion", x=qx, y=qy, z=qz, w=qw),
        ),
    )


# ------------------------------------------------------------------------------ content
@dataclass(frozen=True)
class _Motion:
    """The arm's joint states of a bag, already in ``/joint_states`` order."""

    names: tuple[str, ...]
    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    recording: DemoRecording | None


def _motion(spec: BagSpec, cfg: dict, seed: int, model: Gen3, scene: Scene) -> _Motion:
    """A demonstration, or the arm still at its start state for ``new_scene_duration_s``."""
    if spec.kind == "demonstration":
        rec = make_demo(spec.task, spec.variation, seed, camera=spec.camera, scene=scene,
                        config=cfg, model=model)
        return _Motion((*rec.joint_names, rec.gripper_joint), rec.times,
                       rec.joint_state_positions(), rec.joint_state_velocities(), rec)
    from tref6_ros.sim.demos import wrap_joints

    rate = number(cfg["rates"], "joint_states_hz", "rates")
    duration = number(cfg["bags"], "new_scene_duration_s", "bags")
    times = np.arange(int(np.floor(duration * rate + 1e-9)) + 1) / rate
    q = wrap_joints(arm_start_state(spec.task, spec.variation, spec.camera, model, cfg),
                    model.continuous)
    grip = cfg["gripper"]
    positions = np.tile(np.append(q, number(grip, "open", "gripper")), (times.size, 1))
    return _Motion((*model.joint_names, str(grip["joint"])), times, positions,
                   np.zeros_like(positions), None)


def _camera_times(cfg: dict, motion: _Motion) -> np.ndarray:
    """Camera frame times: at the camera rate within the window the arm is still in."""
    rate = number(cfg["rates"], "camera_hz", "rates")
    window = number(cfg["rates"], "camera_window_s", "rates")
    if motion.recording is not None and window > number(cfg["timing"], "rest_s", "timing"):
        raise ValueError("demos config rates.camera_window_s must not exceed timing.rest_s: "
                         "the synthetic scene does not follow the demonstration's motion")
    if rate <= 0:
        raise ValueError("demos config rates.camera_hz must be > 0")
    times = np.arange(int(np.ceil(window * rate - 1e-9))) / rate
    return times[times <= motion.times[-1]]


def _scene_at(spec: BagSpec, seed: int, T_base_ee: np.ndarray) -> Scene:
    """The bag's scene rendered with the noise model (the wrist camera at ``T_base_ee``)."""
    if spec.camera == "wrist":
        return make_scene(spec.task, spec.variation, seed, noise=True, camera="wrist",
                          T_base_ee=T_base_ee)
    return make_scene(spec.task, spec.variation, seed, noise=True, camera="fixed")


def truth_document(spec: BagSpec, scene: Scene, motion: _Motion,
                   frame_seeds: list[int]) -> dict:
    """The JSON document of ``/tref6/scene_truth`` and ``scene.json``."""
    doc = {
        "format": FORMAT,
        "version": FORMAT_VERSION,
        "bag": {
            "kind": spec.kind,
            "task": spec.task,
            "variation": spec.variation,
            "camera": spec.camera,
            "seed": scene.seed,
            "noise": True,
            "frame_seeds": frame_seeds,
            "image_size": [scene.camera.width, scene.camera.height],
            "image_frame": scene.camera.frame_id,
            "T_base_camera": scene.camera.T_base_camera.tolist(),
            "generator": PROG,
        },
        "truth": truth_to_dict(scene.truth),
        "start_joint_state": {"name": list(motion.names),
                              "position": motion.positions[0].tolist()},
    }
    if motion.recording is not None:
        doc["demonstration"] = jsonable(motion.recording.summary())
    return doc


def write_bag(path: Path, spec: BagSpec, cfg: dict, seed: int,
              model: Gen3 | None = None) -> BagSummary:
    """Make one bag at ``path`` (a new rosbag2 directory) and ``scene.json`` inside it.

    Raises
    ------
    ValueError
        If the demonstration is infeasible, the config is inconsistent, or the path exists.
    """
    started = time.perf_counter()
    model = Gen3() if model is None else model
    types = rosbags_factory()
    t0 = int(round(number(cfg["bags"], "start_time_s", "bags"))) * 1_000_000_000
    first = make_scene(spec.task, spec.variation, seed, noise=False, resolution=(80, 60))
    motion = _motion(spec, cfg, seed, model, first)
    q_arm = motion.positions[:, : model.n_joints]
    cam_times = _camera_times(cfg, motion)
    frame_seeds = [seed + k for k in range(cam_times.size)]
    scenes = []
    for t, frame_seed in zip(cam_times, frame_seeds, strict=True):
        k = int(np.argmin(np.abs(motion.times - t)))
        scenes.append(_scene_at(spec, frame_seed, model.fk(q_arm[k], EE_FRAME)))
    doc = truth_document(spec, scenes[0], motion, frame_seeds)
    text = json.dumps(doc, indent=2, sort_keys=True)
    counts = dict.fromkeys(TOPICS, 0)
    quality = int(number(cfg["bags"], "jpeg_quality", "bags", 1))
    with BagWriter(path) as writer:
        for topic, (msgtype, qos) in TOPICS.items():
            writer.add_topic(topic, msgtype, qos)

        def put(topic: str, stamp_ns: int, msg: Any) -> None:
            writer.write(topic, stamp_ns, msg)
            counts[topic] += 1

        transforms = [_transform_msg(p, c, T, t0, types)
                      for p, c, T in mounting_transforms(scenes[0], spec.camera)]
        put(TF_STATIC, t0, types.new("tf2_msgs/msg/TFMessage", transforms=transforms))
        put(TRUTH, t0, types.new("std_msgs/msg/String", data=text))
        frames = iter(zip(np.rint(cam_times * 1e9).astype(np.int64), scenes, strict=True))
        next_frame = next(frames, None)
        for t, q, dq in zip(np.rint(motion.times * 1e9).astype(np.int64), motion.positions,
                            motion.velocities, strict=True):
            while next_frame is not None and next_frame[0] <= t:
                _write_frame(put, t0 + int(next_frame[0]), next_frame[1], quality, types)
                next_frame = next(frames, None)
            put(JOINT_STATES, t0 + int(t),
                joint_state_msg(motion.names, q, dq, stamp_ns=t0 + int(t), types=types))
    (path / TRUTH_FILE).write_text(text + "\n")
    size = sum(f.stat().st_size for f in path.iterdir() if f.is_file())
    facts = {"frame": scenes[0].camera.frame_id}
    if motion.recording is not None:
        facts["demonstration"] = motion.recording.summary()
    return BagSummary(spec, path, counts, size, float(motion.times[-1]),
                      time.perf_counter() - started, facts)


def _write_frame(put: Any, stamp_ns: int, scene: Scene, quality: int,
                 types: MessageFactory) -> None:
    """One RGB-D frame: colour JPEG, registered 16UC1 depth, and both camera_info."""
    frame = scene.camera.frame_id
    info = camera_to_camera_info(scene.camera, stamp_ns=stamp_ns, types=types)
    put(COLOR, stamp_ns, numpy_to_compressed(scene.rgb, "rgb8", "jpeg", quality=quality,
                                             frame_id=frame, stamp_ns=stamp_ns, types=types))
    put(COLOR_INFO, stamp_ns, info)
    put(DEPTH, stamp_ns, depth_to_image(scene.depth, "16UC1", frame_id=frame, stamp_ns=stamp_ns,
                                        types=types))
    put(DEPTH_INFO, stamp_ns, info)


# ------------------------------------------------------------------------------ README
def _readme(summaries: list[BagSummary], cfg: dict, command: str) -> str:
    rates = cfg["rates"]
    total = sum(s.size_bytes for s in summaries) / 1e6
    rows = []
    for s in summaries:
        c = s.counts
        rows.append(f"| `{s.spec.name}` | {s.spec.kind.replace('_', ' ')} | {s.spec.task} | "
                    f"{s.spec.variation} | {s.spec.camera} | {s.duration_s:.2f} | "
                    f"{c[JOINT_STATES]} | {c[COLOR]} | {s.size_bytes / 1e6:.2f} |")
    demos = []
    for s in summaries:
        d = s.facts.get("demonstration")
        if d is None:
            continue
        phases = ", ".join(f"{n} {p['start_s']:.2f}-{p['stop_s']:.2f}"
                           for n, p in d["phases"].items())
        geo = ", ".join(f"{k} {np.round(np.asarray(v, dtype=float), 4).tolist()}"
                        for k, v in d["geometry"].items())
        demos.append(f"- `{s.spec.name}`: {d['samples']} samples over {d['duration_s']:.2f} s, "
                     f"task phase from sample {d['task_start_index']} "
                     f"({d['task_start_s']:.2f} s); phases (s): {phases}. Geometry: {geo}. "
                     f"Fastest joint {d['max_joint_speed_rad_s']:.2f} rad/s; worst IK residual "
                     f"{d['ik_worst_position_error_m'] * 1e3:.4f} mm.")
    return "\n".join([
        "# Shipped bags",
        "",
        "Generated by the command below from the synthetic scenes (`tref6_ros.sim.scenes`) and",
        "demonstrations (`tref6_ros.sim.demos`), with the settings of `config/demos.yaml`;",
        "deterministic (seeded): running it again reproduces them (`test/core/test_make_bags.py`",
        "checks that). Do not edit by hand: change the config and regenerate.",
        "",
        "```bash",
        command,
        "```",
        "",
        f"{len(summaries)} bags, {total:.1f} MB in all. Each is a rosbag2 directory "
        "(`metadata.yaml` + one `.mcap`, readable by `ros2 bag info`, Foxglove and the mcap "
        "tools) plus `scene.json`.",
        "",
        "| bag | kind | task | scene | camera | duration (s) | /joint_states | RGB-D frames "
        "| size (MB) |",
        "|---|---|---|---|---|---|---|---|---|",
        *rows,
        "",
        "## Topics",
        "",
        "| topic | type | rate | notes |",
        "|---|---|---|---|",
        f"| `{JOINT_STATES}` | sensor_msgs/JointState | {rates['joint_states_hz']:g} Hz | "
        "`joint_1`..`joint_7` (continuous joints 1, 3, 5, 7 wrapped to [-pi, pi) as the real "
        "arm reports them) and `robotiq_85_left_knuckle_joint` (0.0 open, 0.8 closed); "
        "positions and velocities; header stamp = record time |",
        f"| `{COLOR}` | sensor_msgs/CompressedImage | {rates['camera_hz']:g} Hz for the first "
        f"{rates['camera_window_s']:g} s | JPEG (`rgb8; jpeg compressed bgr8`, as "
        "image_transport writes it), 640x480 |",
        f"| `{COLOR_INFO}` | sensor_msgs/CameraInfo | with each frame | |",
        f"| `{DEPTH}` | sensor_msgs/Image | with each frame | 16UC1 millimetres, 0 = no "
        "reading; **registered to the colour image** (same frame_id, same size) |",
        f"| `{DEPTH_INFO}` | sensor_msgs/CameraInfo | with each frame | the colour camera's "
        "(the depth is registered) |",
        f"| `{TF_STATIC}` | tf2_msgs/TFMessage | once, latched | the camera mounting |",
        f"| `{TRUTH}` | std_msgs/String | once, latched | ground truth JSON (= `scene.json`) |",
        "",
        "Why these choices:",
        "",
        "- **Size.** All bags together stay under 30 MB: the arm rate is "
        f"{rates['joint_states_hz']:g} Hz (the driver publishes faster), and camera frames "
        f"come only while the arm is still at its start state ({rates['camera_window_s']:g} s "
        f"at {rates['camera_hz']:g} Hz): the pipeline needs the start-state RGB-D snapshot, "
        "and later frames of a synthetic scene would not show the arm or the moved object. "
        "Frames are full resolution (640x480), each with its own sensor noise; a raw 16UC1 "
        "depth frame is 614 kB, so frames are what costs.",
        "- **Depth topic.** The synthetic depth is rendered from the colour camera, i.e. "
        "registered, like a RealSense's aligned depth or the Kinova's "
        "`/camera/depth_registered/image_rect`. It is published on `/camera/depth/image_raw` "
        "so that the nodes' default topics work with the bags; its frame_id and camera_info "
        "say honestly that it is in the colour camera's frame.",
        "- **Mounting.** Fixed camera: `base_link -> camera_color_frame` (REP 103 body frame) "
        "and `camera_color_frame -> camera_color_optical_frame` (the images' frame). Wrist "
        "camera: `end_effector_link -> camera_link` (xyz 0 0.05639 -0.00305, rpy pi pi 0), "
        "`camera_link -> camera_color_frame` (identity; the images' frame, already optical) "
        "and `camera_link -> camera_depth_frame`; `base_link -> end_effector_link` is the "
        "forward kinematics of `/joint_states`. tf2_msgs is not among the PyPI ROS wheels of "
        "this repository's venv (it is on a real ROS 2 install), so there a replayer cannot "
        "publish `/tf_static`: the colour camera's pose at the first frame is also in the "
        "truth JSON (`bag.T_base_camera`), and the fixed camera is `config/cameras.yaml`'s "
        "default.",
        "- **Truth.** One JSON document, on `/tref6/scene_truth` (for nodes and replay tests) "
        "and as `scene.json` (for tools without a bag reader): `bag` (kind, task, variation, "
        "camera, seed, per-frame seeds, image size and frame, camera pose), `truth` (influence "
        "point, surface normal, interaction point, constraint, descriptions, params; "
        "`tref6_ros.sim.demos.truth_io.truth_from_dict` rebuilds it), `start_joint_state`, "
        "and for demonstrations `demonstration` (phases with sample ranges and times, the "
        "geometry the motion was built on). The segmentation is not stored: "
        "`make_scene(task, variation, seed, camera=...)` regenerates it.",
        "- **Tool point.** Demonstrations move the Gen3 model's `tool_frame` "
        "(`config/robot.yaml`) through the scene's interaction point: the object's top, the "
        "handle's front, the brush's top; the brush's felt is `brush_height` further along "
        "the tool's z axis.",
        "",
        "## Demonstrations",
        "",
        *demos,
        "",
    ])


# ------------------------------------------------------------------------------ command
def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog=PROG, description=(
        "Make the shipped MCAP bags (demonstrations and new scenes) deterministically from "
        "the synthetic scenes, as config/demos.yaml lists them."))
    parser.add_argument("--output", default="bags", help="output directory (default: bags)")
    parser.add_argument("--config", default=None,
                        help="demos config (default: config/demos.yaml)")
    parser.add_argument("--seed", type=int, default=None,
                        help="seed of scenes and tremor (default: bags.seed of the config)")
    parser.add_argument("--only", nargs="+", metavar="NAME", default=None,
                        help="make only these bags (names as --list prints them)")
    parser.add_argument("--list", action="store_true", help="list the bag names and exit")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace bags that exist already (only the ones being made)")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``tref6-make-bags``; returns the exit status."""
    args = _parser().parse_args(argv)
    try:
        cfg = load_demo_config(args.config)
        specs = bag_specs(cfg)
    except (ValueError, OSError) as exc:
        print(f"{PROG}: {exc}", file=sys.stderr)
        return 2
    if args.list:
        print("\n".join(s.name for s in specs))
        return 0
    if args.only:
        unknown = sorted(set(args.only) - {s.name for s in specs})
        if unknown:
            print(f"{PROG}: unknown bag(s) {unknown}; --list shows them", file=sys.stderr)
            return 2
        specs = [s for s in specs if s.name in args.only]
    seed = int(cfg["bags"].get("seed", 0)) if args.seed is None else args.seed
    if seed < 0:
        print(f"{PROG}: --seed must be >= 0", file=sys.stderr)
        return 2
    out = Path(args.output)
    existing = [s.name for s in specs if (out / s.name).exists()]
    if existing and not args.overwrite:
        print(f"{PROG}: {len(existing)} bag(s) exist in {out} ({', '.join(existing)}); "
              "pass --overwrite to replace them", file=sys.stderr)
        return 2
    command = " ".join([PROG, *(argv if argv is not None else sys.argv[1:])])
    model = Gen3()
    summaries = []
    for i, spec in enumerate(specs, 1):
        path = out / spec.name
        if path.exists():
            shutil.rmtree(path)
        try:
            summary = write_bag(path, spec, cfg, seed, model)
        except ValueError as exc:
            print(f"{PROG}: {spec.name}: {exc}", file=sys.stderr)
            return 1
        summaries.append(summary)
        print(f"[{i}/{len(specs)}] {spec.name}: {sum(summary.counts.values())} messages "
              f"({summary.counts[JOINT_STATES]} joint states, {summary.counts[COLOR]} RGB-D "
              f"frames) over {summary.duration_s:.1f} s, {summary.size_bytes / 1e6:.2f} MB, "
              f"made in {summary.seconds:.1f} s", flush=True)
    total = sum(s.size_bytes for s in summaries) / 1e6
    if args.only:
        print(f"{PROG}: {len(summaries)} bag(s), {total:.1f} MB in {out} ({out / 'README.md'} "
              "left as it was: it describes the full set)")
    else:
        (out / "README.md").write_text(_readme(summaries, cfg, command))
        print(f"{PROG}: {len(summaries)} bags, {total:.1f} MB in {out}, described in "
              f"{out / 'README.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
