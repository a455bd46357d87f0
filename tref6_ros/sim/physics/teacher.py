"""A scripted teacher who moves the physical Gen3 by hand: a demonstration made by physics.

The human path is :func:`tref6_ros.sim.demos.make_demo`'s (minimum-jerk reach, the task's
arc or loops, the seeded signal-dependent tremor), built from the same scene truth as the
task objects of :func:`tref6_ros.sim.physics.tasks.make_task`. The teacher does not replay
its joint solution: it pulls the gripper's grasp centre along the path with a Cartesian
spring, turned into joint targets through the arm's Jacobian (pinocchio, the IK's model;
damped least squares, the redundancy held near the start posture), and the servos, the
gripper and the task objects answer with their physics: the fingers stop on the handle,
the door resists with its damping and friction and the hand follows what the hinge allows.
The gripper closes where the human path's gripper signal rises, opens where it falls, and
the teacher lets go at the end (a ``let_go`` phase). On a surface (wiping) the hand presses
the held tool ``PRESS_DEPTH`` into it, as a person leans on a brush.

What is recorded is what the arm's encoders report (:meth:`PhysicsWorld.joint_state`, the
knuckle from the fingers' travel) at the demonstration's rate, the fixed camera's RGB-D at
the start, and the task objects' states: a :class:`PhysicalDemo`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

from tref6_ros.perception.mounting import transform_from_xyz_rpy
from tref6_ros.robot import TOOL_FRAME, Gen3
from tref6_ros.sim.demos import DemoRecording, make_demo, wrap_joints
from tref6_ros.sim.physics.fragment import TaskState
from tref6_ros.sim.physics.gen3 import GripperSpec
from tref6_ros.sim.scenes.noise import DepthNoise
from tref6_ros.skill.reach import minimum_jerk

__all__ = ["PhysicalDemo", "Teacher", "physical_demo", "teach"]

#: sim.demos' tool frames close the fingers along their y; the physical gripper closes along
#: its base's x, turned by ``GripperSpec.yaw`` about the tool axis: the grasp orientation is
#: the demo's turned by the difference (none at the default yaw of pi/2).
FINGER_TURN = Rotation.from_euler("z", np.pi / 2 - GripperSpec().yaw)
#: Depth (m, from end_effector_link along the tool axis) the handle or object is held at:
#: 15 mm short of the pads' centre (``GripperSpec.grasp_depth``), so the 12 mm handle bar
#: lies between the pads.
HOLD_DEPTH = GripperSpec().grasp_depth - 0.015
#: The wiping brush (38 mm tall, felt included) is held by its top 20 mm, at the pads'
#: centre, so that its felt stands 18 mm past the fingers' ends and they stay clear of the
#: board.
HOLD_DEPTHS = {"wiping": GripperSpec().grasp_depth}
#: Time (s) the teacher holds still after opening the gripper at the end.
RELEASE_S = 0.8
#: How far (m) the hand aims below a wiped surface while it presses and wipes: the felt's
#: spring (config/task_physics.yaml) and the servos turn it into the contact force.
PRESS_DEPTH = 0.005


@dataclass
class Teacher:
    """The Cartesian spring: gains and the Jacobian's damping.

    ``stiffness`` (1/s) scales the pose error into a velocity added to the path's own;
    ``damping`` regularises the Jacobian's inverse near singularities; ``posture`` (1/s) pulls
    the redundant joint motion towards the start posture.
    """

    model: Gen3 = field(default_factory=lambda: Gen3(tool_offset=hold_offset()))
    stiffness: float = 5.0
    damping: float = 1e-4
    posture: float = 0.05

    def command(self, q: np.ndarray, target: np.ndarray, velocity: np.ndarray,
                rest: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Joint targets (positions, velocities) pulling the hold point towards ``target``
        (4x4 in base_link) moving at ``velocity`` (linear, angular; 6,), from the measured ``q``.
        """
        T = self.model.fk(q, TOOL_FRAME)
        error = np.concatenate([target[:3, 3] - T[:3, 3], Rotation.from_matrix(
            target[:3, :3] @ T[:3, :3].T).as_rotvec()])
        J = self.model.jacobian(q, TOOL_FRAME, local=False)
        J_inv = J.T @ np.linalg.inv(J @ J.T + self.damping * np.eye(6))
        null = np.eye(J.shape[1]) - J_inv @ J
        qd = J_inv @ (velocity + self.stiffness * error)
        return q + J_inv @ error + null @ (self.posture * (rest - q)), qd


def hold_offset(depth: float = HOLD_DEPTH) -> np.ndarray:
    """The hold point in end_effector_link: ``depth`` (m) along the tool axis."""
    return transform_from_xyz_rpy((0.0, 0.0, depth), (0.0, 0.0, 0.0))


@dataclass(frozen=True, eq=False)
class PhysicalDemo:
    """A demonstration made in the physical world.

    Attributes
    ----------
    plan
        The human path the teacher followed (:func:`make_demo`'s recording).
    times
        (T,) s from the start, at the plan's rate.
    joint_names
        ``joint_1`` ... ``joint_7`` then the gripper's knuckle joint.
    positions, velocities
        (T, 8) as ``/joint_states`` carries them: the encoders' arm joints (continuous ones
        wrapped to [-pi, pi)) and the knuckle (rad, from the fingers' measured travel).
    states
        The task objects' state at every sample (e.g. the hinge angle).
    frames
        RGB-D frames of the fixed camera while the arm is still at the start, with their times.
    phases
        The plan's phases (sample slices) and ``let_go``.
    """

    plan: DemoRecording
    times: np.ndarray
    joint_names: tuple[str, ...]
    positions: np.ndarray
    velocities: np.ndarray
    states: list[TaskState]
    frames: list
    phases: dict[str, slice]

    def joint(self, name: str) -> np.ndarray:
        """(T,) a task joint's position over the demonstration (e.g. ``door_hinge``, rad)."""
        return np.array([s.joints[name] for s in self.states])


def _targets(plan: DemoRecording, start: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Hold-point poses (T, 4, 4) and velocities (T, 6) of the plan: its tool path with the
    gripper's turn, blended in over the reach from where the hold point starts (``start``).
    """
    n = plan.times.size
    rotations = Rotation.from_quat(plan.demonstration.quaternions) * FINGER_TURN
    reach = plan.phases["reach"]
    s = np.clip((np.arange(n) - reach.start) / max(reach.stop - 1 - reach.start, 1), 0.0, 1.0)
    blend = minimum_jerk(s)
    start_rot = Rotation.from_matrix(start[:3, :3])
    turn = (rotations * start_rot.inv()).as_rotvec()  # from the start orientation
    targets = np.tile(np.eye(4), (n, 1, 1))
    targets[:, :3, :3] = (Rotation.from_rotvec(turn * blend[:, None]) * start_rot).as_matrix()
    targets[:, :3, 3] = (1.0 - blend)[:, None] * start[:3, 3] + blend[:, None] * (
        plan.demonstration.positions)
    normal = plan.geometry.get("plane_normal")
    if normal is not None and "press" in plan.phases:
        press, lean = plan.phases["press"], np.zeros(n)
        lean[press] = minimum_jerk(np.linspace(0.0, 1.0, press.stop - press.start))
        lean[press.stop:] = 1.0
        for name in ("liftoff", "end"):
            if name in plan.phases:
                part = plan.phases[name]
                lean[part] = 1.0 - minimum_jerk(np.linspace(0.0, 1.0, part.stop - part.start))
                lean[part.stop:] = 0.0
                break
        targets[:, :3, 3] -= PRESS_DEPTH * lean[:, None] * np.asarray(normal, dtype=float)
    dt = np.gradient(plan.times)
    velocities = np.zeros((n, 6))
    velocities[:, :3] = np.gradient(targets[:, :3, 3], axis=0) / dt[:, None]
    rel = Rotation.from_matrix(targets[1:, :3, :3]) * Rotation.from_matrix(
        targets[:-1, :3, :3]).inv()
    velocities[:-1, 3:] = rel.as_rotvec() / dt[:-1, None]
    return targets, velocities


def teach(world, plan: DemoRecording, teacher: Teacher | None = None, *,
          camera_times: tuple[float, ...] = (0.0, 0.5), camera: str | None = "fixed_camera",
          noise: DepthNoise | None = None) -> PhysicalDemo:
    """Move ``world``'s arm through ``plan`` by hand, then let go; what the encoders saw.

    ``world`` is a :class:`~tref6_ros.sim.physics.world.PhysicsWorld` with the plan's task
    objects, its arm at ``plan``'s start state; ``camera`` (``None``: no images) is rendered
    at ``camera_times`` (s), which must fall in the plan's still ``rest`` phase, with the depth
    and colour ``noise`` if given.
    """
    teacher = teacher or Teacher()
    model = teacher.model
    q_rest = np.array(plan.start_joints, dtype=float)
    targets, velocities = _targets(plan, model.fk(world.measured()[0], TOOL_FRAME))
    g = plan.demonstration.gripper
    dt = float(np.median(np.diff(plan.times)))
    extra = int(round(RELEASE_S / dt))
    n = plan.times.size
    times = np.arange(n + extra) * dt
    rows, vels, states, frames = [], [], [], []
    pending = sorted(camera_times) if camera else []
    closed = False
    for k in range(n + extra):
        i = min(k, n - 1)
        want_closed = bool(g[i] > 0.5) and k < n
        if want_closed != closed:
            reason = world.command_gripper(0.8 if want_closed else 0.0)
            if reason:
                raise ValueError(f"the gripper refused the teacher's command: {reason}")
            closed = want_closed
        q, _ = world.measured()
        velocity = velocities[i] if k < n else np.zeros(6)
        world.command(*teacher.command(q, targets[i], velocity, q_rest))
        while pending and pending[0] <= times[k] + 1e-9:
            frames.append((pending.pop(0), world.render(camera, noise)))
        q_enc, qd_enc = world.joint_state()
        rows.append(np.append(wrap_joints(q_enc, model.continuous), world.knuckle(noisy=True)))
        vels.append(np.append(qd_enc, 0.0))
        states.append(_merged(world.task_states(), float(times[k])))
        world.step(dt)
    positions, velocities_out = np.array(rows), np.array(vels)
    velocities_out[:, -1] = np.gradient(positions[:, -1], times)
    phases = dict(plan.phases)
    phases["let_go"] = slice(n, n + extra)
    return PhysicalDemo(plan, times, (*model.joint_names, plan.gripper_joint), positions,
                        velocities_out, states, frames, phases)


def _merged(states: dict[str, TaskState], time: float) -> TaskState:
    """Every task's joints, poses, forces and contacts in one state."""
    merged = TaskState(time, contacts=tuple(c for s in states.values() for c in s.contacts))
    for state in states.values():
        merged.joints.update(state.joints)
        merged.poses.update(state.poses)
        merged.forces.update(state.forces)
    return merged


def physical_demo(task: str, variation: str = "demo", seed: int = 0, *,
                  camera: bool = True, noise: bool = True) -> PhysicalDemo:
    """The physical demonstration of one task variation: its world built, taught, closed.

    The human path is :func:`make_demo`'s for the fixed camera; the world has
    :func:`~tref6_ros.sim.physics.tasks.make_task`'s objects of the same variation and seed
    and the scene's fixed camera (``config/cameras.yaml``'s default, as the open3d scene's),
    its frames with ``config/scenes.yaml``'s sensor noise when ``noise``.
    """
    from tref6_ros.perception.mounting import fixed_camera
    from tref6_ros.sim.physics.tasks import make_task
    from tref6_ros.sim.physics.world import PhysicsWorld
    from tref6_ros.sim.scenes import noise_model

    plan = make_demo(task, variation, seed, camera="fixed")
    objects = make_task(task, variation, seed)
    with PhysicsWorld([objects], fixed_camera=fixed_camera() if camera else None,
                      initial_positions=plan.start_joints, encoder_noise=1e-4,
                      seed=seed) as world:
        teacher = Teacher(Gen3(tool_offset=hold_offset(HOLD_DEPTHS.get(task, HOLD_DEPTH))))
        return teach(world, plan, teacher, camera="fixed_camera" if camera else None,
                     noise=noise_model() if noise else None)
