"""Pinhole camera model: intrinsics, the optical frame's pose in ``base_link``, and projection.

Conventions
-----------
- ``T_base_camera`` is the 4x4 pose of the camera's *optical* frame in ``base_link``
  (REP 103 optical suffix convention: z forward along the viewing direction, x right, y down).
- Pixel coordinates ``uv`` follow OpenCV and ``sensor_msgs/CameraInfo``: ``u`` is the column,
  ``v`` the row, and the centre of pixel ``depth[v, u]`` is at integer ``(u, v)``.
- "Depth" is the z coordinate in the optical frame (what depth images hold), not the range.
- Lens distortion (``plumb_bob`` with 5 coefficients, ``rational_polynomial`` with 8) is
  handled by OpenCV (``cv2.projectPoints`` / ``cv2.undistortPoints``).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import cv2
import numpy as np

__all__ = [
    "DISTORTION_MODELS",
    "KINOVA_WRIST_COLOR",
    "KINOVA_WRIST_DEPTH",
    "REALSENSE_D435",
    "Intrinsics",
    "PinholeCamera",
]

#: ``CameraInfo.distortion_model`` values this model handles, with their coefficient counts.
DISTORTION_MODELS: dict[str, tuple[int, ...]] = {
    "plumb_bob": (4, 5),
    "rational_polynomial": (8,),
}


def _as_matrix(K: np.ndarray | list[float]) -> np.ndarray:
    K = np.asarray(K, dtype=np.float64)
    if K.shape == (9,):
        K = K.reshape(3, 3)
    if K.shape != (3, 3):
        raise ValueError(f"K must be 3x3 (or 9 row-major values), got shape {K.shape}")
    if not np.all(np.isfinite(K)):
        raise ValueError("K contains non-finite values")
    if K[0, 0] <= 0 or K[1, 1] <= 0:
        raise ValueError(f"focal lengths must be positive, got fx={K[0, 0]}, fy={K[1, 1]}")
    if not np.allclose(K[2], (0.0, 0.0, 1.0)) or K[1, 0] != 0.0:
        raise ValueError(f"K is not an upper-triangular camera matrix with last row 0 0 1: {K}")
    return K


def _as_pose(T: np.ndarray) -> np.ndarray:
    T = np.asarray(T, dtype=np.float64)
    if T.shape != (4, 4):
        raise ValueError(f"T_base_camera must be a 4x4 matrix, got shape {T.shape}")
    if not np.all(np.isfinite(T)):
        raise ValueError("T_base_camera contains non-finite values")
    R = T[:3, :3]
    if not np.allclose(R.T @ R, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0:
        raise ValueError("T_base_camera's rotation block is not a proper rotation matrix")
    if not np.allclose(T[3], (0.0, 0.0, 0.0, 1.0)):
        raise ValueError("T_base_camera's last row must be 0 0 0 1")
    return T


def _as_distortion(D: np.ndarray | list[float] | None) -> np.ndarray | None:
    if D is None:
        return None
    D = np.asarray(D, dtype=np.float64).ravel()
    if D.size == 0 or not np.any(D):
        return None
    if D.size not in (4, 5, 8, 12, 14):
        raise ValueError(f"distortion must have 4, 5, 8, 12 or 14 coefficients, got {D.size}")
    if not np.all(np.isfinite(D)):
        raise ValueError("distortion coefficients contain non-finite values")
    return D


def _as_points(points: np.ndarray, name: str) -> np.ndarray:
    p = np.asarray(points, dtype=np.float64)
    if p.ndim == 1 and p.shape[0] == 3:
        p = p[None, :]
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"{name} must have shape (N, 3), got {np.shape(points)}")
    return p


@dataclass(frozen=True, eq=False)
class PinholeCamera:
    """A calibrated camera at a known pose in ``base_link``.

    Parameters
    ----------
    K
        3x3 camera matrix (or its 9 row-major values, as in ``CameraInfo.k``).
    width, height
        Image size in pixels.
    T_base_camera
        4x4 pose of the optical frame (z forward, x right, y down) in ``base_link``.
    D
        Distortion coefficients in OpenCV order (k1, k2, p1, p2[, k3[, k4, k5, k6]]);
        ``None`` or all zeros means an ideal pinhole.
    frame_id
        The optical frame's name, as stamped on the images.
    """

    K: np.ndarray
    width: int
    height: int
    T_base_camera: np.ndarray
    D: np.ndarray | None = None
    frame_id: str = "camera_color_frame"

    def __post_init__(self) -> None:
        object.__setattr__(self, "K", _as_matrix(self.K))
        object.__setattr__(self, "T_base_camera", _as_pose(self.T_base_camera))
        object.__setattr__(self, "D", _as_distortion(self.D))
        if int(self.width) <= 0 or int(self.height) <= 0:
            raise ValueError(f"image size must be positive, got {self.width}x{self.height}")
        object.__setattr__(self, "width", int(self.width))
        object.__setattr__(self, "height", int(self.height))

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_camera_info(
        cls,
        k: np.ndarray | list[float],
        d: np.ndarray | list[float] | None,
        width: int,
        height: int,
        frame_id: str,
        T_base_camera: np.ndarray,
        distortion_model: str = "plumb_bob",
    ) -> PinholeCamera:
        """Build from the fields of a ``sensor_msgs/CameraInfo`` (plain values, no message).

        Parameters
        ----------
        k
            ``CameraInfo.k``: 9 row-major values (or a 3x3 array).
        d
            ``CameraInfo.d``; empty or all zeros for no distortion.
        width, height
            ``CameraInfo.width`` and ``.height``.
        frame_id
            ``CameraInfo.header.frame_id``: the optical frame.
        T_base_camera
            Pose of that frame in ``base_link`` (from tf or a mounting, see ``mounting``).
        distortion_model
            ``CameraInfo.distortion_model``; ``plumb_bob`` and ``rational_polynomial`` are
            handled; any name is accepted when ``d`` is empty or all zeros.
        """
        coeffs = np.asarray([] if d is None else d, dtype=np.float64).ravel()
        if not np.any(coeffs):
            # No distortion: an ideal pinhole whatever the model's name (drivers publish
            # e.g. "plumb_bob", "" or "inverse_brown_conrady" with all-zero coefficients).
            coeffs = np.zeros(0)
        elif distortion_model not in DISTORTION_MODELS:
            raise ValueError(
                f"unsupported distortion_model {distortion_model!r}; "
                f"handled: {sorted(DISTORTION_MODELS)}"
            )
        if coeffs.size and coeffs.size not in DISTORTION_MODELS[distortion_model]:
            raise ValueError(
                f"{distortion_model} expects {DISTORTION_MODELS[distortion_model]} coefficients, "
                f"got {coeffs.size}"
            )
        return cls(
            K=np.asarray(k, dtype=np.float64),
            width=width,
            height=height,
            T_base_camera=T_base_camera,
            D=coeffs if coeffs.size else None,
            frame_id=frame_id,
        )

    def to_camera_info(self) -> dict:
        """The ``sensor_msgs/CameraInfo`` fields of this camera as plain Python values.

        ``p`` is ``[K | 0]`` (a monocular camera); ``r`` is the identity.
        """
        d = [0.0] * 5 if self.D is None else self.D.tolist()
        models = [m for m, sizes in DISTORTION_MODELS.items() if len(d) in sizes]
        if not models:
            raise ValueError(f"{len(d)} distortion coefficients have no CameraInfo model")
        model = models[0]
        P = np.hstack([self.K, np.zeros((3, 1))])
        return {
            "frame_id": self.frame_id,
            "width": self.width,
            "height": self.height,
            "distortion_model": model,
            "d": d,
            "k": self.K.ravel().tolist(),
            "r": np.eye(3).ravel().tolist(),
            "p": P.ravel().tolist(),
        }

    def with_pose(self, T_base_camera: np.ndarray) -> PinholeCamera:
        """The same camera at another pose (e.g. the wrist camera after the arm moved)."""
        return PinholeCamera(self.K, self.width, self.height, T_base_camera, self.D, self.frame_id)

    def resized(self, width: int, height: int) -> PinholeCamera:
        """The same camera imaging at another resolution (intrinsics scaled per axis).

        Uses the pixel-centre convention: ``c' = (c + 0.5) * s - 0.5``.
        """
        if width <= 0 or height <= 0:
            raise ValueError(f"image size must be positive, got {width}x{height}")
        sx, sy = width / self.width, height / self.height
        K = self.K.copy()
        K[0, 0] *= sx
        K[0, 1] *= sx
        K[1, 1] *= sy
        K[0, 2] = (K[0, 2] + 0.5) * sx - 0.5
        K[1, 2] = (K[1, 2] + 0.5) * sy - 0.5
        return PinholeCamera(K, width, height, self.T_base_camera, self.D, self.frame_id)

    # ------------------------------------------------------------------ properties
    @property
    def fx(self) -> float:
        """Focal length along u, pixels."""
        return float(self.K[0, 0])

    @property
    def fy(self) -> float:
        """Focal length along v, pixels."""
        return float(self.K[1, 1])

    @property
    def cx(self) -> float:
        """Principal point u, pixels."""
        return float(self.K[0, 2])

    @property
    def cy(self) -> float:
        """Principal point v, pixels."""
        return float(self.K[1, 2])

    @property
    def has_distortion(self) -> bool:
        """Whether non-zero distortion coefficients are set."""
        return self.D is not None

    @property
    def position(self) -> np.ndarray:
        """Optical centre in ``base_link`` (m)."""
        return self.T_base_camera[:3, 3].copy()

    @property
    def optical_axis(self) -> np.ndarray:
        """Unit viewing direction (the optical z axis) in ``base_link``."""
        return self.T_base_camera[:3, 2].copy()

    @cached_property
    def T_camera_base(self) -> np.ndarray:
        """Inverse pose: maps ``base_link`` points into the optical frame."""
        R = self.T_base_camera[:3, :3]
        t = self.T_base_camera[:3, 3]
        T = np.eye(4)
        T[:3, :3] = R.T
        T[:3, 3] = -R.T @ t
        return T

    # ------------------------------------------------------------------ frames
    def to_camera(self, points_base: np.ndarray) -> np.ndarray:
        """Points from ``base_link`` into the optical frame, (N, 3)."""
        p = _as_points(points_base, "points_base")
        T = self.T_camera_base
        return p @ T[:3, :3].T + T[:3, 3]

    def to_base(self, points_camera: np.ndarray) -> np.ndarray:
        """Points from the optical frame into ``base_link``, (N, 3)."""
        p = _as_points(points_camera, "points_camera")
        T = self.T_base_camera
        return p @ T[:3, :3].T + T[:3, 3]

    # ------------------------------------------------------------------ projection
    def project(self, points_base: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Project ``base_link`` points into the image.

        Parameters
        ----------
        points_base
            (N, 3) points (or one point of shape (3,)) in ``base_link``, metres.

        Returns
        -------
        uv
            (N, 2) pixel coordinates; NaN for points at or behind the optical centre
            (z <= 0), which no camera can image.
        depth
            (N,) z in the optical frame (m), negative behind the camera.
        """
        pc = self.to_camera(points_base)
        z = pc[:, 2]
        uv = np.full((pc.shape[0], 2), np.nan)
        front = z > 1e-9
        if np.any(front):
            if self.D is None:
                x = pc[front, 0] / z[front]
                y = pc[front, 1] / z[front]
                uv[front, 0] = self.K[0, 0] * x + self.K[0, 1] * y + self.K[0, 2]
                uv[front, 1] = self.K[1, 1] * y + self.K[1, 2]
            else:
                img, _ = cv2.projectPoints(
                    pc[front].reshape(-1, 1, 3), np.zeros(3), np.zeros(3), self.K, self.D
                )
                uv[front] = img.reshape(-1, 2)
        return uv, z

    def in_image(self, uv: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """Boolean mask of pixel coordinates inside the image (NaN counts as outside)."""
        uv = np.asarray(uv, dtype=np.float64).reshape(-1, 2)
        with np.errstate(invalid="ignore"):
            return (
                (uv[:, 0] >= -0.5 + margin)
                & (uv[:, 0] < self.width - 0.5 - margin)
                & (uv[:, 1] >= -0.5 + margin)
                & (uv[:, 1] < self.height - 0.5 - margin)
            )

    def normalized(self, uv: np.ndarray) -> np.ndarray:
        """Undistorted normalised image coordinates (x/z, y/z) of pixels, (N, 2)."""
        uv = np.asarray(uv, dtype=np.float64)
        if uv.ndim == 1 and uv.shape[0] == 2:
            uv = uv[None, :]
        if uv.ndim != 2 or uv.shape[1] != 2:
            raise ValueError(f"uv must have shape (N, 2), got {uv.shape}")
        if self.D is None:
            y = (uv[:, 1] - self.K[1, 2]) / self.K[1, 1]
            x = (uv[:, 0] - self.K[0, 2] - self.K[0, 1] * y) / self.K[0, 0]
            return np.stack([x, y], axis=1)
        # The iterative variant with a tight criterion: the default 5 iterations leave
        # sub-pixel residuals for strong distortion.
        und = cv2.undistortPointsIter(
            uv.reshape(-1, 1, 2),
            self.K,
            self.D,
            np.eye(3),
            np.eye(3),
            (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 100, 1e-14),
        )
        return und.reshape(-1, 2)

    def backproject(self, uv: np.ndarray, depth: np.ndarray | float) -> np.ndarray:
        """Pixels with depth (optical-frame z, m) to ``base_link`` points, (N, 3).

        NaN depths give NaN points.
        """
        xy = self.normalized(uv)
        z = np.broadcast_to(np.asarray(depth, dtype=np.float64).ravel(), (xy.shape[0],))
        pc = np.column_stack([xy[:, 0] * z, xy[:, 1] * z, z])
        return self.to_base(pc)

    @cached_property
    def _ray_grid(self) -> np.ndarray:
        """(H, W, 2) undistorted normalised coordinates of every pixel centre."""
        u, v = np.meshgrid(np.arange(self.width), np.arange(self.height))
        uv = np.column_stack([u.ravel(), v.ravel()]).astype(np.float64)
        return self.normalized(uv).reshape(self.height, self.width, 2)

    def pixel_rays(self) -> tuple[np.ndarray, np.ndarray]:
        """Ray origin and per-pixel directions in ``base_link`` for rendering.

        Returns
        -------
        origin
            (3,) optical centre.
        directions
            (H, W, 3) directions scaled so that the optical-frame z component is 1: a hit at
            ray parameter ``t`` lies at depth ``t``.
        """
        xy = self._ray_grid
        d_cam = np.concatenate([xy, np.ones(xy.shape[:2] + (1,))], axis=2)
        return self.position, d_cam @ self.T_base_camera[:3, :3].T

    def depth_to_points(
        self, depth: np.ndarray, mask: np.ndarray | None = None, frame: str = "base"
    ) -> np.ndarray:
        """Back-project a whole depth image.

        Parameters
        ----------
        depth
            (H, W) depth in metres, NaN (or 0) for no reading; use
            ``tref6_ros.perception.depth.to_metres`` first for 16UC1 images.
        mask
            Optional (H, W) boolean selection.
        frame
            ``"base"`` (``base_link``) or ``"camera"`` (the optical frame).

        Returns
        -------
        ndarray
            Without ``mask``: (H, W, 3) with NaN where depth is missing. With ``mask``:
            (M, 3) points of the masked pixels that have a valid depth, in row-major order.
        """
        depth = np.asarray(depth)
        if depth.shape != (self.height, self.width):
            raise ValueError(
                f"depth image is {depth.shape}, camera is {self.height}x{self.width} (HxW)"
            )
        if not np.issubdtype(depth.dtype, np.floating):
            raise ValueError(
                f"depth must be float metres, got {depth.dtype}; convert with depth.to_metres"
            )
        if frame not in ("base", "camera"):
            raise ValueError(f"frame must be 'base' or 'camera', got {frame!r}")
        z = depth.astype(np.float64)
        z = np.where(z > 0, z, np.nan)
        xy = self._ray_grid
        if mask is not None:
            mask = np.asarray(mask, dtype=bool)
            if mask.shape != depth.shape:
                raise ValueError(f"mask is {mask.shape}, depth is {depth.shape}")
            sel = mask & np.isfinite(z)
            zz = z[sel]
            pc = np.column_stack([xy[sel][:, 0] * zz, xy[sel][:, 1] * zz, zz])
            return pc if frame == "camera" else self.to_base(pc)
        pc = np.concatenate([xy * z[..., None], z[..., None]], axis=2)
        if frame == "camera":
            return pc
        T = self.T_base_camera
        return pc @ T[:3, :3].T + T[:3, 3]


@dataclass(frozen=True)
class Intrinsics:
    """A camera's calibration without a pose: a preset to place with :meth:`at`.

    Attributes
    ----------
    fx, fy, cx, cy
        Focal lengths and principal point, pixels.
    width, height
        Image size, pixels.
    D
        Distortion coefficients (OpenCV order), empty for none.
    frame_id
        The optical frame the driver stamps the images with.
    """

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int
    D: tuple[float, ...] = ()
    frame_id: str = "camera_color_frame"

    @property
    def K(self) -> np.ndarray:
        """3x3 camera matrix."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def at(self, T_base_camera: np.ndarray, frame_id: str | None = None) -> PinholeCamera:
        """Place the calibration at a pose of the optical frame in ``base_link``."""
        return PinholeCamera(
            self.K,
            self.width,
            self.height,
            T_base_camera,
            np.asarray(self.D) if self.D else None,
            frame_id or self.frame_id,
        )


#: Kinova vision module, colour stream default calibration (640x480, no distortion).
KINOVA_WRIST_COLOR = Intrinsics(653.68, 651.86, 311.75, 232.40, 640, 480)
#: Kinova vision module, depth stream default calibration (480x270, no distortion).
KINOVA_WRIST_DEPTH = Intrinsics(
    360.01, 360.01, 243.87, 137.92, 480, 270, frame_id="camera_depth_frame"
)
#: An external Intel RealSense D435 colour stream, depth aligned to colour (640x480).
REALSENSE_D435 = Intrinsics(
    386.0, 386.0, 323.0, 235.0, 640, 480, frame_id="camera_color_optical_frame"
)
