"""Synthetic RGB-D scenes of the paper's three real-world tasks, rendered headless.

``make_scene(task, variation, seed=0, noise=True, camera="fixed")`` returns a
:class:`Scene`: ``.rgb`` (H, W, 3 uint8), ``.depth`` (H, W float32 metres, NaN = no
reading, aligned to the colour image), ``.camera`` (a ``PinholeCamera``) and ``.truth``
(influence point, normal, interaction point, constraint, descriptions, segmentation).
``list_variations(task)`` names the variations of the paper's tables; ``"demo"`` is each
task's demonstration scene. Layouts, colours and the noise model's parameters are in
``config/scenes.yaml``; the fixed camera in ``config/cameras.yaml``.

Scenes are deterministic given ``seed``: placement jitter and sensor noise draw from
separate generators seeded by it, so switching noise off does not move anything.
"""

from __future__ import annotations

import numpy as np

from tref6_ros.perception.camera import PinholeCamera
from tref6_ros.perception.mounting import T_EE_CAMERA_LINK, fixed_camera, look_at, wrist_camera
from tref6_ros.sim.scenes.layout import environment_parts, load_config, vec
from tref6_ros.sim.scenes.noise import DepthNoise, apply_depth_noise, apply_rgb_noise
from tref6_ros.sim.scenes.render import Lighting, render
from tref6_ros.sim.scenes.scene import Constraint, Scene, SceneTruth
from tref6_ros.sim.scenes.tasks import TASKS

#: Where the objects go: the variation's own places, or the demonstration's.
LAYOUTS = ("variation", "demo")

__all__ = [
    "LAYOUTS",
    "TASKS",
    "Constraint",
    "DepthNoise",
    "Scene",
    "SceneTruth",
    "list_variations",
    "make_scene",
    "noise_model",
    "wrist_observation_pose",
]


def _task_module(task: str):
    if task not in TASKS:
        raise ValueError(f"unknown task {task!r}; tasks: {sorted(TASKS)}")
    return TASKS[task]


def list_variations(task: str, include_demo: bool = False) -> list[str]:
    """Names of a task's variations (the paper's table rows), optionally with ``"demo"``."""
    names = _task_module(task).variations(load_config())
    return (["demo"] if include_demo else []) + names


def noise_model(overrides: dict | None = None) -> DepthNoise:
    """The depth-noise model of ``config/scenes.yaml``, with optional parameter overrides."""
    return DepthNoise.from_dict({**load_config().get("noise", {}), **(overrides or {})})


def wrist_observation_pose(task: str) -> np.ndarray:
    """The ``end_effector_link`` pose (4x4, ``base_link``) from which the wrist camera sees
    the task's work area (``wrist_views`` in ``config/scenes.yaml``; not checked by IK).
    """
    _task_module(task)
    view = load_config()["wrist_views"][task]
    T_cam = look_at(vec(view["eye"], 3, "eye"), vec(view["target"], 3, "target"))
    return T_cam @ np.linalg.inv(T_EE_CAMERA_LINK)


def _camera(task: str, camera: str | PinholeCamera, T_base_ee: np.ndarray | None):
    if T_base_ee is not None and not (isinstance(camera, str) and camera == "wrist"):
        raise ValueError("T_base_ee places the wrist camera: pass it with camera='wrist'")
    if isinstance(camera, PinholeCamera):
        return camera, None
    if camera == "fixed":
        return fixed_camera(), None
    if camera == "wrist":
        T = wrist_observation_pose(task) if T_base_ee is None else np.asarray(T_base_ee, float)
        return wrist_camera(T), T
    raise ValueError(f"camera must be 'fixed', 'wrist' or a PinholeCamera, got {camera!r}")


def make_scene(
    task: str,
    variation: str = "demo",
    seed: int = 0,
    noise: bool = True,
    camera: str | PinholeCamera = "fixed",
    *,
    T_base_ee: np.ndarray | None = None,
    resolution: tuple[int, int] | None = None,
    layout: str = "variation",
    jitter: float = 0.0,
    noise_params: dict | None = None,
    cfg: dict | None = None,
    **options: object,
) -> Scene:
    """Render one variation of a task as an RGB-D frame with its ground truth.

    Parameters
    ----------
    task
        ``"peg"``, ``"door"`` or ``"wiping"``.
    variation
        One of :func:`list_variations` or ``"demo"``.
    seed
        Seeds the placement jitter and the sensor noise.
    noise
        Apply the depth- and colour-noise model; ``False`` gives exact depth.
    camera
        ``"fixed"`` (``config/cameras.yaml``'s default), ``"wrist"`` (the Kinova wrist
        camera at ``T_base_ee``, by default :func:`wrist_observation_pose`), or any
        ``PinholeCamera``.
    T_base_ee
        Arm pose for the wrist camera (4x4 ``end_effector_link`` in ``base_link``).
    resolution
        ``(width, height)`` to render at instead of the camera's own (intrinsics scaled).
    layout
        ``"variation"``, or ``"demo"`` to put the objects at the demonstration's places
        (the paper's privileged baseline setup).
    jitter
        Uniform placement noise (m) on the objects' places.
    noise_params
        Overrides of the noise model's parameters.
    cfg
        The scenes configuration; ``config/scenes.yaml`` when None (a randomised variant's,
        :mod:`tref6_ros.sim.physics.tasks.family`, names its variation in its own).
    **options
        Task-specific: ``distractors`` (peg: also place the other rods), ``door_angle``
        (door: opening angle, rad).
    """
    module = _task_module(task)
    unknown = set(options) - set(module.OPTIONS)
    if unknown:
        raise ValueError(
            f"options {sorted(unknown)} do not apply to {task!r}; it takes {module.OPTIONS}"
        )
    if layout not in LAYOUTS:
        raise ValueError(f"layout must be one of {LAYOUTS}, got {layout!r}")
    if not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    cfg = load_config() if cfg is None else cfg
    layout_rng = np.random.default_rng([int(seed), 0])
    noise_rng = np.random.default_rng([int(seed), 1])

    parts, truth = module.build(cfg, variation, layout_rng, layout=layout, jitter=jitter, **options)
    parts = environment_parts(cfg) + parts
    cam, T_ee = _camera(task, camera, T_base_ee)
    if resolution is not None:
        cam = cam.resized(*resolution)

    r = cfg.get("render", {})
    lighting = Lighting(
        direction=tuple(
            vec(r.get("light_direction", Lighting.direction), 3, "render.light_direction")
        ),
        ambient=float(r.get("ambient", Lighting.ambient)),
        diffuse=float(r.get("diffuse", Lighting.diffuse)),
    )
    result = render(parts, cam, lighting)
    rgb, depth = result.rgb, result.depth
    if noise:
        model = noise_model(noise_params)
        depth = apply_depth_noise(result.depth, result.cos_incidence, noise_rng, model)
        rgb = apply_rgb_noise(result.rgb, noise_rng, model.rgb_sigma)

    truth.ids = result.ids
    truth.labels = {i + 1: p.name for i, p in enumerate(parts)}
    return Scene(
        task=task,
        variation=variation,
        seed=int(seed),
        rgb=rgb,
        depth=depth,
        camera=cam,
        truth=truth,
        parts=parts,
        T_base_ee=T_ee,
        exact_depth=result.depth,
    )
