"""MuJoCo as a second renderer: a scene's solids as MJCF, rendered offscreen as RGB-D.

:func:`scene_mjcf` writes one MJCF model of :class:`~tref6_ros.sim.scenes.solids.Solid`
shapes (native box, cylinder, capsule and ellipsoid geoms) or of open3d-meshed parts (mesh
geoms, so the project's own scenes render too): one matte material per colour, a directional
light with the scene's direction and colour casting shadows, a shadowless one carrying the
ambient term, the headlight off, and a camera with the
:class:`~tref6_ros.perception.camera.PinholeCamera`'s intrinsics. MuJoCo's ``focalpixel``,
``principalpixel`` and ``resolution`` camera attributes give fx != fy and an off-centre
principal point exactly (no crop or resize). One sample per pixel (no multisampling), as the
raycaster casts one ray per pixel; shadow maps of 2048 px over 2 m. Lens distortion is not
modelled: a camera with distortion is refused. :class:`MujocoRenderer` renders colour, depth
(MuJoCo's depth buffer linearised to optical-frame z in metres by ``mujoco.Renderer``) and
geom ids; close it (or use it as a context manager).

CPU rendering: without a display or a GPU, ``MUJOCO_GL`` is set to ``osmesa`` (Debian's
``libosmesa6``) before MuJoCo is imported; ``egl`` where a GPU render node exists; an
explicit ``MUJOCO_GL`` is kept.
"""

from __future__ import annotations

from xml.sax.saxutils import quoteattr

import numpy as np
from scipy.spatial.transform import Rotation

from tref6_ros.perception.camera import PinholeCamera
from tref6_ros.sim.physics.gl import gl_backend
from tref6_ros.sim.scenes.primitives import Part
from tref6_ros.sim.scenes.render import Lighting, RenderResult
from tref6_ros.sim.scenes.solids import Solid

__all__ = ["MujocoRenderer", "camera_xml", "cos_incidence", "gl_backend", "lights_xml",
           "render_mujoco", "scene_mjcf"]

#: Near and far clipping planes (m); the model's extent is 1 m so these are absolute.
ZNEAR, ZFAR = 0.02, 30.0
#: MuJoCo geom sizes are half sizes (radius kept).
_HALF = {"box": (0.5, 0.5, 0.5), "cylinder": (1.0, 0.5), "capsule": (1.0, 0.5),
         "ellipsoid": (1.0, 1.0, 1.0)}
#: Optical frame (z forward, y down) -> MuJoCo camera frame (looks along -z, y up).
OPTICAL_TO_MJ = np.diag([1.0, -1.0, -1.0])


def mjcf_numbers(values) -> str:
    """Numbers as an MJCF attribute value (9 significant digits, space separated)."""
    return " ".join(f"{float(v):.9g}" for v in np.ravel(values))


def mjcf_pose(T: np.ndarray) -> str:
    """A 4x4 pose as MJCF `pos` and `quat` (w, x, y, z: MuJoCo order) attributes."""
    q = Rotation.from_matrix(T[:3, :3]).as_quat()  # x, y, z, w
    return f'pos="{mjcf_numbers(T[:3, 3])}" quat="{mjcf_numbers([q[3], q[0], q[1], q[2]])}"'


def camera_xml(camera: PinholeCamera, name: str = "rgbd") -> str:
    """An MJCF ``<camera>`` with ``camera``'s intrinsics exactly, at its optical frame's pose.

    ``camera.T_base_camera`` is read as the pose in the enclosing body (``base_link`` for a
    camera in the worldbody, the mounting body for a camera on the arm). Ideal pinhole only.
    """
    if camera.has_distortion:
        raise ValueError("the MuJoCo renderer has no lens distortion: pass an ideal pinhole")
    T = np.eye(4)
    T[:3, :3] = camera.T_base_camera[:3, :3] @ OPTICAL_TO_MJ
    T[:3, 3] = camera.T_base_camera[:3, 3]
    w, h = camera.width, camera.height
    # MuJoCo's principal point is the image centre's offset from it (measured against the
    # raycaster: both axes negated); OpenCV pixel centres sit at integer coordinates, so
    # the centre is ((w - 1) / 2, (h - 1) / 2).
    offset = ((w - 1) / 2.0 - camera.cx, (h - 1) / 2.0 - camera.cy)
    sensor = (w * 1e-5, h * 1e-5)  # any sensor size: focal and principal scale with it
    return (
        f'<camera name={quoteattr(name)} {mjcf_pose(T)} resolution="{w} {h}" '
        f'sensorsize="{mjcf_numbers(sensor)}" '
        f'focalpixel="{mjcf_numbers([camera.fx, camera.fy])}" '
        f'principalpixel="{mjcf_numbers(offset)}"/>'
    )


def lights_xml(lighting: Lighting | None = None, *, shadows: bool = True) -> str:
    """The scene's two MJCF lights: the directional ``sun`` (``lighting``'s direction towards
    the light, diffuse weight times its colour, casting shadows if ``shadows``) and a
    shadowless ``sky`` carrying the ambient term; the defaults of :class:`Lighting` if None.
    """
    lighting = lighting or Lighting()
    colour = np.asarray(lighting.colour, dtype=float)
    towards = np.asarray(lighting.direction, dtype=float)
    towards = towards / np.linalg.norm(towards)
    return (
        f'<light name="sun" directional="true" pos="{mjcf_numbers(3.0 * towards)}" '
        f'dir="{mjcf_numbers(-towards)}" diffuse="{mjcf_numbers(lighting.diffuse * colour)}" '
        'ambient="0 0 0" specular="0 0 0" '
        f'castshadow="{"true" if shadows else "false"}"/>\n'
        # MuJoCo's shadows take a light's ambient term too: the ambient comes from a second,
        # shadowless light so that shadowed surfaces keep it, as in the raycaster.
        f'    <light name="sky" directional="true" pos="0 0 3" dir="0 0 -1" diffuse="0 0 0" '
        f'ambient="{mjcf_numbers(lighting.ambient * colour)}" specular="0 0 0" castshadow="false"/>'
    )


def scene_mjcf(
    solids: list[Solid | Part],
    camera: PinholeCamera | None = None,
    lighting: Lighting | None = None,
    *,
    shadows: bool = True,
    model_name: str = "tref6_scene",
) -> str:
    """MJCF text of a static scene of ``solids`` (geoms without collisions), lit and seen.

    Parameters
    ----------
    solids
        The shapes; geom ``i`` is ``solids[i]`` (named ``"<part>_<i>"``). A
        :class:`~tref6_ros.sim.scenes.primitives.Part` (an open3d mesh, e.g. of
        ``make_scene(...).parts``) becomes a mesh geom, so the project's own scenes render too.
    camera
        Adds a camera ``"rgbd"`` with its pose and intrinsics (ideal pinhole only).
    lighting
        One directional light: its direction (towards the light), diffuse and ambient
        weights times its colour; the defaults of :class:`Lighting` when ``None``.
    shadows
        Whether the light casts shadows (the raycaster has none).
    """
    if not solids:
        raise ValueError("scene_mjcf needs at least one solid")
    width = max(camera.width if camera else 640, 64)
    height = max(camera.height if camera else 480, 64)
    materials, geoms = [], []
    for i, s in enumerate(solids):
        materials.append(
            f'<material name="m{i}" rgba="{mjcf_numbers(s.albedo)} 1" specular="0" shininess="0" '
            'reflectance="0"/>'
        )
        name = quoteattr(f"{s.name}_{i}")
        if isinstance(s, Part):  # a triangle mesh already placed in base_link
            faces = " ".join(str(int(k)) for k in np.asarray(s.mesh.triangles).ravel())
            materials.append(
                f'<mesh name="mesh{i}" vertex="{mjcf_numbers(np.asarray(s.mesh.vertices))}" '
                f'face="{faces}" inertia="shell"/>'
            )
            geoms.append(f'<geom name={name} type="mesh" mesh="mesh{i}" material="m{i}"/>')
            continue
        size = np.asarray(s.size) * np.asarray(_HALF[s.kind])
        geoms.append(
            f'<geom name={name} type="{s.kind}" size="{mjcf_numbers(size)}" '
            f'{mjcf_pose(s.T)} material="m{i}"/>'
        )
    light = lights_xml(lighting, shadows=shadows)
    return "\n".join(
        [
            f'<mujoco model="{model_name}">',
            "  <statistic extent=\"1\" center=\"0 0 0\"/>",
            "  <visual>",
            f'    <global offwidth="{width}" offheight="{height}"/>',
            f'    <map znear="{ZNEAR}" zfar="{ZFAR}" shadowclip="2"/>',
            '    <quality shadowsize="2048" offsamples="0"/>',
            '    <headlight active="0" ambient="0 0 0" diffuse="0 0 0" specular="0 0 0"/>',
            "  </visual>",
            '  <default><geom contype="0" conaffinity="0"/></default>',
            "  <asset>",
            *("    " + m for m in materials),
            "  </asset>",
            "  <worldbody>",
            "    " + light,
            *("    " + g for g in geoms),
            *(["    " + camera_xml(camera)] if camera is not None else []),
            "  </worldbody>",
            "</mujoco>",
        ]
    )


def cos_incidence(depth: np.ndarray, camera: PinholeCamera) -> np.ndarray:
    """Cosine between the viewing ray and the surface normal estimated from the depth map."""
    h, w = depth.shape
    d = np.asarray(depth, dtype=np.float32)
    rx = ((np.arange(w, dtype=np.float32) - camera.cx) / camera.fx)[None, :]
    ry = ((np.arange(h, dtype=np.float32) - camera.cy) / camera.fy)[:, None]
    # the 3-D points x, y, z per pixel, one channel at a time (float32: 4x less work than
    # stacked float64 arrays, ample for a cosine)
    x, y = rx * d, ry * d
    (xv, xu), (yv, yu), (zv, zu) = (np.gradient(c) for c in (x, y, d))
    nx, ny, nz = yu * zv - zu * yv, zu * xv - xu * zv, xu * yv - yu * xv  # du x dv
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        norm = np.sqrt(nx * nx + ny * ny + nz * nz) * np.sqrt(rx * rx + ry * ry + 1.0)
        cos = np.abs(nx * rx + ny * ry + nz) / norm
    return np.where(np.isfinite(depth), np.nan_to_num(cos, nan=1.0), np.nan).astype(np.float32)


class MujocoRenderer:
    """An offscreen MuJoCo renderer of one static scene at one camera.

    Parameters
    ----------
    solids, camera, lighting, shadows
        As :func:`scene_mjcf`.

    The model is compiled once; :meth:`render` may be called repeatedly. Call
    :meth:`close` (or use ``with``): MuJoCo's GL context is freed there, not at exit.
    """

    def __init__(
        self,
        solids: list[Solid | Part],
        camera: PinholeCamera,
        lighting: Lighting | None = None,
        *,
        shadows: bool = True,
    ) -> None:
        gl_backend()
        import mujoco

        self._mujoco = mujoco
        self.camera = camera
        self.solids = list(solids)
        self.xml = scene_mjcf(self.solids, camera, lighting, shadows=shadows)
        try:
            self.model = mujoco.MjModel.from_xml_string(self.xml)
        except ValueError as err:
            raise ValueError(f"MuJoCo could not compile the scene: {err}") from err
        self.data = mujoco.MjData(self.model)
        mujoco.mj_forward(self.model, self.data)
        self._renderer = mujoco.Renderer(self.model, camera.height, camera.width)

    def render(self) -> RenderResult:
        """Colour, depth (optical z, m; NaN for nothing), ids (1 + solid index) and the
        incidence cosine (from the depth map's local normals).
        """
        if self._renderer is None:
            raise ValueError("this MujocoRenderer is closed")
        r = self._renderer
        r.update_scene(self.data, camera="rgbd")
        rgb = r.render().copy()
        r.enable_depth_rendering()
        r.update_scene(self.data, camera="rgbd")
        depth = r.render().astype(np.float32)
        r.disable_depth_rendering()
        r.enable_segmentation_rendering()
        r.update_scene(self.data, camera="rgbd")
        seg = r.render()
        r.disable_segmentation_rendering()
        geom = seg[..., 0].astype(np.int32)
        is_geom = seg[..., 1] == int(self._mujoco.mjtObj.mjOBJ_GEOM)
        ids = np.where(is_geom & (geom >= 0), geom + 1, 0).astype(np.int32)
        depth = np.where((depth > 0) & (depth < 0.999 * ZFAR) & (ids > 0), depth, np.nan)
        depth = depth.astype(np.float32)
        return RenderResult(
            rgb=rgb, depth=depth, ids=ids, cos_incidence=cos_incidence(depth, self.camera)
        )

    def close(self) -> None:
        """Free the GL context (idempotent)."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __enter__(self) -> MujocoRenderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def render_mujoco(
    solids: list[Solid | Part], camera: PinholeCamera, lighting: Lighting | None = None
) -> RenderResult:
    """Render ``solids`` once with MuJoCo (the renderer is closed before returning)."""
    with MujocoRenderer(solids, camera, lighting) as renderer:
        return renderer.render()
