"""The Gen3 7-DoF with a two-finger gripper and its wrist camera, as an MJCF fragment.

The arm is compiled by MuJoCo from ``config/gen3_7dof.urdf`` (the file the IK uses), so the
kinematics are the URDF's: ``base_link`` at the world origin (REP 103), every link a body of
the same name (static frames kept: ``end_effector_link``, ``camera_color_frame``...). On top of
the URDF:

- **inertials**: Kinova's published link masses, centres of mass and full inertia tensors
  (kortex_description, GEN3 7-DoF URDF V12, bracelet with the vision module), not the URDF's
  uniform-cylinder approximations;
- **the joint servo**: per joint a position actuator (``kp``) and a velocity actuator
  (``kv``, fed the command's velocity), joint damping and rotor armature, gravity
  compensated through the actuators (Kinova's low-level controller compensates gravity)
  and clamped to the URDF's effort limits (39 N m joints 1-4, 9 N m joints 5-7);
- **a two-finger gripper standing in for the Robotiq 2F-85** on ``end_effector_link``, recessed
  so that its pads' centre is ``end_effector_link`` itself (:attr:`GripperSpec.mount`: the
  planner's tool point, ``config/robot.yaml``'s zero ``tool_offset``): two
  fingers on slide joints, 85 mm stroke, the knuckle's 0.0 (open) .. 0.8 rad (closed) mapped
  linearly to the fingers' opening (:func:`knuckle_to_closure`), rubber pads (condim 4, high
  friction), one position servo per finger with a force limit (``forcerange``);
- **the wrist camera**: a camera ``wrist_camera`` on ``camera_color_frame`` (Kinova's
  mounting, :mod:`tref6_ros.perception.mounting`) with the colour stream's intrinsics; depth
  is rendered from the same camera (registered depth).

Collision filter: the arm's and gripper's geoms (``contype`` 2, ``conaffinity`` 1) touch the
world and task objects (``contype``/``conaffinity`` 1, MuJoCo's default) but not each other:
self-collision is the planner's check (:mod:`tref6_ros.robot.collision`).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tref6_ros.perception.camera import KINOVA_WRIST_COLOR, Intrinsics
from tref6_ros.robot.execution import KNUCKLE_RANGE
from tref6_ros.robot.model import ARM_JOINTS
from tref6_ros.sim.physics.fragment import MjcfFragment
from tref6_ros.sim.scenes.mujoco_render import camera_xml

__all__ = [
    "ARM_GEOM_FILTER",
    "FINGER_JOINTS",
    "KINOVA_INERTIALS",
    "STROKE",
    "WRIST_CAMERA",
    "ArmServo",
    "GripperSpec",
    "closure_to_knuckle",
    "gen3_fragment",
    "knuckle_to_closure",
]

#: Name of the wrist camera in the model.
WRIST_CAMERA = "wrist_camera"
#: The fingers' slide joints (0 open .. STROKE / 2 closed, each).
FINGER_JOINTS = ("gripper_left_finger_joint", "gripper_right_finger_joint")
#: Opening between the pads when open (m), the 2F-85's stroke.
STROKE = 0.085
#: contype / conaffinity of the arm's geoms: they touch the world, not each other.
ARM_GEOM_FILTER = 'contype="2" conaffinity="1"'

#: Kinova's link inertials: mass (kg), centre of mass (m, link frame) and inertia about it
#: (kg m^2: ixx, iyy, izz, ixy, ixz, iyz), from kortex_description's GEN3 7-DoF URDF (V12).
KINOVA_INERTIALS = {
    "base_link": (1.697, (-0.000648, -0.000166, 0.084487),
                  (0.004622, 0.004495, 0.002079, 9e-6, 6e-5, 9e-6)),
    "shoulder_link": (1.3773, (-2.3e-5, -0.010364, -0.07336),
                      (0.00457, 0.004831, 0.001409, 1e-6, 2e-6, 0.000448)),
    "half_arm_1_link": (1.1636, (-4.4e-5, -0.09958, -0.013278),
                        (0.011088, 0.001072, 0.011255, 5e-6, 0.0, -0.000691)),
    "half_arm_2_link": (1.1636, (-4.4e-5, -0.006641, -0.117892),
                        (0.010932, 0.011127, 0.001043, 0.0, -7e-6, 0.000606)),
    "forearm_link": (0.9302, (-1.8e-5, -0.075478, -0.015006),
                     (0.008147, 0.000631, 0.008316, -1e-6, 0.0, -0.0005)),
    "spherical_wrist_1_link": (0.6781, (1e-6, -0.009432, -0.063883),
                               (0.001596, 0.001607, 0.000399, 0.0, 0.0, 0.000256)),
    "spherical_wrist_2_link": (0.6781, (1e-6, -0.045483, -0.00965),
                               (0.001641, 0.00041, 0.001641, 0.0, 0.0, -0.000278)),
    "bracelet_link": (0.5006, (-0.000281, -0.011402, -0.029798),
                      (0.000587, 0.000369, 0.000609, 3e-6, 3e-6, 0.000118)),
}


@dataclass(frozen=True)
class ArmServo:
    """The joint servo of the arm: gains, damping and armature per joint (joint_1..joint_7).

    ``kp`` (N m/rad) acts on the position error, ``kv`` (N m s/rad) on the velocity error
    (the command's velocity is fed forward), ``damping`` (N m s/rad) is the joint's viscous
    friction and ``armature`` (kg m^2) the reflected rotor inertia of the harmonic drives.
    Set by hand: ``kv`` near critical damping of ``kp`` with the armature and the links'
    inertia, ``kp`` as stiff as a 2 ms step integrates steadily. ``tref6-bench sim`` measures
    the tracking they give and sweeps the gains (bench/results/sim.md).
    """

    kp: tuple[float, ...] = (3000.0, 3000.0, 3000.0, 3000.0, 1000.0, 1000.0, 1000.0)
    kv: tuple[float, ...] = (100.0, 100.0, 100.0, 100.0, 30.0, 30.0, 30.0)
    damping: tuple[float, ...] = (0.5, 0.5, 0.5, 0.5, 0.2, 0.2, 0.2)
    armature: tuple[float, ...] = (0.2, 0.2, 0.2, 0.2, 0.05, 0.05, 0.05)

    def __post_init__(self) -> None:
        for name in ("kp", "kv", "damping", "armature"):
            values = np.asarray(getattr(self, name), dtype=float)
            if values.shape != (len(ARM_JOINTS),) or not np.all(np.isfinite(values)) \
                    or np.any(values < 0):
                raise ValueError(f"ArmServo.{name} needs {len(ARM_JOINTS)} finite values >= 0")


@dataclass(frozen=True)
class GripperSpec:
    """The stand-in 2F-85: force limit per finger (N), servo gain, pad friction, masses."""

    force: float = 100.0  # N per finger; the 2F-85 grips with 20-235 N
    kp: float = 4000.0  # N/m
    kv: float = 40.0  # N s/m
    friction: float = 1.5  # sliding friction of the pads (rubber on most things)
    base_mass: float = 0.725  # kg; with the fingers 0.925 kg, the 2F-85's mass
    finger_mass: float = 0.1  # kg
    palm: float = 0.075  # m, the gripper's base to the fingers' root along the tool axis
    finger_length: float = 0.065  # m
    #: m, end_effector_link to the gripper's base along the tool axis: recessed by the pads'
    #: depth (0.12 m), so the grasp centre is the pipeline's tool point (end_effector_link
    #: + config/robot.yaml's tool_offset, zero), where the planner puts the handle.
    mount: float = -0.12
    #: m the bracelet's collision cylinder stops short of the flange, the room a grasped
    #: object needs between the recessed pads (the gripper's base fills it on the real arm).
    bracelet_clearance: float = 0.025
    #: rad, the gripper's turn about the tool axis: pi/2 closes the fingers along
    #: end_effector_link's y, the project's tool convention (tool y is the closing
    #: direction, :func:`tref6_ros.sim.demos.tasks.tool_rotation`), which every skill carries.
    yaw: float = float(np.pi / 2)

    @property
    def pad_depth(self) -> float:
        """Distance (m) from the gripper's base to the pads' centre along the tool axis."""
        return self.palm + self.finger_length - 0.02

    @property
    def grasp_depth(self) -> float:
        """Distance (m) from ``end_effector_link`` to the pads' centre along the tool axis."""
        return self.mount + self.pad_depth


def knuckle_to_closure(knuckle: float | np.ndarray) -> float | np.ndarray:
    """Each finger's travel (m, 0 open .. STROKE / 2 closed) at a knuckle position (rad)."""
    return np.asarray(knuckle, dtype=float) / KNUCKLE_RANGE[1] * (STROKE / 2.0)


def closure_to_knuckle(closure: float | np.ndarray) -> float | np.ndarray:
    """The knuckle position (rad) of a finger travel (m); inverse of :func:`knuckle_to_closure`."""
    return np.asarray(closure, dtype=float) / (STROKE / 2.0) * KNUCKLE_RANGE[1]


def mjcf_numbers(values) -> str:
    return " ".join(f"{float(v):.9g}" for v in np.ravel(values))


def _compiled_urdf(urdf: Path) -> ET.Element:
    """MuJoCo's MJCF of the URDF, static links kept as bodies, visuals dropped."""
    import mujoco

    text = urdf.read_text()
    head = text.find(">", text.find("<robot")) + 1
    text = (text[:head] + '<mujoco><compiler fusestatic="false" discardvisual="true"/></mujoco>'
            + text[head:])
    try:
        spec = mujoco.MjSpec.from_string(text)
        spec.compile()
    except ValueError as err:
        raise ValueError(f"{urdf}: MuJoCo could not compile the URDF: {err}") from err
    return ET.fromstring(spec.to_xml())


def _finger(side: str, sign: float, spec: GripperSpec) -> str:
    """One finger: a body on a slide joint closing along -sign*x, a link and a pad.

    The fingers move along the gripper base's x: end_effector_link's y at the default
    :attr:`GripperSpec.yaw` (the tool convention's closing direction).
    """
    half = STROKE / 2.0
    length = spec.finger_length
    joint = f"gripper_{side}_finger_joint"
    return (
        f'<body name="gripper_{side}_finger" pos="{sign * half:.6g} 0 {spec.palm:.6g}">'
        f'<inertial pos="{sign * 0.008:.6g} 0 {length / 2:.6g}" mass="{spec.finger_mass:.6g}" '
        f'diaginertia="4e-5 4e-5 1e-5"/>'
        f'<joint name="{joint}" type="slide" axis="{-sign:.6g} 0 0" range="0 {half:.6g}" '
        f'damping="2" armature="0.01" actuatorfrcrange="{-spec.force:.6g} {spec.force:.6g}"/>'
        f'<geom name="gripper_{side}_finger_link" type="box" size="0.006 0.011 {length / 2:.6g}" '
        f'pos="{sign * 0.011:.6g} 0 {length / 2:.6g}" rgba="0.15 0.15 0.15 1" '
        f'{ARM_GEOM_FILTER}/>'
        f'<geom name="gripper_{side}_pad" type="box" size="0.003 0.011 0.02" '
        f'pos="{sign * 0.003:.6g} 0 {length - 0.02:.6g}" condim="4" '
        f'friction="{spec.friction:.6g} 0.02 0.0005" '
        'solref="0.004 1" solimp="0.99 0.999 0.001" solmix="100" '
        f'rgba="0.05 0.05 0.05 1" {ARM_GEOM_FILTER}/>'
        "</body>"
    )


def _gripper(spec: GripperSpec) -> ET.Element:
    base = (
        f'<body name="gripper_base" pos="0 0 {spec.mount:.6g}" '
        f'quat="{np.cos(spec.yaw / 2):.9g} 0 0 {np.sin(spec.yaw / 2):.9g}" gravcomp="1">'
        f'<inertial pos="0 0 {spec.palm / 2:.6g}" mass="{spec.base_mass:.6g}" '
        'diaginertia="0.0012 0.0010 0.0006"/>'
        f'<geom name="gripper_base_collision" type="cylinder" size="0.038 {spec.palm / 2:.6g}" '
        f'pos="0 0 {spec.palm / 2:.6g}" rgba="0.15 0.15 0.15 1" {ARM_GEOM_FILTER}/>'
        f'<geom name="gripper_palm" type="box" size="0.055 0.018 0.01" '
        f'pos="0 0 {spec.palm - 0.01:.6g}" rgba="0.2 0.2 0.2 1" {ARM_GEOM_FILTER}/>'
        + _finger("left", 1.0, spec).replace("<body ", '<body gravcomp="1" ', 1)
        + _finger("right", -1.0, spec).replace("<body ", '<body gravcomp="1" ', 1)
        + "</body>"
    )
    return ET.fromstring(base)


def _servo_actuators(servo: ArmServo, spec: GripperSpec) -> str:
    lines = []
    for j, joint in enumerate(ARM_JOINTS):
        lines.append(f'<position name="{joint}_position" joint="{joint}" '
                     f'kp="{servo.kp[j]:.6g}" ctrlrange="-1e3 1e3"/>')
        lines.append(f'<velocity name="{joint}_velocity" joint="{joint}" kv="{servo.kv[j]:.6g}" '
                     'ctrlrange="-1e3 1e3"/>')
    for joint in FINGER_JOINTS:
        lines.append(f'<position name="{joint}_position" joint="{joint}" kp="{spec.kp:.6g}" '
                     f'kv="{spec.kv:.6g}" ctrlrange="0 {STROKE / 2:.6g}" '
                     f'forcerange="{-spec.force:.6g} {spec.force:.6g}"/>')
    return "\n".join(lines)


def _trim_bracelet(bracelet: ET.Element, clearance: float) -> None:
    """Shorten the bracelet's collision cylinder by ``clearance`` at its flange end (its
    -z end, where ``end_effector_link`` is), keeping its other end.
    """
    for geom in bracelet.findall("geom"):
        if geom.get("type") != "cylinder" or clearance <= 0:
            continue
        radius, half = (float(v) for v in geom.get("size").split()[:2])
        x, y, z = (float(v) for v in (geom.get("pos") or "0 0 0").split())
        if clearance >= 2 * half:
            raise ValueError(f"bracelet_clearance {clearance} m exceeds the bracelet's length")
        geom.set("size", mjcf_numbers([radius, half - clearance / 2]))
        geom.set("pos", mjcf_numbers([x, y, z + clearance / 2]))


def gen3_fragment(
    urdf: str | Path | None = None,
    servo: ArmServo | None = None,
    gripper: GripperSpec | None = None,
    wrist_intrinsics: Intrinsics | None = KINOVA_WRIST_COLOR,
) -> MjcfFragment:
    """The Gen3 with its gripper and wrist camera as an :class:`MjcfFragment` named ``gen3``.

    Parameters
    ----------
    urdf
        The arm's URDF; ``config/robot.yaml``'s (``config/gen3_7dof.urdf``) by default.
    servo, gripper
        The joint servo and the gripper (defaults of :class:`ArmServo`, :class:`GripperSpec`).
    wrist_intrinsics
        The wrist camera's calibration; ``None`` for no wrist camera.

    Actuators, in order: per arm joint ``<joint>_position`` then ``<joint>_velocity``, then
    the two fingers' ``<finger joint>_position`` (targets in m of travel).
    """
    from tref6_ros.robot.config import load_robot_config

    servo = servo or ArmServo()
    gripper = gripper or GripperSpec()
    path = Path(urdf) if urdf is not None else load_robot_config().urdf
    root = _compiled_urdf(path)
    bodies = {b.get("name"): b for b in root.iter("body")}
    missing = [name for name in (*KINOVA_INERTIALS, "end_effector_link", "camera_color_frame")
               if name not in bodies]
    if missing:
        raise ValueError(f"{path}: the Gen3 model lacks the links {missing}")
    for name, (mass, com, inertia) in KINOVA_INERTIALS.items():
        body = bodies[name]
        for old in body.findall("inertial"):
            body.remove(old)
        body.insert(0, ET.Element("inertial", pos=mjcf_numbers(com), mass=f"{mass:.9g}",
                                  fullinertia=mjcf_numbers(inertia)))
        if name != "base_link":
            body.set("gravcomp", "1")
        for k, geom in enumerate(body.findall("geom")):
            geom.set("name", f"{name}_collision" + (f"_{k}" if k else ""))
            geom.set("contype", "2")
            geom.set("conaffinity", "1")
            geom.set("rgba", "0.75 0.75 0.75 1")
    for j, joint in enumerate(ARM_JOINTS):
        element = next(e for e in root.iter("joint") if e.get("name") == joint)
        element.set("damping", f"{servo.damping[j]:.9g}")
        element.set("armature", f"{servo.armature[j]:.9g}")
        element.set("actuatorgravcomp", "true")
    _trim_bracelet(bodies["bracelet_link"], gripper.bracelet_clearance)
    bodies["end_effector_link"].append(_gripper(gripper))
    if wrist_intrinsics is not None:
        camera = wrist_intrinsics.at(np.eye(4), "camera_color_frame")
        bodies["camera_color_frame"].append(ET.fromstring(camera_xml(camera, WRIST_CAMERA)))
    worldbody = root.find("worldbody")
    inner = "\n".join(ET.tostring(child, encoding="unicode") for child in worldbody)
    return MjcfFragment("gen3", worldbody=inner, actuator=_servo_actuators(servo, gripper))
