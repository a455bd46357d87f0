"""``tref6-demo --world mujoco``: the physical arm's part of a run, its judge and its video.

With ``--world mujoco`` the stand-in arm is mujoco_sim_node (run under arm_sim_node's name,
so every stage talks to it as to the kinematic one) with the new scene's task objects
(``task``, the new-scene bag's variation and seed). After the run, :func:`physics_section`
judges the execution by physics (:func:`tref6_ros.sim.physics.judges.judge` on the hinge
angle and the contacts the evaluation topics carried) and :func:`write_video` renders it
from the fixed camera again from the recorded ``/joint_states`` and hinge angles
(``demo.gif``).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from tref6_ros.system.stages import DemoRun

__all__ = ["CONTACTS", "OBJECT_STATES", "WORLDS", "arm_module", "arm_parameters", "physics_section",
           "write_video"]

WORLDS = ("kinematic", "mujoco")
OBJECT_STATES = "/tref6/sim/object_states"
CONTACTS = "/tref6/sim/contacts"
#: Largest start-state gap (rad) the physical arm may show: its encoders' noise (1e-4 rad).
PHYSICAL_START_GAP = 2e-3


def arm_module(world: str) -> str:
    """The node module that stands in for the arm in ``world``."""
    return "mujoco_sim_node" if world == "mujoco" else "arm_sim_node"


def arm_parameters(world: str, scene_json: dict) -> dict[str, Any]:
    """The stand-in arm's parameters beyond the start state: the physical world's task
    objects of the new scene (its images come from the bag: no camera rendered).
    """
    if world != "mujoco":
        return {}
    bag = scene_json["bag"]
    return {"task": bag["task"], "variation": bag["variation"], "seed": int(bag["seed"]),
            "render": False, "wrist_camera_ns": "", "fixed_camera_ns": ""}


def _task(run: DemoRun) -> Any:
    from tref6_ros.sim.physics.tasks import make_task

    bag = run.scene_json["bag"]
    return make_task(bag["task"], bag["variation"], int(bag["seed"]))


def _object_states(run: DemoRun) -> list:
    """The evaluation topics' task joints and contacts since the trajectory arrived, as
    TaskStates (a state's contacts are those published for the same simulated instant).
    """
    from msg_adapters.time import to_nanoseconds
    from tref6_ros.sim.physics.fragment import Contact, TaskState

    since = run.state.trajectory_arrival
    contacts = {}
    for _, msg in run.observer.decoded(CONTACTS, since):
        doc = json.loads(msg.data)
        contacts[int(round(float(doc["time"]) * 1e3))] = tuple(  # by the ms
            Contact(c["geom1"], c["geom2"], float(c["force"])) for c in doc["contacts"])
    states = []
    for _, msg in run.observer.decoded(OBJECT_STATES, since):
        stamp = to_nanoseconds(msg.header.stamp)
        states.append(TaskState((stamp - since) * 1e-9,
                                joints=dict(zip(msg.name, map(float, msg.position), strict=True)),
                                contacts=contacts.get(int(round(stamp * 1e-6)), ())))
    return states


def physics_section(run: DemoRun) -> dict:
    """The physics judge's verdict on the execution (e.g. the hinge angle reached)."""
    from tref6_ros.sim.physics.judges import judge

    states = _object_states(run)
    if not states:
        raise ValueError(f"no {OBJECT_STATES} message arrived during the execution")
    outcome = judge(_task(run).truth, states)
    return {"success": outcome.success, "reason": outcome.reason, "failure": outcome.failure,
            "measures": outcome.measures, "states": len(states),
            "with_contacts": sum(1 for s in states if s.contacts),
            "judged_on": f"{OBJECT_STATES} and {CONTACTS}"}


def write_video(run: DemoRun, path: Path, fps: float = 5.0) -> str:
    """Render the execution from the scene's fixed camera as a GIF at ``path``; a note."""
    from msg_adapters.joint_state import joint_states_to_arrays
    from tref6_ros.perception.mounting import fixed_camera
    from tref6_ros.sim.physics.playback import playback_frames, write_gif
    from tref6_ros.sim.physics.world import FIXED_CAMERA, PhysicsWorld

    since = run.state.trajectory_arrival
    series = joint_states_to_arrays([m for _, m in run.observer.decoded("/joint_states")])
    t = series.times - since * 1e-9
    keep = t >= -0.5
    states = _object_states(run)
    joints = {name: (np.array([s.time for s in states]), np.array([s.joints[name]
                                                                   for s in states]))
              for name in (states[0].joints if states else {})}
    knuckle = series.gripper[keep] if np.all(np.isfinite(series.gripper[keep])) else None
    with PhysicsWorld([_task(run)], fixed_camera=fixed_camera(), wrist_intrinsics=None,
                      initial_positions=series.positions[keep][0]) as world:
        frames = playback_frames(world, t[keep], series.positions[keep], camera=FIXED_CAMERA,
                                 knuckle=knuckle, joints=joints, fps=fps)
    write_gif(frames, path, fps)
    return f"{len(frames)} frames at {fps:g} fps from the fixed camera, rendered after the run"
