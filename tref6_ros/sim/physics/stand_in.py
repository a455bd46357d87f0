"""The physical world behind the stand-in arm's interface (ROS-free).

``arm_sim_node`` drives a :class:`~tref6_ros.sim.arm.SimulatedController` and a
:class:`~tref6_ros.sim.gripper.SimulatedGripper`: ``receive`` / ``stop`` / ``step(now)`` and
``command`` / ``step`` / ``reached``. :class:`PhysicsArm` and :class:`PhysicsGripper` offer the
same calls on a :class:`~tref6_ros.sim.physics.world.PhysicsWorld`, so ``mujoco_sim_node``
serves the same topic and actions with the same code: ``step(now)`` advances the physics to
``now`` (the node's clock) and returns the *measured* state, with encoder noise.

When the physics falls more than ``max_lag`` behind the clock (slower than real time), the
world skips the rest: the time it dropped is counted in :attr:`PhysicsArm.dropped`. A node
that must not drop time runs the physics as the clock instead (``/clock``, ``use_sim_time``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tref6_ros.robot.trajectory import JointTrajectoryPlan
from tref6_ros.sim.arm import ArmSample, Verdict
from tref6_ros.sim.physics.gen3 import closure_to_knuckle
from tref6_ros.sim.physics.world import PhysicsWorld

__all__ = ["PhysicsArm", "PhysicsGripper"]


@dataclass
class PhysicsArm:
    """A :class:`PhysicsWorld`'s arm with :class:`~tref6_ros.sim.arm.SimulatedController`'s calls.

    ``world.epoch`` is set so that the world's clock starts at ``start`` (the node's time).
    """

    world: PhysicsWorld
    start: float = 0.0
    max_lag: float = 0.25  # s of physics one step may catch up; beyond that time is dropped
    dropped: float = 0.0  # s of clock time the physics skipped
    _reported: int = 0

    def __post_init__(self) -> None:
        self.world.epoch = float(self.start) - float(self.world.data.time)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The controller's joints, in the order of every array."""
        return self.world.controller.joint_names

    @property
    def limits(self):
        """The controller's joint limits."""
        return self.world.controller.limits

    @property
    def executing(self) -> bool:
        """True while a trajectory runs."""
        return self.world.controller.executing

    @property
    def acceptance(self) -> str:
        """The controller's acceptance rules."""
        return self.world.controller.acceptance

    @acceptance.setter
    def acceptance(self, value: str) -> None:
        self.world.controller.acceptance = value

    def advance(self, now: float) -> None:
        """Step the physics up to ``now`` (s, the world's clock), dropping what exceeds
        ``max_lag``.
        """
        behind = now - self.world.time
        if behind > self.max_lag:
            self.dropped += behind - self.max_lag
            self.world.epoch += behind - self.max_lag
            behind = self.max_lag
        if behind >= self.world.model.opt.timestep:
            self.world.step(behind)

    def align(self, now: float) -> None:
        """Set the world's clock to ``now`` without stepping (after a start-up, not a lag)."""
        self.world.epoch += now - self.world.time

    def receive(self, plan: JointTrajectoryPlan, now: float) -> Verdict:
        """Check and start ``plan`` at ``now``, from the measured state."""
        self.advance(now)
        return self.world.send_trajectory(plan)

    def stop(self, now: float) -> bool:
        """Hold the measured state; True if a motion was running."""
        self.advance(now)
        return self.world.stop()

    def step(self, now: float) -> ArmSample:
        """Advance to ``now``; the encoders' state, and a motion that finished since."""
        self.advance(now)
        q, qd = self.world.joint_state()
        finished = None
        if len(self.world.finished) > self._reported:
            finished = self.world.finished[self._reported]
            self._reported += 1
        return ArmSample(q, qd, self.executing, finished)


@dataclass
class PhysicsGripper:
    """The world's gripper with :class:`~tref6_ros.sim.gripper.SimulatedGripper`'s calls.

    ``reached`` is true once the command ramp is done and the fingers have stopped (at the
    target, or on a grasped object: the 2F-85's ``allow_stalling``).
    """

    world: PhysicsWorld
    settle: float = 1e-3  # rad/s of knuckle motion below which the fingers count as stopped

    @property
    def target(self) -> float:
        """The knuckle position commanded last (rad)."""
        return self.world.gripper.target

    def command(self, position: float, now: float) -> str:
        """Move towards ``position`` (rad); the refusal reason, '' when accepted."""
        return self.world.command_gripper(position)

    def set(self, position: float) -> None:
        """Command ``position`` at once (a parameter change): the fingers move there."""
        self.world.gripper.set(position)

    def stop(self, now: float) -> None:
        """Hold the fingers where they are."""
        self.world.gripper.set(self.world.knuckle())

    def step(self, now: float) -> float:
        """The knuckle position (rad) as its encoder reports it; :meth:`PhysicsArm.step`
        steps the world.
        """
        return self.world.knuckle(noisy=True)

    @property
    def reached(self) -> bool:
        """Whether the command ramp is done and the fingers have come to rest."""
        speed = float(np.max(np.abs(self.world.data.qvel[self.world.finger_dofs])))
        stopped = float(closure_to_knuckle(speed)) < self.settle
        return self.world.gripper.reached and stopped
