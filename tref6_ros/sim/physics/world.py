"""The physical world: the Gen3 behind its joint_trajectory_controller, cameras, table, tasks.

:class:`PhysicsWorld` composes one MuJoCo model from fragments (:mod:`.fragment`): the Gen3
with its gripper and wrist camera (:mod:`.gen3`), the room (the open3d scenes' table, top at
z = 0, and wall, from ``config/scenes.yaml``: :mod:`.environment`'s ``env_table`` and
``env_wall``; the lights; a fixed camera placed where a
scene's :class:`~tref6_ros.perception.camera.PinholeCamera` is) and the caller's task objects
(anything with a ``fragment`` and ``state(model, data) -> TaskState``), or MJCF files loaded
with :func:`load_fragment`.

The arm is driven the way the JTC drives the real one: a
:class:`~tref6_ros.sim.arm.SimulatedController` checks each trajectory (the JTC's acceptance
rules) and interpolates it (cubic with velocities, linear without); its command at each
physics step is the joint servo's target (position and velocity), and a new trajectory
starts from the *measured* joint state. The gripper's command is a
:class:`~tref6_ros.sim.gripper.SimulatedGripper` ramp that the finger servos follow; the
reported knuckle is the fingers' measured travel, so a grasped object stops it.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence
from contextlib import AbstractContextManager, nullcontext
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from tref6_ros.perception.camera import KINOVA_WRIST_COLOR, Intrinsics, PinholeCamera
from tref6_ros.robot.limits import default_limits
from tref6_ros.robot.model import ARM_JOINTS, NAMED_POSES
from tref6_ros.robot.trajectory import JointTrajectoryPlan
from tref6_ros.sim.arm import Finished, SimulatedController, Verdict
from tref6_ros.sim.gripper import SimulatedGripper
from tref6_ros.sim.physics.environment import environment_fragment
from tref6_ros.sim.physics.fragment import (
    SECTIONS,
    Contact,
    MjcfFragment,
    TaskState,
    active_contacts,
    compose,
)
from tref6_ros.sim.physics.gen3 import (
    FINGER_JOINTS,
    WRIST_CAMERA,
    ArmServo,
    GripperSpec,
    closure_to_knuckle,
    gen3_fragment,
    knuckle_to_closure,
)
from tref6_ros.sim.physics.gl import gl_backend
from tref6_ros.sim.scenes.layout import load_config
from tref6_ros.sim.scenes.mujoco_render import (
    OPTICAL_TO_MJ,
    ZFAR,
    ZNEAR,
    camera_xml,
    cos_incidence,
    lights_xml,
)
from tref6_ros.sim.scenes.noise import DepthNoise, apply_depth_noise, apply_rgb_noise
from tref6_ros.sim.scenes.render import Lighting

__all__ = ["FIXED_CAMERA", "PhysicsWorld", "RgbdFrame", "TaskObject", "load_fragment",
           "noisy_frame", "view_fragment", "world_option"]

#: Name of the fixed camera in the model.
FIXED_CAMERA = "fixed_camera"


class TaskObject(Protocol):
    """What a task contributes: its MJCF and what it reports of its objects."""

    fragment: MjcfFragment

    def state(self, model: Any, data: Any) -> TaskState:
        """The task's objects at the current instant."""


@dataclass(frozen=True)
class RgbdFrame:
    """One rendered RGB-D frame: colour (h, w, 3 uint8), depth (h, w float32, optical z in m,
    NaN for no reading), the camera at its pose when rendered, and the simulated time (s).
    """

    rgb: np.ndarray
    depth: np.ndarray
    camera: PinholeCamera
    time: float


def noisy_frame(frame: RgbdFrame, noise: DepthNoise, rng: np.random.Generator) -> RgbdFrame:
    """``frame`` with the active-stereo depth noise of :mod:`tref6_ros.sim.scenes.noise`
    (incidence from the depth map's normals) and the colour's sensor noise.
    """
    depth = apply_depth_noise(frame.depth, cos_incidence(frame.depth, frame.camera), rng, noise)
    rgb = apply_rgb_noise(frame.rgb, rng, noise.rgb_sigma)
    return replace(frame, rgb=rgb, depth=depth)


def world_option(timestep: float = 0.002) -> str:
    """The world's ``<option>``: implicit-fast integration and elliptic friction cones with
    ``impratio`` 10, without which a held brush creeps out of the pads' grasp (measured).
    """
    return (f'<option timestep="{timestep:.6g}" integrator="implicitfast" cone="elliptic" '
            'impratio="10"/>')


def view_fragment(fixed_camera: PinholeCamera | None = None, lighting: Lighting | None = None
                  ) -> MjcfFragment:
    """The lights (:func:`~tref6_ros.sim.scenes.mujoco_render.lights_xml`) and the fixed
    camera, if any, named :data:`FIXED_CAMERA`.
    """
    parts = [lights_xml(lighting)]
    if fixed_camera is not None:
        parts.append(camera_xml(fixed_camera, FIXED_CAMERA))
    return MjcfFragment("view", worldbody="\n".join(parts))


def load_fragment(path: str | Path) -> MjcfFragment:
    """The sections of an MJCF file as a fragment named after the file.

    Raises
    ------
    ValueError
        Naming the file, when it cannot be read, is not XML or MuJoCo cannot compile it
        (MuJoCo's message included).
    """
    import mujoco

    path = Path(path)
    try:
        root = ET.fromstring(path.read_text())
    except (OSError, ET.ParseError) as err:
        raise ValueError(f"scene file {path} does not load: {err}") from err
    try:
        mujoco.MjModel.from_xml_path(str(path))
    except ValueError as err:
        raise ValueError(f"scene file {path} does not load: MuJoCo says: {err}") from err
    sections = {}
    for section in SECTIONS:
        element = root.find(section)
        if element is not None:
            sections[section] = "\n".join(ET.tostring(c, encoding="unicode") for c in element)
    return MjcfFragment(path.stem, **sections)


class PhysicsWorld:
    """The Gen3, its gripper and cameras, the table and the task objects in one MuJoCo model.

    Parameters
    ----------
    tasks
        Task objects (``.fragment`` and ``.state(model, data)``), e.g. a door or pegs.
    fragments
        More MJCF (e.g. :func:`load_fragment` of a scene file), without a state to report.
    environment
        The table and wall; :func:`~tref6_ros.sim.physics.environment.environment_fragment`
        of ``config/scenes.yaml`` (the open3d scenes', geoms ``env_table``, ``env_wall``) by
        default.
    fixed_camera
        A scene's external camera (pose in ``base_link`` and intrinsics), or ``None``.
    wrist_intrinsics
        The wrist camera's calibration (``None``: no wrist camera).
    initial_positions
        Joint state at start (rad, joint_1..joint_7); Kinova's ``home`` by default.
    knuckle
        Gripper knuckle at start (rad, 0.0 open .. 0.8 closed).
    acceptance
        The controller's acceptance rules (``"all"`` or ``"controller"``, see
        :class:`~tref6_ros.sim.arm.SimulatedController`).
    servo, gripper
        Joint servo and gripper of :func:`~tref6_ros.sim.physics.gen3.gen3_fragment`.
    gripper_speed
        Knuckle speed of the gripper's command ramp (rad/s).
    encoder_noise
        Standard deviation of the reported joint positions (rad) and velocities (rad/s / 10).
    lighting
        The scene's light (:func:`~tref6_ros.sim.scenes.mujoco_render.lights_xml`).
    timestep
        Physics step (s).
    seed
        Seed of the encoder noise.

    Raises
    ------
    ValueError
        When the composed model does not compile (MuJoCo's message and the fragments named).
    """

    def __init__(
        self,
        tasks: Sequence[TaskObject] = (),
        *,
        fragments: Sequence[MjcfFragment] = (),
        environment: MjcfFragment | None = None,
        fixed_camera: PinholeCamera | None = None,
        wrist_intrinsics: Intrinsics | None = KINOVA_WRIST_COLOR,
        initial_positions: Sequence[float] | None = None,
        knuckle: float = 0.0,
        acceptance: str = "all",
        servo: ArmServo | None = None,
        gripper: GripperSpec | None = None,
        gripper_speed: float = 1.0,
        encoder_noise: float = 0.0,
        lighting: Lighting | None = None,
        timestep: float = 0.002,
        seed: int = 0,
    ) -> None:
        gl_backend()  # before MuJoCo is imported: it picks its GL backend then
        import mujoco

        self._mujoco = mujoco
        self.tasks = list(tasks)
        parts = [gen3_fragment(servo=servo, gripper=gripper, wrist_intrinsics=wrist_intrinsics),
                 environment or environment_fragment(load_config()),
                 view_fragment(fixed_camera, lighting),
                 *(t.fragment for t in self.tasks), *fragments]
        self.xml = compose(parts, option=world_option(timestep))
        try:
            self.model = mujoco.MjModel.from_xml_string(self.xml)
        except ValueError as err:
            names = [p.name for p in parts]
            raise ValueError(f"the world of fragments {names} does not compile: {err}") from err
        self.data = mujoco.MjData(self.model)
        self.epoch = 0.0  # controller clock at physics time 0 (s), e.g. the ROS time at start
        self.limits = default_limits()
        q0 = np.asarray(NAMED_POSES["home"] if initial_positions is None else initial_positions,
                        dtype=float)
        self.controller = SimulatedController(self.limits, q0, acceptance)
        self.gripper = SimulatedGripper(knuckle, gripper_speed)
        self._qadr = np.array([self.model.joint(n).qposadr[0] for n in ARM_JOINTS])
        self._dadr = np.array([self.model.joint(n).dofadr[0] for n in ARM_JOINTS])
        self._fadr = np.array([self.model.joint(n).qposadr[0] for n in FINGER_JOINTS])
        self.finger_dofs = np.array([self.model.joint(n).dofadr[0] for n in FINGER_JOINTS])
        self._pos_act = np.array([self.model.actuator(f"{n}_position").id for n in ARM_JOINTS])
        self._vel_act = np.array([self.model.actuator(f"{n}_velocity").id for n in ARM_JOINTS])
        self._finger_act = np.array([self.model.actuator(f"{n}_position").id
                                     for n in FINGER_JOINTS])
        self.data.qpos[self._qadr] = q0
        self.data.qpos[self._fadr] = knuckle_to_closure(knuckle)
        self.data.ctrl[self._pos_act] = q0
        self.data.ctrl[self._finger_act] = knuckle_to_closure(knuckle)
        mujoco.mj_forward(self.model, self.data)
        self.encoder_noise = float(encoder_noise)
        self._rng = np.random.default_rng(seed)
        self._direct: tuple[np.ndarray, np.ndarray] | None = None
        self.finished: list[Finished] = []  # motions run to their end (measured final state)
        self.intrinsics: dict[str, Intrinsics] = {}
        if wrist_intrinsics is not None:
            self.intrinsics[WRIST_CAMERA] = wrist_intrinsics
        if fixed_camera is not None:
            self.intrinsics[FIXED_CAMERA] = Intrinsics(
                fixed_camera.fx, fixed_camera.fy, fixed_camera.cx, fixed_camera.cy,
                fixed_camera.width, fixed_camera.height, frame_id=fixed_camera.frame_id)
        self._renderers: dict[tuple[int, int], Any] = {}

    # ------------------------------------------------------------------ time and state
    @property
    def time(self) -> float:
        """The controller's clock (s): :attr:`epoch` plus the simulated time."""
        return self.epoch + float(self.data.time)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The arm's joints, in the order of every joint array."""
        return ARM_JOINTS

    def measured(self) -> tuple[np.ndarray, np.ndarray]:
        """Exact joint positions (rad) and velocities (rad/s) of the arm."""
        return self.data.qpos[self._qadr].copy(), self.data.qvel[self._dadr].copy()

    def joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint positions and velocities as the encoders report them (with their noise)."""
        q, qd = self.measured()
        if self.encoder_noise > 0.0:
            q = q + self._rng.normal(0.0, self.encoder_noise, q.shape)
            qd = qd + self._rng.normal(0.0, 10.0 * self.encoder_noise, qd.shape)
        return q, qd

    def knuckle(self, noisy: bool = False) -> float:
        """The gripper's knuckle position (rad) from the fingers' measured travel; with
        ``noisy``, as its encoder reports it (``encoder_noise``), inside 0.0 .. 0.8.
        """
        k = float(closure_to_knuckle(np.mean(self.data.qpos[self._fadr])))
        if noisy and self.encoder_noise > 0.0:
            k += float(self._rng.normal(0.0, self.encoder_noise))
        return float(np.clip(k, 0.0, 0.8))

    def command_target(self) -> tuple[np.ndarray, np.ndarray]:
        """The command at the current instant: positions (rad) and velocities (rad/s), what
        the servo's target is during the next step (compare with :meth:`measured`).
        """
        q, qd = self._command(self.time)
        return np.array(q, dtype=float), np.array(qd, dtype=float)

    def _command(self, now: float) -> tuple[np.ndarray, np.ndarray]:
        """The direct command, or the controller's at ``now`` (recording a finished motion)."""
        if self._direct is not None:
            return self._direct
        sample = self.controller.step(now)
        if sample.finished is not None:
            self._record(sample.finished)
        return sample.positions, sample.velocities

    # ------------------------------------------------------------------ commands
    def send_trajectory(self, plan: JointTrajectoryPlan) -> Verdict:
        """Give ``plan`` to the controller now; it starts from the measured joint state."""
        verdict = self.controller.receive(plan, self.time, measured=self.measured()[0])
        if verdict.accepted:
            self._direct = None
        return verdict

    def stop(self) -> bool:
        """The JTC's stop: hold the measured state; True if a motion was running."""
        self._direct = None
        return self.controller.stop(self.time, measured=self.measured()[0])

    def command(self, positions: Sequence[float], velocities: Sequence[float] | None = None
                ) -> None:
        """Set the servo's target directly (a scripted teacher), ending any trajectory."""
        q = np.asarray(positions, dtype=float)
        qd = np.zeros(len(ARM_JOINTS)) if velocities is None else np.asarray(velocities, float)
        if q.shape != (len(ARM_JOINTS),) or qd.shape != q.shape or not np.all(np.isfinite(q)):
            raise ValueError(f"command needs {len(ARM_JOINTS)} finite positions (and velocities)")
        self.controller.stop(self.time, measured=q)
        self._direct = (q, qd)

    def command_gripper(self, knuckle: float) -> str:
        """Move the gripper towards ``knuckle`` (rad); the refusal reason, '' when accepted."""
        return self.gripper.command(knuckle, self.time)

    # ------------------------------------------------------------------ stepping
    def step(self, duration: float | None = None) -> None:
        """Advance by ``duration`` s (one physics step if None), the servos following the
        controller's command at every step.
        """
        mujoco, model, data = self._mujoco, self.model, self.data
        steps = 1 if duration is None else max(int(round(duration / model.opt.timestep)), 0)
        for _ in range(steps):
            now = self.epoch + float(data.time)
            q, qd = self._command(now)
            data.ctrl[self._pos_act] = q
            data.ctrl[self._vel_act] = qd
            data.ctrl[self._finger_act] = knuckle_to_closure(self.gripper.step(now))
            mujoco.mj_step(model, data)

    def _record(self, done: Finished) -> None:
        q = self.measured()[0]
        error = float(np.max(np.abs(self.limits.wrapped_delta(done.target, q))))
        self.finished.append(replace(done, final=q, error=error))

    # ------------------------------------------------------------------ sensing
    def contacts(self) -> tuple[Contact, ...]:
        """Every active contact: the two geoms' names and the normal force (N)."""
        return active_contacts(self.model, self.data)

    def task_states(self) -> dict[str, TaskState]:
        """What each task reports now, by its fragment's name."""
        return {t.fragment.name: t.state(self.model, self.data) for t in self.tasks}

    @property
    def cameras(self) -> tuple[str, ...]:
        """The cameras that can be rendered."""
        return tuple(self.intrinsics)

    def camera_at(self, name: str) -> PinholeCamera:
        """Camera ``name`` at its current pose (optical frame in ``base_link``)."""
        if name not in self.intrinsics:
            raise ValueError(f"no camera {name!r}; the world has {list(self.intrinsics)}")
        cam = self.model.camera(name).id
        T = np.eye(4)
        T[:3, :3] = self.data.cam_xmat[cam].reshape(3, 3) @ OPTICAL_TO_MJ
        T[:3, 3] = self.data.cam_xpos[cam]
        return self.intrinsics[name].at(T)

    def render(self, name: str, noise: DepthNoise | None = None, *,
               lock: AbstractContextManager | None = None) -> RgbdFrame:
        """Colour and depth of camera ``name`` now (MuJoCo's offscreen renderer).

        With ``noise``, the depth gets the active-stereo noise model of
        :mod:`tref6_ros.sim.scenes.noise` (incidence from the depth map) and the colour its
        sensor noise, drawn from the world's generator. ``lock`` (held by whoever steps the
        world in another thread) is held only while the scene is read, not while it is drawn.
        """
        with lock or nullcontext():
            camera = self.camera_at(name)
            renderer = self._renderer(camera.width, camera.height)
            renderer.update_scene(self.data, camera=name)
            now = self.time
        rgb = renderer.render().copy()
        renderer.enable_depth_rendering()
        depth = renderer.render().astype(np.float32)
        renderer.disable_depth_rendering()
        depth = np.where((depth > 0) & (depth < 0.999 * ZFAR), depth, np.nan).astype(np.float32)
        frame = RgbdFrame(rgb, depth, camera, now)
        return frame if noise is None else noisy_frame(frame, noise, self._rng)

    def _renderer(self, width: int, height: int) -> Any:
        key = (width, height)
        if key not in self._renderers:
            vis = self.model.vis
            vis.global_.offwidth = max(vis.global_.offwidth, width)
            vis.global_.offheight = max(vis.global_.offheight, height)
            self.model.stat.extent = 1.0  # near and far planes in metres
            vis.map.znear, vis.map.zfar, vis.map.shadowclip = ZNEAR, ZFAR, 2.0
            vis.quality.shadowsize, vis.quality.offsamples = 2048, 0
            vis.headlight.active = 0
            self._renderers[key] = self._mujoco.Renderer(self.model, height, width)
        return self._renderers[key]

    def close(self) -> None:
        """Free the renderers' GL contexts (idempotent)."""
        for renderer in self._renderers.values():
            renderer.close()
        self._renderers.clear()

    def __enter__(self) -> PhysicsWorld:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
