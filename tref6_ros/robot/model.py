"""The Kinova Gen3 7-DoF model: pinocchio kinematics behind a 7-joint-angle API.

Pinocchio turns each URDF continuous joint into a (cos, sin) pair, so its configuration has
nq = 11 entries for nv = 7 velocities. :meth:`Gen3.to_pinocchio` and
:meth:`Gen3.from_pinocchio` are the one place where the two are converted; everything public
in :mod:`tref6_ros.robot` speaks 7 joint angles in rad, in the order ``joint_1`` ... ``joint_7``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

from tref6_ros.robot.config import load_robot_config, pose_to_matrix
from tref6_ros.robot.ik import IKResult, UnreachableError, solve_ik
from tref6_ros.robot.limits import JointLimits

ARM_JOINTS: tuple[str, ...] = tuple(f"joint_{i}" for i in range(1, 8))
"""The Gen3 7-DoF arm joints in model order, as the URDF and the Kinova driver name them."""
BASE_FRAME = "base_link"
EE_FRAME = "end_effector_link"
TOOL_FRAME = "tool_frame"

# Kinova's named poses (rad), from the driver's configuration.
NAMED_POSES = {
    "zero": (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    "home": (0.0, 0.2618, np.pi, -2.2689, 0.0, 0.9599, np.pi / 2),
    "retract": (0.0, -0.3491, np.pi, -2.5482, 0.0, -0.8727, np.pi / 2),
}


def as_transform(value: object, name: str = "transform") -> np.ndarray:
    """A 4x4 rigid transform from a 4x4 array or 7 numbers (x, y, z, qx, qy, qz, qw).

    Raises
    ------
    ValueError
        On a wrong shape, non-finite entries or a rotation block that is not a rotation.
    """
    arr = np.asarray(value, dtype=float)
    if arr.shape == (7,):
        return pose_to_matrix(arr[:3], arr[3:], name)
    if arr.shape != (4, 4):
        raise ValueError(f"{name}: expected a 4x4 transform or 7 numbers xyz+quat, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: non-finite entries")
    rot = arr[:3, :3]
    if not np.allclose(rot.T @ rot, np.eye(3), atol=1e-6) or np.linalg.det(rot) < 0:
        raise ValueError(f"{name}: the 3x3 block is not a rotation matrix")
    if not np.allclose(arr[3], [0.0, 0.0, 0.0, 1.0]):
        raise ValueError(f"{name}: last row must be (0, 0, 0, 1), got {arr[3].tolist()}")
    return arr


class Gen3:
    """Kinova Gen3 7-DoF kinematics (forward, Jacobian, inverse) with pinocchio.

    Parameters
    ----------
    urdf_path : str or Path, optional
        URDF of the arm; default: the one named in ``config/robot.yaml``.
    tool_offset : array_like, optional
        Tool point relative to ``end_effector_link`` as a 4x4 transform or 7 numbers
        (x, y, z, qx, qy, qz, qw). It becomes the model frame ``tool_frame``. Default: the
        offset in ``config/robot.yaml``.

    Notes
    -----
    Every frame of the URDF (links such as ``end_effector_link`` or ``camera_color_frame``) and
    ``tool_frame`` can be named in :meth:`fk`, :meth:`jacobian` and :meth:`ik`. Poses are
    expressed in ``base_link``.
    """

    def __init__(self, urdf_path: str | Path | None = None, tool_offset: object = None) -> None:
        config = load_robot_config()
        path = Path(urdf_path) if urdf_path is not None else config.urdf
        if not path.is_file():
            raise ValueError(f"URDF not found: {path}")
        self.urdf_path = path
        self.model = pin.buildModelFromUrdf(str(path))
        offset = (
            config.tool_offset if tool_offset is None else as_transform(tool_offset, "tool_offset")
        )
        self.tool_offset = np.array(offset)
        self._add_tool_frame(self.tool_offset)
        self.data = self.model.createData()
        self._setup_joint_maps()
        self._rng = np.random.default_rng(config.ik.random_seed)

    def _add_tool_frame(self, offset: np.ndarray) -> None:
        ee_id = self.model.getFrameId(EE_FRAME)
        if ee_id >= self.model.nframes:
            raise ValueError(f"{self.urdf_path}: no frame named {EE_FRAME}")
        ee = self.model.frames[ee_id]
        placement = ee.placement * pin.SE3(offset[:3, :3], offset[:3, 3])
        frame = pin.Frame(TOOL_FRAME, ee.parentJoint, ee_id, placement, pin.FrameType.OP_FRAME)
        self.model.addFrame(frame)

    def _setup_joint_maps(self) -> None:
        model = self.model
        joints = list(model.joints)[1:]
        names = tuple(model.names)[1:]
        if model.nv != len(joints) or any(j.nv != 1 for j in joints):
            raise ValueError(f"{self.urdf_path}: expected single-DoF joints only")
        self.continuous = np.array([j.nq == 2 for j in joints])
        idx_q = np.array([j.idx_q for j in joints])
        self._rev = np.flatnonzero(~self.continuous)
        self._cont = np.flatnonzero(self.continuous)
        self._q_rev = idx_q[self._rev]
        self._q_cos = idx_q[self._cont]
        self._q_sin = idx_q[self._cont] + 1
        lower = np.full(len(joints), -np.inf)
        upper = np.full(len(joints), np.inf)
        lower[self._rev] = model.lowerPositionLimit[self._q_rev]
        upper[self._rev] = model.upperPositionLimit[self._q_rev]
        self.limits = JointLimits(
            names=names,
            lower=lower,
            upper=upper,
            velocity=np.array(model.velocityLimit, dtype=float),
            effort=np.array(model.effortLimit, dtype=float),
            continuous=self.continuous.copy(),
        )

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Joint names in model order (``joint_1`` ... ``joint_7``)."""
        return self.limits.names

    @property
    def n_joints(self) -> int:
        """Number of joints (7)."""
        return self.limits.n

    @property
    def frame_names(self) -> tuple[str, ...]:
        """Names usable as ``frame`` (URDF links, joints and ``tool_frame``)."""
        return tuple(f.name for f in self.model.frames)

    def frame_id(self, frame: str) -> int:
        """Pinocchio index of a named frame.

        Raises
        ------
        ValueError
            When the frame does not exist.
        """
        if not self.model.existFrame(frame):
            links = [f.name for f in self.model.frames if f.type in (pin.BODY, pin.OP_FRAME)]
            raise ValueError(f"unknown frame {frame!r}; frames: {links}")
        return self.model.getFrameId(frame)

    def named_pose(self, name: str) -> np.ndarray:
        """One of Kinova's named joint configurations (``zero``, ``home``, ``retract``)."""
        if name not in NAMED_POSES:
            raise ValueError(f"unknown named pose {name!r}; known: {sorted(NAMED_POSES)}")
        return np.array(NAMED_POSES[name], dtype=float)

    def to_pinocchio(self, q: np.ndarray) -> np.ndarray:
        """Pinocchio configuration (nq = 11) from 7 joint angles (no checks: internal hot path)."""
        out = np.empty(self.model.nq)
        out[self._q_rev] = q[self._rev]
        angles = q[self._cont]
        out[self._q_cos] = np.cos(angles)
        out[self._q_sin] = np.sin(angles)
        return out

    def from_pinocchio(self, q_pin: np.ndarray) -> np.ndarray:
        """7 joint angles from a pinocchio configuration (continuous joints in (-pi, pi])."""
        q_pin = np.asarray(q_pin, dtype=float)
        out = np.empty(self.n_joints)
        out[self._rev] = q_pin[self._q_rev]
        out[self._cont] = np.arctan2(q_pin[self._q_sin], q_pin[self._q_cos])
        return out

    def fk(self, q: object, frame: str = EE_FRAME) -> np.ndarray:
        """Pose of ``frame`` in ``base_link`` as a 4x4 transform.

        Parameters
        ----------
        q : array_like (7,) or (N, 7)
            Joint angles in rad.
        frame : str
            Any model frame (default ``end_effector_link``).

        Returns
        -------
        ndarray (4, 4) or (N, 4, 4)
        """
        arr = self.limits.check_joints(q, "q")
        fid = self.frame_id(frame)
        poses = np.array([self._placement(row, fid).homogeneous for row in np.atleast_2d(arr)])
        return poses[0] if arr.ndim == 1 else poses

    def _placement(self, q: np.ndarray, fid: int) -> pin.SE3:
        pin.forwardKinematics(self.model, self.data, self.to_pinocchio(q))
        return pin.updateFramePlacement(self.model, self.data, fid).copy()

    def jacobian(self, q: object, frame: str = EE_FRAME, local: bool = True) -> np.ndarray:
        """6x7 frame Jacobian (linear rows first) in the frame itself or ``LOCAL_WORLD_ALIGNED``."""
        arr = self.limits.check_joints(q, "q")
        if arr.ndim != 1:
            raise ValueError(f"q: expected shape (7,), got {arr.shape}")
        ref = pin.LOCAL if local else pin.LOCAL_WORLD_ALIGNED
        fid = self.frame_id(frame)
        return pin.computeFrameJacobian(self.model, self.data, self.to_pinocchio(arr), fid, ref)

    def ik(
        self,
        T_target: object,
        q_seed: object,
        frame: str = EE_FRAME,
        *,
        restarts: int | None = None,
        position_tolerance: float | None = None,
        orientation_tolerance: float | None = None,
        max_iterations: int | None = None,
    ) -> np.ndarray:
        """Joint angles putting ``frame`` at ``T_target`` (base_link), starting from ``q_seed``.

        Damped least squares on the SE(3) log error (:func:`tref6_ros.robot.ik.solve_ik`),
        revolute joints kept inside their limits, continuous joints free and returned near the
        seed. When the seed does not converge, ``restarts`` random seeds are tried in turn.

        Raises
        ------
        UnreachableError
            (a ``ValueError``) naming the target and the residual when no attempt converges.
        ValueError
            On a malformed target, a NaN seed or a seed outside the joint limits.
        """
        result = self.solve(
            T_target,
            q_seed,
            frame,
            restarts=restarts,
            position_tolerance=position_tolerance,
            orientation_tolerance=orientation_tolerance,
            max_iterations=max_iterations,
        )
        if not result.converged:
            raise UnreachableError(as_transform(T_target, "T_target"), frame, result)
        return result.q

    def solve(
        self,
        T_target: object,
        q_seed: object,
        frame: str = EE_FRAME,
        *,
        restarts: int | None = None,
        **settings: float | int | None,
    ) -> IKResult:
        """Like :meth:`ik` but returning the :class:`IKResult` instead of raising on failure."""
        config = load_robot_config().ik
        target = as_transform(T_target, "T_target")
        seed = self.limits.require_within(q_seed, "q_seed")
        if seed.ndim != 1:
            raise ValueError(f"q_seed: expected shape (7,), got {seed.shape}")
        fid = self.frame_id(frame)
        n_restarts = config.restarts if restarts is None else int(restarts)
        best = solve_ik(self, target, seed, fid, **settings)
        for _ in range(n_restarts):
            if best.converged:
                break
            trial = solve_ik(self, target, self.random_configuration(), fid, **settings)
            if trial.converged or trial.cost < best.cost:
                best = trial
        if best.converged:
            q = self.limits.unwrap(best.q[None], reference=seed)[0]
            best = IKResult(q, best.position_error, best.orientation_error, best.iterations, True)
        return best

    def random_configuration(self, rng: np.random.Generator | None = None) -> np.ndarray:
        """Uniformly random joint angles (revolute in their limits, continuous in [-pi, pi))."""
        rng = self._rng if rng is None else rng
        lower = np.where(self.continuous, -np.pi, self.limits.lower)
        upper = np.where(self.continuous, np.pi, self.limits.upper)
        return rng.uniform(lower, upper)
