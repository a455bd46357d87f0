"""MJCF fragments: the pieces of one MuJoCo model that each part of the physical world adds.

The physical world is one MJCF model composed from fragments: the Gen3 with its gripper and
cameras (:mod:`tref6_ros.sim.physics.gen3`), and one task's objects (a cabinet door on a hinge,
peg objects and rods, a tilted board and a sponge). Each part writes its own XML for the
sections it needs; :func:`compose` joins them, section by section, into one document, so that
no part has to know the others' names. Names must be unique across fragments: a task's names
start with its task (``door_``, ``peg_``, ``wiping_``), the arm's are the URDF's.

:class:`TaskState` is what a task reports of its objects at one instant (the evaluation
topics and the physics judges read it): joint positions such as the hinge angle, body poses,
sensed forces and the contacts of the task's geoms.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

__all__ = ["SECTIONS", "Contact", "MjcfFragment", "TaskState", "active_contacts", "compose"]

#: The MJCF sections a fragment may fill, in the order :func:`compose` writes them.
SECTIONS = ("default", "asset", "worldbody", "contact", "equality", "tendon", "actuator",
            "sensor")


@dataclass(frozen=True)
class MjcfFragment:
    """The XML one part of the world contributes to each MJCF section (inner XML, no tags).

    Parameters
    ----------
    name
        Who contributed it (for error messages).
    default, asset, worldbody, contact, equality, tendon, actuator, sensor
        Inner XML of that section, e.g. ``worldbody='<body name="door_cabinet">...</body>'``.
    """

    name: str
    default: str = ""
    asset: str = ""
    worldbody: str = ""
    contact: str = ""
    equality: str = ""
    tendon: str = ""
    actuator: str = ""
    sensor: str = ""


def compose(fragments: Sequence[MjcfFragment], *, model: str = "tref6_world",
            option: str = '<option timestep="0.002" integrator="implicitfast"/>',
            compiler: str = '<compiler angle="radian" autolimits="true"/>') -> str:
    """Join fragments into one MJCF document, each section holding every fragment's part.

    Parameters
    ----------
    fragments
        The parts of the world, in the order their XML should appear.
    model
        The model's name.
    option, compiler
        The ``<option>`` and ``<compiler>`` elements, written as given.

    Returns
    -------
    str
        The MJCF text, ready for ``mujoco.MjModel.from_xml_string``.

    Raises
    ------
    ValueError
        When two fragments share a name.
    """
    names = [f.name for f in fragments]
    if len(set(names)) != len(names):
        raise ValueError(f"fragment names must be unique, got {names}")
    parts = [f'<mujoco model="{model}">', compiler, option]
    for section in SECTIONS:
        body = "\n".join(getattr(f, section) for f in fragments if getattr(f, section))
        if body:
            parts.append(f"<{section}>\n{body}\n</{section}>")
    parts.append("</mujoco>")
    return "\n".join(parts)


@dataclass(frozen=True)
class Contact:
    """One contact between two geoms, with its normal force (N)."""

    geom1: str
    geom2: str
    force: float


def active_contacts(model, data, prefix: str = "") -> tuple[Contact, ...]:
    """The model's active contacts with their normal forces (N), those involving a geom whose
    name starts with ``prefix`` (every contact for ``""``); unnamed geoms read ``geom<id>``.
    """
    import mujoco

    force = np.zeros(6)
    found = []
    for i in range(data.ncon):
        names = [model.geom(int(g)).name or f"geom{int(g)}" for g in data.contact[i].geom]
        if prefix and not any(name.startswith(prefix) for name in names):
            continue
        mujoco.mj_contactForce(model, data, i, force)
        found.append(Contact(names[0], names[1], float(abs(force[0]))))
    return tuple(found)


@dataclass(frozen=True)
class TaskState:
    """What a task reports of its objects at one simulated instant (SI units, base_link).

    ``joints``: object joint positions (rad or m), e.g. ``{"door_hinge": 1.05}``;
    ``poses``: body poses as ``(position (3,), quaternion (x, y, z, w))``;
    ``forces``: sensed force vectors (N), e.g. the sponge's contact force;
    ``contacts``: the contacts that involve the task's geoms.
    """

    time: float
    joints: dict[str, float] = field(default_factory=dict)
    poses: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    forces: dict[str, np.ndarray] = field(default_factory=dict)
    contacts: tuple[Contact, ...] = ()
