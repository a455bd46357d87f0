"""mujoco_sim_node: the Gen3, its gripper and cameras in MuJoCo behind a trajectory controller.

A stand-in like arm_sim_node, serving the same interfaces with the same code (it is an
:class:`~tref6_ros.nodes.arm_sim_node.ArmSimNode` whose arm and gripper are the physical
world's, :mod:`tref6_ros.sim.physics.stand_in`):

- ``/joint_trajectory_controller/joint_trajectory`` and the FollowJointTrajectory action with
  the JTC's acceptance rules, error codes and texts; cubic interpolation with velocities,
  linear without; a new trajectory replaces the running one from the *measured* state. The
  controller's command is the joint servos' target in
  :class:`~tref6_ros.sim.physics.world.PhysicsWorld`;
- the gripper action (ParallelGripperCommand or GripperCommand): the fingers follow the
  knuckle's command ramp and stop on what they grasp; out of 0.0 .. 0.8 rad is refused;
- ``/joint_states`` at ``rate`` Hz: the measured joints and the knuckle (from the fingers'
  measured travel), with encoder noise;
- RGB-D of the wrist camera (``wrist_camera_ns``, kinova_vision's topics) and the fixed
  camera of config/cameras.yaml (``fixed_camera_ns``): colour rgb8, depth 16UC1 in mm
  registered to the colour camera, CameraInfo for both, at ``camera_rate`` Hz, with the depth
  noise of config/scenes.yaml (``depth_noise``). Rendering runs in its own thread; rendering
  off, or a renderer that fails (no GL), leaves the arm running and says so on ``~/status``;
- the task objects of ``task`` (door, peg, wiping; '' none) in ``variation`` and ``seed``
  (:func:`tref6_ros.sim.physics.tasks.make_task`: the open3d scene's geometry, so the
  fixed camera, the scene's own ``config/cameras.yaml`` camera, sees what the shipped bags
  show); a variation the task does not have stops the node naming the valid ones;
- evaluation topics under ``/tref6/sim``: ``object_states`` (sensor_msgs/JointState: the task
  objects' joints, e.g. the hinge angle), ``poses/<body>`` (geometry_msgs/PoseStamped),
  ``forces/<sensor>`` (geometry_msgs/WrenchStamped) and ``contacts`` (std_msgs/String, JSON:
  every contact's geoms and normal force), at ``evaluation_rate``;
- the clock: by default the physics follows the wall clock (it runs faster than real time
  without rendering: bench/results/sim.md) and drops time it cannot catch up, saying so on
  status; with ``publish_clock`` it is the clock: it steps as fast as it can up to real time,
  publishes ``/clock``, and this node runs on ``use_sim_time`` (set the other nodes' too).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, JointState
from std_msgs.msg import String

from msg_adapters.camera_info import camera_to_camera_info
from msg_adapters.image import depth_to_image, numpy_to_image
from msg_adapters.task_state import task_state_messages
from msg_adapters.time import time_msg
from tref6_ros.nodes.arm_sim_node import INTERFACES as ARM_INTERFACES
from tref6_ros.nodes.arm_sim_node import ArmSimNode
from tref6_ros.nodes.node_support import (
    DEFAULT_QOS,
    SENSOR_QOS,
    help_parser,
    publish_unless_shut_down,
    run_node,
)
from tref6_ros.nodes.stopping import STOP
from tref6_ros.sim.physics.fragment import TaskState
from tref6_ros.sim.physics.world import noisy_frame

NAME = "mujoco_sim_node"
NS = 1_000_000_000
EVALUATION = "/tref6/sim"

INTERFACES = ARM_INTERFACES + """
cameras (render true; '' namespace = camera off):
  publishes   <wrist_camera_ns>/{color/image_raw, color/camera_info, depth/image_raw,
              depth/camera_info}  rgb8, 16UC1 mm (registered to colour), best effort
  publishes   <fixed_camera_ns>/...  the same for config/cameras.yaml's fixed camera
evaluation:
  publishes   /tref6/sim/object_states  sensor_msgs/JointState (task objects' joints)
  publishes   /tref6/sim/poses/<body>  geometry_msgs/PoseStamped (base_link)
  publishes   /tref6/sim/forces/<sensor>  geometry_msgs/WrenchStamped (base_link)
  publishes   /tref6/sim/contacts  std_msgs/String (JSON: geom1, geom2, force N)
  publishes   /clock  rosgraph_msgs/Clock when publish_clock is true"""


class MujocoSimNode(ArmSimNode):
    """The physical Gen3 (+ gripper, cameras, scene) behind the stand-in arm's interfaces."""

    def __init__(self) -> None:
        self._world: Any = None
        super().__init__(NAME)
        self._camera_pubs: dict[str, tuple[Any, Any, Any, Any]] = {}
        for camera, ns in (("wrist_camera", self.params["wrist_camera_ns"]),
                           ("fixed_camera", self.params["fixed_camera_ns"])):
            if ns and camera in self._world.cameras:
                self._camera_pubs[camera] = (
                    self.create_publisher(Image, f"{ns}/color/image_raw", SENSOR_QOS),
                    self.create_publisher(CameraInfo, f"{ns}/color/camera_info", SENSOR_QOS),
                    self.create_publisher(Image, f"{ns}/depth/image_raw", SENSOR_QOS),
                    self.create_publisher(CameraInfo, f"{ns}/depth/camera_info", SENSOR_QOS))
        self._noise = None
        self._rng = np.random.default_rng()
        if self.params["depth_noise"]:
            from tref6_ros.sim.scenes import noise_model

            self._noise = noise_model()
        self._states_pub = self.create_publisher(JointState, f"{EVALUATION}/object_states",
                                                 DEFAULT_QOS)
        self._contacts_pub = self.create_publisher(String, f"{EVALUATION}/contacts", DEFAULT_QOS)
        self._named_pubs: dict[str, Any] = {}
        self._dropped_reported = 0.0
        self.create_timer(1.0 / self.params["evaluation_rate"], self._evaluate)
        self._threads = []
        if self.params["publish_clock"]:
            self._clock_pub = self.create_publisher(Clock, "/clock", DEFAULT_QOS)
            self._threads.append(threading.Thread(target=self._run_clock, daemon=True,
                                                  name="physics-clock"))
        cameras = self._start_cameras()
        if not self.params["publish_clock"]:
            with self._lock:
                self._arm.align(self._now())  # the start-up took time; it was not a lag
        for thread in self._threads:
            thread.start()
        self._report("info", "idle", f"physical world up: {self._world.model.nbody} bodies, "
                     f"timestep {self._world.model.opt.timestep:g} s; {cameras}",
                     cameras=sorted(self._camera_pubs) if self._rendering else [])

    # ------------------------------------------------------------------ the world
    def _make_arm(self, limits: Any, q0: np.ndarray) -> Any:
        from rclpy.exceptions import InvalidParameterValueException

        from tref6_ros.perception.camera import KINOVA_WRIST_COLOR
        from tref6_ros.perception.mounting import fixed_camera
        from tref6_ros.sim.physics.stand_in import PhysicsArm
        from tref6_ros.sim.physics.world import PhysicsWorld, load_fragment

        path = self.params["scene_file"]
        try:
            fragments = [load_fragment(path)] if path else []
        except ValueError as exc:
            raise InvalidParameterValueException("scene_file", path, str(exc)) from None
        tasks = self._task_objects()
        camera = None
        if self.params["fixed_camera_ns"]:
            try:
                camera = fixed_camera(self.params["fixed_camera_name"] or None)
            except ValueError as exc:
                raise InvalidParameterValueException("fixed_camera_name",
                                                     self.params["fixed_camera_name"],
                                                     str(exc)) from None
        wrist = KINOVA_WRIST_COLOR if self.params["wrist_camera_ns"] else None
        self._world = PhysicsWorld(
            tasks, fragments=fragments, fixed_camera=camera, wrist_intrinsics=wrist,
            initial_positions=q0, knuckle=self.params["gripper_position"],
            acceptance=self.params["acceptance"], gripper_speed=self.params["gripper_speed"],
            encoder_noise=self.params["encoder_noise"], timestep=self.params["timestep"])
        if self.params["publish_clock"]:
            self.set_parameters([Parameter("use_sim_time", value=True)])
            start = time.time()
        else:
            start = self._now()
        return PhysicsArm(self._world, start=start)

    def _task_objects(self) -> list[Any]:
        """The task's objects (``task``, ``variation``, ``seed``), none for ``task`` ''.

        Raises
        ------
        InvalidParameterValueException
            For a variation the task does not have (the reason names the valid ones).
        """
        from rclpy.exceptions import InvalidParameterValueException

        from tref6_ros.sim.physics.tasks import make_task

        task = self.params["task"]
        if not task:
            return []
        variation = self.params["variation"]
        try:
            return [make_task(task, variation, int(self.params["seed"]))]
        except ValueError as exc:
            raise InvalidParameterValueException("variation", variation, str(exc)) from None

    def _make_gripper(self) -> Any:
        from tref6_ros.sim.physics.stand_in import PhysicsGripper

        return PhysicsGripper(self._world)

    def destroy_node(self) -> None:
        """Stop the render and clock threads, free the GL contexts, then destroy the node."""
        self._rendering = False
        for thread in self._threads:
            thread.join(timeout=1.0)
        with self._lock:
            self._world.close()
        super().destroy_node()

    # ------------------------------------------------------------------ clock
    def _run_clock(self) -> None:
        """Step the physics in 1 / rate chunks, no faster than real time, publishing /clock."""
        chunk = 1.0 / self.params["rate"]
        wall0, sim0 = time.monotonic(), self._world.time
        while not STOP.is_set() and self.context.ok():
            with self._lock:
                self._arm.advance(self._world.time + chunk)
                now = self._world.time
            msg = Clock(clock=time_msg(now))
            if not publish_unless_shut_down(self, self._clock_pub, msg):
                return
            ahead = (now - sim0) - (time.monotonic() - wall0)
            if ahead > 0:
                time.sleep(ahead)

    # ------------------------------------------------------------------ cameras
    def _start_cameras(self) -> str:
        """Start the render thread if there is something to render; what the status says."""
        self._rendering = False
        if not self._camera_pubs:
            return "no camera"
        if not self.params["render"]:
            return "rendering off (render false): no images, the arm runs"
        self._rendering = True
        self._threads.append(threading.Thread(target=self._run_cameras, daemon=True,
                                              name="render"))
        rate = self.params["camera_rate"]
        return f"rendering {sorted(self._camera_pubs)} at {rate:g} Hz"

    def _run_cameras(self) -> None:
        period = 1.0 / self.params["camera_rate"]
        next_time = time.monotonic()
        while self._rendering and not STOP.is_set() and self.context.ok():
            for camera, pubs in self._camera_pubs.items():
                try:
                    frame = self._world.render(camera, lock=self._lock)  # drawn unlocked
                    if self._noise is not None:
                        frame = noisy_frame(frame, self._noise, self._rng)
                except Exception as exc:  # noqa: BLE001 - a GL failure must not stop the arm
                    self._rendering = False
                    self._report("error", "executing" if self._arm.executing else "idle",
                                 f"camera lost: rendering {camera} failed ({exc}); no more "
                                 "images, the arm keeps running", cameras=[])
                    return
                if not self._publish_frame(frame, pubs):
                    return
            next_time += period
            time.sleep(max(0.0, next_time - time.monotonic()))
            next_time = max(next_time, time.monotonic() - period)

    def _publish_frame(self, frame: Any, pubs: tuple[Any, Any, Any, Any]) -> bool:
        stamp_ns = int(round(frame.time * NS))
        frame_id = frame.camera.frame_id
        info = camera_to_camera_info(frame.camera, stamp_ns=stamp_ns)
        messages = (numpy_to_image(frame.rgb, "rgb8", frame_id=frame_id, stamp_ns=stamp_ns),
                    info,
                    depth_to_image(frame.depth, "16UC1", frame_id=frame_id, stamp_ns=stamp_ns),
                    info)
        return all(publish_unless_shut_down(self, pub, msg) for pub, msg in zip(pubs, messages,
                                                                                 strict=True))

    # ------------------------------------------------------------------ evaluation
    def _evaluate(self) -> None:
        with self._lock:
            states = self._world.task_states()
            contacts = self._world.contacts()
            now, dropped = self._world.time, self._arm.dropped
        merged = TaskState(now, contacts=contacts)
        for state in states.values():
            merged.joints.update(state.joints)
            merged.poses.update(state.poses)
            merged.forces.update(state.forces)
        messages = task_state_messages(merged, stamp_ns=int(round(now * NS)))
        publish_unless_shut_down(self, self._states_pub, messages.joints)
        publish_unless_shut_down(self, self._contacts_pub, messages.contacts)
        for kind, named in (("poses", messages.poses), ("forces", messages.forces)):
            for name, msg in named.items():
                topic = f"{EVALUATION}/{kind}/{name}"
                if topic not in self._named_pubs:
                    cls = type(msg)
                    self._named_pubs[topic] = self.create_publisher(cls, topic, DEFAULT_QOS)
                publish_unless_shut_down(self, self._named_pubs[topic], msg)
        if dropped - self._dropped_reported > 0.5:
            self._dropped_reported = dropped
            self._report("warning", "executing" if self._arm.executing else "idle",
                         f"the physics is slower than real time: {dropped:.1f} s of clock time "
                         "dropped so far (publish_clock true runs it as the clock instead)",
                         dropped_s=dropped)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``ros2 run tref6_ros mujoco_sim_node``."""
    parser = help_parser(NAME, "The Kinova Gen3, its gripper and cameras in MuJoCo behind a "
                         "joint_trajectory_controller: executes JointTrajectory messages, "
                         "publishes /joint_states, RGB-D and the task objects' state.",
                         INTERFACES)
    return run_node(MujocoSimNode, parser, argv, num_threads=6)


if __name__ == "__main__":
    raise SystemExit(main())
