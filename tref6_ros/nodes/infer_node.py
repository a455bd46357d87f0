"""infer_node: influence-point inference on a demonstration path (over tref6_ros.influence).

Input: ``/tref6/demo/path`` (nav_msgs/Path, reliable transient-local) or the last Path of a bag
given by ``bag_path``, and the optional gripper signal ``/tref6/demo/gripper`` (one closure value
per pose, 0 open .. 1 closed). As the authors do, only the task phase is fitted: the poses from
the gripper's close to its reopening (``task_phase_only``; read by
:func:`tref6_ros.skill.reading.read_demonstration`, threshold in config/dmp.yaml); without a
gripper signal, the whole path. The path holds tool poses (record_node's convention), so the
influence point is fitted on the tool's path, as ``chain.learn_demo`` does. Inference waits
``settle_time`` after the last input so a path and its gripper signal are used together, in
whichever order they arrive.

Output: ``/tref6/influence_point`` (geometry_msgs/PointStamped, reliable transient-local), in
the path's frame and with the path's stamp. The status carries what the estimator measured
on the recording (noise level, scale, samples kept) and the point's uncertainty; an estimate
whose uncertainty exceeds the core's threshold (config/influence.yaml ``max_uncertainty``,
2 cm) is published flagged with a WARN status, and refused (ERROR status, nothing
published) when the node's own ``max_uncertainty`` parameter is set (> 0) and exceeded.
Service ``~/infer`` (std_srvs/Trigger) re-runs the
inference on the last path with the current parameters. Inference runs in its own
mutually-exclusive callback group, so parameter and status traffic stays responsive.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from geometry_msgs.msg import PointStamped
from nav_msgs.msg import Path
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.node import Node
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

from msg_adapters.path import path_to_arrays, point_stamped_msg
from msg_adapters.skill_io import gripper_signal_to_array
from msg_adapters.time import to_nanoseconds
from tref6_ros.influence import infer_influence_point
from tref6_ros.nodes.node_support import (
    LATCHED_QOS,
    StatusReporter,
    declare_parameters,
    help_parser,
    outgoing_text,
    run_node,
)
from tref6_ros.skill.reading import read_demonstration

NAME = "infer_node"
INTERFACES = """\
topics:
  subscribes  <path_topic>  nav_msgs/Path (reliable, transient-local)
  subscribes  <gripper_topic>  std_msgs/Float64MultiArray, optional (reliable, transient-local)
  publishes   <output_topic>  geometry_msgs/PointStamped (reliable, transient-local)
  publishes   ~/status  std_msgs/String, JSON status lines (reliable, last 10 latched)
services:
  ~/infer  std_srvs/Trigger: re-run inference on the last path with the current parameters"""


class InferNode(Node):
    """Infers the influence point of each demonstration path it receives."""

    def __init__(self) -> None:
        super().__init__(NAME)
        self._work = MutuallyExclusiveCallbackGroup()
        self._status = StatusReporter(self)
        self.params = declare_parameters(self, NAME, on_change=self._on_parameters_set)
        self._last_path: Any = None
        self._last_gripper: np.ndarray | None = None
        self._last_source = ""
        self._bag_timer = None
        self._settle_timer = None
        self._pub = self.create_publisher(PointStamped, self.params["output_topic"], LATCHED_QOS)
        self.create_subscription(
            Path, self.params["path_topic"], self._on_path, LATCHED_QOS, callback_group=self._work
        )
        self.create_subscription(
            Float64MultiArray,
            self.params["gripper_topic"],
            self._on_gripper,
            LATCHED_QOS,
            callback_group=self._work,
        )
        self.create_service(Trigger, "~/infer", self._on_infer, callback_group=self._work)
        self._status.report("info", "idle", f"waiting for a path on {self.params['path_topic']}")
        if self.params["bag_path"]:
            self._schedule_bag_load()

    # ------------------------------------------------------------------ parameters
    def _on_parameters_set(self, changed: dict[str, Any]) -> None:
        if changed.get("bag_path"):
            self._schedule_bag_load()

    def _schedule_bag_load(self) -> None:
        """Load the bag in the work group (not in the parameter service's callback)."""
        if self._bag_timer is not None:
            self._bag_timer.cancel()
            self.destroy_timer(self._bag_timer)
        self._bag_timer = self.create_timer(0.01, self._load_bag, callback_group=self._work)

    def _load_bag(self) -> None:
        self._bag_timer.cancel()
        path = self.params["bag_path"]
        topic = self.params["path_topic"]
        try:
            from tref6_ros.bags import BagReader

            with BagReader(path) as reader:
                reader.require([topic], {topic: "nav_msgs/msg/Path"})
                messages = reader.read_topic(topic)
                gripper_topic = self.params["gripper_topic"]
                grippers = (
                    reader.read_topic(gripper_topic) if gripper_topic in reader.topics else []
                )
        except ValueError as exc:
            self._status.report("error", "error", f"cannot read a path from bag: {exc}")
            return
        except Exception as exc:  # noqa: BLE001 - a reader fault must not kill the node
            text = f"reading bag {path} crashed: {type(exc).__name__}: {exc}"
            self._status.report("error", "error", text)
            return
        if not messages:
            self._status.report("error", "error", f"bag {path} has no message on {topic}")
            return
        self._last_path, self._last_source = messages[-1].msg, f"bag {path}"
        self._last_gripper = None
        if grippers:
            try:
                self._last_gripper = gripper_signal_to_array(grippers[-1].msg)
            except ValueError as exc:
                self._status.report("warn", "ok", f"gripper signal in bag {path} ignored: {exc}")
        self._infer()

    # ------------------------------------------------------------------ callbacks
    def _on_path(self, msg: Path) -> None:
        self._last_path, self._last_source = msg, f"topic {self.params['path_topic']}"
        self._schedule_inference()

    def _on_gripper(self, msg: Float64MultiArray) -> None:
        try:
            self._last_gripper = gripper_signal_to_array(msg)
        except ValueError as exc:
            self._last_gripper = None
            self._status.report("error", "error", f"gripper signal ignored: {exc}")
            return
        if self._last_path is not None:
            self._schedule_inference()

    def _schedule_inference(self) -> None:
        """(Re)start the settle timer: infer once no input changed for ``settle_time``."""
        if self._settle_timer is not None:
            self._settle_timer.cancel()
            self.destroy_timer(self._settle_timer)
        self._settle_timer = self.create_timer(
            max(float(self.params["settle_time"]), 1e-3), self._settled, callback_group=self._work
        )

    def _settled(self) -> None:
        self._settle_timer.cancel()
        self._infer()

    def _on_infer(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        if self._last_path is None:
            response.success = False
            response.message = "no path received yet"
            self._status.report("warn", "idle", "~/infer called before any path arrived")
            return response
        success, message = self._infer()
        response.success, response.message = success, outgoing_text(message)
        return response

    # ------------------------------------------------------------------ inference
    def _infer(self) -> tuple[bool, str]:
        """Run inference on the last path, publish the point; return (success, message)."""
        msg, source = self._last_path, self._last_source
        started = time.perf_counter()
        try:
            point, frame_id, stamp_ns, est, phase = self._estimate(msg, self._last_gripper)
            self._check_uncertainty(est)
        except ValueError as exc:
            text = f"inference on the path from {source} failed: {exc}"
            self._status.report("error", "error", text)
            return False, text
        except Exception as exc:  # noqa: BLE001 - an estimator fault must not kill the node
            text = f"inference on the path from {source} crashed: {type(exc).__name__}: {exc}"
            self._status.report("error", "error", text)
            return False, text
        out = point_stamped_msg(point, frame_id=frame_id, stamp_ns=stamp_ns)
        self._pub.publish(out)
        elapsed = time.perf_counter() - started
        text = (
            f"influence point ({point[0]:.4f}, {point[1]:.4f}, {point[2]:.4f}) m in "
            f"{frame_id} from {est.n_samples} samples ({phase}) of {source} "
            f"[{est.method}, {self.params['parameterization']}, {elapsed * 1e3:.1f} ms]"
        )
        if est.flagged:
            text = f"{text}; FLAGGED: {uncertainty_text(est)}"
        self._status.report(
            "warn" if est.flagged else "info",
            "ok",
            text,
            **measured_fields(est),
            point=point,
            frame_id=frame_id,
            score=float(est.score),
            method=est.method,
            n_samples=int(est.n_samples),
            converged=bool(est.converged),
            phase=phase,
            seconds=elapsed,
        )
        return True, text

    def _check_uncertainty(self, est: Any) -> None:
        """Refuse an estimate whose uncertainty exceeds ``max_uncertainty`` (when set, > 0)."""
        limit = float(self.params["max_uncertainty"])
        if limit > 0 and est.flagged:
            raise ValueError(
                f"refused, not published: {uncertainty_text(est)} exceeds max_uncertainty = "
                f"{limit:.4g} m"
            )

    def _estimate(
        self, msg: Any, gripper: np.ndarray | None
    ) -> tuple[np.ndarray, str, int, Any, str]:
        arrays = path_to_arrays(msg)
        if len(arrays.positions) < 2:
            raise ValueError(f"the path has {len(arrays.positions)} pose(s); need a trajectory")
        times = arrays.times_from_start()
        if np.all(times == 0.0):
            times = None  # unstamped path: the estimator uses unit spacing / arc length
        phase_only = bool(self.params["task_phase_only"])
        reading = read_demonstration(arrays.positions, arrays.quaternions,
                                     gripper if phase_only else None)
        if reading.note:
            self._status.report("warn", "ok", f"{reading.note}: fitting the whole path")
        phase = reading.task_phase
        phase_note = reading.phase_note() if phase_only or gripper is None else "whole path"
        est = infer_influence_point(
            reading.positions[phase],
            None if times is None else times[phase],
            method=self.params["method"],
            parameterization=self.params["parameterization"],
            seed=int(self.params["seed"]),
            **self._threshold(),
        )
        point = np.asarray(est.point, dtype=np.float64)
        if not np.all(np.isfinite(point)):
            raise ValueError(f"the estimator returned a non-finite point {point.tolist()}")
        frame_id = arrays.frame_id or self.params["default_frame"]
        stamp_ns = to_nanoseconds(msg.header.stamp)
        if stamp_ns == 0:
            stamp_ns = self.get_clock().now().nanoseconds
        return point, frame_id, stamp_ns, est, phase_note


    def _threshold(self) -> dict:
        """The node's ``max_uncertainty`` for the estimator's flag, if set (else the core's)."""
        limit = float(self.params["max_uncertainty"])
        return {"max_uncertainty": limit} if limit > 0 else {}


def uncertainty_text(est: Any) -> str:
    """The uncertainty and the measured noise of an estimate, in words."""
    noise = "unknown" if est.noise_level is None else f"{est.noise_level:.3g} m"
    why = getattr(est, "flag_reason", "") or "too noisy to locate the point"
    return (
        f"point uncertainty {est.uncertainty:.3g} m (measured noise {noise}, scale "
        f"{est.scale:.3g}, {est.samples_kept} samples kept): {why}"
    )


def measured_fields(est: Any) -> dict:
    """What the estimator measured and used, for the status: plain numbers, None if unknown."""
    def number(value: Any) -> float | None:
        return None if value is None else float(value)

    return {
        "noise_level": number(est.noise_level),
        "scale": number(est.scale),
        "samples_kept": None if est.samples_kept is None else int(est.samples_kept),
        "uncertainty": number(est.uncertainty),
        "flagged": bool(est.flagged),
    }


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``ros2 run tref6_ros infer_node``."""
    parser = help_parser(
        NAME, "Influence-point inference (TReF-6) on a demonstration path.", INTERFACES
    )
    return run_node(InferNode, parser, argv)


if __name__ == "__main__":
    raise SystemExit(main())
